//! `rheosph lflow --out DIR`: the paper's L-flow study end to end (Cao & Li 2017, Sections 3-4).
//! Runs the nine cases of `cases/lflow/` (series 1-3 x VGM, Bingham, VGM without slip
//! resistance; embedded in the binary), several at a time, each into `DIR/runs/NAME/`, and writes
//! `DIR/report.md` with the table of final flow distances and stop times, the check of the
//! paper's findings, and the PNG plots (Figs. 7-12 of the paper).

use crate::case_file::CaseFile;
use crate::plot::{FieldPlot, LinePlot, Series, Style};
use crate::runs::run_case_file;
use rheosph_engine::io::atomic::write_atomic;
use rheosph_engine::run::{Control, OnOutput, RunOptions, RunSummary, Snapshot};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The nine cases: (name, TOML text).
pub const CASES: [(&str, &str); 9] = [
    (
        "series1_vgm",
        include_str!("../../../../cases/lflow/series1_vgm.toml"),
    ),
    (
        "series2_vgm",
        include_str!("../../../../cases/lflow/series2_vgm.toml"),
    ),
    (
        "series3_vgm",
        include_str!("../../../../cases/lflow/series3_vgm.toml"),
    ),
    (
        "series1_bingham",
        include_str!("../../../../cases/lflow/series1_bingham.toml"),
    ),
    (
        "series2_bingham",
        include_str!("../../../../cases/lflow/series2_bingham.toml"),
    ),
    (
        "series3_bingham",
        include_str!("../../../../cases/lflow/series3_bingham.toml"),
    ),
    (
        "series1_vgm_noslip",
        include_str!("../../../../cases/lflow/series1_vgm_noslip.toml"),
    ),
    (
        "series2_vgm_noslip",
        include_str!("../../../../cases/lflow/series2_vgm_noslip.toml"),
    ),
    (
        "series3_vgm_noslip",
        include_str!("../../../../cases/lflow/series3_vgm_noslip.toml"),
    ),
];

/// Times of the Figs. 10-11 snapshots (s); the final state is added.
pub const SNAPSHOT_TIMES_S: [f64; 2] = [1.0, 3.0];

/// How to run the study.
#[derive(Clone, Debug)]
pub struct LflowOptions {
    /// Report folder.
    pub out_dir: PathBuf,
    /// Overrides dx (m) of every case (None: the paper's 3.2 mm).
    pub dx_m: Option<f64>,
    /// Overrides the end time (s).
    pub end_time_s: Option<f64>,
    /// Runs at a time.
    pub jobs: usize,
    /// Threads per run.
    pub threads_per_job: usize,
    /// Only these cases (names); empty: all nine.
    pub only: Vec<String>,
}

/// One finished run.
#[derive(Clone, Debug)]
pub struct LflowRun {
    /// Case name.
    pub name: String,
    /// Its summary.
    pub summary: RunSummary,
    /// (t, flow distance, flow velocity, mean tau_f*, mean eta_t).
    pub series: Vec<[f64; 5]>,
    /// Snapshots at [`SNAPSHOT_TIMES_S`] and the final state.
    pub snapshots: Vec<Snapshot>,
}

/// The cases with the options applied.
pub fn cases(opts: &LflowOptions) -> Result<Vec<(String, CaseFile)>, String> {
    let mut out = Vec::new();
    for (name, text) in CASES {
        if !opts.only.is_empty() && !opts.only.iter().any(|o| o == name) {
            continue;
        }
        let mut cf = CaseFile::from_toml(text, Path::new(&format!("cases/lflow/{name}.toml")))
            .map_err(|e| e.to_string())?;
        let case = &mut cf.case;
        case.name = Some(name.to_string());
        if let Some(dx) = opts.dx_m {
            case.dx_m = dx;
        }
        if let Some(t) = opts.end_time_s {
            case.end_time_s = t;
            case.output_interval_s = case.output_interval_s.min(t);
        }
        case.output.vtk = true;
        out.push((name.to_string(), cf));
    }
    Ok(out)
}

/// Runs the cases (several at a time) and writes the report.
pub fn run_lflow(opts: &LflowOptions) -> Result<Vec<LflowRun>, String> {
    let list = cases(opts)?;
    std::fs::create_dir_all(opts.out_dir.join("runs"))
        .map_err(|e| format!("{}: {e}", opts.out_dir.display()))?;
    let t0 = std::time::Instant::now();
    let done = Mutex::new(0usize);
    let n = list.len();
    // A plain job queue over OS threads: each run has its own rayon pool of
    // `threads_per_job` threads, so at most `jobs` runs progress at a time (a rayon pool here
    // would let a waiting worker start further runs).
    let next = Mutex::new(0usize);
    let slots: Vec<Mutex<Option<Result<LflowRun, String>>>> =
        (0..n).map(|_| Mutex::new(None)).collect();
    let run_one = |name: &String, case: &CaseFile| -> Result<LflowRun, String> {
        let dir = opts.out_dir.join("runs").join(name);
        let _ = std::fs::remove_dir_all(&dir);
        let ro = RunOptions {
            out_dir: dir,
            threads: Some(opts.threads_per_job.max(1)),
            end_time_s: None,
            overwrite: true,
            checkpoint_every_s: None,
        };
        let mut series = Vec::new();
        let mut snaps: Vec<Snapshot> = Vec::new();
        let mut last: Option<Snapshot> = None;
        let mut next_snap = 0usize;
        let started = std::time::Instant::now();
        let summary = run_case_file(
            case,
            Path::new(&format!("cases/lflow/{name}.toml")),
            &ro,
            &mut OnOutput(|o: &rheosph_engine::run::Observation<'_>| {
                let r = o.row;
                series.push([
                    r.time_s,
                    r.flow_distance_m,
                    r.flow_velocity_m_s,
                    r.mean_tau_f_star_pa,
                    r.mean_eta_t_pa_s,
                ]);
                if next_snap < SNAPSHOT_TIMES_S.len()
                    && r.time_s >= SNAPSHOT_TIMES_S[next_snap] - 1e-9
                {
                    snaps.push(o.snapshot());
                    next_snap += 1;
                }
                last = Some(o.snapshot());
                Control::Continue
            }),
        )
        .map_err(|e| format!("{name}: {e}"))?;
        snaps.extend(last);
        let mut d = done.lock().map_err(|e| e.to_string())?;
        *d += 1;
        eprintln!(
            "lflow: {name} done ({}/{n}) in {:.1} s: flow distance {:.3} m, stop {}",
            *d,
            started.elapsed().as_secs_f64(),
            summary.final_flow_distance_m,
            match (summary.flow_stop_time_s, summary.flowed) {
                (Some(t), _) => format!("at {t:.2} s"),
                (None, true) => "not reached".to_string(),
                (None, false) =>
                    "not reached (it never flowed faster than the stop speed)".to_string(),
            }
        );
        Ok(LflowRun {
            name: name.clone(),
            summary,
            series,
            snapshots: snaps,
        })
    };
    std::thread::scope(|sc| {
        for _ in 0..opts.jobs.max(1).min(n.max(1)) {
            sc.spawn(|| loop {
                let k = {
                    let Ok(mut g) = next.lock() else { return };
                    let k = *g;
                    *g += 1;
                    k
                };
                if k >= n {
                    return;
                }
                let (name, case) = &list[k];
                let r = run_one(name, case);
                if let Ok(mut slot) = slots[k].lock() {
                    *slot = Some(r);
                }
            });
        }
    });
    let results: Vec<Result<LflowRun, String>> = slots
        .into_iter()
        .map(|m| {
            m.into_inner()
                .ok()
                .flatten()
                .unwrap_or_else(|| Err("a run did not finish".into()))
        })
        .collect();
    let mut runs = Vec::new();
    for r in results {
        runs.push(r?);
    }
    write_report(opts, &runs, t0.elapsed().as_secs_f64())?;
    Ok(runs)
}

/// The run's front is within 2 dx of the channel's end wall.
fn reached_end(r: &LflowRun) -> bool {
    let c = &r.summary.case;
    let dx = c.get("dx_m").and_then(|v| v.as_f64());
    let length = c
        .get("lflow")
        .and_then(|l| l.get("channel_length_m"))
        .and_then(|v| v.as_f64());
    match (dx, length) {
        (Some(dx), Some(l)) => r.summary.final_flow_distance_m >= l - 2.0 * dx,
        _ => false,
    }
}

fn get<'a>(runs: &'a [LflowRun], name: &str) -> Option<&'a LflowRun> {
    runs.iter().find(|r| r.name == name)
}

fn dist(runs: &[LflowRun], name: &str) -> f64 {
    get(runs, name).map_or(f64::NAN, |r| r.summary.final_flow_distance_m)
}

/// All the named runs exist and none was stopped by the end wall: a run that reached it has
/// the channel's length as its distance, not the mortar's, so a distance finding that
/// involves it is not decidable.
fn free(runs: &[LflowRun], names: &[&str]) -> bool {
    names
        .iter()
        .all(|n| get(runs, n).is_some_and(|r| !reached_end(r)))
}

fn vmax(runs: &[LflowRun], name: &str) -> f64 {
    get(runs, name).map_or(f64::NAN, |r| {
        r.series.iter().map(|s| s[2]).fold(0.0, f64::max)
    })
}

/// Relative change of a series column between its first and last finite values.
fn rel_change(r: &LflowRun, col: usize) -> f64 {
    let v: Vec<f64> = r
        .series
        .iter()
        .map(|s| s[col])
        .filter(|x| x.is_finite())
        .collect();
    match (v.first(), v.last()) {
        (Some(a), Some(b)) if *a != 0.0 => (b - a) / a,
        _ => f64::NAN,
    }
}

/// One finding of the paper: text, what was measured, reproduced or not (None: no data).
pub type Finding = (String, String, Option<bool>);

/// The paper's findings checked against the runs (Section 4.2).
pub fn findings(runs: &[LflowRun]) -> Vec<Finding> {
    let mut f: Vec<Finding> = Vec::new();
    let yes = |b: bool| Some(b);
    let (d1, d2, d3) = (
        dist(runs, "series1_vgm"),
        dist(runs, "series2_vgm"),
        dist(runs, "series3_vgm"),
    );
    let ok = d1.is_finite() && d2.is_finite() && d3.is_finite();
    let decidable = free(runs, &["series1_vgm", "series2_vgm", "series3_vgm"]);
    f.push((
        "Final distance No.1 < No.2 ~ No.3 (VGM; ~ = within 15 %)".into(),
        format!("{d1:.3} / {d2:.3} / {d3:.3} m"),
        if ok && decidable {
            yes(d1 < d2 && ((d2 - d3) / d3).abs() < 0.15)
        } else {
            None
        },
    ));
    let (v1, v2, v3) = (
        vmax(runs, "series1_vgm"),
        vmax(runs, "series2_vgm"),
        vmax(runs, "series3_vgm"),
    );
    f.push((
        "No.3 flows fastest (peak flow velocity, VGM)".into(),
        format!("{v1:.3} / {v2:.3} / {v3:.3} m/s"),
        if ok { yes(v3 > v1 && v3 > v2) } else { None },
    ));
    for (k, rel) in [
        (1, "larger than"),
        (2, "larger than"),
        (3, "about equal to"),
    ] {
        let (dv, db) = (
            dist(runs, &format!("series{k}_vgm")),
            dist(runs, &format!("series{k}_bingham")),
        );
        let pass = if k == 3 {
            ((dv - db) / dv).abs() < 0.1
        } else {
            dv > db
        };
        f.push((
            format!("No.{k}: VGM final distance {rel} Bingham"),
            format!("VGM {dv:.3} m, Bingham {db:.3} m"),
            if free(
                runs,
                &[&format!("series{k}_vgm"), &format!("series{k}_bingham")],
            ) {
                yes(pass)
            } else {
                None
            },
        ));
    }
    for k in 1..=3 {
        let (dv, dn) = (
            dist(runs, &format!("series{k}_vgm")),
            dist(runs, &format!("series{k}_vgm_noslip")),
        );
        let change = (dn - dv) / dv;
        let matters = change.abs() > 0.05;
        f.push((
            format!(
                "No.{k}: ignoring slip resistance {} (|change| {} 5 %)",
                if k == 3 { "does not matter" } else { "matters" },
                if k == 3 { "<" } else { ">" }
            ),
            format!(
                "with slip {dv:.3} m, without {dn:.3} m ({:+.1} %)",
                100.0 * change
            ),
            if free(
                runs,
                &[&format!("series{k}_vgm"), &format!("series{k}_vgm_noslip")],
            ) {
                yes(if k == 3 { !matters } else { matters })
            } else {
                None
            },
        ));
    }
    // tau_f* larger lower down: at the first snapshot, failed particles in the lower half of
    // the mortar against the upper half.
    for k in 1..=3 {
        let name = format!("series{k}_vgm");
        let r = get(runs, &name);
        let (lo, hi) = r
            .and_then(|r| r.snapshots.first())
            .map_or((f64::NAN, f64::NAN), |s| {
                let ys: Vec<f64> = s.x.iter().map(|x| x[1]).collect();
                let ymax = ys.iter().copied().fold(0.0, f64::max);
                let mean = |sel: &dyn Fn(f64) -> bool| {
                    let (a, n) = (0..ys.len())
                        .filter(|&i| sel(ys[i]))
                        .fold((0.0, 0usize), |(a, n), i| (a + s.tau_f_star_pa[i], n + 1));
                    a / n.max(1) as f64
                };
                (mean(&|y| y < 0.5 * ymax), mean(&|y| y >= 0.5 * ymax))
            });
        f.push((
            format!("No.{k}: tau_f* larger lower down (first snapshot, lower vs upper half)"),
            format!("{lo:.0} Pa vs {hi:.0} Pa"),
            if lo.is_finite() && hi.is_finite() {
                yes(lo > hi)
            } else {
                None
            },
        ));
        let fall = r.map_or(f64::NAN, |r| rel_change(r, 3));
        f.push((
            format!("No.{k}: mean tau_f* falls with time"),
            format!("{:+.1} % first to last output", 100.0 * fall),
            if fall.is_finite() {
                yes(fall < 0.0)
            } else {
                None
            },
        ));
        let et = r.map_or(f64::NAN, |r| rel_change(r, 4));
        let want_fall = k == 1;
        f.push((
            format!(
                "No.{k}: mean eta_t {}",
                if want_fall {
                    "falls"
                } else {
                    "nearly constant (within 5 %)"
                }
            ),
            format!("{:+.1} % first to last output", 100.0 * et),
            if et.is_finite() {
                yes(if want_fall {
                    et < -0.05
                } else {
                    et.abs() < 0.05
                })
            } else {
                None
            },
        ));
    }
    f
}

fn line_plot(
    runs: &[LflowRun],
    title: &str,
    y_label: &str,
    col: usize,
    filter: &dyn Fn(&str) -> bool,
) -> LinePlot {
    let mut p = LinePlot::new(title, "time (s)", y_label);
    for r in runs.iter().filter(|r| filter(&r.name)) {
        let style = if r.name.contains("noslip") {
            Style::Dashed
        } else if r.name.contains("bingham") {
            Style::LineMarkers
        } else {
            Style::Line
        };
        p.add(Series::new(
            &r.name,
            r.series.iter().map(|s| (s[0], s[col])).collect(),
            style,
        ));
    }
    p
}

fn write_report(opts: &LflowOptions, runs: &[LflowRun], wall_s: f64) -> Result<(), String> {
    let dir = &opts.out_dir;
    let mut pngs: Vec<(String, String)> = Vec::new();
    let mut save_line = |p: &LinePlot, file: &str, caption: &str| -> Result<(), String> {
        p.save_png(&dir.join(file), 1000, 650).map_err(|e| e.0)?;
        pngs.push((file.into(), caption.into()));
        Ok(())
    };
    let all = |_: &str| true;
    save_line(
        &line_plot(
            runs,
            "Flow distance (cf. Fig. 8)",
            "flow distance (m)",
            1,
            &all,
        ),
        "fig8_flow_distance.png",
        "Flow distance from the gate against time, all runs (Fig. 8).",
    )?;
    save_line(
        &line_plot(
            runs,
            "Flow velocity (cf. Fig. 9)",
            "flow velocity (m/s)",
            2,
            &all,
        ),
        "fig9_flow_velocity.png",
        "Flow velocity (rate of change of the flow distance) against time (Fig. 9).",
    )?;
    let vgm = |n: &str| n.contains("vgm");
    save_line(
        &line_plot(runs, "Mean tau_f* of failed, moving particles (cf. Fig. 12)", "tau_f* (Pa)", 3, &vgm),
        "fig12_tau_f_star.png",
        "Mean yield stress tau_f* over the failed particles moving faster than 0.015 m/s (Fig. 12).",
    )?;
    save_line(
        &line_plot(
            runs,
            "Mean eta_t of failed, moving particles (cf. Fig. 12)",
            "eta_t (Pa s)",
            4,
            &vgm,
        ),
        "fig12_eta_t.png",
        "Mean plastic viscosity eta_t over the same particles (Fig. 12).",
    )?;
    // Fig. 7: final shapes, one plot per series, the three runs as markers.
    for k in 1..=3 {
        let mut p = LinePlot::new(
            &format!("Final shape, series No.{k} (cf. Fig. 7)"),
            "x (m)",
            "y (m)",
        );
        for r in runs
            .iter()
            .filter(|r| r.name.starts_with(&format!("series{k}_")))
        {
            if let Some(s) = r.snapshots.last() {
                p.add(Series::new(
                    &r.name,
                    s.x.iter().map(|x| (x[0], x[1])).collect(),
                    Style::Markers,
                ));
            }
        }
        save_line(
            &p,
            &format!("fig7_final_shape_series{k}.png"),
            &format!("Final particle positions of series No.{k} (Fig. 7)."),
        )?;
    }
    // Figs. 10-11: snapshots coloured by tau_f* and eta_t (VGM runs with slip).
    for k in 1..=3 {
        let Some(r) = get(runs, &format!("series{k}_vgm")) else {
            continue;
        };
        for s in &r.snapshots {
            for (field, label, vals, fig) in [
                ("tau_f_star", "tau_f* (Pa)", &s.tau_f_star_pa, 10),
                ("eta_t", "eta_t (Pa s)", &s.eta_t_pa_s, 11),
            ] {
                let fp = FieldPlot {
                    title: format!(
                        "Series No.{k}, VGM: {field} at t = {:.2} s (cf. Fig. {fig})",
                        s.time_s
                    ),
                    points: s.x.iter().map(|x| (x[0], x[1])).collect(),
                    values: vals.clone(),
                    value_label: label.into(),
                    range: None,
                    ..FieldPlot::new("", "")
                };
                let file = format!("fig{fig}_series{k}_{field}_t{:.2}.png", s.time_s);
                fp.save_png(&dir.join(&file), 1000).map_err(|e| e.0)?;
                pngs.push((
                    file,
                    format!(
                        "{field} of series No.{k} (VGM) at t = {:.2} s (Fig. {fig}).",
                        s.time_s
                    ),
                ));
            }
        }
    }
    let mut md = String::from("# L-flow test: rheosph against Cao & Li (2017)\n\n");
    let _ =
        writeln!(
        md,
        "Geometry: the `[lflow]` defaults (validation.md section 1 assumptions: 100 mm x 250 mm \
         fill, 100 mm deep, 0.9 m channel), gate at 0.1 m/s for 0.25 m. Flow stop: flow velocity \
         below 0.015 m/s. dx = {} m. Whole report: {wall_s:.1} s wall time with {} runs at a time, \
         {} thread(s) each.\n",
        opts.dx_m.map_or("0.0032 (the paper's resolution)".to_string(), |d| d.to_string()),
        opts.jobs,
        opts.threads_per_job
    );
    md.push_str("| run | particles | final flow distance (m) | at the channel end | flow stop (s) | end time (s) | steps | wall time (s) |\n|---|---|---|---|---|---|---|---|\n");
    let mut any_end = false;
    for r in runs {
        let s = &r.summary;
        let end = reached_end(r);
        any_end |= end;
        let _ = writeln!(
            md,
            "| {} | {} | {:.3} | {} | {} | {:.2} | {} | {:.1} |",
            r.name,
            s.fluid_particles,
            s.final_flow_distance_m,
            if end { "**yes**" } else { "no" },
            match (s.flow_stop_time_s, s.flowed) {
                (Some(t), _) => format!("{t:.2}"),
                (None, true) => "not reached".into(),
                (None, false) => "never flowed".into(),
            },
            s.final_time_s,
            s.steps,
            s.wall_time_s
        );
    }
    if any_end {
        md.push_str(
            "\nRuns marked at the channel end reached the end wall: their final distance is the \
             box's, not the mortar's, and findings that compare them say little.\n",
        );
    }
    md.push_str(
        "\n## The paper's findings\n\n| finding | measured | reproduced |\n|---|---|---|\n",
    );
    for (what, measured, ok) in findings(runs) {
        let _ = writeln!(
            md,
            "| {what} | {measured} | {} |",
            match ok {
                Some(true) => "yes",
                Some(false) => "**no**",
                None => "not decidable (a run missing or stopped by the end wall, or no failed particle moving faster than the stop speed)",
            }
        );
    }
    md.push_str(
        "\nWhy findings marked no are not reproduced, as far as it is known (rheosph's \
         docs/validation.md, \"Why the L-flow mortar creeps\" and the sections after it): with \
         a viscous operator that is right at a free surface, series 1 hardly reaches its yield \
         stress and creeps out on the pre-failure viscosity of Eq. 19; series 2 and 3 fail and \
         then creep as viscous sheets, faster than the stop speed, so they do not stop on the \
         level channel; the slip yield stresses of Table 2 (0.2-2 Pa) are too small to matter. \
         A flow stop here is the paper's criterion (flow velocity below the stop speed once the \
         gate has stopped), not proof of arrest.\n",
    );
    md.push_str("\n## Plots\n\n");
    for (file, caption) in &pngs {
        let _ = writeln!(md, "{caption}\n\n![{file}]({file})\n");
    }
    write_atomic(&dir.join("report.md"), md.as_bytes()).map_err(|e| e.to_string())?;
    Ok(())
}
