//! Running case files as the program does: the file read with its study sections
//! ([`CaseFile`]), the study's geometry expanded, its stop rule installed, then the engine's
//! run loop ([`rheosph_engine::run`]).

use crate::case_file::CaseFile;
use crate::lflow::geometry::LflowStop;
use rheosph_engine::run::{
    self, CheckReport, Observers, RunError, RunObserver, RunOptions, RunSummary,
};
use std::path::{Path, PathBuf};

/// The stop rules the study sections of a case install.
fn stop_rules(cf: &CaseFile) -> Option<LflowStop> {
    cf.studies.lflow.as_ref().map(|l| LflowStop {
        measure: l.measure(cf.case.dx_m),
    })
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
    let mut all: Vec<&mut dyn RunObserver> = Vec::new();
    if let Some(s) = stop.as_mut() {
        all.push(s);
    }
    all.push(observer);
    run::run(&input, opts, &mut Observers(all))
}

/// Loads a case file and runs it.
pub fn run_file(
    path: &Path,
    opts: &RunOptions,
    observer: &mut dyn RunObserver,
) -> Result<RunSummary, RunError> {
    let cf = CaseFile::load(path).map_err(RunError::Case)?;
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
    let (ck_path, ck) = run::latest_checkpoint(dir)?;
    let (cf, file) = match case_file {
        Some(p) => (CaseFile::load(p).map_err(RunError::Case)?, p.to_path_buf()),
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
    let mut all: Vec<&mut dyn RunObserver> = Vec::new();
    if let Some(s) = stop.as_mut() {
        all.push(s);
    }
    all.push(observer);
    run::resume(dir, &ck_path, ck, &input, opts, &mut Observers(all))
}

/// Validates a case file and estimates its cost without running it.
pub fn check_file(path: &Path) -> Result<CheckReport, RunError> {
    let cf = CaseFile::load(path).map_err(RunError::Case)?;
    let input = cf.run_input(path).map_err(RunError::Case)?;
    run::check_case(&input.case, path)
}
