//! The L-flow as a [`Study`]: the `[lflow]` section, its geometry, the flow measured on the
//! channel floor from the gate, the stop at flow stop or at the end wall, and `rheosph lflow`
//! (the nine runs and the report).

use super::geometry::{LflowConfig, LflowStop};
use super::report::{cases, run_lflow, LflowOptions};
use crate::case_file::{with_overrides, Override};
use crate::format::num;
use crate::study::{CommandContext, ParamError, Study};
use rheosph_engine::case::Case;
use rheosph_engine::measure::{FlowMeasure, FlowOrigin};
use rheosph_engine::run::{RunObserver, RunSummary};
use std::path::PathBuf;
use std::process::ExitCode;

/// The paper's L-flow test (Cao & Li 2017, Sections 3-4).
#[derive(Clone, Copy, Debug, Default)]
pub struct Lflow;

/// The metres of a length as `rheosph run` prints it: below a micrometre as 0.
pub(crate) fn metres(x: f64) -> String {
    if x.abs() < 1e-6 {
        "0".into()
    } else {
        num(x, 3)
    }
}

/// The ending of an L-flow that never flowed as fast as the stop speed `stop` (m/s): it did
/// not flow, or, past the gate (`distance_m` > 0), it crept slower than that.
pub(crate) fn never_flowed(distance_m: f64, stop: f64) -> String {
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

impl Study for Lflow {
    type Config = LflowConfig;
    const SECTION: &'static str = "lflow";
    const NULL_WHEN_ABSENT: bool = true;
    const ENGINE_PROBLEMS_TOO: bool = true;

    fn check(&self, config: &LflowConfig, case: &Case) -> Vec<ParamError> {
        config.validate(case.dx_m)
    }

    fn expand(&self, config: &LflowConfig, case: &Case) -> Case {
        config.expand(case)
    }

    fn flow(&self, config: &LflowConfig, case: &Case) -> FlowMeasure {
        let m = config.measure(case.dx_m);
        FlowMeasure {
            origin: FlowOrigin::FloorFront {
                face_x_m: m.gate_face_x_m,
                floor_y_m: m.floor_y_m,
            },
            stop_speed_m_s: m.stop_speed_m_s,
            armed_from_s: m.gate_open_s,
        }
    }

    fn stop_rule(&self, config: &LflowConfig, case: &Case) -> Option<Box<dyn RunObserver>> {
        Some(Box::new(LflowStop {
            measure: config.measure(case.dx_m),
        }))
    }

    fn stop_rule_words(&self, config: &LflowConfig, _case: &Case) -> Option<String> {
        config
            .stop_when_arrested
            .then(|| "ends at flow stop or at the end wall".to_string())
    }

    fn ending(&self, config: &LflowConfig, s: &RunSummary) -> Option<String> {
        let stop = config.stop_speed_m_s;
        Some(match (s.flow_stop_time_s, s.flowed) {
            (Some(t), _) => format!(
                "; the flow stopped at {} s (flow velocity below {} m/s)",
                num(t, 3),
                num(stop, 3)
            ),
            (None, false) => never_flowed(s.final_flow_distance_m, stop),
            (None, true) => "; the flow has not stopped".to_string(),
        })
    }

    fn outcome(&self, _config: &LflowConfig, s: &RunSummary) -> Option<String> {
        Some(format!(
            "flow distance {} m past the gate at {} s (flow velocity {} m/s)",
            metres(s.final_flow_distance_m),
            num(s.final_time_s, 3),
            num(s.last.flow_velocity_m_s, 3)
        ))
    }

    fn command(&self) -> Option<clap::Command> {
        use clap::CommandFactory;
        Some(LflowArgs::command())
    }

    fn run_command(&self, args: &clap::ArgMatches, ctx: CommandContext) -> ExitCode {
        use clap::FromArgMatches;
        match LflowArgs::from_arg_matches(args) {
            Ok(a) => a.run(ctx),
            Err(e) => e.exit(),
        }
    }
}

/// The paper's L-flow study: the nine cases of cases/lflow/ (series 1-3 x VGM, Bingham,
/// VGM without slip resistance), then DIR/report.md with the table, the findings and the
/// plots (Figs. 7-12).
#[derive(clap::Parser, Debug)]
#[command(name = "lflow", display_order = 5, alias = "paper")]
struct LflowArgs {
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
    #[arg(long = "set", value_name = "KEY=VALUE", help = concat!(crate::set_help!(), ". Applied to all nine cases, before --dx and --end-time"))]
    set: Vec<String>,
}

/// The `--set` overrides, or the exit status 2 with the message printed.
pub(crate) fn overrides(set: &[String]) -> Result<Vec<Override>, ExitCode> {
    Override::parse_all(set).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    })
}

/// Runs at a time (`--jobs`, default the cores) and threads per run (`--threads`, default
/// the cores divided by the runs at a time).
pub(crate) fn jobs_and_threads(jobs: Option<usize>, threads: Option<usize>) -> (usize, usize) {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = jobs.unwrap_or(cores).max(1);
    (jobs, threads.unwrap_or(cores / jobs).max(1))
}

impl LflowArgs {
    fn run(self, ctx: CommandContext) -> ExitCode {
        let sets = match overrides(&self.set) {
            Ok(o) => o,
            Err(code) => return code,
        };
        let (jobs, threads_per_job) = jobs_and_threads(self.jobs, ctx.threads);
        let opts = LflowOptions {
            out_dir: self.out.clone(),
            dx_m: self.dx,
            end_time_s: self.end_time,
            jobs,
            threads_per_job,
            only: self.only,
        };
        // Every case is read and set up before the first run starts, so that a bad --set
        // (or --dx) is refused at once, with exit status 2.
        if let Err(e) = with_overrides(&sets, || check_cases(&opts)) {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
        match with_overrides(&sets, || run_lflow(&opts)) {
            Ok(_) => {
                println!("report: {}", self.out.join("report.md").display());
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        }
    }
}

/// Reads and sets up the study's cases (as `rheosph check` does) without running them.
fn check_cases(opts: &LflowOptions) -> Result<(), String> {
    for (name, cf) in cases(opts)? {
        crate::runs::check_set_up(&cf, &format!("cases/lflow/{name}.toml"))?;
    }
    Ok(())
}
