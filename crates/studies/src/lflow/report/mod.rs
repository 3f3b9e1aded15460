//! `rheosph lflow --out DIR`: the paper's L-flow study end to end (Cao & Li 2017, Sections 3-4).
//! Runs the nine cases of `cases/lflow/` (series 1-3 x VGM, Bingham, VGM without slip
//! resistance; embedded in the binary), several at a time, each into `DIR/runs/NAME/`, and writes
//! `DIR/report.md` for readers who know concrete, not the code: what the test and the mortars
//! are (Tables 1-2), how the flow is simulated, the geometry and its assumptions, the resolution
//! and its known effect, the table of final flow distances and stop times, the paper's findings
//! quoted beside the check of each ([`findings`]), and the PNG plots of Figs. 7-12
//! ([`figures`]; the text in [`text`]).

use crate::case_file::CaseFile;
use crate::lflow::geometry::LflowConfig;
use crate::runs::{case_of, run_case_file};
use crate::study::queue::run_jobs;
use rheosph_engine::io::atomic::write_atomic;
use rheosph_engine::model::rheology::Preset;
use rheosph_engine::run::{Control, OnOutput, RunOptions, RunSummary, Snapshot};
use std::path::{Path, PathBuf};

mod figures;
mod text;

/// The presets of series No.1-3 (Tables 1-2).
pub const PRESETS: [Preset; 3] = [Preset::Series1, Preset::Series2, Preset::Series3];

/// The nine cases: (name, TOML text).
pub const CASES: [(&str, &str); 9] = [
    (
        "series1_vgm",
        include_str!("../../../../../cases/lflow/series1_vgm.toml"),
    ),
    (
        "series2_vgm",
        include_str!("../../../../../cases/lflow/series2_vgm.toml"),
    ),
    (
        "series3_vgm",
        include_str!("../../../../../cases/lflow/series3_vgm.toml"),
    ),
    (
        "series1_bingham",
        include_str!("../../../../../cases/lflow/series1_bingham.toml"),
    ),
    (
        "series2_bingham",
        include_str!("../../../../../cases/lflow/series2_bingham.toml"),
    ),
    (
        "series3_bingham",
        include_str!("../../../../../cases/lflow/series3_bingham.toml"),
    ),
    (
        "series1_vgm_noslip",
        include_str!("../../../../../cases/lflow/series1_vgm_noslip.toml"),
    ),
    (
        "series2_vgm_noslip",
        include_str!("../../../../../cases/lflow/series2_vgm_noslip.toml"),
    ),
    (
        "series3_vgm_noslip",
        include_str!("../../../../../cases/lflow/series3_vgm_noslip.toml"),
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

/// Runs the cases (several at a time, on the study job queue) and writes the report.
pub fn run_lflow(opts: &LflowOptions) -> Result<Vec<LflowRun>, String> {
    let list = cases(opts)?;
    std::fs::create_dir_all(opts.out_dir.join("runs"))
        .map_err(|e| format!("{}: {e}", opts.out_dir.display()))?;
    let t0 = std::time::Instant::now();
    let results = run_jobs(
        &list,
        opts.jobs,
        |_, (name, case)| {
            let started = std::time::Instant::now();
            run_one(opts, name, case).map(|r| (r, started.elapsed()))
        },
        |done, n, _, r| {
            let Ok((run, took)) = r else { return };
            let summary = &run.summary;
            eprintln!(
                "lflow: {} done ({done}/{n}) in {:.1} s: flow distance {:.3} m, stop {}",
                run.name,
                took.as_secs_f64(),
                summary.final_flow_distance_m,
                match (summary.flow_stop_time_s, summary.flowed) {
                    (Some(t), _) => format!("at {t:.2} s"),
                    (None, true) => "not reached".to_string(),
                    (None, false) =>
                        "not reached (it never flowed faster than the stop speed)".to_string(),
                }
            );
        },
    );
    let mut runs = Vec::new();
    for r in results {
        runs.push(r?.0);
    }
    write_report(opts, &runs, t0.elapsed().as_secs_f64())?;
    Ok(runs)
}

/// Runs one case into `DIR/runs/NAME/`, recording its series and snapshots.
fn run_one(opts: &LflowOptions, name: &str, case: &CaseFile) -> Result<LflowRun, String> {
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
            if next_snap < SNAPSHOT_TIMES_S.len() && r.time_s >= SNAPSHOT_TIMES_S[next_snap] - 1e-9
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
    Ok(LflowRun {
        name: name.to_string(),
        summary,
        series,
        snapshots: snaps,
    })
}

/// The `[lflow]` keys and dx (m) a run ran with (its summary's case, read back typed).
fn geometry_of(r: &LflowRun) -> Option<(LflowConfig, f64)> {
    let cf = case_of(&r.summary)?;
    let l = cf.studies.get::<LflowConfig>()?.clone();
    Some((l, cf.case.dx_m))
}

/// The run's front is within 2 dx of the channel's end wall.
fn reached_end(r: &LflowRun) -> bool {
    geometry_of(r)
        .is_some_and(|(l, dx)| r.summary.final_flow_distance_m >= l.channel_length_m - 2.0 * dx)
}

fn get<'a>(runs: &'a [LflowRun], name: &str) -> Option<&'a LflowRun> {
    runs.iter().find(|r| r.name == name)
}

fn dist(runs: &[LflowRun], name: &str) -> f64 {
    get(runs, name).map_or(f64::NAN, |r| r.summary.final_flow_distance_m)
}

/// Whether a distance finding over the named runs can be decided: all of them exist and none
/// was stopped by the end wall (a run that reached it has the channel's length as its
/// distance, not the mortar's). Err: why not.
fn decidable(runs: &[LflowRun], names: &[&str]) -> Result<(), String> {
    for n in names {
        match get(runs, n) {
            None => return Err(format!("{n} was not run")),
            Some(r) if reached_end(r) => {
                return Err(format!(
                    "{n} reached the end wall: its distance is the channel's"
                ))
            }
            Some(_) => {}
        }
    }
    Ok(())
}

/// Peak flow velocity of a run (m/s).
pub(crate) fn vmax(runs: &[LflowRun], name: &str) -> f64 {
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

/// The verdict on one finding.
#[derive(Clone, Debug, PartialEq)]
pub enum Verdict {
    /// Reproduced.
    Yes,
    /// Not reproduced.
    No,
    /// Cannot be decided from these runs, and why.
    Undecidable(String),
}

/// One finding of the paper checked against the runs.
#[derive(Clone, Debug)]
pub struct Finding {
    /// Short name, e.g. "No.1: VGM farther than Bingham".
    pub name: String,
    /// What the paper says, quoted with its section.
    pub paper: &'static str,
    /// How it is checked here.
    pub check: String,
    /// What was measured.
    pub measured: String,
    /// Reproduced or not.
    pub verdict: Verdict,
}

fn verdict(d: Result<bool, String>) -> Verdict {
    match d {
        Ok(true) => Verdict::Yes,
        Ok(false) => Verdict::No,
        Err(why) => Verdict::Undecidable(why),
    }
}

/// Why the Fig. 12 means of a run are empty.
const NO_MEANS: &str = "no failed particle moved faster than 0.015 m/s at any output, so the \
                        Fig. 12 means are empty";

/// The paper's statements (Sections 4.1, 4.2 and 5; the bracketed readings correct its typos).
pub mod paper {
    /// Final distances.
    pub const ORDER: &str = "\"The final flow distance of series No. 1 mortar was shortest\"; \
        \"the final flow distances of series No. 2 and No. 3 were near (about 6 cm [read: 60 cm])\" \
        (4.1, experiment); \"Like the experimental results, the final flow distances increase \
        with the decrease [read: increase] of W/C\" (4.2)";
    /// Flow speed.
    pub const FASTEST: &str = "\"The flow speed of No. 3 was the fastest\" (4.1); \"the maximum \
        flow velocity increases with the increase of W/C\" (4.2, Fig. 9)";
    /// VGM against Bingham, No.1 and No.2.
    pub const VGM_FARTHER: &str = "\"In case of series No. 1 and No. 2, the final flow distance \
        of VGM model is slightly larger than that of Bingham model\" (4.2, Fig. 7)";
    /// VGM against Bingham, No.3.
    pub const VGM_CLOSE: &str = "\"in case of series No. 3, the numerical results using either \
        of the VGM and Bingham models are very close to the experimental results\" (4.2); \
        \"Using the VGM model and the Bingham model got close numerical results\" (5)";
    /// Slip resistance, No.1 and No.2.
    pub const SLIP_MATTERS: &str = "\"for series No. 1 and No. 2, the numerical results were not \
        well consistent with the experimental results when the slippage resistance was not \
        taken into account\" (4.2, Fig. 8)";
    /// Slip resistance, No.3.
    pub const SLIP_NOT: &str = "\"The numerical results of series No. 3, using the VGM model but \
        ignoring the slippage resistance, were close to experimental results\" (4.2, Fig. 8)";
    /// tau_f* with depth.
    pub const LOWER: &str = "\"For the same sample and flow moment, the τf* at lower location is \
        larger. This is because the σn is larger at the lower location\" (4.2, Fig. 10)";
    /// tau_f* with time.
    pub const TAU_FALLS: &str = "\"The average τf* decreases with the flow time and finally \
        approaches to a certain value\" (4.2, Fig. 12)";
    /// eta_t of No.1.
    pub const ETA_FALLS: &str = "\"The average ηt of series No.1 decreases with the flow time\" \
        (4.2, Fig. 12)";
    /// eta_t of No.2 and No.3.
    pub const ETA_FLAT: &str = "\"the average ηt of any of series No.2 and No.3 nearly don't \
        change\" (4.2, Fig. 12)";
}

/// The paper's findings checked against the runs (Section 4.2): 17 of them.
pub fn findings(runs: &[LflowRun]) -> Vec<Finding> {
    let mut f: Vec<Finding> = Vec::new();
    let vgm = ["series1_vgm", "series2_vgm", "series3_vgm"];
    let (d1, d2, d3) = (dist(runs, vgm[0]), dist(runs, vgm[1]), dist(runs, vgm[2]));
    f.push(Finding {
        name: "Final distance No.1 < No.2 ≈ No.3 (VGM)".into(),
        paper: paper::ORDER,
        check: "No.1 shorter than No.2, No.2 within 15 % of No.3".into(),
        measured: format!("{d1:.3} / {d2:.3} / {d3:.3} m"),
        verdict: verdict(decidable(runs, &vgm).map(|()| d1 < d2 && ((d2 - d3) / d3).abs() < 0.15)),
    });
    let (v1, v2, v3) = (vmax(runs, vgm[0]), vmax(runs, vgm[1]), vmax(runs, vgm[2]));
    let all_vgm = vgm
        .iter()
        .try_for_each(|n| get(runs, n).map(|_| ()).ok_or(format!("{n} was not run")));
    f.push(Finding {
        name: "No.3 flows fastest (VGM)".into(),
        paper: paper::FASTEST,
        check: "peak flow velocity of No.3 above those of No.1 and No.2".into(),
        measured: format!("{v1:.3} / {v2:.3} / {v3:.3} m/s"),
        verdict: verdict(all_vgm.map(|()| v3 > v1 && v3 > v2)),
    });
    for k in 1..=3 {
        let (nv, nb) = (format!("series{k}_vgm"), format!("series{k}_bingham"));
        let (dv, db) = (dist(runs, &nv), dist(runs, &nb));
        let close = k == 3;
        f.push(Finding {
            name: format!(
                "No.{k}: VGM final distance {} Bingham",
                if close {
                    "about equal to"
                } else {
                    "larger than"
                }
            ),
            paper: if close {
                paper::VGM_CLOSE
            } else {
                paper::VGM_FARTHER
            },
            check: if close {
                "the two within 10 % of the VGM distance".into()
            } else {
                "VGM distance larger".into()
            },
            measured: format!("VGM {dv:.3} m, Bingham {db:.3} m"),
            verdict: verdict(decidable(runs, &[&nv, &nb]).map(|()| {
                if close {
                    ((dv - db) / dv).abs() < 0.1
                } else {
                    dv > db
                }
            })),
        });
    }
    for k in 1..=3 {
        let (nv, nn) = (format!("series{k}_vgm"), format!("series{k}_vgm_noslip"));
        let (dv, dn) = (dist(runs, &nv), dist(runs, &nn));
        let change = (dn - dv) / dv;
        let matters = change.abs() > 0.05;
        let not = k == 3;
        f.push(Finding {
            name: format!(
                "No.{k}: ignoring the slip resistance {}",
                if not { "does not matter" } else { "matters" }
            ),
            paper: if not {
                paper::SLIP_NOT
            } else {
                paper::SLIP_MATTERS
            },
            check: format!(
                "final distance without slip resistance (frictionless walls) {} 5 % from the one with it",
                if not { "within" } else { "more than" }
            ),
            measured: if change.is_finite() {
                format!("with {dv:.3} m, without {dn:.3} m ({:+.1} %)", 100.0 * change)
            } else {
                format!("with {dv:.3} m, without {dn:.3} m")
            },
            verdict: verdict(decidable(runs, &[&nv, &nn]).and_then(|()| {
                if dv > 0.0 {
                    Ok(if not { !matters } else { matters })
                } else {
                    Err(format!(
                        "{nv} did not pass the gate (0 m), so a relative change is undefined"
                    ))
                }
            })),
        });
    }
    // tau_f* larger lower down: at the first snapshot, the lower half of the mortar against
    // the upper half.
    for k in 1..=3 {
        let name = format!("series{k}_vgm");
        let r = get(runs, &name);
        let first = r.and_then(|r| r.snapshots.first());
        let (lo, hi) = first.map_or((f64::NAN, f64::NAN), |s| {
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
        let at = first.map_or(String::new(), |s| format!(" at {:.2} s", s.time_s));
        f.push(Finding {
            name: format!("No.{k}: τf* larger lower down"),
            paper: paper::LOWER,
            check: format!(
                "mean τf* (the failure limit τf where not yet failed) of the lower half of the \
                 mortar above that of the upper half, first snapshot{at}"
            ),
            measured: format!("{lo:.0} Pa vs {hi:.0} Pa"),
            verdict: verdict(if lo.is_finite() && hi.is_finite() {
                Ok(lo > hi)
            } else {
                Err(format!("{name} was not run"))
            }),
        });
        let means = |col: usize| -> Result<f64, String> {
            let r = r.ok_or(format!("{name} was not run"))?;
            let c = rel_change(r, col);
            if c.is_finite() {
                Ok(c)
            } else {
                Err(NO_MEANS.to_string())
            }
        };
        let fall = means(3);
        f.push(Finding {
            name: format!("No.{k}: mean τf* falls with time"),
            paper: paper::TAU_FALLS,
            check: "mean τf* of the failed particles moving faster than 0.015 m/s lower at the \
                    last output than at the first"
                .into(),
            measured: fall.as_ref().map_or("-".into(), |c| {
                format!("{:+.1} % first to last output", 100.0 * c)
            }),
            verdict: verdict(fall.map(|c| c < 0.0)),
        });
        let et = means(4);
        let theta_f = PRESETS[k - 1].data().theta_f_rad;
        let reach = 100.0 * (1.0 - theta_f.cos());
        let falls = k == 1;
        f.push(Finding {
            name: format!(
                "No.{k}: mean ηt {}",
                if falls { "falls" } else { "nearly constant" }
            ),
            paper: if falls {
                paper::ETA_FALLS
            } else {
                paper::ETA_FLAT
            },
            check: if falls {
                format!(
                    "mean ηt (same particles) falls by more than 5 % from the first to the last \
                     output. Note: ηt = η/cos θ can fall at most {reach:.1} % (θ from θf = \
                     {theta_f} rad to 0), so this check cannot pass as set"
                )
            } else {
                format!(
                    "mean ηt (same particles) changes by less than 5 %. Note: ηt = η/cos θ can \
                     change at most {reach:.1} % (θf = {theta_f} rad), so this holds by \
                     construction once there are means"
                )
            },
            measured: et.as_ref().map_or("-".into(), |c| {
                format!("{:+.1} % first to last output", 100.0 * c)
            }),
            verdict: verdict(et.map(|c| if falls { c < -0.05 } else { c.abs() < 0.05 })),
        });
    }
    f
}

/// Writes the figures and `report.md`.
fn write_report(opts: &LflowOptions, runs: &[LflowRun], wall_s: f64) -> Result<(), String> {
    let study = Study::of(opts, runs);
    let figures = figures::write_all(&opts.out_dir, &study, runs)?;
    let md = text::report(&study, runs, &findings(runs), &figures, wall_s);
    write_atomic(&opts.out_dir.join("report.md"), md.as_bytes()).map_err(|e| e.to_string())?;
    Ok(())
}

/// What the report needs to know of the study besides the runs: the options, the geometry
/// (the `[lflow]` table of the first run, the defaults if none) and the resolution.
pub(crate) struct Study<'a> {
    /// The options of the study.
    pub opts: &'a LflowOptions,
    /// The `[lflow]` geometry as run.
    pub geometry: LflowConfig,
    /// Particle spacing (m).
    pub dx_m: f64,
    /// |g| (m/s^2).
    pub g_m_s2: f64,
}

impl<'a> Study<'a> {
    fn of(opts: &'a LflowOptions, runs: &[LflowRun]) -> Self {
        let case = runs.first().and_then(|r| case_of(&r.summary));
        let geometry = case
            .as_ref()
            .and_then(|c| c.studies.get::<LflowConfig>().cloned())
            .or_else(|| serde_json::from_value::<LflowConfig>(serde_json::json!({})).ok());
        let dx_m = case
            .as_ref()
            .map(|c| c.case.dx_m)
            .or(opts.dx_m)
            .unwrap_or(PAPER_DX_M);
        let g_m_s2 = case.as_ref().map_or(9.81, |c| {
            c.case
                .gravity_m_s2
                .iter()
                .map(|x| x * x)
                .sum::<f64>()
                .sqrt()
        });
        Study {
            opts,
            geometry: geometry.expect("the [lflow] defaults deserialize from {}"),
            dx_m,
            g_m_s2,
        }
    }

    /// Gate thickness (m).
    pub fn gate_thickness_m(&self) -> f64 {
        self.geometry.gate_thickness(self.dx_m)
    }

    /// x of the gate's downstream face, where flow distances start (m).
    pub fn gate_face_m(&self) -> f64 {
        self.geometry.section_length_m + self.gate_thickness_m()
    }

    /// x of the channel's end wall (m).
    pub fn end_wall_m(&self) -> f64 {
        self.gate_face_m() + self.geometry.channel_length_m
    }

    /// How far the gate has risen at `t` (m).
    pub fn gate_lift_m(&self, t: f64) -> f64 {
        let g = &self.geometry;
        ((t - g.gate_start_s) * g.gate_speed_m_s).clamp(0.0, g.gate_travel_m)
    }

    /// When the gate stops (s).
    pub fn gate_open_s(&self) -> f64 {
        let g = &self.geometry;
        g.gate_start_s + g.gate_travel_m / g.gate_speed_m_s
    }
}

/// The paper's resolution: 2376 particles for 0.1 m x 0.25 m (m).
pub const PAPER_DX_M: f64 = 0.0032;

/// Series number (1-3) and model of a case name.
pub(crate) fn parts(name: &str) -> (usize, &'static str) {
    let k = name
        .strip_prefix("series")
        .and_then(|r| r.chars().next())
        .and_then(|c| c.to_digit(10))
        .map_or(0, |d| d as usize);
    let model = if name.ends_with("_noslip") {
        "VGM, no slip resistance"
    } else if name.ends_with("_bingham") {
        "Bingham"
    } else {
        "VGM"
    };
    (k, model)
}
