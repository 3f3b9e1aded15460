//! Running case files as the program does: the file read with its study sections
//! ([`CaseFile`]), the study's geometry expanded, its stop rule installed, then the engine's
//! run loop ([`rheosph_engine::run`]).

use crate::case_file::{CaseFile, Override};
use crate::format::metres;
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

/// Continues the run of a parsed case file in `dir` from its checkpoint `ck` (read from
/// `ck_path`), with `observer` beside the study's stop rules (see [`run::resume`]).
pub fn resume_case_file(
    cf: &CaseFile,
    file: &Path,
    dir: &Path,
    (ck_path, ck): (&Path, rheosph_engine::io::checkpoint::Checkpoint),
    opts: &RunOptions,
    observer: &mut dyn RunObserver,
) -> Result<RunSummary, RunError> {
    let input = cf.run_input(file).map_err(RunError::Case)?;
    let mut stop = stop_rules(cf);
    run::resume(
        dir,
        ck_path,
        ck,
        &input,
        opts,
        &mut with_stop_rules(&mut stop, observer),
    )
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
    check_set_up_report(cf, file, None).map(|_| ())
}

/// [`check_set_up`] with the estimate (for the end time `end_time_s`, default the case's)
/// and its warnings ([`warnings`]).
pub fn check_set_up_report(
    cf: &CaseFile,
    file: &str,
    end_time_s: Option<f64>,
) -> Result<(CheckReport, Vec<String>), String> {
    let file = PathBuf::from(file);
    preflight(cf, &file, end_time_s).map_err(|e| e.to_string())
}

/// The estimate `rheosph run` makes before it starts a case (as `rheosph check`, for the end
/// time `end_time_s`, default the case's, and without the deprecation warnings the run
/// prints), and the warnings of the case.
pub fn preflight(
    cf: &CaseFile,
    file: &Path,
    end_time_s: Option<f64>,
) -> Result<(CheckReport, Vec<String>), RunError> {
    let input = cf.run_input(file).map_err(RunError::Case)?;
    let mut case = input.case.clone();
    if let Some(t) = end_time_s {
        // The run's end time (`--end-time`); an output interval past it only lands on the end.
        case.end_time_s = t;
        case.output_interval_s = case.output_interval_s.min(t);
    }
    let report = run::estimate_case(&case, file)?;
    let warnings = warnings(cf, &report);
    Ok((report, warnings))
}

/// The steps over which `check` and `run` warn that a run will be long.
pub const WARN_STEPS: f64 = 1.0e8;

/// The steps over which `run` refuses to start without `--force`.
pub const FORCE_STEPS: f64 = 1.0e9;

/// The range of densities of a mortar, a concrete or their constituents the checks take as
/// plausible (kg/m^3); outside it, a warning.
pub const DENSITY_RANGE_KG_M3: (f64, f64) = (500.0, 5000.0);

/// The wall speed above which the checks warn (m/s).
pub const WARN_WALL_SPEED_M_S: f64 = 10.0;

/// The values of a case that the checks allow but that are implausible, each a sentence
/// naming its key and value: an estimated step count over [`WARN_STEPS`], a material density
/// outside [`DENSITY_RANGE_KG_M3`], what the case's study finds ([`crate::study::Section::warnings`]:
/// gravity not pointing down as its geometry has it, its walls faster than
/// [`WARN_WALL_SPEED_M_S`]), and for a case without a study a wall faster than that.
pub fn warnings(cf: &CaseFile, r: &CheckReport) -> Vec<String> {
    let mut out: Vec<String> = steps_warning(r).into_iter().collect();
    out.extend(value_warnings(cf, r));
    out
}

/// The warning of an estimate over [`WARN_STEPS`] (None: not over).
pub fn steps_warning(r: &CheckReport) -> Option<String> {
    (r.estimated_steps > WARN_STEPS).then(|| {
        format!(
            "about {} steps estimated to the end time {} s, over {}: such a run takes days or \
             longer (check end_time_s and dx_m){}",
            num(r.estimated_steps, 2),
            num(r.end_time_s, 4),
            num(WARN_STEPS, 1),
            if r.estimated_steps > FORCE_STEPS {
                format!(
                    "; `rheosph run` refuses to start it without --force (over {})",
                    num(FORCE_STEPS, 1)
                )
            } else {
                String::new()
            }
        )
    })
}

/// The warnings of [`warnings`] but the estimate's: the values of the case.
pub fn value_warnings(cf: &CaseFile, r: &CheckReport) -> Vec<String> {
    let mut out = Vec::new();
    let (lo, hi) = DENSITY_RANGE_KG_M3;
    let rho = r.density_kg_m3;
    if !(lo..=hi).contains(&rho) {
        out.push(format!(
            "material.density_kg_m3 = {}: outside {lo}-{hi} kg/m3 (mortar and concrete: about \
             2000-2400 kg/m3, water 1000); is the unit kg/m3?",
            num(rho, 3)
        ));
    }
    match cf.studies.running() {
        Some(study) => out.extend(study.warnings(&cf.case)),
        None => {
            if r.max_wall_speed_m_s > WARN_WALL_SPEED_M_S {
                out.push(format!(
                    "a wall moves at up to {} m/s, above {} m/s (walls[].motion)",
                    num(r.max_wall_speed_m_s, 3),
                    num(WARN_WALL_SPEED_M_S, 2)
                ));
            }
        }
    }
    out
}

/// The warning of a study whose geometry has "down" along `-axis` (`1`: -y, the L-flow; `2`:
/// -z, the flow table), when the case's gravity does not point that way (None: it does).
pub fn gravity_not_down(gravity_m_s2: &[f64], axis: usize, study: &str) -> Option<String> {
    let g: f64 = gravity_m_s2.iter().map(|x| x * x).sum::<f64>().sqrt();
    let along = gravity_m_s2.get(axis).copied().unwrap_or(0.0);
    let names = ["x", "y", "z"];
    let shown: Vec<String> = gravity_m_s2.iter().map(|x| num(*x, 3)).collect();
    let down = g > 0.0 && along < 0.0 && (-along - g).abs() <= 1e-6 * g;
    (!down).then(|| {
        format!(
            "gravity_m_s2 = [{}]: does not point down; the {study} has down along -{} (e.g. \
             gravity_m_s2 = {})",
            shown.join(", "),
            names[axis],
            if gravity_m_s2.len() == 2 {
                "[0.0, -9.81]"
            } else if axis == 1 {
                "[0.0, -9.81, 0.0]"
            } else {
                "[0.0, 0.0, -9.81]"
            }
        )
    })
}

/// The warning for a study's wall speed key above [`WARN_WALL_SPEED_M_S`] (None: not above).
pub fn wall_too_fast(key: &str, speed_m_s: f64, usual: &str) -> Option<String> {
    (speed_m_s > WARN_WALL_SPEED_M_S).then(|| {
        format!(
            "{key} = {}: above {} m/s ({usual})",
            num(speed_m_s, 3),
            num(WARN_WALL_SPEED_M_S, 2)
        )
    })
}

#[cfg(test)]
mod tests {
    use super::num;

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
