//! The folder of a study's command (`rheosph lflow`, `rheosph flowtable`): the rule for an
//! existing folder (as `rheosph run`'s: refused when not empty, unless `--overwrite`; or
//! continued with `--resume`), and each run of `DIR/runs/NAME/` started afresh, resumed from
//! its checkpoint, or kept as it finished.
//!
//! Study runs write a checkpoint every [`CHECKPOINT_EVERY_S`] of simulated time (and at their
//! end; checkpoints never change the steps), so that a study interrupted (Ctrl-C, a closed
//! terminal, a crash) and run again with `--resume` goes on from where each run was: a run
//! with a complete `summary.json` (and its final checkpoint and snapshot file) is kept, an
//! interrupted one is resumed from its latest checkpoint, the others start. Interrupted
//! (Ctrl-C, SIGTERM), the running runs write a checkpoint and stop, the queued ones do not
//! start, and the command exits 130.

use crate::case_file::CaseFile;
use crate::runs::{resume_case_file, run_case_file};
use rheosph_engine::io::atomic::write_atomic;
use rheosph_engine::io::checkpoint::{self, Checkpoint};
use rheosph_engine::io::run_output::Row;
use rheosph_engine::run::{
    refuse_non_empty, Observation, Observers, RunError, RunObserver, RunOptions, RunSummary,
    Snapshot,
};
use std::path::{Path, PathBuf};

/// The default checkpoint interval of a study's runs (s of simulated time): one L-flow run of
/// 10 s writes ten, a flow-table run one a drop; each is a few hundred kB, written in
/// milliseconds.
pub const CHECKPOINT_EVERY_S: f64 = 1.0;

/// The file of a study run's folder that holds the particles its report draws (postcard:
/// the snapshots at fixed times and the last one), so that a kept or resumed run draws them.
pub const SNAPSHOTS_FILE: &str = "report_snapshots.bin";

/// How a study command treats its folder.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FolderMode {
    /// `--overwrite`: replace the study's outputs in a non-empty folder.
    pub overwrite: bool,
    /// `--resume`: keep the finished runs and resume the interrupted ones.
    pub resume: bool,
}

/// The study's folder against the rule of every command that writes a folder: a non-empty
/// one is refused unless `--overwrite` or `--resume` (the message of `rheosph run`).
pub fn check_folder(dir: &Path, mode: FolderMode) -> Result<(), RunError> {
    if mode.resume {
        if dir.exists() && !dir.is_dir() {
            return Err(RunError::Usage(format!(
                "--out {}: exists and is not a folder",
                dir.display()
            )));
        }
        return Ok(());
    }
    refuse_non_empty(
        dir,
        mode.overwrite,
        Some("--resume to continue the study in it"),
    )
    .map(|_| ())
}

/// What is done with one run of a study.
#[derive(Debug)]
pub enum Plan {
    /// Run it from the start (its folder removed first).
    Fresh,
    /// Continue it from its checkpoint.
    Resume {
        /// Where the checkpoint was read.
        path: PathBuf,
        /// The checkpoint.
        checkpoint: Box<Checkpoint>,
    },
    /// Keep it: it finished (its summary and every row of its time series).
    Done {
        /// Its `summary.json`.
        summary: Box<RunSummary>,
        /// Every row of its `timeseries.csv` (from its final checkpoint).
        rows: Vec<Row>,
    },
}

impl Plan {
    /// The simulated time a resumed run continues from (s).
    pub fn resumed_from_s(&self) -> Option<f64> {
        match self {
            Plan::Resume { checkpoint, .. } => Some(checkpoint.sim.time_s),
            _ => None,
        }
    }
}

/// What to do with the run of `cf` in `dir` (`name` for messages): without `resume`, start
/// it; with it, keep a finished run (a `summary.json` that reads, a final checkpoint of the
/// same case and every file of `keep`), resume an interrupted one from its checkpoint, start
/// the others. Refused (a usage error) when the folder holds a run of another case (other
/// `--dx`, `--end-time` or `--set`).
pub fn plan(
    dir: &Path,
    name: &str,
    cf: &CaseFile,
    resume: bool,
    keep: &[&str],
) -> Result<Plan, RunError> {
    if !resume {
        return Ok(Plan::Fresh);
    }
    let Ok((path, ck)) = checkpoint::find_latest(dir) else {
        return Ok(Plan::Fresh);
    };
    if checkpoint::case_hash(&cf.as_given()) != ck.case_hash {
        return Err(RunError::Usage(format!(
            "--resume: {} holds a run of {name} with another case than this one (other --dx, \
             --end-time or --set?): give the options of the first run, or --overwrite to run \
             it again",
            dir.display()
        )));
    }
    let summary = std::fs::read_to_string(dir.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<RunSummary>(&t).ok());
    let complete = keep.iter().all(|f| dir.join(f).is_file());
    match summary {
        Some(s)
            if complete && ck.recorder.rows.last().map(|r| r.time_s) == Some(s.final_time_s) =>
        {
            Ok(Plan::Done {
                summary: Box::new(s),
                rows: ck.recorder.rows,
            })
        }
        _ => Ok(Plan::Resume {
            path,
            checkpoint: Box::new(ck),
        }),
    }
}

/// A study run carried out ([`execute`]).
pub struct Executed {
    /// The run's summary, or why it failed.
    pub result: Result<RunSummary, RunError>,
    /// Every row of its time series (those before a resume's checkpoint too).
    pub rows: Vec<Row>,
}

/// Collects the rows of a run.
struct Rows(Vec<Row>);

impl RunObserver for Rows {
    fn output(&mut self, obs: &Observation<'_>) -> rheosph_engine::run::Control {
        self.0.push(obs.row.clone());
        rheosph_engine::run::Control::Continue
    }
}

/// Carries out `plan` for the run of `cf` (`file` names it) in `dir` with `threads` threads
/// and a checkpoint every `checkpoint_every_s` (None: none), `observer` beside the study's
/// stop rules (it sees only the outputs of this session: none for a kept run).
pub fn execute(
    plan: Plan,
    cf: &CaseFile,
    file: &Path,
    dir: &Path,
    threads: usize,
    checkpoint_every_s: Option<f64>,
    observer: &mut dyn RunObserver,
) -> Executed {
    let ro = RunOptions {
        out_dir: dir.to_path_buf(),
        threads: Some(threads.max(1)),
        end_time_s: None,
        overwrite: true,
        checkpoint_every_s,
    };
    let mut rows = Rows(Vec::new());
    if interrupted() && !matches!(plan, Plan::Done { .. }) {
        return Executed {
            result: Err(RunError::Usage(format!(
                "{}: not started (interrupted)",
                dir.display()
            ))),
            rows: Vec::new(),
        };
    }
    match plan {
        Plan::Done { summary, rows } => Executed {
            result: Ok(*summary),
            rows,
        },
        Plan::Fresh => {
            let _ = std::fs::remove_dir_all(dir);
            let result = run_case_file(cf, file, &ro, &mut Observers(vec![&mut rows, observer]));
            Executed {
                result,
                rows: rows.0,
            }
        }
        Plan::Resume { path, checkpoint } => {
            let mut all = checkpoint.recorder.rows.clone();
            let result = resume_case_file(
                cf,
                file,
                dir,
                (&path, *checkpoint),
                &ro,
                &mut Observers(vec![&mut rows, observer]),
            );
            all.extend(rows.0);
            Executed { result, rows: all }
        }
    }
}

/// The particles a study's report draws of one run ([`SNAPSHOTS_FILE`]).
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct ReportSnapshots {
    /// The snapshots at the study's fixed times, in order.
    pub timed: Vec<Snapshot>,
    /// The last output's, once the run ended.
    pub last: Option<Snapshot>,
}

impl ReportSnapshots {
    /// Reads them from a run folder (empty when the file is missing or does not read).
    pub fn read(dir: &Path) -> ReportSnapshots {
        std::fs::read(dir.join(SNAPSHOTS_FILE))
            .ok()
            .and_then(|b| postcard::from_bytes(&b).ok())
            .unwrap_or_default()
    }

    /// Writes them into a run folder (atomically).
    pub fn write(&self, dir: &Path) -> Result<(), String> {
        let bytes = postcard::to_stdvec(self).map_err(|e| e.to_string())?;
        write_atomic(&dir.join(SNAPSHOTS_FILE), &bytes)
            .map_err(|e| format!("{}: {e}", dir.join(SNAPSHOTS_FILE).display()))
    }

    /// The timed snapshots a run resumed at `from_s` keeps (those taken up to then).
    pub fn up_to(mut self, from_s: f64) -> ReportSnapshots {
        self.timed.retain(|s| s.time_s <= from_s + 1e-9);
        self.last = None;
        self
    }
}

/// Whether the study was interrupted (Ctrl-C, SIGTERM or SIGHUP, when the program installed
/// its handler): the running runs wrote a checkpoint and stopped, the others did not start.
pub fn interrupted() -> bool {
    rheosph_engine::interrupt::requested()
}

/// The message and exit status (130) of an interrupted study command `command` (`lflow`).
pub fn interrupted_exit(command: &str) -> std::process::ExitCode {
    eprintln!(
        "error: interrupted; the running runs wrote their checkpoints: continue with the same \
         `rheosph {command}` options and --resume"
    );
    std::process::ExitCode::from(rheosph_engine::run::EXIT_INTERRUPTED as u8)
}

/// How a study run started, for its line: "" (fresh), " (resumed at T s)", " (kept from the
/// earlier run)".
pub fn start_words(resumed_from_s: Option<f64>, kept: bool) -> String {
    match (kept, resumed_from_s) {
        (true, _) => " (kept from the earlier run)".into(),
        (false, Some(t)) => format!(" (resumed at {} s)", crate::format::num(t, 3)),
        (false, None) => String::new(),
    }
}
