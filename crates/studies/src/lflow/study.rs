//! The L-flow as a [`Study`]: the `[lflow]` section, its geometry, the flow measured on the
//! channel floor from the gate, the stop at flow stop or at the end wall, and `rheosph lflow`
//! (the nine runs and the report).

use super::geometry::{LflowConfig, LflowStop};
use super::report::{cases, plans, run_lflow, LflowOptions, CASES};
use crate::case_file::{with_overrides, Override};
use crate::format::{metres, num};
use crate::runs::FORCE_STEPS;
use crate::study::args::unknown_names;
use crate::study::folder::{check_folder, FolderMode};
use crate::study::{CommandContext, ParamError, Study};
use rheosph_engine::case::Case;
use rheosph_engine::measure::{FlowMeasure, FlowOrigin};
use rheosph_engine::run::{RunObserver, RunSummary};
use std::path::PathBuf;
use std::process::ExitCode;

/// The paper's L-flow test (Cao & Li 2017, Sections 3-4).
#[derive(Clone, Copy, Debug, Default)]
pub struct Lflow;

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

    fn warnings(&self, config: &LflowConfig, case: &Case) -> Vec<String> {
        let mut out = Vec::new();
        out.extend(crate::runs::gravity_not_down(
            &case.gravity_m_s2,
            1,
            "L-flow",
        ));
        out.extend(crate::runs::wall_too_fast(
            "lflow.gate_speed_m_s",
            config.gate_speed_m_s,
            "the paper's gate rises at 0.1 m/s",
        ));
        out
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
    /// Report folder; must not exist or be empty, unless --overwrite or --resume.
    #[arg(long, default_value = "report")]
    out: PathBuf,
    /// Override dx of every case (m, > 0); default: the paper's 3.2 mm.
    #[arg(long, allow_negative_numbers = true, value_parser = crate::study::args::positive_m)]
    dx: Option<f64>,
    /// Override the end time of every case (s, > 0).
    #[arg(long, allow_negative_numbers = true, value_parser = crate::study::args::positive_s)]
    end_time: Option<f64>,
    /// Runs at a time (>= 1; default: the number of cores).
    #[arg(long, allow_negative_numbers = true, value_parser = crate::study::args::count)]
    jobs: Option<usize>,
    /// Only these cases (repeatable), e.g. --only series1_vgm; every name must be a case.
    #[arg(long)]
    only: Vec<String>,
    #[arg(long = "set", value_name = "KEY=VALUE", help = concat!(crate::set_help!(), ". Applied to all nine cases, before --dx and --end-time"))]
    set: Vec<String>,
    #[command(flatten)]
    folder: StudyFolderArgs,
}

/// The flags of a study command about its folder and its runs' checkpoints.
#[derive(clap::Args, Debug)]
pub(crate) struct StudyFolderArgs {
    /// Replace the outputs of an earlier study in the output folder (every run again).
    #[arg(long, conflicts_with = "resume")]
    overwrite: bool,
    /// Continue the study in the output folder: keep the runs that finished (a complete
    /// summary.json), resume the interrupted ones from their checkpoints, start the others;
    /// the options must be those of the first session.
    #[arg(long)]
    resume: bool,
    /// Write a checkpoint of every run every SECONDS of simulated time (and at its end), what
    /// --resume continues from.
    #[arg(long, value_name = "SECONDS", default_value_t = crate::study::folder::CHECKPOINT_EVERY_S, allow_negative_numbers = true, value_parser = crate::study::args::positive_s)]
    checkpoint_every: f64,
    /// Start even when a run's estimated steps are over 1e9.
    #[arg(long)]
    force: bool,
}

impl StudyFolderArgs {
    /// `--overwrite` and `--resume`.
    pub(crate) fn mode(&self) -> FolderMode {
        FolderMode {
            overwrite: self.overwrite,
            resume: self.resume,
        }
    }
    /// `--checkpoint-every`.
    pub(crate) fn checkpoint_every_s(&self) -> f64 {
        self.checkpoint_every
    }
    /// `--force`.
    pub(crate) fn force(&self) -> bool {
        self.force
    }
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
        let names: Vec<&str> = CASES.iter().map(|c| c.0).collect();
        if let Err(code) = refuse_unknown(&self.only, &names) {
            return code;
        }
        let (jobs, threads_per_job) = jobs_and_threads(self.jobs, ctx.threads);
        let opts = LflowOptions {
            out_dir: self.out.clone(),
            dx_m: self.dx,
            end_time_s: self.end_time,
            jobs,
            threads_per_job,
            only: self.only,
            folder: self.folder.mode(),
            checkpoint_every_s: Some(self.folder.checkpoint_every_s()),
        };
        if let Err(e) = check_folder(&opts.out_dir, opts.folder) {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
        // Every case is read and set up before the first run starts, so that a bad --set
        // (or --dx) is refused at once, with exit status 2; so is a folder holding runs of
        // another case for --resume.
        let checked = with_overrides(&sets, || {
            let list = cases(&opts)?;
            check_cases("lflow", &list, self.folder.force())?;
            plans(&opts).map_err(|e| e.to_string())?;
            Ok::<_, String>(())
        });
        if let Err(e) = checked {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
        let result = with_overrides(&sets, || run_lflow(&opts));
        if crate::study::folder::interrupted() {
            return crate::study::folder::interrupted_exit("lflow");
        }
        match result {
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

/// `--only` against the study's case names: every unknown name is refused (exit 2), each
/// with the nearest case named.
pub(crate) fn refuse_unknown(only: &[String], names: &[&str]) -> Result<(), ExitCode> {
    let problems = unknown_names("--only", "case", only, names);
    if problems.is_empty() {
        return Ok(());
    }
    for p in problems {
        eprintln!("error: {p}");
    }
    Err(ExitCode::from(2))
}

/// Reads and sets up a study's cases (as `rheosph check` does) without running them: the
/// first problem refuses the study; each case's warnings are printed, and an estimate over
/// [`FORCE_STEPS`] refuses it unless `force`. `study` is the folder of `cases/` they come from.
pub(crate) fn check_cases(
    study: &str,
    list: &[(String, crate::case_file::CaseFile)],
    force: bool,
) -> Result<(), String> {
    for (name, cf) in list {
        let file = format!("cases/{study}/{name}.toml");
        let (report, _) = crate::runs::check_set_up_report(cf, &file, None)?;
        let refused = report.estimated_steps > FORCE_STEPS && !force;
        let steps = if refused {
            None
        } else {
            crate::runs::steps_warning(&report)
        };
        for w in steps
            .into_iter()
            .chain(crate::runs::value_warnings(cf, &report))
        {
            eprintln!("warning: {file}: {w}");
        }
        if refused {
            return Err(format!(
                "{file}: about {} steps estimated to the end time {} s, over {}: give --force \
                 to run it anyway, or a shorter --end-time or a larger --dx",
                num(report.estimated_steps, 2),
                num(report.end_time_s, 4),
                num(FORCE_STEPS, 1)
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::never_flowed;

    /// Series 1 VGM at the paper's resolution creeps 0.091 m past the gate in 10 s without
    /// ever reaching 0.015 m/s: a creep, not "it did not flow".
    #[test]
    fn a_creep_past_the_gate_is_not_called_no_flow() {
        assert!(never_flowed(0.0914, 0.015).contains("crept past the gate"));
        assert!(never_flowed(0.0, 0.015).ends_with("0.015 m/s: it did not flow"));
    }
}
