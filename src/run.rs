//! Running a case end to end: load, set up, step to the end time with outputs at every output
//! interval, progress on stderr, `summary.json` at the end.

use crate::case::{Case, CaseError};
use crate::integrators::timestep::choose;
use crate::output::atomic::write_atomic;
use crate::output::run_output::{Recorder, Row};
use crate::setup::{dimension_of, Setup};
use crate::sim::{Divergence, Simulation};
use indicatif::{ProgressBar, ProgressStyle};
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
    /// No progress bar.
    pub quiet: bool,
    /// Overrides the case's end time (s).
    pub end_time_s: Option<f64>,
}

/// What a finished run reports (also `summary.json`).
#[derive(Clone, Debug, serde::Serialize)]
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
    pub wall_time_s: f64,
    /// Particle-steps per second.
    pub particle_steps_per_s: f64,
    /// Particle force evaluations per second.
    pub particle_force_evaluations_per_s: f64,
    /// Threads.
    pub threads: usize,
    /// Sound speed c0 (m/s).
    pub sound_speed_m_s: f64,
    /// Smoothing length h (m).
    pub h_m: f64,
    /// Final simulated time (s).
    pub final_time_s: f64,
    /// The last time-series row.
    pub last: Row,
    /// The case as read.
    pub case: Case,
}

/// Why a run failed; `exit_code` is the process status the CLI uses.
#[derive(Debug)]
pub enum RunError {
    /// Bad case file (exit 2).
    Case(CaseError),
    /// The run diverged (exit 3); the last good state was written.
    Diverged(Divergence),
    /// I/O or setup failure (exit 1).
    Other(String),
}

impl RunError {
    /// Process exit status.
    pub fn exit_code(&self) -> i32 {
        match self {
            RunError::Case(_) => 2,
            RunError::Diverged(_) => 3,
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

/// Loads a case file and runs it.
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
    let dim = dimension_of(case, file).map_err(RunError::Case)?;
    let pool = pool(opts.threads)?;
    pool.install(|| match dim {
        2 => run_dim::<2>(case, file, opts),
        _ => run_dim::<3>(case, file, opts),
    })
}

/// Builds a simulation of dimension `D` from a case.
pub fn build<const D: usize>(case: &Case, file: &Path) -> Result<Simulation<D>, RunError> {
    let setup = Setup::<D>::new(case, file).map_err(RunError::Case)?;
    Simulation::new(setup).map_err(|e| {
        RunError::Case(CaseError {
            file: file.to_path_buf(),
            problems: vec![e],
        })
    })
}

fn run_dim<const D: usize>(
    case: &Case,
    file: &Path,
    opts: &RunOptions,
) -> Result<RunSummary, RunError> {
    let mut sim = build::<D>(case, file)?;
    let end = opts.end_time_s.unwrap_or(case.end_time_s);
    let mut rec = Recorder::new(&opts.out_dir, &sim)?;
    rec.record(&sim)?;
    let bar = if opts.quiet {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::new(1000);
        b.set_style(
            ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:30} {msg} ETA {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    };
    let interval = case.output_interval_s;
    let mut next_out = interval;
    let t_start = Instant::now();
    let steps0 = sim.step;
    let evals0 = sim.force_evals;
    while sim.time_s < end - 1e-12 {
        let mut target = next_out.min(end);
        if let Some(tp) = rec.next_probe_time(&sim) {
            if tp > sim.time_s + 1e-12 {
                target = target.min(tp);
            }
        }
        if let Err(d) = sim.step(target) {
            bar.abandon();
            let dir = opts.out_dir.join("last_good");
            // The snapshot is written even when the case turns VTK output off.
            std::fs::create_dir_all(dir.join("particles"))?;
            std::fs::create_dir_all(dir.join("walls"))?;
            let mut r = Recorder::new(&dir, &sim)?;
            r.write_snapshot(&sim, "last_good")?;
            return Err(RunError::Diverged(d));
        }
        rec.sample_probes(&sim, false)?;
        if sim.time_s >= next_out - 1e-12 || sim.time_s >= end - 1e-12 {
            rec.record(&sim)?;
            while next_out <= sim.time_s + 1e-12 {
                next_out += interval;
            }
        }
        if sim.step % 50 == 0 {
            bar.set_position(((sim.time_s / end) * 1000.0) as u64);
            bar.set_message(format!(
                "t = {:.4} s / {:.4} s, step {}, dt {:.2e} s ({})",
                sim.time_s, end, sim.step, sim.dt_s, sim.dt_limit
            ));
        }
    }
    bar.finish_and_clear();
    let wall = t_start.elapsed().as_secs_f64();
    let n = sim.n_fluid();
    let steps = sim.step - steps0;
    let evals = sim.force_evals - evals0;
    let summary = RunSummary {
        case_name: case.display_name().to_string(),
        dimension: D,
        fluid_particles: n,
        wall_particles: sim.setup.walls.len(),
        steps: sim.step,
        force_evaluations: sim.force_evals,
        neighbour_rebuilds: sim.rebuilds,
        wall_time_s: wall,
        particle_steps_per_s: (n as f64 * steps as f64) / wall.max(1e-9),
        particle_force_evaluations_per_s: (n as f64 * evals as f64) / wall.max(1e-9),
        threads: rayon::current_num_threads(),
        sound_speed_m_s: sim.setup.eos.c0_m_s,
        h_m: sim.setup.dx * case.h_over_dx,
        final_time_s: sim.time_s,
        last: rec.rows.last().cloned().unwrap_or_default(),
        case: case.clone(),
    };
    let json =
        serde_json::to_string_pretty(&summary).map_err(|e| RunError::Other(e.to_string()))?;
    write_atomic(&opts.out_dir.join("summary.json"), json.as_bytes())?;
    Ok(summary)
}

/// What `rheosph check` prints.
#[derive(Clone, Debug)]
pub struct CheckReport {
    /// Dimension.
    pub dimension: usize,
    /// Fluid particles.
    pub fluid_particles: usize,
    /// Wall particles.
    pub wall_particles: usize,
    /// First time step (s).
    pub first_dt_s: f64,
    /// Which limit sets it.
    pub first_dt_limit: String,
    /// Estimated steps to the end time.
    pub estimated_steps: f64,
    /// Sound speed (m/s).
    pub sound_speed_m_s: f64,
    /// Material model.
    pub model: String,
}

/// Validates a case and estimates its cost without running it.
pub fn check_file(path: &Path) -> Result<CheckReport, RunError> {
    let case = Case::load(path).map_err(RunError::Case)?;
    let dim = dimension_of(&case, path).map_err(RunError::Case)?;
    fn go<const D: usize>(case: &Case, path: &Path) -> Result<CheckReport, RunError> {
        let sim = build::<D>(case, path)?;
        let (dt, lim) = choose(&sim.last_limits_now(), case.sph.cfl);
        Ok(CheckReport {
            dimension: D,
            fluid_particles: sim.n_fluid(),
            wall_particles: sim.setup.walls.len(),
            first_dt_s: dt,
            first_dt_limit: lim.name().into(),
            estimated_steps: case.end_time_s / dt,
            sound_speed_m_s: sim.setup.eos.c0_m_s,
            model: sim.setup.rheology.name().into(),
        })
    }
    match dim {
        2 => go::<2>(&case, path),
        _ => go::<3>(&case, path),
    }
}
