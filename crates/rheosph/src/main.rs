//! The `rheosph` command line: a thin layer over the library.

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use rheosph_engine::run::{Ending, Progress, RunInput, RunObserver, RunOptions};
use rheosph_studies::bench::{run_bench, run_lflow_bench, BenchOptions, LflowBenchOptions};
use rheosph_studies::case_file::{with_overrides, Override};
use rheosph_studies::runs::{
    check_file_with, num, result_line, result_lines, resume_dir_with, run_file_with,
};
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
    /// No progress bar, and the result in one line: `run` prints one line at the end (why
    /// the run ended, what came out, where the outputs are), `check` one line. Accepted by
    /// every command; `lflow`, `validate` and `bench` still print their per-run lines.
    #[arg(long, global = true)]
    quiet: bool,
    /// Worker threads. `run` and `validate`: default all cores; `lflow`: threads of each run
    /// (default: the cores divided by --jobs); `bench --implicit`: default 2. Not used by
    /// `check`; refused by `bench` without --implicit (it times 1 and 2 threads).
    #[arg(long, global = true, value_name = "N")]
    threads: Option<usize>,
    #[command(subcommand)]
    command: Command,
}

/// Help of `--set`, shared by the commands that take it.
macro_rules! set_help {
    () => {
        "Override a key of the case file (repeatable): a dotted key path and a \
TOML value, applied to the file before it is read, so a bad key or value is refused as in the \
file. E.g. --set sph.density_diffusion=0.1 --set lflow.channel_length_m=0.65 \
--set material.unloading='\"regularised-plug\"' (a string value keeps its quotes); \
walls.0.condition picks the first [[walls]] entry"
    };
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
        /// Override the end time of the case (s).
        #[arg(long)]
        end_time: Option<f64>,
        #[arg(long = "set", value_name = "KEY=VALUE", help = set_help!())]
        set: Vec<String>,
    },
    /// Validate a case and print particle counts, the first time step and its limit, and the
    /// estimated number of steps, without running it.
    Check {
        /// The case file (TOML).
        case: PathBuf,
        #[arg(long = "set", value_name = "KEY=VALUE", help = set_help!())]
        set: Vec<String>,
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
        /// With --implicit: cap of simulated time (s) (default: the case's 10 s).
        #[arg(long)]
        max_time: Option<f64>,
        /// With --implicit: explicit steps to time for the extrapolation.
        #[arg(long, default_value_t = rheosph_studies::bench::EXPLICIT_SAMPLE_STEPS)]
        explicit_steps: u64,
    },
    /// The flow-table test of Table 1 predicted from Table 2: the six cases of
    /// cases/flow_table/ (series 1-3 x VGM, Bingham) into DIR/runs/, then DIR/report.md with
    /// the predicted and measured spreads, the spread against time and a top view of each
    /// final deposit.
    Flowtable {
        /// Report folder.
        #[arg(long, default_value = "flowtable-report")]
        out: PathBuf,
        /// Override dx of every case (m); default: the cases' 5 mm.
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
        #[arg(long = "set", value_name = "KEY=VALUE", help = concat!(set_help!(), ". Applied to all six cases, before --dx and --end-time, e.g. --set flow_table.drops=0"))]
        set: Vec<String>,
        /// Instead: time one run (series1_vgm, or the first --only) and print its
        /// particle-steps per second and time to solution; no report.
        #[arg(long)]
        bench: bool,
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
        #[arg(long = "set", value_name = "KEY=VALUE", help = concat!(set_help!(), ". Applied to all nine cases, before --dx and --end-time"))]
        set: Vec<String>,
    },
}

/// The progress bar of `rheosph run` (hidden with `--quiet`). When the case has a stop rule
/// (the L-flow's `stop_when_arrested`) it says that the end time is an upper bound.
struct Bar {
    bar: ProgressBar,
    stop_rule: Option<String>,
}

impl Bar {
    fn new(quiet: bool) -> Self {
        let bar = if quiet {
            ProgressBar::hidden()
        } else {
            let b = ProgressBar::new(1000);
            b.set_style(Self::style("ETA {eta}"));
            b
        };
        Bar {
            bar,
            stop_rule: None,
        }
    }

    fn style(eta: &str) -> ProgressStyle {
        ProgressStyle::with_template(&format!(
            "{{spinner}} [{{elapsed_precise}}] {{bar:30}} {{msg}} {eta}"
        ))
        .unwrap_or_else(|_| ProgressStyle::default_bar())
    }
}

impl RunObserver for Bar {
    fn start(&mut self, input: &RunInput, _end_time_s: f64) {
        self.stop_rule = input.stop_rule.clone();
        if self.stop_rule.is_some() {
            self.bar.set_style(Self::style("ETA at most {eta}"));
        }
    }
    fn progress(&mut self, p: &Progress) {
        self.bar
            .set_position(((p.time_s / p.end_time_s) * 1000.0) as u64);
        let time = match &self.stop_rule {
            Some(rule) => format!(
                "t = {} s of at most {} s ({rule})",
                num(p.time_s, 3),
                num(p.end_time_s, 4)
            ),
            None => format!("t = {} s / {} s", num(p.time_s, 3), num(p.end_time_s, 4)),
        };
        self.bar.set_message(format!(
            "{time}, step {}, dt {:.2e} s {}",
            p.step, p.dt_s, p.dt_limit
        ));
    }
    fn finish(&mut self, how: Ending) {
        match how {
            Ending::Done => self.bar.finish_and_clear(),
            Ending::Abandoned => self.bar.abandon(),
        }
    }
}

/// The `--set` overrides, or the exit status 2 with the message printed.
fn overrides(set: &[String]) -> Result<Vec<Override>, ExitCode> {
    Override::parse_all(set).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    })
}

/// Ctrl-C, SIGTERM and SIGHUP ask the run to stop after the current step (the `ctrlc` crate
/// with its `termination` feature); the engine then writes a checkpoint.
fn install_interrupt_handler() -> Result<(), String> {
    ctrlc::set_handler(rheosph_engine::interrupt::request)
        .map_err(|e| format!("cannot install the signal handler: {e}"))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let (quiet, threads) = (cli.quiet, cli.threads);
    match cli.command {
        Command::Run {
            case,
            out,
            overwrite,
            checkpoint_every,
            resume,
            end_time,
            set,
        } => {
            let sets = match overrides(&set) {
                Ok(o) => o,
                Err(code) => return code,
            };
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
                (Some(dir), case) => resume_dir_with(dir, case.as_deref(), &sets, &opts, &mut bar),
                (None, Some(case)) => run_file_with(case, &sets, &opts, &mut bar),
                (None, None) => {
                    eprintln!("error: give a case file, or --resume DIR");
                    return ExitCode::from(2);
                }
            };
            match result {
                Ok(s) => {
                    if quiet {
                        println!("{}", result_line(&s, &out));
                    } else {
                        for l in result_lines(&s, &out) {
                            println!("{l}");
                        }
                    }
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(e.exit_code() as u8)
                }
            }
        }
        Command::Check { case, set } => {
            let sets = match overrides(&set) {
                Ok(o) => o,
                Err(code) => return code,
            };
            match check_file_with(&case, &sets) {
                Ok((r, stop_rule)) => {
                    let (low, high) = r.estimated_steps_range;
                    if quiet {
                        println!(
                            "{}: {} fluid and {} wall particles, first time step {} s ({}), about {} steps to {} s",
                            case.display(),
                            r.fluid_particles,
                            r.wall_particles,
                            num(r.first_dt_s, 3),
                            r.first_dt_limit,
                            num(r.estimated_steps, 2),
                            num(r.end_time_s, 4)
                        );
                        return ExitCode::SUCCESS;
                    }
                    println!("case: {} ({}D, {})", case.display(), r.dimension, r.model);
                    println!("fluid particles: {}", r.fluid_particles);
                    println!("wall particles: {}", r.wall_particles);
                    println!("sound speed: {:.4} m/s", r.sound_speed_m_s);
                    println!(
                        "first time step: {:.4e} s (set by the {} limit)",
                        r.first_dt_s, r.first_dt_limit
                    );
                    println!(
                        "estimated steps: {:.3e} to the end time {} s ({:.3e} at the first time step, {:.3e} if the flow reaches {} m/s; outputs landed on)",
                        r.estimated_steps,
                        num(r.end_time_s, 4),
                        low,
                        high,
                        num(r.flow_speed_m_s, 2)
                    );
                    if let Some(rule) = stop_rule {
                        println!("the run may end earlier: it {rule} (lflow.stop_when_arrested or flow_table.stop_when_at_rest)");
                    }
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(e.exit_code() as u8)
                }
            }
        }
        Command::Bench {
            out,
            implicit: true,
            max_time,
            explicit_steps,
            ..
        } => match run_lflow_bench(&LflowBenchOptions {
            out_dir: out,
            threads: threads.unwrap_or(2),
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
        } => {
            if threads.is_some() {
                eprintln!(
                    "error: --threads: `rheosph bench` times 1 and 2 threads; --threads applies to bench --implicit"
                );
                return ExitCode::from(2);
            }
            match run_bench(&BenchOptions {
                out_dir: out,
                quick,
                repeat: repeat as usize,
            }) {
                Ok(_) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::FAILURE
                }
            }
        }
        Command::Lflow {
            out,
            dx,
            end_time,
            jobs,
            only,
            set,
        } => {
            let sets = match overrides(&set) {
                Ok(o) => o,
                Err(code) => return code,
            };
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            let jobs = jobs.unwrap_or(cores).max(1);
            let opts = rheosph_studies::lflow::report::LflowOptions {
                out_dir: out.clone(),
                dx_m: dx,
                end_time_s: end_time,
                jobs,
                threads_per_job: threads.unwrap_or(cores / jobs).max(1),
                only,
            };
            // Every case is read and set up before the first run starts, so that a bad --set
            // (or --dx) is refused at once, with exit status 2.
            if let Err(e) = with_overrides(&sets, || lflow_check(&opts)) {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
            match with_overrides(&sets, || rheosph_studies::lflow::report::run_lflow(&opts)) {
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
        Command::Flowtable {
            out,
            dx,
            end_time,
            jobs,
            only,
            set,
            bench,
        } => {
            let sets = match overrides(&set) {
                Ok(o) => o,
                Err(code) => return code,
            };
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            let jobs = jobs.unwrap_or(cores).max(1);
            let opts = rheosph_studies::flow_table::report::FlowTableOptions {
                out_dir: out.clone(),
                dx_m: dx,
                end_time_s: end_time,
                jobs,
                threads_per_job: threads.unwrap_or(cores / jobs).max(1),
                only,
            };
            if let Err(e) = with_overrides(&sets, || flowtable_check(&opts)) {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
            if bench {
                let mut o = opts.clone();
                o.threads_per_job = threads.unwrap_or(2).max(1);
                return match with_overrides(&sets, || {
                    rheosph_studies::flow_table::report::bench(&o)
                }) {
                    Ok(lines) => {
                        for l in lines {
                            println!("{l}");
                        }
                        ExitCode::SUCCESS
                    }
                    Err(e) => {
                        eprintln!("error: {e}");
                        ExitCode::FAILURE
                    }
                };
            }
            match with_overrides(&sets, || {
                rheosph_studies::flow_table::report::run_flowtable(&opts)
            }) {
                Ok(runs) => {
                    println!("report: {}", out.join("report.md").display());
                    let diverged: Vec<&str> = runs
                        .iter()
                        .filter(|r| r.failure.is_some())
                        .map(|r| r.name.as_str())
                        .collect();
                    if diverged.is_empty() {
                        ExitCode::SUCCESS
                    } else {
                        // The report holds them (their last good outputs); exit 3 as a
                        // diverged `rheosph run`.
                        eprintln!(
                            "error: {} of {} runs diverged ({}): see the report",
                            diverged.len(),
                            runs.len(),
                            diverged.join(", ")
                        );
                        ExitCode::from(3)
                    }
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::FAILURE
                }
            }
        }
        Command::Validate { out, quick } => {
            let mut opts = ValidateOptions::new(out, quick);
            opts.threads = threads;
            match run_validate(&opts) {
                Ok(r) if r.all_pass() => ExitCode::SUCCESS,
                Ok(_) => ExitCode::FAILURE,
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::FAILURE
                }
            }
        }
    }
}

/// Reads and sets up the flow-table cases (as `rheosph check` does) without running them.
fn flowtable_check(
    opts: &rheosph_studies::flow_table::report::FlowTableOptions,
) -> Result<(), String> {
    for (name, cf) in rheosph_studies::flow_table::report::cases(opts)? {
        let file = PathBuf::from(format!("cases/flow_table/{name}.toml"));
        let input = cf.run_input(&file).map_err(|e| e.to_string())?;
        rheosph_engine::run::check_case(&input.case, &file).map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Reads and sets up the study's cases (as `rheosph check` does) without running them.
fn lflow_check(opts: &rheosph_studies::lflow::report::LflowOptions) -> Result<(), String> {
    for (name, cf) in rheosph_studies::lflow::report::cases(opts)? {
        let file = PathBuf::from(format!("cases/lflow/{name}.toml"));
        let input = cf.run_input(&file).map_err(|e| e.to_string())?;
        rheosph_engine::run::check_case(&input.case, &file).map_err(|e| e.to_string())?;
    }
    Ok(())
}
