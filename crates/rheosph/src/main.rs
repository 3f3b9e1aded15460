//! The `rheosph` command line: a thin layer over the library.

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use rheosph_engine::run::{Ending, Progress, RunObserver, RunOptions};
use rheosph_studies::bench::{run_bench, run_lflow_bench, BenchOptions, LflowBenchOptions};
use rheosph_studies::runs::{check_file, resume_dir, run_file};
use rheosph_studies::validation::runner::{run_validate, ValidateOptions};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "rheosph",
    version,
    about = "SPH simulator of fresh concrete and mortar flow"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a case file, or continue an interrupted run with --resume. Exit status: 0 done,
    /// 1 I/O error, 2 bad case file or options (or a refused output folder), 3 the run
    /// diverged (last good state in DIR/last_good/), 130 interrupted by Ctrl-C or SIGTERM (a
    /// checkpoint was written; continue with --resume DIR).
    Run {
        /// The case file (TOML). With --resume it is optional: the case stored in the
        /// checkpoint is used, and a case given must be the same case.
        #[arg(required_unless_present = "resume")]
        case: Option<PathBuf>,
        /// Output folder; must not exist or be empty, unless --overwrite.
        #[arg(long, required_unless_present = "resume", conflicts_with = "resume")]
        out: Option<PathBuf>,
        /// Replace the outputs of an earlier run in the output folder.
        #[arg(long, conflicts_with = "resume")]
        overwrite: bool,
        /// Write a checkpoint to OUT/checkpoint/latest.bin every SECONDS of simulated time
        /// (and at the end of the run).
        #[arg(long, value_name = "SECONDS")]
        checkpoint_every: Option<f64>,
        /// Continue the run in DIR from its latest checkpoint, appending to its outputs.
        #[arg(long, value_name = "DIR")]
        resume: Option<PathBuf>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Override the end time of the case (s).
        #[arg(long)]
        end_time: Option<f64>,
    },
    /// Validate a case and print particle counts, the first time step and its limit, and the
    /// estimated number of steps, without running it.
    Check {
        /// The case file (TOML).
        case: PathBuf,
    },
    /// Benchmark the reference 2D dam break (cases/bench_dam_break_2d.toml) with 1 and 2
    /// threads: time to solution at 20k particles, throughput at 80k and 320k; writes
    /// bench.md and bench.json.
    Bench {
        /// Output folder.
        #[arg(long, default_value = "bench-out")]
        out: PathBuf,
        /// Run (a) to 0.03 s only, fewer steps, no 320k run.
        #[arg(long)]
        quick: bool,
        /// Make every run N times, the 1- and 2-thread runs alternating, and report each
        /// pair's speed-up and their median (the host's speed drifts between runs).
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=20))]
        repeat: u64,
        /// Instead: time the implicit scheme on the paper's L-flow
        /// (cases/lflow/series1_vgm.toml, series 1 VGM, 2418 particles) from the gate opening
        /// to flow stop (as `rheosph run` ends it), and extrapolate the explicit scheme's wall
        /// time from a timed sample; writes bench_lflow.md and bench_lflow.json.
        #[arg(long)]
        implicit: bool,
        /// With --implicit: worker threads (default 2).
        #[arg(long, default_value_t = 2)]
        threads: usize,
        /// With --implicit: cap of simulated time (s) (default: the case's 10 s).
        #[arg(long)]
        max_time: Option<f64>,
        /// With --implicit: explicit steps to time for the extrapolation.
        #[arg(long, default_value_t = rheosph_studies::bench::EXPLICIT_SAMPLE_STEPS)]
        explicit_steps: u64,
    },
    /// Run the validation cases of cases/ and compare them with their references; writes
    /// validation.md and one PNG per case, exits 1 if a check fails.
    Validate {
        /// Output folder.
        #[arg(long, default_value = "validate-out")]
        out: PathBuf,
        /// Coarse variants (dx x 2) for a smoke run.
        #[arg(long)]
        quick: bool,
    },
    /// The paper's L-flow study: the nine cases of cases/lflow/ (series 1-3 x VGM, Bingham,
    /// VGM without slip resistance), then DIR/report.md with the table, the findings and the
    /// plots (Figs. 7-12).
    #[command(alias = "paper")]
    Lflow {
        /// Report folder.
        #[arg(long, default_value = "report")]
        out: PathBuf,
        /// Override dx of every case (m); default: the paper's 3.2 mm.
        #[arg(long)]
        dx: Option<f64>,
        /// Override the end time of every case (s).
        #[arg(long)]
        end_time: Option<f64>,
        /// Runs at a time (default: the number of cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// Only these cases (repeatable), e.g. --only series1_vgm.
        #[arg(long)]
        only: Vec<String>,
    },
}

/// The progress bar of `rheosph run` (hidden with `--quiet`).
struct Bar(ProgressBar);

impl Bar {
    fn new(quiet: bool) -> Self {
        if quiet {
            return Bar(ProgressBar::hidden());
        }
        let b = ProgressBar::new(1000);
        b.set_style(
            ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:30} {msg} ETA {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        Bar(b)
    }
}

impl RunObserver for Bar {
    fn progress(&mut self, p: &Progress) {
        self.0
            .set_position(((p.time_s / p.end_time_s) * 1000.0) as u64);
        self.0.set_message(format!(
            "t = {:.4} s / {:.4} s, step {}, dt {:.2e} s ({})",
            p.time_s, p.end_time_s, p.step, p.dt_s, p.dt_limit
        ));
    }
    fn finish(&mut self, how: Ending) {
        match how {
            Ending::Done => self.0.finish_and_clear(),
            Ending::Abandoned => self.0.abandon(),
        }
    }
}

/// Ctrl-C, SIGTERM and SIGHUP ask the run to stop after the current step (the `ctrlc` crate
/// with its `termination` feature); the engine then writes a checkpoint.
fn install_interrupt_handler() -> Result<(), String> {
    ctrlc::set_handler(rheosph_engine::interrupt::request)
        .map_err(|e| format!("cannot install the signal handler: {e}"))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Run {
            case,
            out,
            overwrite,
            checkpoint_every,
            resume,
            threads,
            quiet,
            end_time,
        } => {
            if let Err(e) = install_interrupt_handler() {
                eprintln!("warning: {e}; Ctrl-C will stop the run without a checkpoint");
            }
            let out = resume.clone().or(out).unwrap_or_default();
            let opts = RunOptions {
                out_dir: out.clone(),
                threads,
                end_time_s: end_time,
                overwrite,
                checkpoint_every_s: checkpoint_every,
            };
            let mut bar = Bar::new(quiet);
            let result = match (&resume, &case) {
                (Some(dir), case) => resume_dir(dir, case.as_deref(), &opts, &mut bar),
                (None, Some(case)) => run_file(case, &opts, &mut bar),
                (None, None) => {
                    eprintln!("error: give a case file, or --resume DIR");
                    return ExitCode::from(2);
                }
            };
            match result {
                Ok(s) => {
                    if !quiet {
                        eprintln!(
                            "{}: {} fluid particles, {} steps, {:.2} s wall time, {:.3e} particle-steps/s; outputs in {}",
                            s.case_name,
                            s.fluid_particles,
                            s.steps,
                            s.wall_time_s,
                            s.particle_steps_per_s,
                            out.display()
                        );
                    }
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(e.exit_code() as u8)
                }
            }
        }
        Command::Check { case } => match check_file(&case) {
            Ok(r) => {
                println!("case: {} ({}D, {})", case.display(), r.dimension, r.model);
                println!("fluid particles: {}", r.fluid_particles);
                println!("wall particles: {}", r.wall_particles);
                println!("sound speed: {:.4} m/s", r.sound_speed_m_s);
                println!(
                    "first time step: {:.4e} s (set by the {} limit)",
                    r.first_dt_s, r.first_dt_limit
                );
                println!("estimated steps: {:.3e}", r.estimated_steps);
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(e.exit_code() as u8)
            }
        },
        Command::Bench {
            out,
            implicit: true,
            threads,
            max_time,
            explicit_steps,
            ..
        } => match run_lflow_bench(&LflowBenchOptions {
            out_dir: out,
            threads,
            max_time_s: max_time,
            explicit_steps,
        }) {
            Ok(_) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        },
        Command::Bench {
            out, quick, repeat, ..
        } => match run_bench(&BenchOptions {
            out_dir: out,
            quick,
            repeat: repeat as usize,
        }) {
            Ok(_) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        },
        Command::Lflow {
            out,
            dx,
            end_time,
            jobs,
            only,
        } => {
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            let opts = rheosph_studies::lflow::report::LflowOptions {
                out_dir: out.clone(),
                dx_m: dx,
                end_time_s: end_time,
                jobs: jobs.unwrap_or(cores).max(1),
                threads_per_job: (cores / jobs.unwrap_or(cores).max(1)).max(1),
                only,
            };
            match rheosph_studies::lflow::report::run_lflow(&opts) {
                Ok(_) => {
                    println!("report: {}", out.join("report.md").display());
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::FAILURE
                }
            }
        }
        Command::Validate { out, quick } => match run_validate(&ValidateOptions::new(out, quick)) {
            Ok(r) if r.all_pass() => ExitCode::SUCCESS,
            Ok(_) => ExitCode::FAILURE,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        },
    }
}
