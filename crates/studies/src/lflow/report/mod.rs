//! `rheosph lflow --out DIR`: the paper's L-flow study end to end (Cao & Li 2017, Sections 3-4).
//! Runs the nine cases of `cases/lflow/` (series 1-3 x VGM, Bingham, VGM without slip
//! resistance; embedded in the binary), several at a time, each into `DIR/runs/NAME/`, and writes
//! `DIR/report.md` for readers who know concrete, not the code: what the test and the mortars
//! are (Tables 1-2), how the flow is simulated, the geometry and its assumptions, the resolution
//! and its known effect, the table of final flow distances and stop times, the paper's findings
//! quoted beside the check of each ([`findings`], defined in [`statements`]), and the PNG plots of Figs. 7-12
//! ([`figures`]; the text in [`text`]).

use crate::case_file::CaseFile;
use crate::lflow::geometry::LflowConfig;
use crate::lflow::run_result::{tau_low_high, RunResult};
use crate::lflow::statements::{self, Scored};
use crate::runs::case_of;
use crate::study::folder::{
    execute, plan, start_words, FolderMode, Plan, ReportSnapshots, SNAPSHOTS_FILE,
};
use crate::study::queue::run_jobs;
use rheosph_engine::io::atomic::write_atomic;
use rheosph_engine::model::rheology::Preset;
use rheosph_engine::run::RunError;
use rheosph_engine::run::{Control, OnOutput, RunSummary, Snapshot};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

mod figures;
mod text;

/// The presets of series No.1-3 (Tables 1-2).
pub const PRESETS: [Preset; 3] = [Preset::Series1, Preset::Series2, Preset::Series3];

pub use crate::lflow::cases::CASES;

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
    /// `--overwrite` and `--resume` (default: neither; the folder is checked by the command,
    /// [`crate::study::folder::check_folder`]).
    pub folder: FolderMode,
    /// Checkpoint interval of every run (s of simulated time; None: no checkpoints, and
    /// nothing to resume from). `rheosph lflow`: [`crate::study::folder::CHECKPOINT_EVERY_S`] by
    /// default.
    pub checkpoint_every_s: Option<f64>,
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
    let names: Vec<&str> = CASES.iter().map(|c| c.0).collect();
    let unknown = crate::study::args::unknown_names("--only", "case", &opts.only, &names);
    if !unknown.is_empty() {
        return Err(unknown.join("\n"));
    }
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

/// The case file a run of the study names in messages.
fn file_of(name: &str) -> PathBuf {
    PathBuf::from(format!("cases/lflow/{name}.toml"))
}

/// What is done with each case's run ([`plan`]): all started, or with `--resume` the
/// finished ones kept and the interrupted ones resumed. A folder holding a run of another
/// case is refused (a usage error).
pub fn plans(opts: &LflowOptions) -> Result<Vec<(String, CaseFile, Plan)>, RunError> {
    let list = cases(opts).map_err(RunError::Usage)?;
    let mut out = Vec::new();
    for (name, cf) in list {
        let dir = opts.out_dir.join("runs").join(&name);
        let p = plan(&dir, &name, &cf, opts.folder.resume, &[SNAPSHOTS_FILE])?;
        out.push((name, cf, p));
    }
    Ok(out)
}

/// Runs the cases (several at a time, on the study job queue) and writes the report.
pub fn run_lflow(opts: &LflowOptions) -> Result<Vec<LflowRun>, String> {
    let list: Vec<(String, CaseFile, Mutex<Option<Plan>>)> = plans(opts)
        .map_err(|e| e.to_string())?
        .into_iter()
        .map(|(n, c, p)| (n, c, Mutex::new(Some(p))))
        .collect();
    std::fs::create_dir_all(opts.out_dir.join("runs"))
        .map_err(|e| format!("{}: {e}", opts.out_dir.display()))?;
    let t0 = std::time::Instant::now();
    let results = run_jobs(
        &list,
        opts.jobs,
        |_, (name, case, p)| {
            let started = std::time::Instant::now();
            let p = p
                .lock()
                .ok()
                .and_then(|mut g| g.take())
                .unwrap_or(Plan::Fresh);
            let (kept, from) = (matches!(p, Plan::Done { .. }), p.resumed_from_s());
            run_one(opts, name, case, p).map(|r| (r, started.elapsed(), start_words(from, kept)))
        },
        |done, n, _, r| {
            let Ok((run, took, how)) = r else { return };
            let summary = &run.summary;
            eprintln!(
                "lflow: {} done ({done}/{n}) in {:.1} s{how}: flow distance {:.3} m, stop {}",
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

/// Runs one case into `DIR/runs/NAME/` as `plan` says (started, resumed or kept),
/// recording its series and snapshots (kept in the run folder's [`SNAPSHOTS_FILE`]).
fn run_one(
    opts: &LflowOptions,
    name: &str,
    case: &CaseFile,
    plan: Plan,
) -> Result<LflowRun, String> {
    let dir = opts.out_dir.join("runs").join(name);
    let earlier = match &plan {
        Plan::Fresh => ReportSnapshots::default(),
        Plan::Resume { checkpoint, .. } => ReportSnapshots::read(&dir).up_to(checkpoint.sim.time_s),
        Plan::Done { .. } => ReportSnapshots::read(&dir),
    };
    let mut snaps: Vec<Snapshot> = earlier.timed;
    let mut last: Option<Snapshot> = earlier.last;
    let mut next_snap = snaps.len();
    let mut write_error = None;
    let done = execute(
        plan,
        case,
        &file_of(name),
        &dir,
        opts.threads_per_job,
        opts.checkpoint_every_s,
        &mut OnOutput(|o: &rheosph_engine::run::Observation<'_>| {
            if next_snap < SNAPSHOT_TIMES_S.len()
                && o.row.time_s >= SNAPSHOT_TIMES_S[next_snap] - 1e-9
            {
                snaps.push(o.snapshot());
                next_snap += 1;
                let kept = ReportSnapshots {
                    timed: snaps.clone(),
                    last: None,
                };
                if let Err(e) = kept.write(&dir) {
                    write_error = Some(e);
                }
            }
            last = Some(o.snapshot());
            Control::Continue
        }),
    );
    let summary = done.result.map_err(|e| format!("{name}: {e}"))?;
    if let Some(e) = write_error {
        return Err(e);
    }
    let kept = ReportSnapshots {
        timed: snaps.clone(),
        last: last.clone(),
    };
    kept.write(&dir)?;
    let series = done
        .rows
        .iter()
        .map(|r| {
            [
                r.time_s,
                r.flow_distance_m,
                r.flow_velocity_m_s,
                r.mean_tau_f_star_pa,
                r.mean_eta_t_pa_s,
            ]
        })
        .collect();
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

/// Peak flow velocity of a run (m/s).
pub(crate) fn vmax(runs: &[LflowRun], name: &str) -> f64 {
    get(runs, name).map_or(f64::NAN, |r| {
        r.series.iter().map(|s| s[2]).fold(0.0, f64::max)
    })
}

/// What the statements read of a run ([`statements::score`]), from its summary, series and
/// first snapshot at or after 1 s (as the reading study records it).
pub fn facts(r: &LflowRun) -> RunResult {
    let stop = geometry_of(r).map_or(0.015, |(l, _)| l.stop_speed_m_s);
    let tau_low_high_pa = r
        .snapshots
        .iter()
        .find(|s| s.time_s >= SNAPSHOT_TIMES_S[0] - 1e-9)
        .map_or((f64::NAN, f64::NAN), |s| tau_low_high(s, stop));
    RunResult {
        name: r.name.clone(),
        distance_m: r.summary.final_flow_distance_m,
        stop_s: r.summary.flow_stop_time_s,
        flowed: r.summary.flowed,
        reached_end: reached_end(r),
        final_time_s: r.summary.final_time_s,
        wall_s: r.summary.wall_time_s,
        means: r.series.iter().map(|s| [s[0], s[3], s[4]]).collect(),
        tau_low_high_pa,
        vmax_m_s: r.series.iter().map(|s| s[2]).fold(0.0, f64::max),
        error: None,
        pressure: None,
    }
}

/// The paper's statements scored on the runs: the one list and count of
/// [`statements::STATEMENTS`].
pub fn findings(runs: &[LflowRun]) -> Vec<Scored> {
    let facts: BTreeMap<String, RunResult> =
        runs.iter().map(|r| (r.name.clone(), facts(r))).collect();
    statements::score(&facts)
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
