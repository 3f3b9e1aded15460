//! `rheosph bench`: throughput and time to solution on the reference 2D dam break
//! (`cases/bench_dam_break_2d.toml`: a water column 1 m x 2 m in a 4 m x 3 m tank).
//!
//! Runs, each with 1 and with 2 worker threads:
//! - (a) the case at dx = 0.01 m (20,000 fluid particles) to its end time, 0.15 s (with
//!   `--quick` [`QUICK_END_TIME_S`]), through [`run_case`] (outputs included, VTK off): the
//!   time to solution;
//! - (b) the same case at dx = 0.005 m (80k) and 0.0025 m (320k) for a fixed number of steps,
//!   timed around the [`Simulation::step`](rheosph_engine::solver::Simulation::step) calls only (setup
//!   excluded).
//!
//! Each run gives one [`BenchRow`]; the table goes to stdout, `DIR/bench.md` and
//! `DIR/bench.json`, with the 2-thread speed-up (ratio of particle-step rates) per case.

use crate::case_file::CaseFile;
use crate::runs::run_case_file;
use rheosph_engine::case::Case;
use rheosph_engine::io::atomic::write_atomic;
use rheosph_engine::run::{build, run_case, NoObserver, RunOptions};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The benchmark case file, relative to the working directory.
pub const CASE_FILE: &str = "cases/bench_dam_break_2d.toml";

/// The shipped copy of [`CASE_FILE`], used when the file is not found (e.g. run from
/// another directory).
const CASE_TEXT: &str = include_str!("../../../cases/bench_dam_break_2d.toml");

/// Thread counts every run is made with.
pub const THREADS: [usize; 2] = [1, 2];

/// With `--quick`, run (a) stops at this simulated time (s) instead of the case's end time.
pub const QUICK_END_TIME_S: f64 = 0.03;

/// The fixed-step runs (b): (dx in m, steps, steps with `--quick`; `None`: skipped).
const FIXED_STEP_RUNS: [(f64, u64, Option<u64>); 2] = [(0.005, 40, Some(10)), (0.0025, 20, None)];

/// How to benchmark.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Output folder (`bench.md`, `bench.json`, the run folders under `runs/`).
    pub out_dir: PathBuf,
    /// Run (a) to [`QUICK_END_TIME_S`] only, fewer steps in (b), no 320k run.
    pub quick: bool,
    /// How many times every run is made (at least 1). The 1- and 2-thread runs of a case
    /// alternate, so that a drift of the host's speed hits both alike; the report gives each
    /// pair's speed-up and their median.
    pub repeat: usize,
}

/// One benchmark run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct BenchRow {
    /// What was run.
    pub case: String,
    /// Which repetition (1-based; `--repeat`).
    pub repeat: usize,
    /// Worker threads.
    pub threads: usize,
    /// Fluid particles.
    pub particles: usize,
    /// Steps timed.
    pub steps: u64,
    /// Force evaluations timed (2 per step).
    pub force_evaluations: u64,
    /// Wall-clock time of the timed part (s).
    pub wall_time_s: f64,
    /// Particle-steps per second.
    pub particle_steps_per_s: f64,
    /// Particle force evaluations per second.
    pub particle_force_evaluations_per_s: f64,
}

/// The speed-up of a case with 2 threads over 1 thread.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Speedup {
    /// The case (as in [`BenchRow::case`]).
    pub case: String,
    /// The repetition both rows belong to.
    pub repeat: usize,
    /// Particle-steps/s with `threads` over particle-steps/s with 1 thread.
    pub speedup: f64,
    /// The thread count compared with 1.
    pub threads: usize,
}

/// What `rheosph bench` measured (also `bench.json`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct BenchReport {
    /// One row per run.
    pub rows: Vec<BenchRow>,
    /// Speed-ups per case and repetition.
    pub speedups: Vec<Speedup>,
    /// Median speed-up per case and thread count over the repetitions: (case, threads,
    /// median).
    pub median_speedups: Vec<(String, usize, f64)>,
    /// Simulated end time of run (a) (s): the case's 0.15 s, or [`QUICK_END_TIME_S`].
    pub time_to_solution_end_time_s: f64,
    /// Wall time of run (a) per thread count: (threads, s).
    pub time_to_solution_s: Vec<(usize, f64)>,
    /// Cores the machine offers.
    pub available_cores: usize,
    /// Whether `--quick` was given.
    pub quick: bool,
}

/// Loads the benchmark case from [`CASE_FILE`], or the shipped copy when it is absent.
fn load_case() -> Result<(Case, PathBuf), String> {
    let path = PathBuf::from(CASE_FILE);
    if path.exists() {
        return Case::load(&path)
            .map(|c| (c, path))
            .map_err(|e| e.to_string());
    }
    Case::from_toml(CASE_TEXT, &path)
        .map(|c| (c, path))
        .map_err(|e| e.to_string())
}

/// Throughputs from particle count, steps, force evaluations and wall time.
fn row(
    case: &str,
    threads: usize,
    particles: usize,
    steps: u64,
    evals: u64,
    wall_s: f64,
) -> BenchRow {
    let w = wall_s.max(1e-9);
    BenchRow {
        case: case.to_string(),
        repeat: 1,
        threads,
        particles,
        steps,
        force_evaluations: evals,
        wall_time_s: wall_s,
        particle_steps_per_s: particles as f64 * steps as f64 / w,
        particle_force_evaluations_per_s: particles as f64 * evals as f64 / w,
    }
}

/// Run (a): the case to its end time through [`run_case`].
fn time_to_solution(
    case: &Case,
    path: &Path,
    threads: usize,
    out: &Path,
) -> Result<BenchRow, String> {
    let opts = RunOptions {
        out_dir: out.to_path_buf(),
        threads: Some(threads),
        end_time_s: None,
        overwrite: true,
        checkpoint_every_s: None,
    };
    let s = run_case(case, path, &opts).map_err(|e| e.to_string())?;
    let label = format!("dam break dx {} m to {} s", case.dx_m, case.end_time_s);
    Ok(BenchRow {
        case: label,
        repeat: 1,
        threads,
        particles: s.fluid_particles,
        steps: s.steps,
        force_evaluations: s.force_evaluations,
        wall_time_s: s.wall_time_s,
        particle_steps_per_s: s.particle_steps_per_s,
        particle_force_evaluations_per_s: s.particle_force_evaluations_per_s,
    })
}

/// Run (b): `steps` unbounded steps at spacing `dx_m`, timed without the setup.
fn fixed_steps(
    case: &Case,
    path: &Path,
    dx_m: f64,
    steps: u64,
    threads: usize,
) -> Result<BenchRow, String> {
    let mut case = case.clone();
    case.dx_m = dx_m;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| format!("cannot start threads: {e}"))?;
    pool.install(|| {
        let mut sim = build::<2>(&case, path).map_err(|e| e.to_string())?;
        let (steps0, evals0) = (sim.step, sim.force_evals);
        let t0 = Instant::now();
        for _ in 0..steps {
            sim.step(f64::INFINITY).map_err(|d| d.to_string())?;
        }
        let wall = t0.elapsed().as_secs_f64();
        let label = format!("dam break dx {dx_m} m, {steps} steps");
        Ok(row(
            &label,
            threads,
            sim.n_fluid(),
            sim.step - steps0,
            sim.force_evals - evals0,
            wall,
        ))
    })
}

/// Speed-ups of every case and repetition that has a 1-thread row, for each other thread
/// count of the same repetition.
pub fn speedups(rows: &[BenchRow]) -> Vec<Speedup> {
    let mut out = Vec::new();
    for base in rows.iter().filter(|r| r.threads == 1) {
        for r in rows
            .iter()
            .filter(|r| r.case == base.case && r.repeat == base.repeat && r.threads != 1)
        {
            out.push(Speedup {
                case: r.case.clone(),
                repeat: r.repeat,
                speedup: r.particle_steps_per_s / base.particle_steps_per_s,
                threads: r.threads,
            });
        }
    }
    out
}

/// The median speed-up of each case and thread count over its repetitions (the mean of the
/// two middle values for an even count), in order of first appearance.
pub fn median_speedups(speedups: &[Speedup]) -> Vec<(String, usize, f64)> {
    let mut out: Vec<(String, usize, f64)> = Vec::new();
    for s in speedups {
        if out.iter().any(|(c, t, _)| *c == s.case && *t == s.threads) {
            continue;
        }
        let mut v: Vec<f64> = speedups
            .iter()
            .filter(|u| u.case == s.case && u.threads == s.threads)
            .map(|u| u.speedup)
            .collect();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let m = if n % 2 == 1 {
            v[n / 2]
        } else {
            0.5 * (v[n / 2 - 1] + v[n / 2])
        };
        out.push((s.case.clone(), s.threads, m));
    }
    out
}

/// The Markdown table of the runs, then the speed-ups.
pub fn format_table(rows: &[BenchRow], speedups: &[Speedup]) -> String {
    let repeated = rows.iter().any(|r| r.repeat > 1);
    let mut s = String::new();
    s.push_str(
        "| case | threads | particles | steps | force evaluations | wall time (s) | particle-steps/s | particle-force-evaluations/s |\n",
    );
    s.push_str("|---|---:|---:|---:|---:|---:|---:|---:|\n");
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {:.3} | {:.3e} | {:.3e} |",
            r.case,
            r.threads,
            r.particles,
            r.steps,
            r.force_evaluations,
            r.wall_time_s,
            r.particle_steps_per_s,
            r.particle_force_evaluations_per_s
        );
    }
    if !speedups.is_empty() {
        s.push_str("\n| case | threads | speed-up over 1 thread |\n|---|---:|---:|\n");
        for u in speedups {
            let tag = if repeated {
                format!(" (run {})", u.repeat)
            } else {
                String::new()
            };
            let _ = writeln!(s, "| {}{tag} | {} | {:.2} |", u.case, u.threads, u.speedup);
        }
        if repeated {
            s.push_str("\n| case | threads | median speed-up |\n|---|---:|---:|\n");
            for (c, t, m) in median_speedups(speedups) {
                let _ = writeln!(s, "| {c} | {t} | {m:.2} |");
            }
        }
    }
    s
}

/// Runs the benchmark, prints each row as it finishes (stderr) and the table (stdout), and
/// writes `bench.md` and `bench.json` into the output folder.
pub fn run_bench(opts: &BenchOptions) -> Result<BenchReport, String> {
    let (case, path) = load_case()?;
    let runs_dir = opts.out_dir.join("runs");
    std::fs::create_dir_all(&runs_dir).map_err(|e| format!("{}: {e}", runs_dir.display()))?;
    let mut rows = Vec::new();
    let mut tts = Vec::new();
    let progress = |r: &BenchRow| {
        eprintln!(
            "bench: {} with {} thread(s): {} particles, {} steps in {:.3} s ({:.3e} particle-steps/s)",
            r.case, r.threads, r.particles, r.steps, r.wall_time_s, r.particle_steps_per_s
        )
    };
    let mut case_a = case.clone();
    if opts.quick {
        case_a.end_time_s = QUICK_END_TIME_S;
        case_a.output_interval_s = case_a.output_interval_s.min(QUICK_END_TIME_S);
    }
    let repeat = opts.repeat.max(1);
    for k in 1..=repeat {
        for &t in &THREADS {
            let out = runs_dir.join(format!("{}-{t}t", case.display_name()));
            let mut r = time_to_solution(&case_a, &path, t, &out)?;
            r.repeat = k;
            progress(&r);
            tts.push((t, r.wall_time_s));
            rows.push(r);
        }
    }
    for &(dx, n, quick_n) in &FIXED_STEP_RUNS {
        let n = match (opts.quick, quick_n) {
            (false, _) => n,
            (true, Some(q)) => q,
            (true, None) => continue,
        };
        for k in 1..=repeat {
            for &t in &THREADS {
                let mut r = fixed_steps(&case, &path, dx, n, t)?;
                r.repeat = k;
                progress(&r);
                rows.push(r);
            }
        }
    }
    let sp = speedups(&rows);
    let report = BenchReport {
        rows,
        median_speedups: median_speedups(&sp),
        speedups: sp,
        time_to_solution_end_time_s: case_a.end_time_s,
        time_to_solution_s: tts,
        available_cores: std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
        quick: opts.quick,
    };
    let table = format_table(&report.rows, &report.speedups);
    let mut md = String::from("# rheosph bench\n\n");
    let _ = writeln!(
        md,
        "Case `{CASE_FILE}`{}; {} cores available.\n",
        if opts.quick { " (--quick)" } else { "" },
        report.available_cores
    );
    md.push_str(&table);
    md.push('\n');
    for (t, w) in &report.time_to_solution_s {
        let _ = writeln!(
            md,
            "Time to solution ({} s of dam break, {t} thread(s)): {w:.2} s  ",
            case_a.end_time_s
        );
    }
    write_atomic(&opts.out_dir.join("bench.md"), md.as_bytes()).map_err(|e| e.to_string())?;
    let json = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
    write_atomic(&opts.out_dir.join("bench.json"), json.as_bytes()).map_err(|e| e.to_string())?;
    print!("{table}");
    for (t, w) in &report.time_to_solution_s {
        println!(
            "time to solution ({} to {} s, {t} thread(s)): {w:.2} s",
            case.display_name(),
            case_a.end_time_s
        );
    }
    Ok(report)
}

/// The case of `rheosph bench --implicit`: the paper's L-flow, series 1 VGM, as the README's
/// first command runs it (relative to the working directory; the copy embedded in the binary
/// when the file is not there).
pub const LFLOW_CASE_FILE: &str = "cases/lflow/series1_vgm.toml";

/// The shipped copy of [`LFLOW_CASE_FILE`].
const LFLOW_CASE_TEXT: &str = include_str!("../../../cases/lflow/series1_vgm.toml");

/// Explicit steps timed for the extrapolation.
pub const EXPLICIT_SAMPLE_STEPS: u64 = 300;

/// How to run `rheosph bench --implicit`.
#[derive(Clone, Debug)]
pub struct LflowBenchOptions {
    /// Output folder (`bench_lflow.md`, `bench_lflow.json`).
    pub out_dir: PathBuf,
    /// Worker threads.
    pub threads: usize,
    /// Cap of simulated time (s); default: the case's end time.
    pub max_time_s: Option<f64>,
    /// Explicit steps to time for the extrapolation.
    pub explicit_steps: u64,
}

/// What `rheosph bench --implicit` measured (also `bench_lflow.json`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LflowReport {
    /// Fluid particles.
    pub particles: usize,
    /// Worker threads.
    pub threads: usize,
    /// Implicit run: simulated time at flow stop (or at the cap) (s).
    pub implicit_end_time_s: f64,
    /// Whether the flow stopped (the L-flow criterion, docs/equations.md section 11) before
    /// the cap.
    pub flow_stopped: bool,
    /// Final flow distance from the gate (m).
    pub final_front_m: f64,
    /// Implicit run: steps.
    pub implicit_steps: u64,
    /// Implicit run: wall time of the time loop (s).
    pub implicit_wall_time_s: f64,
    /// Implicit run: particle-steps per second.
    pub implicit_particle_steps_per_s: f64,
    /// Implicit run: mean time step (s).
    pub implicit_mean_dt_s: f64,
    /// Implicit run: viscous CG iterations per step (mean over the output rows).
    pub implicit_cg_iterations_per_step: f64,
    /// Explicit sample: steps timed from the gate opening.
    pub explicit_steps_timed: u64,
    /// Explicit sample: wall time (s).
    pub explicit_wall_time_s: f64,
    /// Explicit sample: mean time step (s).
    pub explicit_mean_dt_s: f64,
    /// Explicit sample: particle-steps per second.
    pub explicit_particle_steps_per_s: f64,
    /// Explicit, extrapolated: steps to the implicit run's end time, `end / mean dt`.
    pub explicit_extrapolated_steps: f64,
    /// Explicit, extrapolated wall time: extrapolated steps at the sampled rate (s).
    pub explicit_extrapolated_wall_time_s: f64,
    /// Extrapolated explicit wall time over the implicit wall time.
    pub speedup: f64,
    /// Flow distance against time of the implicit run: (t s, flow distance m).
    pub front_curve: Vec<(f64, f64)>,
}

fn load_lflow() -> Result<(CaseFile, PathBuf), String> {
    let path = PathBuf::from(LFLOW_CASE_FILE);
    if path.exists() {
        return CaseFile::load(&path)
            .map(|c| (c, path))
            .map_err(|e| e.to_string());
    }
    CaseFile::from_toml(LFLOW_CASE_TEXT, &path)
        .map(|c| (c, path))
        .map_err(|e| e.to_string())
}

/// Runs the implicit scheme on the shipped L-flow case with `rheosph run`'s own loop (VTK
/// snapshots off, the time series and summary into `DIR/implicit_run/`) from the gate opening
/// until the flow stops (the L-flow criterion: flow velocity below 0.015 m/s once the flow
/// has started and the gate has stopped rising) or the cap, then times
/// [`EXPLICIT_SAMPLE_STEPS`] explicit steps of the same case from the gate opening and
/// extrapolates the explicit wall time to the same end time (`end / mean dt` steps at the
/// sampled rate; the explicit step is viscosity-limited, so its dt hardly changes during the
/// run). Prints a table and writes `bench_lflow.md` and `bench_lflow.json`.
pub fn run_lflow_bench(opts: &LflowBenchOptions) -> Result<LflowReport, String> {
    use crate::validation::closed_form::read_timeseries;
    use rheosph_engine::case::Scheme;
    let (case, path) = load_lflow()?;
    let mut timed = case.clone();
    timed.case.output.vtk = false;
    if let Some(l) = timed
        .studies
        .get_mut::<crate::lflow::geometry::LflowConfig>()
    {
        l.stop_when_arrested = true;
    }
    let run_dir = opts.out_dir.join("implicit_run");
    let summary = run_case_file(
        &timed,
        &path,
        &RunOptions {
            out_dir: run_dir.clone(),
            threads: Some(opts.threads.max(1)),
            end_time_s: opts.max_time_s,
            overwrite: true,
            checkpoint_every_s: None,
        },
        &mut NoObserver,
    )
    .map_err(|e| e.to_string())?;
    let ts = run_dir.join("timeseries.csv");
    let curve = read_timeseries(&ts, "flow_distance_m")?;
    let its = read_timeseries(&ts, "viscosity_iterations")?;
    let cg_per_step = if its.len() > 1 {
        its[1..].iter().map(|r| r.1).sum::<f64>() / (its.len() - 1) as f64
    } else {
        0.0
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads.max(1))
        .build()
        .map_err(|e| format!("cannot start threads: {e}"))?;
    let report = pool.install(|| -> Result<LflowReport, String> {
        let wall = summary.wall_time_s;
        let n = summary.fluid_particles;
        let steps = summary.steps;
        let end = summary.final_time_s;
        let stopped = summary.flow_stop_time_s.is_some();
        // Explicit sample from the gate opening.
        let mut ex_case = case.run_input(&path).map_err(|e| e.to_string())?.case;
        ex_case.sph.scheme = Scheme::ExplicitWcsph;
        let mut ex = build::<2>(&ex_case, &path).map_err(|e| e.to_string())?;
        let te = Instant::now();
        for _ in 0..opts.explicit_steps {
            ex.step(f64::INFINITY).map_err(|d| d.to_string())?;
        }
        let ex_wall = te.elapsed().as_secs_f64();
        let ex_dt = ex.time_s / ex.step.max(1) as f64;
        let ex_rate = n as f64 * ex.step as f64 / ex_wall.max(1e-9);
        let ex_steps = end / ex_dt;
        let ex_total = ex_steps * n as f64 / ex_rate;
        Ok(LflowReport {
            particles: n,
            threads: rayon::current_num_threads(),
            implicit_end_time_s: end,
            flow_stopped: stopped,
            final_front_m: summary.final_flow_distance_m,
            implicit_steps: steps,
            implicit_wall_time_s: wall,
            implicit_particle_steps_per_s: n as f64 * steps as f64 / wall.max(1e-9),
            implicit_mean_dt_s: end / steps.max(1) as f64,
            implicit_cg_iterations_per_step: cg_per_step,
            explicit_steps_timed: ex.step,
            explicit_wall_time_s: ex_wall,
            explicit_mean_dt_s: ex_dt,
            explicit_particle_steps_per_s: ex_rate,
            explicit_extrapolated_steps: ex_steps,
            explicit_extrapolated_wall_time_s: ex_total,
            speedup: ex_total / wall.max(1e-9),
            front_curve: curve,
        })
    })?;
    let mut md = String::from("# rheosph bench --implicit\n\n");
    let _ = writeln!(
        md,
        "Case `{LFLOW_CASE_FILE}` (series 1, VGM, {} particles), {} thread(s).\n",
        report.particles, report.threads
    );
    md.push_str("| scheme | simulated time (s) | steps | mean dt (s) | wall time (s) | particle-steps/s |\n|---|---:|---:|---:|---:|---:|\n");
    let _ = writeln!(
        md,
        "| implicit{} | {:.3} | {} | {:.3e} | {:.1} | {:.3e} |",
        if report.flow_stopped {
            " (to flow stop)"
        } else {
            " (to the cap)"
        },
        report.implicit_end_time_s,
        report.implicit_steps,
        report.implicit_mean_dt_s,
        report.implicit_wall_time_s,
        report.implicit_particle_steps_per_s
    );
    let _ = writeln!(
        md,
        "| explicit, {} steps timed | {:.3e} | {} | {:.3e} | {:.1} | {:.3e} |",
        report.explicit_steps_timed,
        report.explicit_mean_dt_s * report.explicit_steps_timed as f64,
        report.explicit_steps_timed,
        report.explicit_mean_dt_s,
        report.explicit_wall_time_s,
        report.explicit_particle_steps_per_s
    );
    let _ = writeln!(
        md,
        "| explicit, extrapolated to {:.3} s | {:.3} | {:.3e} | {:.3e} | {:.0} | |",
        report.implicit_end_time_s,
        report.implicit_end_time_s,
        report.explicit_extrapolated_steps,
        report.explicit_mean_dt_s,
        report.explicit_extrapolated_wall_time_s
    );
    let _ = writeln!(
        md,
        "\nSpeed-up (extrapolated explicit wall time / implicit wall time): {:.1}; final flow distance {:.4} m; {:.1} CG iterations per step.",
        report.speedup, report.final_front_m, report.implicit_cg_iterations_per_step
    );
    std::fs::create_dir_all(&opts.out_dir)
        .map_err(|e| format!("{}: {e}", opts.out_dir.display()))?;
    write_atomic(&opts.out_dir.join("bench_lflow.md"), md.as_bytes()).map_err(|e| e.to_string())?;
    let json = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
    write_atomic(&opts.out_dir.join("bench_lflow.json"), json.as_bytes())
        .map_err(|e| e.to_string())?;
    print!("{md}");
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Repetitions pair each 2-thread row with the 1-thread row of the same repetition; the
    /// median of 1.5, 2.0 and 1.9 is 1.9, of 1.5 and 2.0 is 1.75.
    #[test]
    fn repeated_runs_give_pairwise_and_median_speedups() {
        let mut rows = Vec::new();
        for (k, w2) in [(1, 2.0 / 1.5), (2, 1.0), (3, 2.0 / 1.9)] {
            for (t, w) in [(1, 2.0), (2, w2)] {
                let mut r = row("c", t, 1000, 10, 20, w);
                r.repeat = k;
                rows.push(r);
            }
        }
        let sp = speedups(&rows);
        assert_eq!(sp.len(), 3);
        let m = median_speedups(&sp);
        assert_eq!(m.len(), 1);
        assert!((m[0].2 - 1.9).abs() < 1e-12, "{m:?}");
        assert!((median_speedups(&sp[..2])[0].2 - 1.75).abs() < 1e-12);
        let t = format_table(&rows, &sp);
        assert!(t.contains("| c (run 2) | 2 | 2.00 |"), "{t}");
        assert!(t.contains("| c | 2 | 1.90 |"), "{t}");
    }

    #[test]
    fn table_has_a_row_per_run_and_the_speedup() {
        let rows = vec![
            row("c", 1, 1000, 10, 20, 2.0),
            row("c", 2, 1000, 10, 20, 1.0),
        ];
        assert_eq!(rows[0].particle_steps_per_s, 5000.0);
        assert_eq!(rows[0].particle_force_evaluations_per_s, 10000.0);
        let sp = speedups(&rows);
        assert_eq!(sp.len(), 1);
        assert!((sp[0].speedup - 2.0).abs() < 1e-12);
        let t = format_table(&rows, &sp);
        let lines: Vec<&str> = t.lines().collect();
        assert!(lines[0].starts_with("| case | threads | particles"), "{t}");
        assert_eq!(
            lines[2],
            "| c | 1 | 1000 | 10 | 20 | 2.000 | 5.000e3 | 1.000e4 |"
        );
        assert_eq!(
            lines[3],
            "| c | 2 | 1000 | 10 | 20 | 1.000 | 1.000e4 | 2.000e4 |"
        );
        assert!(t.contains("| c | 2 | 2.00 |"), "{t}");
        // Every table line has the same number of columns as its header.
        assert!(
            lines[..4].iter().all(|l| l.matches('|').count() == 9),
            "{t}"
        );
    }

    #[test]
    fn shipped_lflow_case_is_the_papers_series1_vgm() {
        let cf = CaseFile::from_toml(LFLOW_CASE_TEXT, Path::new(LFLOW_CASE_FILE)).expect("parses");
        let c = &cf.case;
        assert_eq!((c.dimension, c.dx_m), (2, 0.0032));
        assert_eq!(c.sph.scheme, rheosph_engine::case::Scheme::Implicit);
        assert!(cf
            .studies
            .get::<crate::lflow::geometry::LflowConfig>()
            .is_some());
        assert_eq!(c.display_name(), "series1_vgm");
    }

    #[test]
    fn shipped_case_is_the_reference_dam_break() {
        let c = Case::from_toml(CASE_TEXT, Path::new(CASE_FILE)).expect("parses");
        assert_eq!((c.dimension, c.dx_m, c.end_time_s), (2, 0.01, 0.15));
        assert_eq!(c.fluid[0].max_m, vec![1.0, 2.0]);
        assert!(!c.output.vtk);
    }
}
