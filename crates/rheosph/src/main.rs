//! The `rheosph` command line: a thin layer over the library.

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use rheosph_engine::run::{Ending, Progress, RunInput, RunObserver, RunOptions};
use rheosph_studies::bench::{run_bench, run_lflow_bench, BenchOptions, LflowBenchOptions};
use rheosph_studies::case_file::Override;
use rheosph_studies::run_plot::write_timeseries_png;
use rheosph_studies::runs::{
    about_wall_time, check_file_with, num, result_line, result_lines, resume_dir_with,
    run_file_with, time_file_with,
};
use rheosph_studies::study::{CommandContext, Registry};
use rheosph_studies::validation::runner::{run_validate, ValidateOptions};
use std::path::{Path, PathBuf};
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
    /// (default: the cores divided by --jobs); `bench --implicit`: default 2; `check`: the
    /// threads its timed sample of steps runs on (default all cores); refused by `bench`
    /// without --implicit (it times 1 and 2 threads).
    #[arg(long, global = true, value_name = "N")]
    threads: Option<usize>,
    #[command(subcommand)]
    command: Command,
}

/// The engine's commands; each study of the registry adds its own (`rheosph lflow`,
/// `rheosph flowtable`), placed in the listing by its `display_order`.
#[derive(Subcommand)]
enum Command {
    /// Run a case file, or continue an interrupted run with --resume. Exit status: 0 done,
    /// 1 I/O error, 2 bad case file or options (or a refused output folder), 3 the run
    /// diverged (last good state in DIR/last_good/), 130 interrupted by Ctrl-C or SIGTERM (a
    /// checkpoint was written; continue with --resume DIR).
    #[command(display_order = 0)]
    Run(RunArgs),
    /// Validate a case and print particle counts, the first time step and its limit, the
    /// estimated number of steps, and the estimated wall time (from a few timed steps on
    /// --threads threads), without running it.
    #[command(display_order = 1)]
    Check {
        /// The case file (TOML).
        case: PathBuf,
        #[arg(long = "set", value_name = "KEY=VALUE", help = rheosph_studies::set_help!())]
        set: Vec<String>,
    },
    /// Benchmark the reference 2D dam break (cases/bench_dam_break_2d.toml) with 1 and 2
    /// threads: time to solution at 20k particles, throughput at 80k and 320k; writes
    /// bench.md and bench.json.
    #[command(display_order = 2)]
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
    /// Redraw DIR/timeseries.png (flow distance or spread, velocity, kinetic energy against
    /// time) from DIR/timeseries.csv, for any run folder (`rheosph run --out DIR`, a study's
    /// runs/NAME/).
    #[command(display_order = 3)]
    Plot {
        /// The run folder (holding timeseries.csv).
        dir: PathBuf,
    },
    /// Run the validation cases of cases/ and compare them with their references; writes
    /// validation.md and one PNG per case, exits 1 if a check fails.
    #[command(display_order = 4)]
    Validate {
        /// Output folder.
        #[arg(long, default_value = "validate-out")]
        out: PathBuf,
        /// Coarse variants (dx x 2) for a smoke run.
        #[arg(long)]
        quick: bool,
    },
}

/// The flags of `rheosph run`.
#[derive(clap::Args)]
struct RunArgs {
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
    #[arg(long = "set", value_name = "KEY=VALUE", help = rheosph_studies::set_help!())]
    set: Vec<String>,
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
    let registry = Registry::shipped();
    let mut command = Cli::command();
    for study in registry.studies() {
        if let Some(c) = study.command() {
            command = command.subcommand(c);
        }
    }
    let matches = command.get_matches();
    let ctx = CommandContext {
        quiet: matches.get_flag("quiet"),
        threads: matches.get_one::<usize>("threads").copied(),
    };
    if let Some((name, args)) = matches.subcommand() {
        if let Some(study) = registry.command_of(name) {
            return study.run_command(args, ctx);
        }
    }
    let cli = match Cli::from_arg_matches(&matches) {
        Ok(c) => c,
        Err(e) => e.exit(),
    };
    let (quiet, threads) = (cli.quiet, cli.threads);
    match cli.command {
        Command::Run(a) => run(a, quiet, threads),
        Command::Check { case, set } => check(&case, &set, quiet, threads),
        Command::Plot { dir } => match write_timeseries_png(&dir) {
            Ok(p) => {
                println!("{}", p.display());
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(2)
            }
        },
        Command::Bench {
            out,
            implicit: true,
            max_time,
            explicit_steps,
            ..
        } => finished(run_lflow_bench(&LflowBenchOptions {
            out_dir: out,
            threads: threads.unwrap_or(2),
            max_time_s: max_time,
            explicit_steps,
        })),
        Command::Bench {
            out, quick, repeat, ..
        } => {
            if threads.is_some() {
                eprintln!(
                    "error: --threads: `rheosph bench` times 1 and 2 threads; --threads applies to bench --implicit"
                );
                return ExitCode::from(2);
            }
            finished(run_bench(&BenchOptions {
                out_dir: out,
                quick,
                repeat: repeat as usize,
            }))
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

/// Exit status 0 for a finished command, 1 with the message printed for one that failed.
fn finished<T, E: std::fmt::Display>(r: Result<T, E>) -> ExitCode {
    match r {
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// `rheosph run`: a case file run, or a run continued from its checkpoint; the result lines.
fn run(a: RunArgs, quiet: bool, threads: Option<usize>) -> ExitCode {
    let sets = match overrides(&a.set) {
        Ok(o) => o,
        Err(code) => return code,
    };
    if let Err(e) = install_interrupt_handler() {
        eprintln!("warning: {e}; Ctrl-C will stop the run without a checkpoint");
    }
    let out = a.resume.clone().or(a.out).unwrap_or_default();
    let opts = RunOptions {
        out_dir: out.clone(),
        threads,
        end_time_s: a.end_time,
        overwrite: a.overwrite,
        checkpoint_every_s: a.checkpoint_every,
    };
    let mut bar = Bar::new(quiet);
    let result = match (&a.resume, &a.case) {
        (Some(dir), case) => resume_dir_with(dir, case.as_deref(), &sets, &opts, &mut bar),
        (None, Some(case)) => run_file_with(case, &sets, &opts, &mut bar),
        (None, None) => {
            eprintln!("error: give a case file, or --resume DIR");
            return ExitCode::from(2);
        }
    };
    match result {
        Ok(s) => {
            let plot = write_timeseries_png(&out);
            if quiet {
                println!("{}", result_line(&s, &out));
            } else {
                for l in result_lines(&s, &out) {
                    println!("{l}");
                }
            }
            if let Err(e) = plot {
                eprintln!("warning: no timeseries.png: {e}");
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

/// Steps `rheosph check` times for its wall-time estimate (at most 5 s of them).
const CHECK_TIMED_STEPS: u64 = 5;

/// `rheosph check`: the case validated and its cost estimated, in lines or one line.
fn check(case: &Path, set: &[String], quiet: bool, threads: Option<usize>) -> ExitCode {
    let sets = match overrides(set) {
        Ok(o) => o,
        Err(code) => return code,
    };
    let (r, stop_rule) = match check_file_with(case, &sets) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(e.exit_code() as u8);
        }
    };
    let (low, high) = r.estimated_steps_range;
    let wall = match time_file_with(case, &sets, threads, CHECK_TIMED_STEPS) {
        Ok(t) => format!(
            "{} (from {} timed step{} on {} thread{})",
            about_wall_time(t.wall_s(r.estimated_steps)),
            t.steps,
            if t.steps == 1 { "" } else { "s" },
            t.threads,
            if t.threads == 1 { "" } else { "s" }
        ),
        Err(e) => format!("unknown (the timed steps failed: {e})"),
    };
    if quiet {
        println!(
            "{}: {} fluid and {} wall particles, first time step {} s ({}), about {} steps to {} s, estimated wall time {wall}",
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
    println!("estimated wall time: {wall}");
    if let Some(rule) = stop_rule {
        println!("the run may end earlier: it {rule} (lflow.stop_when_arrested or flow_table.stop_when_at_rest)");
    }
    ExitCode::SUCCESS
}
