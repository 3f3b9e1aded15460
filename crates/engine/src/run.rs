//! Running a case end to end: load, set up, step to the end time with outputs at every output
//! interval, progress on stderr, `summary.json` at the end.
//!
//! Robustness (README "Robustness: checkpoints, resume, exit codes"):
//! - a fresh run refuses an existing non-empty output folder unless `overwrite` is set (then
//!   the outputs a run writes are removed first; other files are left alone);
//! - with `checkpoint_every_s`, a checkpoint ([`crate::io::checkpoint`]) is written after the first
//!   step at or past every multiple of it and at the end; checkpoints never change the steps;
//! - an interruption ([`crate::interrupt`]) is honoured between steps: a checkpoint is written
//!   and the run returns [`RunError::Interrupted`] (exit status 130);
//! - [`resume`] continues from the latest checkpoint of an output folder
//!   ([`latest_checkpoint`]), bit for bit as if the run had not stopped, extending its outputs.
//!
//! What a study adds to a run comes in through two doors: the [`RunInput`] (the case it
//! expanded, the case as the user wrote it, and how the flow is measured) and a
//! [`RunObserver`] (called at every output time, where it may stop the run, and with the
//! progress).

use crate::case::{Case, CaseError};
use crate::io::atomic::write_atomic;
use crate::io::checkpoint::{self, Checkpoint};
use crate::io::run_output::{Recorder, Row};
use crate::measure::FlowMeasure;
pub use crate::measure::{Snapshot, StudyColumns};
use crate::setup::{dimension_of, Setup};
use crate::solver::timestep::DtLimit;
use crate::solver::{Divergence, Simulation};
use std::fmt;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How to run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Output folder.
    pub out_dir: PathBuf,
    /// Worker threads (None: all cores).
    pub threads: Option<usize>,
    /// Overrides the case's end time (s).
    pub end_time_s: Option<f64>,
    /// Allow a fresh run into an existing non-empty output folder (its run outputs are removed
    /// first). Without it such a folder is refused (exit status 2).
    pub overwrite: bool,
    /// Write a checkpoint every this many seconds of simulated time (and at the end).
    pub checkpoint_every_s: Option<f64>,
}

/// What a finished run reports (also `summary.json`, which reads back as one: a NaN written
/// as `null` reads as NaN).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct RunSummary {
    /// Case name.
    pub case_name: String,
    /// Dimension.
    pub dimension: usize,
    /// Fluid particles.
    pub fluid_particles: usize,
    /// Wall particles.
    pub wall_particles: usize,
    /// Steps taken.
    pub steps: u64,
    /// Force evaluations (2 per step).
    pub force_evaluations: u64,
    /// Neighbour-list rebuilds.
    pub neighbour_rebuilds: u64,
    /// Wall-clock time of the time loop (s).
    #[serde(deserialize_with = "crate::io::nan_null::f64")]
    pub wall_time_s: f64,
    /// Particle-steps per second.
    #[serde(deserialize_with = "crate::io::nan_null::f64")]
    pub particle_steps_per_s: f64,
    /// Particle force evaluations per second.
    #[serde(deserialize_with = "crate::io::nan_null::f64")]
    pub particle_force_evaluations_per_s: f64,
    /// Threads.
    pub threads: usize,
    /// Sound speed c0 (m/s).
    #[serde(deserialize_with = "crate::io::nan_null::f64")]
    pub sound_speed_m_s: f64,
    /// Smoothing length h (m).
    #[serde(deserialize_with = "crate::io::nan_null::f64")]
    pub h_m: f64,
    /// Final simulated time (s).
    #[serde(deserialize_with = "crate::io::nan_null::f64")]
    pub final_time_s: f64,
    /// The last time-series row.
    pub last: Row,
    /// When the flow stopped (s): the first output time after the flow started at which
    /// `flow_velocity_m_s` was below the stop speed (0.015 m/s, the paper's criterion; L-flow:
    /// `lflow.stop_speed_m_s`) after it had reached that speed at an earlier output. None if
    /// it never did.
    pub flow_stop_time_s: Option<f64>,
    /// Whether the flow velocity reached the stop speed at some output; false: the flow never
    /// flowed (and so never stopped).
    pub flowed: bool,
    /// Whether the flow distance grew by more than two particle spacings from the first
    /// output to the last (a slow creep that never reached the stop speed has `flowed` false
    /// and `moved` true).
    pub moved: bool,
    /// `flow_distance_m` at the end of the run (m).
    #[serde(deserialize_with = "crate::io::nan_null::f64")]
    pub final_flow_distance_m: f64,
    /// Why the run ended, as a code: the [`StopReason::code`] of the stop rule that ended it
    /// (an observer's [`Control::Stop`]: `flow_stop`, `end_wall`, `at_rest`, `end_of_drops`),
    /// or [`END_TIME`] when it ran to its end time. Never empty.
    pub stop_reason: String,
    /// Why the run ended, in words: the stop rule's sentence (e.g. the L-flow's "flow stopped
    /// at 2.5 s (flow velocity below 0.015 m/s)"), or "end time 10 s reached".
    pub stop_message: String,
    /// The end time the run was given (s): the case's or `--end-time`.
    #[serde(deserialize_with = "crate::io::nan_null::f64")]
    pub end_time_s: f64,
    /// The case as read ([`RunInput::as_given`]).
    pub case: serde_json::Value,
    /// The last values of a study's columns ([`RunInput::columns`]), as `final_<name>`
    /// (e.g. `final_spread_m`), written at the top level of `summary.json`.
    #[serde(flatten)]
    pub study_finals: std::collections::BTreeMap<String, Option<f64>>,
    /// The fluid taken out of the run when it left the domain (`health.leaving_domain =
    /// "remove"` only; absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub removed: Option<RemovedFluid>,
}

/// The fluid a run took out when it left the domain (`summary.json`'s `removed`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RemovedFluid {
    /// Particles removed.
    pub particles: usize,
    /// Their mass (kg).
    pub mass_kg: f64,
    /// Their share of the fluid's initial mass.
    pub mass_fraction: f64,
}

/// What a run is given: the case the engine runs and what a study adds to it.
#[derive(Clone, Debug)]
pub struct RunInput {
    /// The case the engine runs (a study's sections already expanded into blocks and walls).
    pub case: Case,
    /// The case file (messages; the checkpoint records it).
    pub file: PathBuf,
    /// The case as the user wrote it, as JSON: `summary.json`'s `case`, and what a checkpoint
    /// stores and hashes (a resume is refused for another case).
    pub as_given: serde_json::Value,
    /// How `flow_distance_m` and the flow stop are measured.
    pub flow: FlowMeasure,
    /// The stop rule a study installs beside the run (an observer that may end it before its
    /// end time), in words for messages, e.g. "ends at flow stop"; None: the run goes to its
    /// end time.
    pub stop_rule: Option<String>,
    /// Columns a study adds to `timeseries.csv` (after the engine's), measured at every
    /// output; their last values go into `summary.json` as `final_<name>`. None: no columns.
    pub columns: Option<std::sync::Arc<dyn StudyColumns>>,
}

impl RunInput {
    /// A case with nothing added: as given = the case itself, the flow measured from the
    /// initial front.
    pub fn plain(case: &Case, file: &Path) -> Self {
        Self {
            case: case.clone(),
            file: file.to_path_buf(),
            as_given: serde_json::to_value(case).unwrap_or_default(),
            flow: FlowMeasure::default(),
            stop_rule: None,
            columns: None,
        }
    }
}

/// What an observer tells the run loop after an output time.
#[derive(Clone, Debug, PartialEq)]
pub enum Control {
    /// Go on.
    Continue,
    /// End the run here (a stop rule was met), and why (`summary.json`'s `stop_reason` and
    /// `stop_message`).
    Stop(StopReason),
}

/// Why a stop rule ended a run: a code for programs (`summary.json` `stop_reason`, e.g.
/// `flow_stop`) and a sentence for people (`stop_message`).
#[derive(Clone, Debug, PartialEq)]
pub struct StopReason {
    /// A short code: `flow_stop`, `end_wall`, `at_rest`, `end_of_drops` for the shipped
    /// studies' stop rules; [`END_TIME`] is what a run that reached its end time gets.
    pub code: String,
    /// The sentence, e.g. "flow stopped at 2.5 s (flow velocity below 0.015 m/s)".
    pub message: String,
}

impl StopReason {
    /// A reason with its code and sentence.
    pub fn new(code: &str, message: impl Into<String>) -> Self {
        StopReason {
            code: code.to_string(),
            message: message.into(),
        }
    }
}

/// The `stop_reason` of a run that ran to its end time.
pub const END_TIME: &str = "end_time";

/// The progress of a run, reported every [`PROGRESS_EVERY_STEPS`] steps.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// Simulated time (s).
    pub time_s: f64,
    /// End time (s).
    pub end_time_s: f64,
    /// Steps taken.
    pub step: u64,
    /// Last time step (s).
    pub dt_s: f64,
    /// What set it.
    pub dt_limit: DtLimit,
}

/// Steps between two [`RunObserver::progress`] calls.
pub const PROGRESS_EVERY_STEPS: u64 = 50;

/// How the run loop ended, for [`RunObserver::finish`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ending {
    /// The end time was reached or an observer stopped the run.
    Done,
    /// The run diverged or was interrupted.
    Abandoned,
}

/// What watches a run: stop rules, progress bars, recorders of a study. Every method has a
/// default that does nothing.
pub trait RunObserver: Send {
    /// Once, before the first step (a fresh run or a resumed one), with what is run and the
    /// end time (s).
    fn start(&mut self, _input: &RunInput, _end_time_s: f64) {}
    /// At every output time, after its row was written (and at the start of a fresh run);
    /// [`Control::Stop`] ends the run.
    fn output(&mut self, _obs: &Observation<'_>) -> Control {
        Control::Continue
    }
    /// Every [`PROGRESS_EVERY_STEPS`] steps.
    fn progress(&mut self, _p: &Progress) {}
    /// Once, when the time loop ends.
    fn finish(&mut self, _how: Ending) {}
}

/// An observer that does nothing.
pub struct NoObserver;

impl RunObserver for NoObserver {}

/// An observer made of a function called at every output time.
pub struct OnOutput<F>(pub F);

impl<F: FnMut(&Observation<'_>) -> Control + Send> RunObserver for OnOutput<F> {
    fn output(&mut self, obs: &Observation<'_>) -> Control {
        (self.0)(obs)
    }
}

/// Several observers as one, called in order; the run stops when any of them says so.
pub struct Observers<'a>(pub Vec<&'a mut dyn RunObserver>);

impl RunObserver for Observers<'_> {
    fn start(&mut self, input: &RunInput, end_time_s: f64) {
        for o in self.0.iter_mut() {
            o.start(input, end_time_s);
        }
    }
    fn output(&mut self, obs: &Observation<'_>) -> Control {
        let mut verdict = Control::Continue;
        for o in self.0.iter_mut() {
            if let (Control::Stop(why), Control::Continue) = (o.output(obs), &verdict) {
                verdict = Control::Stop(why);
            }
        }
        verdict
    }
    fn progress(&mut self, p: &Progress) {
        for o in self.0.iter_mut() {
            o.progress(p);
        }
    }
    fn finish(&mut self, how: Ending) {
        for o in self.0.iter_mut() {
            o.finish(how);
        }
    }
}

/// Why a run failed; `exit_code` is the process status the CLI uses.
#[derive(Debug)]
pub enum RunError {
    /// Bad case file (exit 2).
    Case(CaseError),
    /// The run diverged (exit 3); the last good state was written.
    Diverged(Divergence),
    /// A bad command line or output folder: a refused folder, an option out of range, no or
    /// a mismatching checkpoint to resume from (exit 2).
    Usage(String),
    /// Stopped by Ctrl-C or SIGTERM after writing a checkpoint (exit 130).
    Interrupted {
        /// Simulated time reached (s).
        time_s: f64,
        /// Steps taken.
        step: u64,
        /// The output folder (resume with `rheosph run --resume DIR`).
        out_dir: PathBuf,
    },
    /// I/O or setup failure (exit 1).
    Other(String),
}

/// Exit status of an interrupted run (128 + SIGINT, the shell's convention).
pub const EXIT_INTERRUPTED: i32 = 130;

impl RunError {
    /// Process exit status.
    pub fn exit_code(&self) -> i32 {
        match self {
            RunError::Case(_) | RunError::Usage(_) => 2,
            RunError::Diverged(_) => 3,
            RunError::Interrupted { .. } => EXIT_INTERRUPTED,
            RunError::Other(_) => 1,
        }
    }
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunError::Case(e) => write!(f, "{e}"),
            RunError::Diverged(d) => write!(
                f,
                "{d}; the last good state is in last_good/ of the output folder"
            ),
            RunError::Usage(s) => write!(f, "{s}"),
            RunError::Interrupted {
                time_s,
                step,
                out_dir,
            } => write!(
                f,
                "interrupted at t = {time_s:.6e} s (step {step}); checkpoint written to {}; \
                 continue with: rheosph run --resume {}",
                out_dir
                    .join(checkpoint::FOLDER)
                    .join(checkpoint::LATEST)
                    .display(),
                out_dir.display()
            ),
            RunError::Other(s) => write!(f, "{s}"),
        }
    }
}

impl std::error::Error for RunError {}

impl From<std::io::Error> for RunError {
    fn from(e: std::io::Error) -> Self {
        RunError::Other(format!("output error: {e}"))
    }
}

/// Loads a case file (engine keys only) and runs it.
pub fn run_file(path: &Path, opts: &RunOptions) -> Result<RunSummary, RunError> {
    let case = Case::load(path).map_err(RunError::Case)?;
    run_case(&case, path, opts)
}

fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool, RunError> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        b = b.num_threads(t.max(1));
    }
    b.build()
        .map_err(|e| RunError::Other(format!("cannot start threads: {e}")))
}

/// Runs a parsed case (`file` is used in messages).
pub fn run_case(case: &Case, file: &Path, opts: &RunOptions) -> Result<RunSummary, RunError> {
    run(&RunInput::plain(case, file), opts, &mut NoObserver)
}

/// Runs a case as a study prepared it, with an observer.
pub fn run(
    input: &RunInput,
    opts: &RunOptions,
    observer: &mut dyn RunObserver,
) -> Result<RunSummary, RunError> {
    let dim = dimension_of(&input.case, &input.file).map_err(RunError::Case)?;
    check_options(opts)?;
    let pool = pool(opts.threads)?;
    pool.install(|| match dim {
        2 => run_dim::<2>(input, opts, None, observer),
        _ => run_dim::<3>(input, opts, None, observer),
    })
}

/// What an observer sees at an output time.
pub struct Observation<'a> {
    /// The time-series row just written.
    pub row: &'a Row,
    /// The first output time at which the flow counted as stopped so far (s).
    pub flow_stop_time_s: Option<f64>,
    snapshot: &'a dyn Fn() -> Snapshot,
}

impl Observation<'_> {
    /// The particles now (computed on demand).
    pub fn snapshot(&self) -> Snapshot {
        (self.snapshot)()
    }
}

/// The latest checkpoint of an output folder and its path; refused (usage error) if there is
/// none or it cannot be read.
pub fn latest_checkpoint(dir: &Path) -> Result<(PathBuf, Checkpoint), RunError> {
    checkpoint::find_latest(dir).map_err(RunError::Usage)
}

/// Continues the run in `dir` from its checkpoint `ck` (read from `ck_path` by
/// [`latest_checkpoint`]), writing into `dir` (`opts.out_dir` and `opts.overwrite` are
/// ignored). `input` is the case to continue: the one stored in the checkpoint
/// (`ck.case_json`, rebuilt by the caller) or one the user gave, which must be the same case
/// (same values; comments, layout and the file name may differ) or the resume is refused.
/// `opts.end_time_s` may extend the run; without a new `checkpoint_every_s` the checkpoint
/// interval of the original run is kept.
pub fn resume(
    dir: &Path,
    ck_path: &Path,
    ck: Checkpoint,
    input: &RunInput,
    opts: &RunOptions,
    observer: &mut dyn RunObserver,
) -> Result<RunSummary, RunError> {
    check_options(opts)?;
    if checkpoint::case_hash(&input.as_given) != ck.case_hash {
        return Err(RunError::Usage(format!(
            "{}: this case differs from the one the checkpoint {} was written for ({}); \
             resume without a case file to use the stored one",
            input.file.display(),
            ck_path.display(),
            ck.case_file
        )));
    }
    let dim = dimension_of(&input.case, &input.file).map_err(RunError::Case)?;
    let mut o = opts.clone();
    o.out_dir = dir.to_path_buf();
    if o.checkpoint_every_s.is_none() {
        o.checkpoint_every_s = ck.checkpoint_every_s;
    }
    let pool = pool(o.threads)?;
    pool.install(|| match dim {
        2 => run_dim::<2>(input, &o, Some(ck), observer),
        _ => run_dim::<3>(input, &o, Some(ck), observer),
    })
}

fn check_options(opts: &RunOptions) -> Result<(), RunError> {
    if let Some(t) = opts.end_time_s {
        if !(t.is_finite() && t > 0.0) {
            return Err(RunError::Usage(format!(
                "--end-time = {t}: must be a finite number > 0 s"
            )));
        }
    }
    if let Some(t) = opts.checkpoint_every_s {
        if !(t.is_finite() && t > 0.0) {
            return Err(RunError::Usage(format!(
                "--checkpoint-every = {t}: must be a finite number > 0 s of simulated time"
            )));
        }
    }
    if opts.threads == Some(0) {
        return Err(RunError::Usage("--threads = 0: must be >= 1".into()));
    }
    Ok(())
}

/// The files and folders a run writes into its output folder (what `overwrite` removes;
/// `timeseries.png` is drawn by the program after the run, and removed with the rest so that a
/// run that fails leaves no plot of the run before).
pub const RUN_OUTPUTS: [&str; 10] = [
    "timeseries.csv",
    "timeseries.png",
    "summary.json",
    "particles.pvd",
    "walls.pvd",
    "particles",
    "walls",
    "probes",
    "last_good",
    checkpoint::FOLDER,
];

/// The rule of every command that writes a folder (`run`, `lflow`, `flowtable`, `bench`,
/// `validate`): an existing non-empty output folder is refused (a usage error, exit 2) unless
/// `overwrite`. `resume` is how the command continues in such a folder, for the message
/// (`run`: "--resume DIR to continue the run in it"; None: it cannot). Ok(true): the folder
/// exists and is not empty (and `overwrite` allows it).
pub fn refuse_non_empty(
    dir: &Path,
    overwrite: bool,
    resume: Option<&str>,
) -> Result<bool, RunError> {
    if !dir.exists() {
        return Ok(false);
    }
    if !dir.is_dir() {
        return Err(RunError::Usage(format!(
            "--out {}: exists and is not a folder",
            dir.display()
        )));
    }
    let non_empty = std::fs::read_dir(dir)?.next().is_some();
    if non_empty && !overwrite {
        let resume = resume.map_or(String::new(), |r| format!("{r}, "));
        return Err(RunError::Usage(format!(
            "--out {}: the output folder exists and is not empty; give --overwrite to replace \
             its outputs, {resume}or another folder",
            dir.display(),
        )));
    }
    Ok(non_empty)
}

/// Refuses an existing non-empty output folder unless `overwrite` ([`refuse_non_empty`]);
/// with it, removes the outputs of an earlier run ([`RUN_OUTPUTS`]).
pub fn prepare_out_dir(dir: &Path, overwrite: bool) -> Result<(), RunError> {
    let resume = format!("--resume {} to continue the run in it", dir.display());
    if !refuse_non_empty(dir, overwrite, Some(&resume))? {
        return Ok(());
    }
    for name in RUN_OUTPUTS {
        let p = dir.join(name);
        if p.is_dir() {
            std::fs::remove_dir_all(&p)?;
        } else if p.exists() {
            std::fs::remove_file(&p)?;
        }
    }
    Ok(())
}

/// Builds a simulation of dimension `D` from a case.
pub fn build<const D: usize>(case: &Case, file: &Path) -> Result<Simulation<D>, RunError> {
    for d in case.deprecations() {
        eprintln!("warning: {}: {d}", file.display());
    }
    build_quiet(case, file)
}

/// [`build`] without the deprecation warnings (for an estimate made before a run that
/// prints them).
fn build_quiet<const D: usize>(case: &Case, file: &Path) -> Result<Simulation<D>, RunError> {
    let setup = Setup::<D>::new(case, file).map_err(RunError::Case)?;
    Simulation::new(setup).map_err(|e| {
        RunError::Case(CaseError {
            file: file.to_path_buf(),
            problems: vec![e],
        })
    })
}

/// Where the run loop stands between steps: the recorder of the outputs, the next output
/// time and the next checkpoint time (s).
struct LoopState {
    rec: Recorder,
    next_out: f64,
    next_ckpt: Option<f64>,
}

/// The first output of a fresh run (into a prepared output folder), or the recorder and the
/// next times of a resumed one restored from its checkpoint.
fn start_or_resume<const D: usize>(
    sim: &mut Simulation<D>,
    input: &RunInput,
    opts: &RunOptions,
    resume: Option<Checkpoint>,
    observer: &mut dyn RunObserver,
) -> Result<LoopState, RunError> {
    let interval = input.case.output_interval_s;
    let every = opts.checkpoint_every_s;
    match resume {
        None => {
            prepare_out_dir(&opts.out_dir, opts.overwrite)?;
            let mut rec = Recorder::new(&opts.out_dir, sim, input.flow)?;
            rec.set_columns(input.columns.clone());
            let row = rec.record(sim)?;
            // A stop at the first output is ignored, as the loop has not started.
            let _ = observer.output(&Observation {
                row: &row,
                flow_stop_time_s: rec.flow_stop_time_s,
                snapshot: &|| Snapshot::of(sim),
            });
            Ok(LoopState {
                rec,
                next_out: interval,
                next_ckpt: every,
            })
        }
        Some(ck) => {
            checkpoint::apply(&ck, sim).map_err(|e| {
                RunError::Usage(format!(
                    "{}: the checkpoint does not fit the case: {e}",
                    opts.out_dir.display()
                ))
            })?;
            let mut rec = Recorder::new(&opts.out_dir, sim, input.flow)?;
            rec.set_columns(input.columns.clone());
            rec.restore(ck.recorder)?;
            let next_ckpt = match (every, ck.next_checkpoint_s, ck.checkpoint_every_s) {
                (Some(e), Some(n), Some(old)) if e == old => Some(n),
                (Some(e), _, _) => Some(sim.time_s + e),
                (None, _, _) => None,
            };
            Ok(LoopState {
                rec,
                next_out: ck.next_output_s,
                next_ckpt,
            })
        }
    }
}

/// Writes checkpoints of a run, at most one per step.
struct Checkpointer<'a> {
    input: &'a RunInput,
    opts: &'a RunOptions,
    saved_step: Option<u64>,
}

impl Checkpointer<'_> {
    /// Writes the checkpoint of the current state (unless this step's is written).
    fn save<const D: usize>(
        &mut self,
        sim: &Simulation<D>,
        state: &LoopState,
    ) -> Result<(), std::io::Error> {
        if self.saved_step == Some(sim.step) {
            return Ok(());
        }
        let ck = checkpoint::capture(
            sim,
            &self.input.as_given,
            &self.input.file,
            state.rec.state(),
            state.next_out,
            self.opts.checkpoint_every_s,
            state.next_ckpt,
        );
        checkpoint::write(&self.opts.out_dir, &ck)?;
        self.saved_step = Some(sim.step);
        Ok(())
    }
}

/// The last good state of a run that diverged, written to `OUT/last_good/` (even when the
/// case turns VTK output off).
fn write_last_good<const D: usize>(
    sim: &Simulation<D>,
    input: &RunInput,
    opts: &RunOptions,
) -> Result<(), RunError> {
    let dir = opts.out_dir.join("last_good");
    std::fs::create_dir_all(dir.join("particles"))?;
    std::fs::create_dir_all(dir.join("walls"))?;
    let mut r = Recorder::new(&dir, sim, input.flow)?;
    r.write_snapshot(sim, "last_good")?;
    Ok(())
}

/// The time-series row of an output time, shown to the observers; whether one of them stops
/// the run (and why). Moves the next output time past the current time.
fn output_now<const D: usize>(
    sim: &Simulation<D>,
    state: &mut LoopState,
    interval: f64,
    observer: &mut dyn RunObserver,
) -> Result<Control, RunError> {
    let row = state.rec.record(sim)?;
    let verdict = observer.output(&Observation {
        row: &row,
        flow_stop_time_s: state.rec.flow_stop_time_s,
        snapshot: &|| Snapshot::of(sim),
    });
    while state.next_out <= sim.time_s + 1e-12 {
        state.next_out += interval;
    }
    Ok(verdict)
}

/// The run loop of dimension `D`: start or resume, then step to every output and probe time
/// until the end time or a stop rule, with checkpoints and progress, and the summary.
fn run_dim<const D: usize>(
    input: &RunInput,
    opts: &RunOptions,
    resume: Option<Checkpoint>,
    observer: &mut dyn RunObserver,
) -> Result<RunSummary, RunError> {
    let (case, file) = (&input.case, input.file.as_path());
    let mut sim = build::<D>(case, file)?;
    let end = opts.end_time_s.unwrap_or(case.end_time_s);
    let interval = case.output_interval_s;
    let every = opts.checkpoint_every_s;
    let mut state = start_or_resume(&mut sim, input, opts, resume, observer)?;
    observer.start(input, end);
    let mut stop_reason = None;
    let t_start = Instant::now();
    let (steps0, evals0) = (sim.step, sim.force_evals);
    let mut ckpt = Checkpointer {
        input,
        opts,
        saved_step: None,
    };
    while sim.time_s < end - 1e-12 {
        if crate::interrupt::requested() {
            observer.finish(Ending::Abandoned);
            ckpt.save(&sim, &state)?;
            return Err(RunError::Interrupted {
                time_s: sim.time_s,
                step: sim.step,
                out_dir: opts.out_dir.clone(),
            });
        }
        let mut target = state.next_out.min(end);
        if let Some(tp) = state.rec.next_probe_time(&sim) {
            if tp > sim.time_s + 1e-12 {
                target = target.min(tp);
            }
        }
        if let Err(d) = sim.step(target) {
            observer.finish(Ending::Abandoned);
            write_last_good(&sim, input, opts)?;
            return Err(RunError::Diverged(d));
        }
        state.rec.sample_probes(&sim, false)?;
        if sim.time_s >= state.next_out - 1e-12 || sim.time_s >= end - 1e-12 {
            if let Control::Stop(why) = output_now(&sim, &mut state, interval, observer)? {
                stop_reason = Some(why);
                break;
            }
        }
        if let (Some(nc), Some(e)) = (state.next_ckpt, every) {
            if sim.time_s >= nc - 1e-12 {
                let mut n = nc;
                while n <= sim.time_s + 1e-12 {
                    n += e;
                }
                state.next_ckpt = Some(n);
                ckpt.save(&sim, &state)?;
            }
        }
        if sim.step % PROGRESS_EVERY_STEPS == 0 {
            observer.progress(&Progress {
                time_s: sim.time_s,
                end_time_s: end,
                step: sim.step,
                dt_s: sim.dt_s,
                dt_limit: sim.dt_limit,
            });
        }
    }
    if every.is_some() {
        ckpt.save(&sim, &state)?;
    }
    observer.finish(Ending::Done);
    let timing = Timing {
        wall_s: t_start.elapsed().as_secs_f64(),
        steps: sim.step - steps0,
        evals: sim.force_evals - evals0,
    };
    let summary = summarize(&sim, input, &state.rec, end, stop_reason, timing);
    let json =
        serde_json::to_string_pretty(&summary).map_err(|e| RunError::Other(e.to_string()))?;
    write_atomic(&opts.out_dir.join("summary.json"), json.as_bytes())?;
    Ok(summary)
}

/// The time loop's wall time (s) and the steps and force evaluations it made.
struct Timing {
    wall_s: f64,
    steps: u64,
    evals: u64,
}

/// What a finished run reports (`summary.json`).
fn summarize<const D: usize>(
    sim: &Simulation<D>,
    input: &RunInput,
    rec: &Recorder,
    end: f64,
    stop_reason: Option<StopReason>,
    timing: Timing,
) -> RunSummary {
    let case = &input.case;
    let stop = stop_reason.unwrap_or_else(|| {
        StopReason::new(
            END_TIME,
            format!("end time {} s reached", (sim.time_s * 1e6).round() / 1e6),
        )
    });
    let first_d = rec.rows.first().map_or(0.0, |r| r.flow_distance_m);
    let last_d = rec.rows.last().map_or(0.0, |r| r.flow_distance_m);
    let wall = timing.wall_s;
    let n = sim.n_fluid();
    RunSummary {
        case_name: case.display_name().to_string(),
        dimension: D,
        fluid_particles: n,
        wall_particles: sim.setup.walls.len(),
        steps: sim.step,
        force_evaluations: sim.force_evals,
        neighbour_rebuilds: sim.rebuilds,
        wall_time_s: wall,
        particle_steps_per_s: (n as f64 * timing.steps as f64) / wall.max(1e-9),
        particle_force_evaluations_per_s: (n as f64 * timing.evals as f64) / wall.max(1e-9),
        threads: rayon::current_num_threads(),
        sound_speed_m_s: sim.setup.eos.c0_m_s,
        h_m: sim.setup.dx * case.h_over_dx,
        final_time_s: sim.time_s,
        last: rec.rows.last().cloned().unwrap_or_default(),
        flow_stop_time_s: rec.flow_stop_time_s,
        flowed: rec.flowed(input.flow.stop_speed_m_s),
        moved: last_d - first_d > 2.0 * sim.setup.dx,
        final_flow_distance_m: last_d,
        stop_reason: stop.code,
        stop_message: stop.message,
        end_time_s: end,
        case: input.as_given.clone(),
        study_finals: study_finals(input, rec.rows.last()),
        removed: sim.bounds.remove_leaving.then(|| {
            let (particles, mass_kg) = sim.removed();
            let m0: f64 = mass_kg + sim.setup.fluid.mass.iter().sum::<f64>();
            RemovedFluid {
                particles,
                mass_kg,
                mass_fraction: mass_kg / m0.max(f64::MIN_POSITIVE),
            }
        }),
    }
}

/// `final_<name>` of each study column, from the last row (None for NaN: `null`).
fn study_finals(
    input: &RunInput,
    last: Option<&Row>,
) -> std::collections::BTreeMap<String, Option<f64>> {
    let names = input
        .columns
        .as_ref()
        .map(|c| c.names())
        .unwrap_or_default();
    names
        .into_iter()
        .enumerate()
        .map(|(k, n)| {
            let v = last.and_then(|r| r.extra.get(k).copied());
            (format!("final_{n}"), v.filter(|x| x.is_finite()))
        })
        .collect()
}

mod check;
pub use check::{
    check_case, check_file, estimate_case, steps_with_outputs, time_steps, CheckReport, StepTiming,
};
