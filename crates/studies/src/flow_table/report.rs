//! `rheosph flowtable --out DIR`: the flow-table test of Cao & Li (2017, Section 3.1, Table 1)
//! predicted from Table 2's parameters. Runs the six cases of `cases/flow_table/` (series 1-3 x
//! VGM, Bingham; embedded in the binary), several at a time, each into `DIR/runs/NAME/`, and
//! writes `DIR/report.md`: the predicted spreads against the measured ones (168, 205 and 208 mm,
//! with their ranges), the spread against time of every run (`spread.png`) and a top view of
//! every final deposit coloured by height (`top_NAME.png`). Nothing is tuned to the measured
//! spreads: the material parameters are the presets of Table 2.

use crate::case_file::CaseFile;
use crate::flow_table::geometry::FlowTableConfig;
use crate::flow_table::measure::{Deposit, FlowTableColumns, Measured};
use crate::format::num;
use crate::plot::{FieldPlot, LinePlot, Series, Style, PALETTE};
use crate::runs::{case_of, ending, run_case_file};
use crate::study::queue::run_jobs;
use rheosph_engine::io::atomic::write_atomic;
use rheosph_engine::run::{Control, OnOutput, RunError, RunOptions, RunSummary, Snapshot};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The six cases: (name, TOML text).
pub const CASES: [(&str, &str); 6] = [
    (
        "series1_vgm",
        include_str!("../../../../cases/flow_table/series1_vgm.toml"),
    ),
    (
        "series2_vgm",
        include_str!("../../../../cases/flow_table/series2_vgm.toml"),
    ),
    (
        "series3_vgm",
        include_str!("../../../../cases/flow_table/series3_vgm.toml"),
    ),
    (
        "series1_bingham",
        include_str!("../../../../cases/flow_table/series1_bingham.toml"),
    ),
    (
        "series2_bingham",
        include_str!("../../../../cases/flow_table/series2_bingham.toml"),
    ),
    (
        "series3_bingham",
        include_str!("../../../../cases/flow_table/series3_bingham.toml"),
    ),
];

/// Table 1's measured spreads (m): the mean of three tests and their range, series No.1-3.
pub const MEASURED_M: [(f64, f64, f64); 3] = [
    (0.168, 0.165, 0.172),
    (0.205, 0.201, 0.208),
    (0.208, 0.207, 0.210),
];

/// How to run the study.
#[derive(Clone, Debug)]
pub struct FlowTableOptions {
    /// Report folder.
    pub out_dir: PathBuf,
    /// Overrides dx (m) of every case (None: the cases' 5 mm).
    pub dx_m: Option<f64>,
    /// Overrides the end time (s).
    pub end_time_s: Option<f64>,
    /// Runs at a time.
    pub jobs: usize,
    /// Threads per run.
    pub threads_per_job: usize,
    /// Only these cases (names); empty: all six.
    pub only: Vec<String>,
}

/// One finished run, or one that diverged (its outputs up to the last good state).
#[derive(Clone, Debug)]
pub struct FlowTableRun {
    /// Case name.
    pub name: String,
    /// Its summary; None when the run diverged ([`Self::failure`]).
    pub summary: Option<RunSummary>,
    /// Why the run diverged (the engine's message); None when it finished.
    pub failure: Option<String>,
    /// Particle spacing of the run (m).
    pub dx_m: f64,
    /// Simulated time of the last output (s).
    pub last_time_s: f64,
    /// (t, spread_m, spread_area_m, centre_height_m) at every output.
    pub series: Vec<[f64; 4]>,
    /// The final particles.
    pub last: Snapshot,
    /// The table's top at the end (m).
    pub table_z_m: f64,
    /// Whether the run holds only the quarter x >= 0, y >= 0 (`flow_table.symmetry`); its
    /// [`Self::last`] particles are the quarter's.
    pub quarter: bool,
}

impl FlowTableRun {
    /// The final particles' positions (m), mirrored into the whole deposit for a quarter run.
    pub fn final_positions(&self) -> Vec<[f64; 3]> {
        if self.quarter {
            super::measure::mirror_quarter(&self.last.x)
        } else {
            self.last.x.clone()
        }
    }
}

/// The series number (1-3) and model ("VGM", "Bingham") of a case name.
pub fn parts(name: &str) -> (usize, &'static str) {
    let k = name
        .strip_prefix("series")
        .and_then(|r| r.chars().next())
        .and_then(|c| c.to_digit(10))
        .map_or(0, |d| d as usize);
    (
        k,
        if name.ends_with("_vgm") {
            "VGM"
        } else {
            "Bingham"
        },
    )
}

/// The cases with the options applied.
pub fn cases(opts: &FlowTableOptions) -> Result<Vec<(String, CaseFile)>, String> {
    let mut out = Vec::new();
    for (name, text) in CASES {
        if !opts.only.is_empty() && !opts.only.iter().any(|o| o == name) {
            continue;
        }
        let file = format!("cases/flow_table/{name}.toml");
        let mut cf = CaseFile::from_toml(text, Path::new(&file)).map_err(|e| e.to_string())?;
        let case = &mut cf.case;
        case.name = Some(name.to_string());
        if let Some(dx) = opts.dx_m {
            case.dx_m = dx;
        }
        if let Some(t) = opts.end_time_s {
            case.end_time_s = t;
            case.output_interval_s = case.output_interval_s.min(t);
        }
        out.push((name.to_string(), cf));
    }
    if out.is_empty() {
        return Err(format!(
            "--only {}: no such case; the cases are {}",
            opts.only.join(", "),
            CASES.map(|c| c.0).join(", ")
        ));
    }
    Ok(out)
}

/// Runs one case into `dir`, recording its spread and its final particles. A run that diverges
/// is kept (its outputs up to the last good state, [`FlowTableRun::failure`] saying why); a bad
/// case or output folder is an error.
pub fn run_one(
    name: &str,
    cf: &CaseFile,
    dir: &Path,
    threads: usize,
) -> Result<FlowTableRun, String> {
    let _ = std::fs::remove_dir_all(dir);
    let ro = RunOptions {
        out_dir: dir.to_path_buf(),
        threads: Some(threads.max(1)),
        end_time_s: None,
        overwrite: true,
        checkpoint_every_s: None,
    };
    let mut series = Vec::new();
    let mut last: Option<(Snapshot, f64)> = None;
    let result = run_case_file(
        cf,
        Path::new(&format!("cases/flow_table/{name}.toml")),
        &ro,
        &mut OnOutput(|o: &rheosph_engine::run::Observation<'_>| {
            let m = FlowTableColumns::of_row(o.row).unwrap_or(Measured {
                deposit: NO_DEPOSIT,
                table_z_m: f64::NAN,
            });
            let d = m.deposit;
            series.push([o.row.time_s, d.spread_m, d.spread_area_m, d.centre_height_m]);
            last = Some((o.snapshot(), m.table_z_m));
            Control::Continue
        }),
    );
    let (summary, failure) = match result {
        Ok(s) => (Some(s), None),
        Err(RunError::Diverged(d)) => (None, Some(d.to_string())),
        Err(e) => return Err(format!("{name}: {e}")),
    };
    let last_time_s = series.last().map_or(0.0, |s| s[0]);
    let (last, table_z_m) = last.unwrap_or_default();
    Ok(FlowTableRun {
        name: name.to_string(),
        summary,
        failure,
        dx_m: cf.case.dx_m,
        last_time_s,
        series,
        last,
        table_z_m,
        quarter: cf
            .studies
            .get::<super::geometry::FlowTableConfig>()
            .is_some_and(|f| f.symmetry == super::geometry::Symmetry::Quarter),
    })
}

/// Runs the cases (several at a time, on the study job queue) and writes the report.
pub fn run_flowtable(opts: &FlowTableOptions) -> Result<Vec<FlowTableRun>, String> {
    let list = cases(opts)?;
    std::fs::create_dir_all(opts.out_dir.join("runs"))
        .map_err(|e| format!("{}: {e}", opts.out_dir.display()))?;
    let t0 = std::time::Instant::now();
    let results = run_jobs(
        &list,
        opts.jobs,
        |_, (name, cf)| {
            let started = std::time::Instant::now();
            let dir = opts.out_dir.join("runs").join(name);
            run_one(name, cf, &dir, opts.threads_per_job).map(|run| (run, started.elapsed()))
        },
        |_, _, _, r| {
            if let Ok((run, took)) = r {
                eprintln!(
                    "flowtable: {} done in {:.1} s: spread {} mm; {}",
                    run.name,
                    took.as_secs_f64(),
                    num(1e3 * final_spread(run), 3),
                    run_ending(run)
                );
            }
        },
    );
    let mut runs = Vec::new();
    for r in results {
        runs.push(r?.0);
    }
    write_report(opts, &runs, t0.elapsed().as_secs_f64())?;
    Ok(runs)
}

/// A deposit that was not measured (every measure NaN).
const NO_DEPOSIT: Deposit = Deposit {
    spread_m: f64::NAN,
    spread_x_m: f64::NAN,
    spread_y_m: f64::NAN,
    spread_area_m: f64::NAN,
    centre_height_m: f64::NAN,
};

/// The deposit at the end of a run (its last output, `summary.json`'s `final_spread_m` and
/// the other `final_` values); every measure NaN for a run that diverged (its last spread is
/// in [`FlowTableRun::series`]).
pub fn final_deposit(r: &FlowTableRun) -> Deposit {
    r.summary
        .as_ref()
        .and_then(|s| FlowTableColumns::of_row(&s.last))
        .map_or(NO_DEPOSIT, |m| m.deposit)
}

/// `final_spread_m` of a run; NaN for a run that diverged (its last spread is in
/// [`FlowTableRun::series`]) or has none.
pub fn final_spread(r: &FlowTableRun) -> f64 {
    final_deposit(r).spread_m
}

/// `x` to 3 significant digits, "-" when it is not finite (a run that diverged has no final
/// spread).
fn shown(x: f64) -> String {
    if x.is_finite() {
        num(x, 3)
    } else {
        "-".to_string()
    }
}

/// How a run ended: its stop rule or end time; for a diverged run, when and why, with the
/// spread of its last good output.
pub fn run_ending(r: &FlowTableRun) -> String {
    match (&r.summary, &r.failure) {
        (Some(s), _) => {
            let mut e = ending(s);
            if let Some(rm) = &s.removed {
                if rm.particles > 0 {
                    e.push_str(&format!(
                        "; {} particles ({} % of the mass) fell off the table and left the run",
                        rm.particles,
                        num(100.0 * rm.mass_fraction, 2)
                    ));
                }
            }
            e
        }
        (None, failure) => format!(
            "diverged after its output at {} s (spread then {} mm): {}",
            num(r.last_time_s, 3),
            num(1e3 * r.series.last().map_or(f64::NAN, |s| s[1]), 3),
            failure.as_deref().unwrap_or("unknown")
        ),
    }
}

/// Writes `report.md` and its figures.
pub fn write_report(
    opts: &FlowTableOptions,
    runs: &[FlowTableRun],
    wall_s: f64,
) -> Result<(), String> {
    let dir = &opts.out_dir;
    let mut md = String::new();
    let dx = runs.first().map_or(f64::NAN, |r| r.dx_m);
    let _ = writeln!(
        md,
        "# Flow-table test: predicted spreads of the three mortars\n"
    );
    let _ = writeln!(
        md,
        "The mortars of Cao & Li (2017) were tested on the flow table of JIS R 5201:2015: a \
         cone-shaped mould (100 mm across at the bottom, 70 mm at the top, 60 mm high) is \
         filled with mortar on a flat table 300 mm across and lifted off; the table is then \
         dropped 15 times in 15 s through 12.5 mm, and the diameter of the spread mortar is \
         measured in two perpendicular directions. Table 1 gives the mean of three tests and \
         their range. Here each test is simulated (3D SPH, the same solver settings and wall \
         slip as the paper's L-flow study) with the VGM and the Bingham model, using only the \
         material parameters the paper measured with its rheometer (Table 2): a prediction, \
         with nothing adjusted to the measured spreads.\n"
    );
    let _ = writeln!(
        md,
        "How it is simulated: the mould is lifted at 0.05 m/s by 0.1 m (it clears the mortar \
         after 1.2 s; the lift speed is not in the paper), then the table, a rigid disc, is \
         raised 12.5 mm by a cam in 0.2 s and falls freely onto its frame, once a second; the \
         mortar moves with it (its walls push with g minus the table's acceleration). The \
         reading is the L-flow cases': the table resists slip by Murata's law with Table 2's \
         slip parameters over a 1.6 mm slip layer (as the L-flow box's floor), the mould is \
         smooth (as the L-flow's rising gate) and the free surface carries no tension. {} The \
         spread is the mean of the deposit's extents along x and along y, taken on the \
         particles within 3 particle spacings of the table (the largest connected patch, so a \
         splash does not count); the equivalent-area diameter is also given. Particle spacing \
         dx = {} mm; each extent runs from the outer edge of the outermost particle on one \
         side to that on the other. A run ends, and its spread is taken, when the 15 drop \
         cycles are over (17 s: JIS R 5201 and EN 1015-3 measure the spread right after the \
         drops), or earlier when the spread and the height at the centre have changed by less \
         than 2 mm/s over 0.2 s after the last drop.\n",
        if runs.iter().any(|r| r.quarter) {
            "Only the quarter x >= 0, y >= 0 of the mortar is simulated, between two smooth \
             symmetry planes that move with the table (the test is axisymmetric and its motions \
             vertical); it is measured and drawn mirrored into the whole deposit."
        } else {
            "The whole cone is simulated."
        },
        num(dx * 1e3, 3)
    );
    if let Some(w) = resolution_warning(dx) {
        let _ = writeln!(md, "{w}\n");
    }
    let _ = writeln!(md, "## Predicted and measured spreads\n");
    let _ = writeln!(
        md,
        "| mortar | model | predicted spread (mm) | equivalent-area diameter (mm) | height at the centre (mm) | measured (mm) | error (mm) | error (%) | within the measured range | how the run ended |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
    for r in runs {
        let (k, model) = parts(&r.name);
        let (mean, lo, hi) =
            MEASURED_M
                .get(k.wrapping_sub(1))
                .copied()
                .unwrap_or((f64::NAN, f64::NAN, f64::NAN));
        let s = final_spread(r);
        let within = if s.is_finite() {
            if s >= lo - 1e-9 && s <= hi + 1e-9 {
                "yes"
            } else {
                "no"
            }
        } else {
            "-"
        };
        let _ = writeln!(
            md,
            "| No.{k} | {model} | {} | {} | {} | {} ({}-{}) | {} | {} | {within} | {} |",
            shown(1e3 * s),
            shown(1e3 * final_deposit(r).spread_area_m),
            shown(1e3 * final_deposit(r).centre_height_m),
            num(1e3 * mean, 3),
            num(1e3 * lo, 3),
            num(1e3 * hi, 3),
            shown(1e3 * (s - mean)),
            shown(100.0 * (s - mean) / mean),
            run_ending(r).replace('|', "/")
        );
    }
    let _ = writeln!(md);
    let fig = "spread.png";
    let p = spread_plot(runs);
    p.save_png(&dir.join(fig), 1000, 600)
        .map_err(|e| format!("{fig}: {e}"))?;
    let _ = writeln!(md, "## Spread against time\n");
    let drops_at = runs
        .iter()
        .filter_map(|r| r.summary.as_ref())
        .filter_map(case_of)
        .find_map(|cf| {
            cf.studies
                .get::<FlowTableConfig>()
                .filter(|f| f.drops > 0)
                .map(|f| f.drops_start())
        });
    let _ = writeln!(
        md,
        "![spread against time]({fig})\n\nThe spread of every run at every output (VGM solid, \
         Bingham dashed; No.1 blue, No.2 orange, No.3 green), with Table 1's measured spread \
         of each mortar as a dotted horizontal line of its colour. What the curves show, run by \
         run:\n"
    );
    for r in runs {
        let (k, model) = parts(&r.name);
        let at = |t: f64| {
            r.series
                .iter()
                .rev()
                .find(|s| s[0] <= t + 1e-9 && s[1].is_finite())
                .map(|s| (s[0], s[1]))
        };
        let last = r
            .series
            .iter()
            .rev()
            .find(|s| s[1].is_finite())
            .map(|s| (s[0], s[1]));
        let text = match (drops_at.and_then(at), last) {
            (Some((t0, s0)), Some((t1, s1))) if t1 > t0 + 1e-9 => format!(
                "{} mm when the drops begin ({} s), {} mm at {} s ({:+} mm over the drops)",
                num(1e3 * s0, 3),
                num(t0, 3),
                num(1e3 * s1, 3),
                num(t1, 3),
                num(1e3 * (s1 - s0), 2)
            ),
            (_, Some((t1, s1))) => format!("{} mm at {} s", num(1e3 * s1, 3), num(t1, 3)),
            _ => "no spread measured".to_string(),
        };
        let _ = writeln!(md, "- No.{k} {model}: {text}.");
    }
    let _ = writeln!(md);
    let _ = writeln!(md, "## The final deposits, seen from above\n");
    for r in runs {
        let file = format!("top_{}.png", r.name);
        let (k, model) = parts(&r.name);
        let x = r.final_positions();
        let mut idx: Vec<usize> = (0..x.len()).collect();
        // Higher particles drawn last, so the view is the deposit's top.
        idx.sort_by(|&a, &b| x[a][2].total_cmp(&x[b][2]));
        let mut f = FieldPlot::new(
            &format!("No.{k} {model}: final deposit from above"),
            "height above the table (mm)",
        );
        f.points = idx.iter().map(|&i| (x[i][0], x[i][1])).collect();
        f.values = idx.iter().map(|&i| 1e3 * (x[i][2] - r.table_z_m)).collect();
        f.spacing = dx.is_finite().then_some(dx);
        f.view = Some(((-0.15, 0.15), (-0.15, 0.15)));
        f.save_png(&dir.join(&file), 700)
            .map_err(|e| format!("{file}: {e}"))?;
        let _ = writeln!(
            md,
            "![No.{k} {model}]({file})\n\nNo.{k} {model} at {} s: spread {} mm (the view is the \
             300 mm table).\n",
            num(r.last_time_s, 3),
            shown(1e3 * final_spread(r))
        );
    }
    let _ = writeln!(md, "## Runs\n");
    let _ = writeln!(
        md,
        "| run | particles | steps | wall time (s) | particle-steps/s | threads |\n|---|---|---|---|---|---|"
    );
    for r in runs {
        let Some(s) = &r.summary else {
            let _ = writeln!(md, "| runs/{} | diverged | - | - | - | - |", r.name);
            continue;
        };
        let _ = writeln!(
            md,
            "| runs/{} | {} | {} | {} | {} | {} |",
            r.name,
            s.fluid_particles,
            s.steps,
            num(s.wall_time_s, 3),
            num(s.particle_steps_per_s, 3),
            s.threads
        );
    }
    let _ = writeln!(
        md,
        "\nTotal wall time {} s ({} runs at a time). Each run folder holds `timeseries.csv` \
         (with `spread_m`, `spread_area_m`, `centre_height_m` at every output) and \
         `summary.json` (with `final_spread_m`).",
        num(wall_s, 3),
        opts.jobs
    );
    write_atomic(&dir.join("report.md"), md.as_bytes())
        .map_err(|e| format!("{}: {e}", dir.join("report.md").display()))
}

/// `spread.png`: the spread of every run against time (VGM solid, Bingham dashed, a colour per
/// mortar) and Table 1's measured spread of each mortar run, a dotted horizontal line of its
/// colour.
pub fn spread_plot(runs: &[FlowTableRun]) -> LinePlot {
    let mut p = LinePlot::new(
        "Spread against time (the mould is lifted, then the table dropped)",
        "time (s)",
        "spread (mm)",
    );
    let t_max = runs
        .iter()
        .filter_map(|r| r.series.last().map(|s| s[0]))
        .fold(0.0, f64::max);
    for r in runs {
        let (k, model) = parts(&r.name);
        let st = if model == "VGM" {
            Style::Line
        } else {
            Style::Dashed
        };
        let pts = r.series.iter().map(|s| (s[0], 1e3 * s[1])).collect();
        p.add(
            Series::new(&format!("No.{k} {model}"), pts, st)
                .with_color(PALETTE[k.saturating_sub(1) % 3]),
        );
    }
    let mut measured_shown = Vec::new();
    for r in runs {
        let (k, _) = parts(&r.name);
        if measured_shown.contains(&k) || t_max <= 0.0 {
            continue;
        }
        if let Some((mean, _, _)) = MEASURED_M.get(k.wrapping_sub(1)) {
            measured_shown.push(k);
            p.add(
                Series::new(
                    &format!("No.{k} measured (Table 1)"),
                    vec![(0.0, 1e3 * mean), (t_max, 1e3 * mean)],
                    Style::Dotted,
                )
                .with_color(PALETTE[(k - 1) % 3]),
            );
        }
    }
    p
}

/// The coarsest spacing at which the report's spreads are taken as results (m): the cases'
/// 5 mm. Above it the spreads change by more than 3 % with the spacing.
pub const RESOLVED_DX_M: f64 = 0.005;

/// The warning at the top of a report run at a spacing coarser than [`RESOLVED_DX_M`], with
/// the measured effect of the spacing (docs/validation.md, "The flow table of Table 1": from
/// 7.5 to 5 mm the spreads changed by up to 5.6 %, No.2 Bingham 177.2 to 167.2 mm, where the
/// two finest spacings differ by under 3 %); None at 5 mm and finer.
pub fn resolution_warning(dx_m: f64) -> Option<String> {
    (dx_m > RESOLVED_DX_M * (1.0 + 1e-9)).then(|| {
        format!(
            "> **Resolution of this report: particle spacing dx = {} mm, coarser than the \
             cases' 5 mm.** In the project's convergence runs (docs/validation.md, \"The flow \
             table of Table 1\") the spreads changed by up to 5.6 % from 7.5 to 5 mm (No.2 \
             Bingham 177.2 to 167.2 mm, No.2 VGM 207.2 to 217.2 mm), against under 3 % between \
             the two finest spacings run (3.75 and 2.5 mm for No.1 and No.2 VGM, 5 and 3.75 mm for \
             the others). At this spacing the spreads show that \
             the study runs; compare them with Table 1 only at 5 mm or finer (`rheosph \
             flowtable` without `--dx`, or `--dx 0.00375`).",
            num(1e3 * dx_m, 3)
        )
    })
}

/// `rheosph flowtable --bench`: one run (the first case of the options) into
/// `out_dir/bench/NAME/`, timed; the lines to print: particles, steps, simulated and wall
/// time, particle-steps per second, threads.
pub fn bench(opts: &FlowTableOptions) -> Result<Vec<String>, String> {
    let list = cases(opts)?;
    let Some((name, cf)) = list.first() else {
        return Err("no case to time".into());
    };
    let dir = opts.out_dir.join("bench").join(name);
    let t0 = std::time::Instant::now();
    let r = run_one(name, cf, &dir, opts.threads_per_job)?;
    let wall = t0.elapsed().as_secs_f64();
    let Some(s) = &r.summary else {
        return Err(format!("{name}: {}", run_ending(&r)));
    };
    Ok(vec![
        format!(
            "flowtable bench: {name}, dx {} m, {} fluid + {} wall particles, {} threads",
            num(cf.case.dx_m, 3),
            s.fluid_particles,
            s.wall_particles,
            s.threads
        ),
        format!(
            "{} steps to {} s simulated ({}); spread {} mm",
            s.steps,
            num(s.final_time_s, 4),
            run_ending(&r),
            num(1e3 * final_spread(&r), 3)
        ),
        format!(
            "time to solution {} s (time loop {} s), {} particle-steps/s (fluid particles x steps / time loop)",
            num(wall, 4),
            num(s.wall_time_s, 4),
            num(s.particle_steps_per_s, 4)
        ),
        format!("outputs: {}", dir.display()),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table 1's measured spread is a horizontal line in `spread.png`, one per mortar run, in
    /// the mortar's colour, across the runs' time.
    #[test]
    fn spread_plot_has_the_measured_spread_as_a_line() {
        let run = |name: &str| FlowTableRun {
            name: name.into(),
            summary: None,
            failure: None,
            dx_m: 0.01,
            last_time_s: 2.0,
            series: vec![[0.0, 0.1, 0.1, 0.06], [2.0, 0.15, 0.15, 0.04]],
            last: Snapshot::default(),
            table_z_m: 0.0,
            quarter: true,
        };
        let p = spread_plot(&[
            run("series2_vgm"),
            run("series2_bingham"),
            run("series3_vgm"),
        ]);
        assert_eq!(p.series.len(), 5);
        let lines: Vec<_> = p
            .series
            .iter()
            .filter(|s| s.style == Style::Dotted)
            .map(|s| (&s.label, &s.points))
            .collect();
        assert_eq!(lines.len(), 2, "one line per mortar: {lines:?}");
        assert_eq!(lines[0].0, "No.2 measured (Table 1)");
        assert_eq!(lines[0].1, &vec![(0.0, 205.0), (2.0, 205.0)]);
        assert_eq!(lines[1].1[0].1, 208.0);
    }

    /// Coarser than the cases' 5 mm the report warns, with the measured change (5.6 % from
    /// 7.5 to 5 mm); at 5 mm and finer it does not.
    #[test]
    fn coarse_reports_warn_with_the_measured_change() {
        let w = resolution_warning(0.0075).expect("a warning at 7.5 mm");
        assert!(w.contains("dx = 7.5 mm") && w.contains("5.6 %"), "{w}");
        assert!(resolution_warning(0.005).is_none());
        assert!(resolution_warning(0.00375).is_none());
    }
}
