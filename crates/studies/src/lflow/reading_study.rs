//! The reading study of issue 18: the nine L-flow cases run under combinations of the model
//! readings (Eq. 20's slip law, the VGM unloading and failure switch, the failure limit's
//! sigma_n, the sigma_n of tau_f*, density diffusion, the channel length), each combination
//! scored against the paper's statements (Cao & Li 2017, Section 4), and the pressure-noise
//! criterion of the issue ([`pressure_noise`]).
//!
//! The driver is [`run_study`]; `crates/studies/examples/reading_study.rs` runs it and writes
//! the tables of docs/lflow-reading-study.md. Runs that a factor cannot change are shared:
//! the Bingham cases read only the slip law, density diffusion and the channel, the cases
//! without slip resistance do not read the slip law.

use crate::case_file::CaseFile;
use crate::lflow::cases::CASES;
use crate::lflow::geometry::LflowConfig;
pub use crate::lflow::run_result::{tau_low_high, PressureNoise, RunResult};
use crate::lflow::statements;
use crate::runs::run_case_file;
use crate::study::queue::run_jobs;
use rheosph_engine::base::kernel::Kernel;
use rheosph_engine::case::Tension;
use rheosph_engine::forces::WallPressure;
use rheosph_engine::model::rheology::vgm::{FailureSigmaN, FailureSwitch, Unloading};
use rheosph_engine::model::rheology::{ModelKind, SigmaNMode};
use rheosph_engine::model::walls::slip::SlipLaw;
use rheosph_engine::model::walls::WallCondition;
use rheosph_engine::run::{Control, OnOutput, RunOptions, Snapshot};
use rheosph_engine::solver::Simulation;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// How a failed VGM particle behaves at low shear rate (the "VGM unloading" factor).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum UnloadingReading {
    /// Today's: min switch, back on the Eq. 19 line.
    PreFailureLine,
    /// Once failed, Eq. 17 with a Papanastasiou plug (`unloading = "regularised-plug"`).
    RegularisedPlug,
    /// The stress switch `tau >= tau_f` (`failure_switch = "stress"`), reversible.
    StressSwitch,
}

impl UnloadingReading {
    /// Short label for tables.
    pub fn label(self) -> &'static str {
        match self {
            UnloadingReading::PreFailureLine => "line",
            UnloadingReading::RegularisedPlug => "plug",
            UnloadingReading::StressSwitch => "stress",
        }
    }
}

/// One combination of readings.
#[derive(Clone, Debug, PartialEq)]
pub struct Combo {
    /// Eq. 20's reading.
    pub slip_law: SlipLaw,
    /// The VGM unloading.
    pub unloading: UnloadingReading,
    /// The sigma_n of the failure limit (Eq. 18/19).
    pub failure_sigma_n: FailureSigmaN,
    /// The sigma_n of tau_f* (Eqs. 17, 26), `sph.sigma_n`.
    pub sigma_n: SigmaNMode,
    /// `sph.density_diffusion`.
    pub density_diffusion: f64,
    /// `[lflow] channel_length_m`.
    pub channel_length_m: f64,
    /// `sph.wall_pressure` (the seventh field; Adami's Shepard pressure when left out).
    pub wall_pressure: WallPressure,
    /// `sph.tension` (the eighth field; the case's own when left out).
    pub tension: Option<Tension>,
}

fn sigma_label(s: SigmaNMode) -> String {
    match s {
        SigmaNMode::Overburden => "over".into(),
        SigmaNMode::Pressure => "press".into(),
        SigmaNMode::Table2 => "const".into(),
        SigmaNMode::OverburdenSurcharge => "over+252".into(),
        SigmaNMode::UniformPa(p) => format!("{p} Pa"),
    }
}

impl Combo {
    /// The shipped reading of `cases/lflow/` (combination 20 of the study: Eq. 20 as printed
    /// and density diffusion 0.1, the engine's other defaults), channel 0.9 m.
    pub fn shipped() -> Self {
        Combo {
            slip_law: SlipLaw::PaSOverDelta,
            unloading: UnloadingReading::PreFailureLine,
            failure_sigma_n: FailureSigmaN::Local,
            sigma_n: SigmaNMode::Overburden,
            density_diffusion: 0.1,
            channel_length_m: 0.9,
            wall_pressure: WallPressure::Shepard,
            tension: None,
        }
    }

    /// Parses `slip,unloading,failure_sigma_n,sigma_n,dd,channel`, e.g.
    /// `delta,plug,T2,over,0.1,0.9`: slip `m` (Pa s/m) or `delta`; unloading `line`, `plug`,
    /// `stress`; failure sigma_n `local` or `T2`; sigma_n `over`, `press`, `const`, `sur`.
    pub fn parse(s: &str) -> Result<Combo, String> {
        let p: Vec<&str> = s.split(',').map(str::trim).collect();
        if !(6..=8).contains(&p.len()) {
            return Err(format!("{s}: want 6 to 8 comma-separated fields"));
        }
        Ok(Combo {
            slip_law: match p[0] {
                "m" => SlipLaw::PaSPerM,
                "delta" => SlipLaw::PaSOverDelta,
                o => return Err(format!("slip {o}")),
            },
            unloading: match p[1] {
                "line" => UnloadingReading::PreFailureLine,
                "plug" => UnloadingReading::RegularisedPlug,
                "stress" => UnloadingReading::StressSwitch,
                o => return Err(format!("unloading {o}")),
            },
            failure_sigma_n: match p[2] {
                "local" => FailureSigmaN::Local,
                "T2" => FailureSigmaN::Table2,
                o => return Err(format!("failure sigma_n {o}")),
            },
            sigma_n: match p[3] {
                "over" => SigmaNMode::Overburden,
                "press" => SigmaNMode::Pressure,
                "const" => SigmaNMode::Table2,
                "sur" => SigmaNMode::OverburdenSurcharge,
                o => return Err(format!("sigma_n {o}")),
            },
            density_diffusion: p[4].parse().map_err(|e| format!("dd {}: {e}", p[4]))?,
            channel_length_m: p[5].parse().map_err(|e| format!("channel {}: {e}", p[5]))?,
            wall_pressure: match p.get(6).copied() {
                None | Some("shepard") => WallPressure::Shepard,
                Some("split") => WallPressure::Split,
                Some("mirror") => WallPressure::Mirror,
                Some(o) => return Err(format!("wall pressure {o}")),
            },
            tension: match p.get(7).copied() {
                None => None,
                Some("allow") => Some(Tension::Allow),
                Some("clip") => Some(Tension::Clip),
                Some("clip-surface") => Some(Tension::ClipSurface),
                Some(o) => return Err(format!("tension {o}")),
            },
        })
    }

    /// A short label: slip / unloading / failure sigma_n / tau_f* sigma_n / dd / channel.
    pub fn label(&self) -> String {
        format!(
            "{} {} fail:{} tf*:{} dd{} L{}{}{}",
            match self.slip_law {
                SlipLaw::PaSPerM => "Pa.s/m",
                SlipLaw::PaSOverDelta => "Pa.s/delta",
            },
            self.unloading.label(),
            match self.failure_sigma_n {
                FailureSigmaN::Local => "local",
                FailureSigmaN::Table2 => "T2",
            },
            sigma_label(self.sigma_n),
            self.density_diffusion,
            self.channel_length_m,
            match self.wall_pressure {
                WallPressure::Shepard => String::new(),
                w => format!(" wp:{}", w.name()),
            },
            match self.tension {
                None => String::new(),
                Some(Tension::Allow) => " tension:allow".into(),
                Some(Tension::Clip) => " tension:clip".into(),
                Some(Tension::ClipSurface) => " tension:clip-surface".into(),
            }
        )
    }

    /// Applies the combination to one of the nine cases (through the struct fields; the
    /// VGM keys only where the model is VGM).
    pub fn apply(&self, cf: &mut CaseFile, dx_m: f64) {
        let c = &mut cf.case;
        c.dx_m = dx_m;
        c.output.vtk = false;
        c.sph.density_diffusion = self.density_diffusion;
        c.sph.wall_pressure = self.wall_pressure;
        if let Some(t) = self.tension {
            c.sph.tension = t;
        }
        c.material.slip.slip_law = Some(self.slip_law);
        if c.material.model == Some(ModelKind::Vgm) {
            c.sph.sigma_n = self.sigma_n;
            c.material
                .set_value("failure_sigma_n", &self.failure_sigma_n);
            match self.unloading {
                UnloadingReading::PreFailureLine => {}
                UnloadingReading::RegularisedPlug => c
                    .material
                    .set_value("unloading", &Unloading::RegularisedPlug),
                UnloadingReading::StressSwitch => c
                    .material
                    .set_value("failure_switch", &FailureSwitch::Stress),
            }
        }
        if let Some(l) = cf.studies.get_mut::<LflowConfig>() {
            l.channel_length_m = self.channel_length_m;
        }
    }

    /// The key of the run of case `name` under this combination: only what the case reads.
    pub fn run_key(&self, name: &str) -> String {
        let bingham = name.contains("bingham");
        let noslip = name.contains("noslip");
        let slip = if noslip {
            "-".to_string()
        } else {
            format!("{:?}", self.slip_law)
        };
        let vgm = if bingham {
            "-".to_string()
        } else {
            format!(
                "{:?}/{:?}/{:?}",
                self.unloading, self.failure_sigma_n, self.sigma_n
            )
        };
        format!(
            "{name}|{slip}|{vgm}|dd{}|L{}|{}{}",
            self.density_diffusion,
            self.channel_length_m,
            self.wall_pressure.name(),
            self.tension.map_or(String::new(), |t| format!("|{t:?}"))
        )
    }
}

/// Runs one case file (VTK off) into `dir` with one thread and collects what the score reads.
pub fn run_one(name: &str, cf: &CaseFile, dir: &Path) -> RunResult {
    let _ = std::fs::remove_dir_all(dir);
    let ro = RunOptions {
        out_dir: dir.to_path_buf(),
        threads: Some(1),
        end_time_s: None,
        overwrite: true,
        checkpoint_every_s: None,
    };
    let mut means = Vec::new();
    let mut vmax: f64 = 0.0;
    let mut tlh = (f64::NAN, f64::NAN);
    let mut have_snap = false;
    let mut last_noise = None;
    let h_m = cf.case.dx_m * cf.case.h_over_dx;
    let g = cf.case.gravity_m_s2.clone();
    let g3 = [
        g.first().copied().unwrap_or(0.0),
        g.get(1).copied().unwrap_or(0.0),
        g.get(2).copied().unwrap_or(0.0),
    ];
    let stop = cf
        .studies
        .get::<LflowConfig>()
        .map_or(0.015, |l| l.stop_speed_m_s);
    let started = std::time::Instant::now();
    let res = run_case_file(
        cf,
        Path::new(&format!("cases/lflow/{name}.toml")),
        &ro,
        &mut OnOutput(|o: &rheosph_engine::run::Observation<'_>| {
            let r = o.row;
            means.push([r.time_s, r.mean_tau_f_star_pa, r.mean_eta_t_pa_s]);
            vmax = vmax.max(r.flow_velocity_m_s);
            let snap = o.snapshot();
            if !have_snap && r.time_s >= 1.0 - 1e-9 {
                tlh = tau_low_high(&snap, stop);
                have_snap = true;
            }
            last_noise = Some((snap, r.time_s));
            Control::Continue
        }),
    );
    let wall_s = started.elapsed().as_secs_f64();
    let pressure = last_noise.map(|(snap, _)| pressure_noise_of(&snap, h_m, &g3));
    match res {
        Ok(s) => {
            let reached_end = cf.studies.get::<LflowConfig>().is_some_and(|l| {
                s.final_flow_distance_m >= l.channel_length_m - 2.0 * cf.case.dx_m
            });
            RunResult {
                name: name.to_string(),
                distance_m: s.final_flow_distance_m,
                stop_s: s.flow_stop_time_s,
                flowed: s.flowed,
                reached_end,
                final_time_s: s.final_time_s,
                wall_s,
                means,
                tau_low_high_pa: tlh,
                vmax_m_s: vmax,
                error: None,
                pressure,
            }
        }
        Err(e) => RunResult {
            name: name.to_string(),
            distance_m: f64::NAN,
            wall_s,
            error: Some(e.to_string()),
            ..Default::default()
        },
    }
}

/// What `result.json` holds: the run's key (the combination's reading of the case, the case
/// itself as JSON) and its result.
#[derive(serde::Serialize, serde::Deserialize)]
struct CachedRun {
    key: String,
    case: serde_json::Value,
    result: RunResult,
}

/// [`run_one`], or the result kept in `dir/result.json` when it is of the same key and case
/// (a study restarted into its folder does not redo its finished runs).
fn cached_run(key: &str, name: &str, cf: &CaseFile, dir: &Path) -> RunResult {
    let case = serde_json::to_value(&cf.case).unwrap_or_default();
    let file = dir.join("result.json");
    if let Some(c) = std::fs::read_to_string(&file)
        .ok()
        .and_then(|t| serde_json::from_str::<CachedRun>(&t).ok())
    {
        if c.key == key && c.case == case && c.result.error.is_none() {
            return c.result;
        }
    }
    let result = run_one(name, cf, dir);
    let c = CachedRun {
        key: key.to_string(),
        case,
        result,
    };
    if let Ok(t) = serde_json::to_string_pretty(&c) {
        let _ = rheosph_engine::io::atomic::write_atomic(&file, t.as_bytes());
    }
    c.result
}

/// The nine cases as shipped, parsed.
pub fn shipped_cases() -> Vec<(String, CaseFile)> {
    CASES
        .iter()
        .map(|(name, text)| {
            let mut cf = CaseFile::from_toml(text, Path::new(&format!("cases/lflow/{name}.toml")))
                .expect("shipped case parses");
            cf.case.name = Some(name.to_string());
            (name.to_string(), cf)
        })
        .collect()
}

/// One statement of the paper checked on one combination ([`statements::STATEMENTS`]).
#[derive(Clone, Debug)]
pub struct Statement {
    /// Short name (table column).
    pub key: &'static str,
    /// What was measured.
    pub measured: String,
    /// Reproduced.
    pub pass: bool,
    /// The verdict (reproduced, not, by construction, not decidable).
    pub verdict: statements::Verdict,
}

/// The paper's statements on the nine runs of one combination: [`statements::score`], the one
/// definition the report and the README count with.
pub fn score(runs: &BTreeMap<String, RunResult>) -> Vec<Statement> {
    statements::score(runs)
        .into_iter()
        .map(|s| Statement {
            key: s.def.key,
            measured: s.measured,
            pass: s.verdict == statements::Verdict::Reproduced,
            verdict: s.verdict,
        })
        .collect()
}

/// The results of a study.
#[derive(Clone, Debug, Default)]
pub struct StudyResult {
    /// dx (m).
    pub dx_m: f64,
    /// Per combination: the combination, its nine runs, its statements.
    pub combos: Vec<(Combo, BTreeMap<String, RunResult>, Vec<Statement>)>,
    /// Unique runs made and their summed wall time (s).
    pub runs_made: usize,
    /// Sum of the runs' wall-clock times (s).
    pub run_wall_s: f64,
    /// Wall time of the whole study (s).
    pub study_wall_s: f64,
}

/// Runs `combos` at `dx_m` (`jobs` runs at a time, one thread each), unique runs once, under
/// `out_dir/runs/`; `progress` gets a line per finished run.
pub fn run_study(combos: &[Combo], dx_m: f64, jobs: usize, out_dir: &Path) -> StudyResult {
    let t0 = std::time::Instant::now();
    let cases = shipped_cases();
    // Unique runs.
    let mut jobs_list: Vec<(String, String, CaseFile)> = Vec::new();
    for c in combos {
        for (name, base) in &cases {
            let key = c.run_key(name);
            if jobs_list.iter().any(|(k, _, _)| *k == key) {
                continue;
            }
            let mut cf = base.clone();
            c.apply(&mut cf, dx_m);
            jobs_list.push((key, name.clone(), cf));
        }
    }
    let n = jobs_list.len();
    let results = run_jobs(
        &jobs_list,
        jobs,
        |k, (key, name, cf)| {
            let dir: PathBuf = out_dir.join("runs").join(format!("run{k:03}_{name}"));
            cached_run(key, name, cf, &dir)
        },
        |done, n, k, r| {
            eprintln!(
                "[{:>3}/{n}] {}: {:.3} m, stop {}, {:.1} s{}",
                done,
                jobs_list[k].0,
                r.distance_m,
                r.stop_s.map_or("-".into(), |t| format!("{t:.2} s")),
                r.wall_s,
                r.error
                    .as_deref()
                    .map_or(String::new(), |e| format!(" ERROR {e}"))
            );
        },
    );
    let by_key: BTreeMap<String, RunResult> = jobs_list
        .iter()
        .zip(results)
        .map(|((k, _, _), r)| (k.clone(), r))
        .collect();
    let run_wall_s = by_key.values().map(|r| r.wall_s).sum();
    let mut out = StudyResult {
        dx_m,
        runs_made: n,
        run_wall_s,
        ..Default::default()
    };
    for c in combos {
        let runs: BTreeMap<String, RunResult> = cases
            .iter()
            .filter_map(|(name, _)| {
                by_key
                    .get(&c.run_key(name))
                    .map(|r| (name.clone(), r.clone()))
            })
            .collect();
        let st = score(&runs);
        out.combos.push((c.clone(), runs, st));
    }
    out.study_wall_s = t0.elapsed().as_secs_f64();
    out
}

/// The study's tables in Markdown: the score table (statements pass/fail per combination)
/// and the distance table (nine distances and stop times per combination).
pub fn tables_markdown(r: &StudyResult) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let keys: Vec<&str> = r
        .combos
        .first()
        .map_or(Vec::new(), |c| c.2.iter().map(|st| st.key).collect());
    let _ = writeln!(
        s,
        "dx = {} mm; {} combinations, {} distinct runs, {:.0} s of run time, {:.0} s wall.\n",
        r.dx_m * 1e3,
        r.combos.len(),
        r.runs_made,
        r.run_wall_s,
        r.study_wall_s
    );
    let _ = writeln!(s, "| # | combination | score | {} |", keys.join(" | "));
    let _ = writeln!(s, "|---|---|---|{}", "---|".repeat(keys.len()));
    for (k, (c, _, st)) in r.combos.iter().enumerate() {
        let passed = st.iter().filter(|x| x.pass).count();
        let testable = st
            .iter()
            .filter(|x| x.verdict != statements::Verdict::ByConstruction)
            .count();
        let cells: Vec<String> = st
            .iter()
            .map(|x| {
                let v = match x.verdict {
                    statements::Verdict::Reproduced => "**P**",
                    statements::Verdict::NotReproduced => "f",
                    statements::Verdict::ByConstruction => "c",
                    statements::Verdict::Undecidable(_) => "?",
                };
                format!("{v} {}", x.measured)
            })
            .collect();
        let _ = writeln!(
            s,
            "| {} | {} | {}/{} | {} |",
            k + 1,
            c.label(),
            passed,
            testable,
            cells.join(" | ")
        );
    }
    let _ = writeln!(
        s,
        "\nDistances (m) and stop times (s; `-`: did not stop, `E`: front at the end wall):\n"
    );
    let names: Vec<&str> = CASES.iter().map(|c| c.0).collect();
    let short: Vec<String> = names
        .iter()
        .map(|n| {
            n.replace("series", "")
                .replace("_vgm_noslip", " V-nss")
                .replace("_vgm", " V")
                .replace("_bingham", " B")
        })
        .collect();
    let _ = writeln!(s, "| # | {} |", short.join(" | "));
    let _ = writeln!(s, "|---|{}", "---|".repeat(names.len()));
    for (k, (_, runs, _)) in r.combos.iter().enumerate() {
        let cells: Vec<String> = names
            .iter()
            .map(|n| match runs.get(*n) {
                Some(x) if x.error.is_some() => "error".into(),
                Some(x) => format!(
                    "{:.3} / {}",
                    x.distance_m,
                    if x.reached_end {
                        "E".into()
                    } else {
                        x.stop_s.map_or("-".into(), |t| format!("{t:.2}"))
                    }
                ),
                None => "?".into(),
            })
            .collect();
        let _ = writeln!(s, "| {} | {} |", k + 1, cells.join(" | "));
    }
    s
}

/// Measures [`PressureNoise`] on a simulation's current state ([`pressure_noise_of`] on its
/// [`Snapshot`]).
pub fn pressure_noise<const D: usize>(sim: &Simulation<D>) -> PressureNoise {
    let s = &sim.setup;
    pressure_noise_of(
        &Snapshot::of(sim),
        s.kernel.smoothing_length(),
        &rheosph_engine::base::dim::to_3d(&s.gravity),
    )
}

/// Measures [`PressureNoise`] on a snapshot of `D`-dimensional particles (the dimension of
/// the cubic spline of smoothing length `h_m` is read from the padded positions: 2 when every
/// third coordinate is 0), `gravity` padded to 3 components. The neighbours are found by
/// brute force (all pairs closer than the support radius; no periodic images), so it suits
/// the few thousand particles of the L-flow and the dam break.
pub fn pressure_noise_of(s: &Snapshot, h_m: f64, gravity: &[f64; 3]) -> PressureNoise {
    let n = s.x.len();
    let rho0 = s.rho0_kg_m3;
    let planar = s.x.iter().all(|x| x[2] == 0.0) && gravity[2] == 0.0;
    let (support, w): (f64, Box<dyn Fn(f64) -> f64>) = if planar {
        let k = rheosph_engine::base::kernel::CubicSpline::<2>::new(h_m);
        (k.support_radius(), Box::new(move |r| k.w(r)))
    } else {
        let k = rheosph_engine::base::kernel::CubicSpline::<3>::new(h_m);
        (k.support_radius(), Box::new(move |r| k.w(r)))
    };
    let dist = |i: usize, j: usize| {
        let (a, b) = (s.x[i], s.x[j]);
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    let gn = (gravity[0].powi(2) + gravity[1].powi(2) + gravity[2].powi(2)).sqrt();
    let up = [
        -gravity[0] / gn.max(1e-300),
        -gravity[1] / gn.max(1e-300),
        -gravity[2] / gn.max(1e-300),
    ];
    let p = |i: usize| s.pressure_pa[i];
    let mut sq = 0.0;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut counts = vec![0usize; n];
    for (i, count) in counts.iter_mut().enumerate() {
        let (mut num, mut den) = (s.volume[i] * p(i) * w(0.0), s.volume[i] * w(0.0));
        for j in 0..n {
            if j == i {
                continue;
            }
            let r = dist(i, j);
            if r >= support {
                continue;
            }
            *count += 1;
            let wj = w(r) * s.volume[j];
            num += wj * p(j);
            den += wj;
        }
        let avg = num / den;
        sq += (p(i) - avg) * (p(i) - avg);
        let hgt = s.x[i][0] * up[0] + s.x[i][1] * up[1] + s.x[i][2] * up[2];
        lo = lo.min(hgt);
        hi = hi.max(hgt);
    }
    let rms = if n > 0 { (sq / n as f64).sqrt() } else { 0.0 };
    let hydro = rho0 * gn * (hi - lo).max(0.0);
    let share = |k: usize, of: usize| if of > 0 { k as f64 / of as f64 } else { 0.0 };
    let full = (0.9 * counts.iter().copied().max().unwrap_or(0) as f64).ceil() as usize;
    let interior: Vec<usize> = (0..n).filter(|&i| counts[i] >= full).collect();
    PressureNoise {
        n,
        tension_share: share((0..n).filter(|&i| p(i) < 0.0).count(), n),
        rms_deviation_pa: rms,
        hydrostatic_pa: hydro,
        relative: if hydro > 0.0 { rms / hydro } else { f64::NAN },
        tension_beyond_1pc_share: share((0..n).filter(|&i| p(i) < -0.01 * hydro).count(), n),
        interior_tension_share: share(
            interior.iter().filter(|&&i| p(i) < 0.0).count(),
            interior.len(),
        ),
        min_p_pa: (0..n).map(p).fold(f64::INFINITY, f64::min),
        unbalanced_tension_share: share(
            (0..n)
                .filter(|&i| p(i) < -s.shear_stress_pa.get(i).copied().unwrap_or(0.0))
                .count(),
            n,
        ),
    }
}

/// Steps `sim` to each of `times_s` (sorted) and measures [`pressure_noise`] there, under a
/// one-thread pool.
pub fn pressure_noise_at<const D: usize>(
    sim: &mut Simulation<D>,
    times_s: &[f64],
) -> Result<Vec<(f64, PressureNoise)>, String> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| e.to_string())?;
    pool.install(|| {
        let mut out = Vec::new();
        for &t in times_s {
            while sim.time_s < t - 1e-12 {
                sim.step(t).map_err(|e| e.to_string())?;
            }
            out.push((sim.time_s, pressure_noise(sim)));
        }
        Ok(out)
    })
}

/// The L-flow case `name` (one of [`CASES`]) under `combo` at `dx_m`, built as a simulation.
pub fn build_lflow(name: &str, combo: &Combo, dx_m: f64) -> Result<Simulation<2>, String> {
    let (_, mut cf) = shipped_cases()
        .into_iter()
        .find(|(n, _)| n == name)
        .ok_or_else(|| format!("no case {name}"))?;
    combo.apply(&mut cf, dx_m);
    let file = PathBuf::from(format!("cases/lflow/{name}.toml"));
    let input = cf.run_input(&file).map_err(|e| e.to_string())?;
    rheosph_engine::run::build::<2>(&input.case, &file).map_err(|e| e.to_string())
}

/// The shipped dam break (`cases/dam_break_2d.toml`) with `density_diffusion`, built.
pub fn build_dam_break(density_diffusion: f64) -> Result<Simulation<2>, String> {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/dam_break_2d.toml");
    let mut cf = CaseFile::load(&file).map_err(|e| e.to_string())?;
    cf.case.sph.density_diffusion = density_diffusion;
    cf.case.output.vtk = false;
    rheosph_engine::run::build::<2>(&cf.case, &file).map_err(|e| e.to_string())
}

/// Whether a wall condition is the slip one (used to tell the "nss" cases).
pub fn has_slip(cf: &CaseFile) -> bool {
    cf.studies
        .get::<LflowConfig>()
        .is_some_and(|l| l.wall_condition != WallCondition::FreeSlip)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rheosph_engine::case::Case;

    const TANK: &str = "name = \"t\"\ndimension = 2\ndx_m = 0.01\ngravity_m_s2 = [0.0, -9.81]\n\
        end_time_s = 0.01\noutput_interval_s = 0.01\n[material]\nmodel = \"newtonian\"\n\
        mu_pa_s = 1.0e-3\ndensity_kg_m3 = 1000.0\n[[fluid]]\nmin_m = [0.0, 0.0]\n\
        max_m = [0.2, 0.1]\n[[walls]]\nname = \"tank\"\nkind = \"tank\"\nmin_m = [0.0, 0.0]\n\
        max_m = [0.2, 0.2]\nopen = [\"+y\"]\ncondition = \"free-slip\"\n";

    fn tank() -> Simulation<2> {
        let case = Case::from_toml(TANK, Path::new("t.toml")).expect("case");
        rheosph_engine::run::build::<2>(&case, Path::new("t.toml")).expect("build")
    }

    #[test]
    fn pressure_noise_on_hand_made_fields() {
        let mut sim = tank();
        let n = sim.n_fluid();
        assert_eq!(n, 200);
        // A uniform pressure: no tension, no deviation.
        for d in sim.derived.iter_mut() {
            d.p = 1000.0;
        }
        let u = pressure_noise(&sim);
        assert_eq!(u.tension_share, 0.0);
        assert!(u.rms_deviation_pa < 1e-9, "{u:?}");
        // Height 0.09 m between the lowest and the highest particle centre.
        assert!(
            (u.hydrostatic_pa - 1000.0 * 9.81 * 0.09).abs() < 1e-6,
            "{u:?}"
        );
        // The hydrostatic field: smooth (a linear field's Shepard average is off only at the
        // free surface and the floor, by a fraction of rho g h).
        let top = 0.095;
        for i in 0..n {
            sim.derived[i].p = 1000.0 * 9.81 * (top - sim.setup.fluid.x[i][1]);
        }
        let h = pressure_noise(&sim);
        assert_eq!(h.tension_share, 0.0);
        assert!(h.relative < 0.05, "{h:?}");
        // A checkerboard of +-500 Pa on top of it: every particle's own value is off its
        // neighbourhood's by nearly 500 Pa, and half the particles are in tension where the
        // hydrostatic part is small.
        for i in 0..n {
            let x = sim.setup.fluid.x[i];
            let k = ((x[0] / 0.01).floor() as i64 + (x[1] / 0.01).floor() as i64).rem_euclid(2);
            sim.derived[i].p = if k == 0 { 500.0 } else { -500.0 };
        }
        let c = pressure_noise(&sim);
        assert!((c.tension_share - 0.5).abs() < 1e-12, "{c:?}");
        assert!(
            c.rms_deviation_pa > 250.0 && c.rms_deviation_pa < 500.0,
            "{c:?}"
        );
        assert!(c.relative > 0.25, "{c:?}");
        // Tension is counted as unbalanced only beyond the particle's own shear stress: none
        // when every particle carries 600 Pa of it, all of the tension at 400 Pa.
        assert_eq!(c.unbalanced_tension_share, c.tension_share, "{c:?}");
        let mut snap = Snapshot::of(&sim);
        let (h_m, g) = (
            sim.setup.kernel.smoothing_length(),
            rheosph_engine::base::dim::to_3d(&sim.setup.gravity),
        );
        snap.shear_stress_pa = vec![600.0; n];
        assert_eq!(
            pressure_noise_of(&snap, h_m, &g).unbalanced_tension_share,
            0.0
        );
        snap.shear_stress_pa = vec![400.0; n];
        let u = pressure_noise_of(&snap, h_m, &g);
        assert!((u.unbalanced_tension_share - 0.5).abs() < 1e-12, "{u:?}");
    }

    /// A kept run reads back as it was written, NaN (a Bingham run's tau_f* split) included.
    #[test]
    fn kept_results_round_trip_nan_included() {
        let r = RunResult {
            name: "series1_bingham".into(),
            distance_m: 0.125,
            stop_s: Some(4.4),
            flowed: true,
            final_time_s: 4.4,
            means: vec![[0.0, f64::NAN, 833.0], [0.05, 1254.0, f64::NAN]],
            tau_low_high_pa: (f64::NAN, 12.5),
            vmax_m_s: 0.02,
            ..Default::default()
        };
        let c = CachedRun {
            key: "k".into(),
            case: serde_json::json!({"dx_m": 0.0032}),
            result: r.clone(),
        };
        let text = serde_json::to_string(&c).expect("write");
        let back: CachedRun = serde_json::from_str(&text).expect("read");
        assert_eq!(back.key, "k");
        let b = back.result;
        assert_eq!((b.distance_m, b.stop_s, b.flowed), (0.125, Some(4.4), true));
        assert!(b.tau_low_high_pa.0.is_nan() && b.tau_low_high_pa.1 == 12.5);
        assert!(b.means[0][1].is_nan() && b.means[1][2].is_nan());
        assert_eq!((b.means[0][2], b.means[1][1]), (833.0, 1254.0));
    }

    #[test]
    fn run_keys_share_what_a_case_does_not_read() {
        let a = Combo::shipped();
        let mut b = a.clone();
        b.sigma_n = SigmaNMode::Pressure;
        b.unloading = UnloadingReading::RegularisedPlug;
        assert_eq!(a.run_key("series1_bingham"), b.run_key("series1_bingham"));
        assert_ne!(a.run_key("series1_vgm"), b.run_key("series1_vgm"));
        let mut c = a.clone();
        c.slip_law = SlipLaw::PaSPerM;
        assert_eq!(
            a.run_key("series2_vgm_noslip"),
            c.run_key("series2_vgm_noslip")
        );
        assert_ne!(a.run_key("series2_vgm"), c.run_key("series2_vgm"));
        assert_ne!(a.run_key("series2_bingham"), c.run_key("series2_bingham"));
    }

    #[test]
    fn combos_apply_to_the_shipped_cases() {
        let mut c = Combo::shipped();
        c.slip_law = SlipLaw::PaSOverDelta;
        c.unloading = UnloadingReading::StressSwitch;
        c.failure_sigma_n = FailureSigmaN::Table2;
        c.sigma_n = SigmaNMode::OverburdenSurcharge;
        c.density_diffusion = 0.1;
        c.channel_length_m = 0.65;
        for (name, mut cf) in shipped_cases() {
            c.apply(&mut cf, 0.01);
            let file = PathBuf::from(format!("cases/lflow/{name}.toml"));
            let input = cf.run_input(&file).expect("valid case");
            rheosph_engine::setup::Setup::<2>::new(&input.case, &file)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(has_slip(&cf), !name.contains("noslip"));
        }
    }
}
