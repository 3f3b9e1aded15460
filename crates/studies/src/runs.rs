//! Running case files as the program does: the file read with its study sections
//! ([`CaseFile`]), the study's geometry expanded, its stop rule installed, then the engine's
//! run loop ([`rheosph_engine::run`]).

use crate::case_file::{CaseFile, Override};
use crate::flow_table::measure::FlowTableStop;
use crate::lflow::geometry::LflowStop;
use rheosph_engine::run::{
    self, CheckReport, Observers, RunError, RunObserver, RunOptions, RunSummary,
};
use std::path::{Path, PathBuf};

pub use crate::format::num;

/// A length (m) as [`num`] writes it, below a micrometre as 0 (far below any resolution).
fn metres(x: f64) -> String {
    if x.abs() < 1e-6 {
        "0".into()
    } else {
        num(x, 3)
    }
}

/// The L-flow section of a summary's case (`case.lflow`), if the run was an L-flow.
fn lflow_of(s: &RunSummary) -> Option<&serde_json::Map<String, serde_json::Value>> {
    s.case.get("lflow").and_then(|l| l.as_object())
}

/// Why the run ended, in words: the stop rule that ended it, or the end time; for an L-flow
/// that ran to its end time, whether the flow stopped, is still flowing or never flowed.
pub fn ending(s: &RunSummary) -> String {
    if let Some(why) = &s.stop_reason {
        return why.clone();
    }
    let mut out = format!("end time {} s reached", num(s.final_time_s, 4));
    if let Some(l) = lflow_of(s) {
        let stop = l
            .get("stop_speed_m_s")
            .and_then(|v| v.as_f64())
            .unwrap_or(rheosph_engine::measure::FlowMeasure::default().stop_speed_m_s);
        match (s.flow_stop_time_s, s.flowed) {
            (Some(t), _) => out.push_str(&format!(
                "; the flow stopped at {} s (flow velocity below {} m/s)",
                num(t, 3),
                num(stop, 3)
            )),
            (None, false) => out.push_str(&never_flowed(s.final_flow_distance_m, stop)),
            (None, true) => out.push_str("; the flow has not stopped"),
        }
    }
    out
}

/// The ending of an L-flow that never flowed as fast as the stop speed `stop` (m/s): it did
/// not flow, or, past the gate (`distance_m` > 0), it crept slower than that.
fn never_flowed(distance_m: f64, stop: f64) -> String {
    if distance_m > 0.0 {
        format!(
            "; the flow never reached the stop speed {} m/s: it crept past the gate slower than \
             that",
            num(stop, 3)
        )
    } else {
        format!(
            "; the flow never reached the stop speed {} m/s: it did not flow",
            num(stop, 3)
        )
    }
}

/// What came out: the flow distance (L-flow: from the gate) or the front, at the final time.
pub fn outcome(s: &RunSummary) -> String {
    let r = &s.last;
    if let Some(Some(d)) = s.study_finals.get("final_spread_m") {
        let h = s
            .study_finals
            .get("final_centre_height_m")
            .copied()
            .flatten()
            .unwrap_or(f64::NAN);
        return format!(
            "spread {} m (height at the axis {} m) at {} s",
            metres(*d),
            metres(h),
            num(s.final_time_s, 3)
        );
    }
    if lflow_of(s).is_some() {
        format!(
            "flow distance {} m past the gate at {} s (flow velocity {} m/s)",
            metres(s.final_flow_distance_m),
            num(s.final_time_s, 3),
            num(r.flow_velocity_m_s, 3)
        )
    } else {
        let axis = s
            .case
            .get("flow_axis")
            .and_then(|a| a.as_str())
            .unwrap_or("x");
        format!(
            "front at {axis} = {} m ({} m from its start), largest speed {} m/s at {} s",
            metres(r.front_m),
            metres(s.final_flow_distance_m),
            num(r.max_speed_m_s, 3),
            num(s.final_time_s, 3)
        )
    }
}

/// The lines `rheosph run` prints at the end: why the run ended, what came out, where the
/// outputs are, and the counts and speed.
pub fn result_lines(s: &RunSummary, out_dir: &Path) -> Vec<String> {
    let files: Vec<&str> = [
        "timeseries.csv",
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

/// The stop rules the study sections of a case install.
fn stop_rules(cf: &CaseFile) -> Vec<Box<dyn RunObserver>> {
    let mut out: Vec<Box<dyn RunObserver>> = Vec::new();
    if let Some(l) = &cf.studies.lflow {
        out.push(Box::new(LflowStop {
            measure: l.measure(cf.case.dx_m),
        }));
    }
    if let Some(ft) = &cf.studies.flow_table {
        out.push(Box::new(FlowTableStop::new(ft.measure(&cf.case))));
    }
    out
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

#[cfg(test)]
mod tests {
    use super::{never_flowed, num};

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
