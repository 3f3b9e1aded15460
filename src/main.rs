//! The `rheosph` command line: a thin layer over the library.

use clap::{Parser, Subcommand};
use rheosph::bench::{run_bench, run_lflow_bench, BenchOptions, LflowBenchOptions};
use rheosph::run::{check_file, run_file, RunOptions};
use rheosph::validate::{run_validate, ValidateOptions};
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
    /// Run a case file.
    Run {
        /// The case file (TOML).
        case: PathBuf,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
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
        /// Instead: time the implicit scheme on the L-flow stand-in
        /// (cases/bench_lflow_series1_implicit.toml, series 1 VGM, 2418 particles) from the gate
        /// opening to flow stop (front slower than 0.015 m/s), and extrapolate the explicit
        /// scheme's wall time from a timed sample; writes bench_lflow.md and bench_lflow.json.
        #[arg(long)]
        implicit: bool,
        /// With --implicit: worker threads (default 2).
        #[arg(long, default_value_t = 2)]
        threads: usize,
        /// With --implicit: cap of simulated time (s) (default: the case's 10 s).
        #[arg(long)]
        max_time: Option<f64>,
        /// With --implicit: explicit steps to time for the extrapolation.
        #[arg(long, default_value_t = rheosph::bench::EXPLICIT_SAMPLE_STEPS)]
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
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Run {
            case,
            out,
            threads,
            quiet,
            end_time,
        } => {
            let opts = RunOptions {
                out_dir: out.clone(),
                threads,
                quiet,
                end_time_s: end_time,
            };
            match run_file(&case, &opts) {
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
        Command::Bench { out, quick, .. } => match run_bench(&BenchOptions {
            out_dir: out,
            quick,
        }) {
            Ok(_) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        },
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
