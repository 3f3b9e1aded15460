//! Running case files as the program does: the file read with its study sections
//! ([`CaseFile`]), the study's geometry expanded, its stop rule installed, then the engine's
//! run loop ([`rheosph_engine::run`]).

use crate::case_file::{CaseFile, Override};
use crate::lflow::study::metres;
use crate::study::Registry;
use rheosph_engine::run::{
    self, CheckReport, Observers, RunError, RunObserver, RunOptions, RunSummary,
};
use std::path::{Path, PathBuf};

pub use crate::format::num;

/// The case file of a run, read back from its summary's `case` (the case as given) with the
/// shipped studies; None if it does not read (a summary of another registry's study).
pub fn case_of(s: &RunSummary) -> Option<CaseFile> {
    CaseFile::from_as_given_value(&Registry::shipped(), s.case.clone()).ok()
}

/// Why the run ended, in words: the stop rule that ended it, or the end time, with what the
/// case's study adds to it (the L-flow: whether the flow stopped, is still flowing or never
/// flowed).
pub fn ending(s: &RunSummary) -> String {
    if s.stop_reason != run::END_TIME {
        return s.stop_message.clone();
    }
    let mut out = format!("end time {} s reached", num(s.final_time_s, 4));
    let cf = case_of(s);
    if let Some(more) = cf
        .as_ref()
        .and_then(|cf| cf.studies.running())
        .and_then(|st| st.ending(s))
    {
        out.push_str(&more);
    }
    out
}

/// What came out: what the case's study measures (the L-flow's distance from the gate, the
/// flow table's spread), or the front, at the final time.
pub fn outcome(s: &RunSummary) -> String {
    let cf = case_of(s);
    let study = cf.as_ref().and_then(|cf| cf.studies.running());
    if let Some(o) = study.and_then(|st| st.outcome(s)) {
        return o;
    }
    let r = &s.last;
    let axis = cf.as_ref().map_or("x", |cf| cf.case.flow_axis.name());
    format!(
        "front at {axis} = {} m ({} m from its start), largest speed {} m/s at {} s",
        metres(r.front_m),
        metres(s.final_flow_distance_m),
        num(r.max_speed_m_s, 3),
        num(s.final_time_s, 3)
    )
}

/// The lines `rheosph run` prints at the end: why the run ended, what came out, where the
/// outputs are, and the counts and speed.
pub fn result_lines(s: &RunSummary, out_dir: &Path) -> Vec<String> {
    let files: Vec<&str> = [
        "timeseries.csv",
        "timeseries.png",
        "summary.json",
        "particles.pvd",
        "walls.pvd",
    ]
    .into_iter()
    .filter(|f| out_dir.join(f).exists())
    .collect();
    vec![
        format!("{}: {}", s.case_name, ending(s)),
        format!("result: {}", outcome(s)),
        format!("outputs: {} ({})", out_dir.display(), files.join(", ")),
        format!(
            "{} fluid particles, {} steps, {} s wall time, {} particle-steps/s",
            s.fluid_particles,
            s.steps,
            num(s.wall_time_s, 3),
            num(s.particle_steps_per_s, 3)
        ),
    ]
}

/// The one line of `rheosph run --quiet`: why the run ended, what came out, where.
pub fn result_line(s: &RunSummary, out_dir: &Path) -> String {
    format!(
        "{}: {}; {}; outputs in {}",
        s.case_name,
        ending(s),
        outcome(s),
        out_dir.display()
    )
}

/// The stop rule the study of a case installs (none for a plain case).
fn stop_rules(cf: &CaseFile) -> Vec<Box<dyn RunObserver>> {
    cf.studies
        .0
        .iter()
        .filter_map(|s| s.stop_rule(&cf.case))
        .collect()
}

/// The study's stop rules, then `observer`, as one observer.
fn with_stop_rules<'a>(
    stop: &'a mut [Box<dyn RunObserver>],
    observer: &'a mut dyn RunObserver,
) -> Observers<'a> {
    let mut all: Vec<&mut dyn RunObserver> = Vec::new();
    for s in stop.iter_mut() {
        all.push(s.as_mut());
    }
    all.push(observer);
    Observers(all)
}

/// Runs a parsed case file, with `observer` beside the study's stop rules.
pub fn run_case_file(
    cf: &CaseFile,
    file: &Path,
    opts: &RunOptions,
    observer: &mut dyn RunObserver,
) -> Result<RunSummary, RunError> {
    let input = cf.run_input(file).map_err(RunError::Case)?;
    let mut stop = stop_rules(cf);
    run::run(&input, opts, &mut with_stop_rules(&mut stop, observer))
}

/// Loads a case file and runs it.
pub fn run_file(
    path: &Path,
    opts: &RunOptions,
    observer: &mut dyn RunObserver,
) -> Result<RunSummary, RunError> {
    run_file_with(path, &[], opts, observer)
}

/// Loads a case file with `--set` overrides and runs it.
pub fn run_file_with(
    path: &Path,
    overrides: &[Override],
    opts: &RunOptions,
    observer: &mut dyn RunObserver,
) -> Result<RunSummary, RunError> {
    let cf = CaseFile::load_with_overrides(path, overrides).map_err(RunError::Case)?;
    run_case_file(&cf, path, opts, observer)
}

/// Continues the run in `dir` from its latest checkpoint (see [`run::resume`]): with the case
/// stored in the checkpoint, or with `case_file`, which must be the same case.
pub fn resume_dir(
    dir: &Path,
    case_file: Option<&Path>,
    opts: &RunOptions,
    observer: &mut dyn RunObserver,
) -> Result<RunSummary, RunError> {
    resume_dir_with(dir, case_file, &[], opts, observer)
}

/// [`resume_dir`] with `--set` overrides of the case file given (which, overridden, must be
/// the case of the checkpoint); refused without a case file, as the stored case already
/// holds the overrides of the run that wrote it.
pub fn resume_dir_with(
    dir: &Path,
    case_file: Option<&Path>,
    overrides: &[Override],
    opts: &RunOptions,
    observer: &mut dyn RunObserver,
) -> Result<RunSummary, RunError> {
    if case_file.is_none() && !overrides.is_empty() {
        return Err(RunError::Usage(
            "--set with --resume needs the case file: the case stored in the checkpoint \
             already holds the overrides of the run that wrote it"
                .into(),
        ));
    }
    let (ck_path, ck) = run::latest_checkpoint(dir)?;
    let (cf, file) = match case_file {
        Some(p) => (
            CaseFile::load_with_overrides(p, overrides).map_err(RunError::Case)?,
            p.to_path_buf(),
        ),
        None => (
            CaseFile::from_as_given(&ck.case_json).map_err(|e| {
                RunError::Usage(format!(
                    "{}: the stored case cannot be read: {e}",
                    ck_path.display()
                ))
            })?,
            PathBuf::from(&ck.case_file),
        ),
    };
    let input = cf.run_input(&file).map_err(RunError::Case)?;
    let mut stop = stop_rules(&cf);
    run::resume(
        dir,
        &ck_path,
        ck,
        &input,
        opts,
        &mut with_stop_rules(&mut stop, observer),
    )
}

/// Validates a case file and estimates its cost without running it.
pub fn check_file(path: &Path) -> Result<CheckReport, RunError> {
    check_file_with(path, &[]).map(|(r, _)| r)
}

/// [`check_file`] with `--set` overrides; also the stop rule the case's study installs (in
/// words), under which the run may end before the end time of the estimate.
pub fn check_file_with(
    path: &Path,
    overrides: &[Override],
) -> Result<(CheckReport, Option<String>), RunError> {
    let cf = CaseFile::load_with_overrides(path, overrides).map_err(RunError::Case)?;
    let input = cf.run_input(path).map_err(RunError::Case)?;
    Ok((run::check_case(&input.case, path)?, input.stop_rule))
}

/// Times up to `steps` steps of a case file (its study expanded, `--set` applied) on `threads`
/// threads, for `rheosph check`'s wall-time estimate ([`run::time_steps`], at most 5 s of
/// timing).
pub fn time_file_with(
    path: &Path,
    overrides: &[Override],
    threads: Option<usize>,
    steps: u64,
) -> Result<run::StepTiming, RunError> {
    let cf = CaseFile::load_with_overrides(path, overrides).map_err(RunError::Case)?;
    let input = cf.run_input(path).map_err(RunError::Case)?;
    run::time_steps(&input.case, path, threads, steps, 5.0)
}

/// A wall time for people: "about 40 s", "about 12 min", "about 3.5 h".
pub fn about_wall_time(s: f64) -> String {
    if !s.is_finite() {
        "unknown".into()
    } else if s < 90.0 {
        format!("about {} s", num(s.max(1.0), 2))
    } else if s < 3.0 * 3600.0 {
        format!("about {} min", (s / 60.0).round())
    } else {
        format!("about {} h", num(s / 3600.0, 2))
    }
}

/// Expands and sets up a parsed case (as `rheosph check` does) without running it: how a
/// study's command refuses a bad case before its first run starts. `file` names the case in
/// messages.
pub fn check_set_up(cf: &CaseFile, file: &str) -> Result<(), String> {
    let file = PathBuf::from(file);
    let input = cf.run_input(&file).map_err(|e| e.to_string())?;
    run::check_case(&input.case, &file).map_err(|e| e.to_string())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::num;
    use crate::lflow::study::never_flowed;

    /// Series 1 VGM at the paper's resolution creeps 0.091 m past the gate in 10 s without
    /// ever reaching 0.015 m/s: a creep, not "it did not flow".
    #[test]
    fn a_creep_past_the_gate_is_not_called_no_flow() {
        assert!(never_flowed(0.0914, 0.015).contains("crept past the gate"));
        assert!(never_flowed(0.0, 0.015).ends_with("0.015 m/s: it did not flow"));
    }

    #[test]
    fn numbers_are_rounded_for_people() {
        assert_eq!(num(2.499999999999999, 3), "2.5");
        assert_eq!(num(2.5, 3), "2.5");
        assert_eq!(num(10.0, 3), "10");
        assert_eq!(num(0.015, 3), "0.015");
        assert_eq!(num(0.0112934, 3), "0.0113");
        assert_eq!(num(-0.61234, 2), "-0.61");
        assert_eq!(num(8.3123e5, 3), "8.31e5");
        assert_eq!(super::about_wall_time(12.3), "about 12 s");
        assert_eq!(super::about_wall_time(754.0), "about 13 min");
        assert_eq!(super::about_wall_time(5.0 * 3600.0), "about 5 h");
        assert_eq!(num(12345.0, 3), "12300");
        assert_eq!(num(99.96, 3), "100");
        assert_eq!(num(3.7020e-5, 3), "3.7e-5");
        assert_eq!(num(3.7020e-4, 3), "3.7e-4");
        assert_eq!(num(0.00123, 3), "0.00123");
        assert_eq!(num(1.0e7, 3), "1e7");
        assert_eq!(num(0.0, 3), "0");
        assert_eq!(num(f64::NAN, 3), "NaN");
    }
}
