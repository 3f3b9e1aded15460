//! The flow table as a [`Study`]: the `[flow_table]` section, the filled mould and the table
//! it expands into, the spread columns, the stop after the drops or at rest, and
//! `rheosph flowtable` (the six runs and the report, or one timed run).

use super::geometry::FlowTableConfig;
use super::measure::{FlowTableColumns, FlowTableStop};
use super::report::{bench, cases, plans, run_flowtable, FlowTableOptions, CASES};
use crate::case_file::with_overrides;
use crate::format::{metres, num};
use crate::lflow::study::{
    check_cases, jobs_and_threads, overrides, refuse_unknown, StudyFolderArgs,
};
use crate::study::folder::check_folder;
use crate::study::{CommandContext, ParamError, Study};
use rheosph_engine::case::Case;
use rheosph_engine::run::{RunObserver, RunSummary, StudyColumns};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;

/// The mortar flow-table test (JIS R 5201 / EN 1015-3; Cao & Li 2017, Table 1).
#[derive(Clone, Copy, Debug, Default)]
pub struct FlowTable;

impl Study for FlowTable {
    type Config = FlowTableConfig;
    const SECTION: &'static str = "flow_table";

    fn check(&self, config: &FlowTableConfig, case: &Case) -> Vec<ParamError> {
        config.validate(case)
    }

    fn expand(&self, config: &FlowTableConfig, case: &Case) -> Case {
        config.expand(case)
    }

    fn columns(&self, config: &FlowTableConfig, case: &Case) -> Option<Arc<dyn StudyColumns>> {
        Some(Arc::new(FlowTableColumns::new(&config.measure(case))))
    }

    fn stop_rule(&self, config: &FlowTableConfig, case: &Case) -> Option<Box<dyn RunObserver>> {
        Some(Box::new(FlowTableStop::new(config.measure(case))))
    }

    fn stop_rule_words(&self, config: &FlowTableConfig, case: &Case) -> Option<String> {
        config
            .measure(case)
            .stop_when_at_rest
            .then(|| "ends when the deposit is at rest after the last drop".to_string())
    }

    fn outcome(&self, _config: &FlowTableConfig, s: &RunSummary) -> Option<String> {
        let d = FlowTableColumns::of_row(&s.last)?.deposit;
        d.spread_m.is_finite().then(|| {
            format!(
                "spread {} m (height at the axis {} m) at {} s",
                metres(d.spread_m),
                metres(d.centre_height_m),
                num(s.final_time_s, 3)
            )
        })
    }

    fn warnings(&self, config: &FlowTableConfig, case: &Case) -> Vec<String> {
        // Gravity off -z is refused by the section's checks (`check`).
        let _ = case;
        let mut out = Vec::new();
        out.extend(crate::runs::wall_too_fast(
            "flow_table.lift_speed_m_s",
            config.lift_speed_m_s,
            "the mould is lifted at 0.05 m/s",
        ));
        if config.drop_rise_s > 0.0 {
            out.extend(crate::runs::wall_too_fast(
                "the table's rise, flow_table.drop_height_m / flow_table.drop_rise_s",
                config.drop_height_m / config.drop_rise_s,
                "the cam raises it 12.5 mm in 0.2 s",
            ));
        }
        out
    }

    fn command(&self) -> Option<clap::Command> {
        use clap::CommandFactory;
        Some(FlowtableArgs::command())
    }

    fn run_command(&self, args: &clap::ArgMatches, ctx: CommandContext) -> ExitCode {
        use clap::FromArgMatches;
        match FlowtableArgs::from_arg_matches(args) {
            Ok(a) => a.run(ctx),
            Err(e) => e.exit(),
        }
    }
}

/// The flow-table test of Table 1 predicted from Table 2: the six cases of
/// cases/flow_table/ (series 1-3 x VGM, Bingham) into DIR/runs/, then DIR/report.md with
/// the predicted and measured spreads, the spread against time and a top view of each
/// final deposit.
#[derive(clap::Parser, Debug)]
#[command(name = "flowtable", display_order = 3)]
struct FlowtableArgs {
    /// Report folder; must not exist or be empty, unless --overwrite or --resume.
    #[arg(long, default_value = "flowtable-report")]
    out: PathBuf,
    /// Override dx of every case (m, > 0); default: the cases' 5 mm.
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
    #[arg(long = "set", value_name = "KEY=VALUE", help = concat!(crate::set_help!(), ". Applied to all six cases, before --dx and --end-time, e.g. --set flow_table.drops=0"))]
    set: Vec<String>,
    /// Instead: time one run (series1_vgm, or the first --only) into DIR/bench/NAME/ and
    /// print its particle-steps per second and time to solution; no report.
    #[arg(long)]
    bench: bool,
    #[command(flatten)]
    folder: StudyFolderArgs,
}

impl FlowtableArgs {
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
        let opts = FlowTableOptions {
            out_dir: self.out.clone(),
            dx_m: self.dx,
            end_time_s: self.end_time,
            jobs,
            threads_per_job,
            only: self.only,
            folder: self.folder.mode(),
            checkpoint_every_s: Some(self.folder.checkpoint_every_s()),
        };
        // `--bench` writes DIR/bench/NAME/; the report DIR itself.
        let written = if self.bench {
            self.out.join("bench")
        } else {
            self.out.clone()
        };
        if let Err(e) = check_folder(&written, opts.folder) {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
        let checked = with_overrides(&sets, || {
            let list = cases(&opts)?;
            check_cases("flow_table", &list, self.folder.force())?;
            if !self.bench {
                plans(&opts).map_err(|e| e.to_string())?;
            }
            Ok::<_, String>(())
        });
        if let Err(e) = checked {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
        if self.bench {
            let mut o = opts.clone();
            o.threads_per_job = ctx.threads.unwrap_or(2).max(1);
            return match with_overrides(&sets, || bench(&o)) {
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
        let result = with_overrides(&sets, || run_flowtable(&opts));
        if crate::study::folder::interrupted() {
            return crate::study::folder::interrupted_exit("flowtable");
        }
        match result {
            Ok(runs) => {
                println!("report: {}", self.out.join("report.md").display());
                let diverged: Vec<&str> = runs
                    .iter()
                    .filter(|r| r.failure.is_some())
                    .map(|r| r.name.as_str())
                    .collect();
                if diverged.is_empty() {
                    ExitCode::SUCCESS
                } else {
                    // The report holds them (their last good outputs); exit 3 as a diverged
                    // `rheosph run`.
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
}
