//! The L-flow test at coarse resolution (dx = 10 mm, 3 s, the shipped cases) for the default
//! suite: the gate opens, the
//! mortar flows into the channel, the flow distance grows after the gate clears, the volume
//! `sum m/rho` stays within 1 % of its start, no particle leaves the box, and the three
//! series' distances are their recorded regression values. The paper's resolution runs in the
//! long suite (`full_lflow_paper_resolution`, `full_lflow_series2_vgm_at_half_dx`) and with
//! `rheosph lflow`.

use crate::common;

use common::{assert_volume_kept, out_dir, run_file, run_file_with_volume, VOLUME_DRIFT_TOLERANCE};
use rheosph_engine::case::{PressureScheme, Scheme};
use rheosph_studies::case_file::CaseFile;
use rheosph_studies::lflow::report::CASES;
use rheosph_studies::validation::closed_form::read_timeseries;
use std::path::Path;

fn coarse(name: &str, end_s: f64) -> CaseFile {
    let text = CASES
        .iter()
        .find(|c| c.0 == name)
        .map(|c| c.1)
        .expect("case");
    let mut cf = CaseFile::from_toml(text, Path::new(name)).expect("parse");
    let c = &mut cf.case;
    c.dx_m = 0.01;
    c.end_time_s = end_s;
    c.output_interval_s = 0.05;
    c.output.vtk = false;
    if let Some(l) = cf
        .studies
        .get_mut::<rheosph_studies::lflow::geometry::LflowConfig>()
    {
        l.stop_when_arrested = false;
    }
    cf
}

/// Runs one coarse case; returns (time, flow distance) rows and checks the invariants.
fn check_run(name: &str, end_s: f64) -> Vec<(f64, f64)> {
    let case = coarse(name, end_s);
    let dir = out_dir(&format!("lflow-{name}"));
    let (s, volume) = run_file_with_volume(&case, &dir, None);
    assert_volume_kept(name, &volume, VOLUME_DRIFT_TOLERANCE);
    let ts = dir.join("timeseries.csv");
    let dist = read_timeseries(&ts, "flow_distance_m").expect("flow distance");
    // The gate starts at the floor: nothing is past it at t = 0.
    assert_eq!(dist[0].1, 0.0, "{name}: no flow before the gate opens");
    // Flow into the channel.
    let end = dist.last().expect("rows").1;
    assert!(end > 0.02, "{name}: flow distance at the end {end} m");
    // Monotonic once flowing: no retreat by more than dx/2 (the front moves a particle at a time).
    for w in dist.windows(2) {
        assert!(w[1].1 >= w[0].1 - 0.005, "{name}: flow distance fell {w:?}");
    }
    // No particle left the box: the run would have diverged (particle out of the domain); the
    // front stays inside the channel.
    let front = read_timeseries(&ts, "front_m").expect("front");
    let box_end = 0.1 + 0.03 + 0.9;
    assert!(
        front.iter().all(|f| f.1 <= box_end + 1e-9),
        "{name}: front beyond the end wall"
    );
    assert!(s.final_time_s >= end_s - 1e-9);
    let _ = std::fs::remove_dir_all(&dir);
    dist
}

/// The relative band of a regression value: a change of the order of the neighbour sums alone
/// (two flow-table runs that differ only in wall particles no fluid particle sees,
/// docs/validation.md "The flow table in the quarter") moved a deposit's measure by 0.5 %; the
/// band is twice that. 1 and 2 threads give the same bits, so the thread count adds nothing.
pub const REGRESSION_BAND: f64 = 0.01;

/// Asserts `got` within [`REGRESSION_BAND`] of the regression value `recorded`, naming it.
pub fn assert_regression(what: &str, got: f64, recorded: f64) {
    let e = got / recorded - 1.0;
    assert!(
        e.abs() < REGRESSION_BAND,
        "{what}: {got:.5} against the recorded {recorded:.5} ({:+.2} %, band {:.0} %)",
        100.0 * e,
        100.0 * REGRESSION_BAND
    );
}

/// The coarse runs to 6 s (dx 10 mm, the shipped reading: a 1.6 mm slip layer, a smooth gate,
/// no tension at the free surface, the stop rule off). Regression values, recorded at commit
/// 2f4b1b5 with the release test binary: the flow distances past the gate at 6 s. They are not
/// the paper's distances (dx 10 mm is 3 times coarser than the paper's resolution; the README's
/// figures at 3.2 mm are guarded by `full_lflow_paper_resolution`), but any change of the
/// physics, the slip law or the gate moves them by more than the band.
#[test]
fn lflow_coarse_series_regression() {
    let t = 6.0;
    let d: Vec<f64> = ["series1_vgm", "series2_vgm", "series3_vgm"]
        .iter()
        .map(|n| check_run(n, t).last().expect("rows").1)
        .collect();
    eprintln!("coarse flow distances at {t} s: {d:?}");
    for (k, recorded) in LFLOW_COARSE_6S_M.iter().enumerate() {
        assert_regression(&format!("series{} VGM at 6 s", k + 1), d[k], *recorded);
    }
}

/// The regression values of [`lflow_coarse_series_regression`] (m), series 1-3 VGM.
const LFLOW_COARSE_6S_M: [f64; 3] = [0.026_179_9, 0.159_234_0, 0.332_301_1];

/// The L-flow geometry in 3D (coarse case shipped in cases/lflow_3d/): the mortar block is
/// 10 x 25 x 10 particles, the gate moves, three steps run and keep the volume `sum m/rho`
/// within 1 % of its start.
#[test]
fn lflow_3d_sets_up_and_steps() {
    let file = Path::new("series1_vgm_3d.toml");
    let case = common::load_file("lflow_3d/series1_vgm_3d.toml")
        .run_input(file)
        .expect("case")
        .case;
    let mut sim = rheosph_engine::run::build::<3>(&case, file).expect("setup");
    assert_eq!(sim.n_fluid(), 2500);
    assert!(
        sim.setup.wall_motion.iter().any(|m| m.is_some()),
        "the gate moves"
    );
    let volume = |sim: &rheosph_engine::solver::Simulation<3>| -> f64 {
        let f = &sim.setup.fluid;
        f.mass.iter().zip(&f.rho).map(|(m, r)| m / r).sum()
    };
    let v0 = volume(&sim);
    for _ in 0..3 {
        sim.step(case.end_time_s).expect("step");
    }
    let v1 = volume(&sim);
    assert!(
        (v1 / v0 - 1.0).abs() < VOLUME_DRIFT_TOLERANCE,
        "volume {v1} against {v0}"
    );
    assert!(sim.time_s > 0.0);
}

/// The coarse L-flow `name` (dx = 10 mm) to `end_s` by the implicit scheme with the given
/// pressure scheme, acoustic Courant number (`None`: as shipped) and theta; returns the
/// output folder.
fn implicit_run(
    name: &str,
    end_s: f64,
    tag: &str,
    pressure: PressureScheme,
    acoustic: Option<f64>,
    theta: f64,
) -> std::path::PathBuf {
    let mut implicit = coarse(name, end_s);
    assert_eq!(implicit.case.sph.scheme, Scheme::Implicit, "shipped scheme");
    implicit.case.sph.implicit.pressure = pressure;
    if let Some(a) = acoustic {
        implicit.case.sph.implicit.acoustic_courant = a;
    }
    implicit.case.sph.implicit.pressure_theta = theta;
    let di = out_dir(&format!("lflow-{name}-{tag}-implicit"));
    run_file(&implicit, &di, None);
    di
}

/// The same case by the explicit scheme (explicit viscosity and pressure; the reference, at
/// its viscous step limit, about 3.2e-6 s for series 1).
fn explicit_run(name: &str, end_s: f64, tag: &str) -> std::path::PathBuf {
    let mut explicit = coarse(name, end_s);
    explicit.case.sph.scheme = Scheme::ExplicitWcsph;
    let de = out_dir(&format!("lflow-{name}-{tag}-explicit"));
    run_file(&explicit, &de, None);
    de
}

fn column(dir: &Path, name: &str) -> Vec<(f64, f64)> {
    read_timeseries(&dir.join("timeseries.csv"), name).expect(name)
}

/// Issue 5, the implicit viscosity (with the explicit pressure) against the explicit scheme on
/// the VGM law behind the rising gate
/// (series 1, Murata walls, dx = 10 mm, first 0.5 s: the gate opens 50 mm and the mortar starts
/// to squeeze under it). Reference: the explicit run, converged in dt (a 4x smaller viscous
/// step changed its kinetic energy by < 1e-5 relative). Tolerance 3 % (the issue's): kinetic
/// energy at every output time relative to the explicit one, and x momentum relative to its
/// largest explicit magnitude (it changes sign). Measured with the Laplacian operator: KE
/// within 0.9 %, momentum within 0.7 % (0.30 % and 0.33 % with `sph.wall_pressure_projection`). Before the implicit step corrected the density for its viscous velocity change
/// (docs/equations.md section 12) the implicit kinetic energy was 3-5x too low here.
/// The same with the implicit pressure by the trapezoidal rule (`pressure_theta = 0.5`) at
/// `c dt / h <= 0.25`: measured KE within 0.76 %, momentum within 0.82 % (with the default
/// `laplacian-transpose` operator; 3.4 % at `c dt / h <= 0.5`, where the Laplacian alone gave
/// 2.3 %). Explicit pressure: 0.59 % and 0.62 %. This quasi-static phase is made of
/// small pressure-driven oscillations, so its kinetic energy converges with the step as the
/// rule's phase error does (second order): 0.45 % at `c dt / h <= 0.25`, 11 % at 1 (13 % at
/// theta 0.55), against 9 % for backward Euler at 0.5. The front, which the L-flow cases are
/// judged on, is compared over 5 s in `full_lflow_implicit_matches_explicit`.
#[test]
fn vgm_gate_release_implicit_matches_explicit() {
    let de = explicit_run("series1_vgm", 0.5, "gate");
    for (pressure, acoustic, theta, tag) in [
        (PressureScheme::Explicit, 0.5, 1.0, "gate"),
        (PressureScheme::Implicit, 0.25, 0.5, "gate-ip"),
    ] {
        let di = implicit_run("series1_vgm", 0.5, tag, pressure, Some(acoustic), theta);
        let (ke, ki) = (
            column(&de, "kinetic_energy_J"),
            column(&di, "kinetic_energy_J"),
        );
        let (me, mi) = (
            column(&de, "momentum_x_kg_m_s"),
            column(&di, "momentum_x_kg_m_s"),
        );
        assert_eq!(ke.len(), ki.len());
        assert!(ke.len() >= 11, "{} outputs", ke.len());
        let m_scale = me.iter().map(|r| r.1.abs()).fold(0.0, f64::max);
        assert!(m_scale > 0.0);
        let (mut worst_ke, mut worst_m) = (0.0f64, 0.0f64);
        for k in 1..ke.len() {
            assert!((ke[k].0 - ki[k].0).abs() < 1e-9, "output times");
            worst_ke = worst_ke.max((ki[k].1 - ke[k].1).abs() / ke[k].1);
            worst_m = worst_m.max((mi[k].1 - me[k].1).abs() / m_scale);
        }
        eprintln!(
            "gate release, {pressure:?} pressure (c dt/h <= {acoustic}, theta {theta}): KE within {worst_ke:.4}, momentum within {worst_m:.4}"
        );
        assert!(
            worst_ke < 0.03,
            "{tag}: kinetic energy differs by {worst_ke:.4}"
        );
        assert!(
            worst_m < 0.03,
            "{tag}: x momentum differs by {worst_m:.4} of its scale"
        );
    }
}

/// Issue 5 at full length: pairs of runs to 5 s, the implicit scheme exactly as the L-flow
/// cases ship it (implicit pressure by the trapezoidal rule at their `acoustic_courant`,
/// two-level viscous CG, the `laplacian-transpose` operator) against the explicit scheme, for
/// series 1 (which creeps on its pre-failure viscosity) and series 2 (which fails and flows);
/// the front (`front_m`) within 1 % of the explicit front at every output time, and the flow
/// distance too once it exceeds 5 dx (the README's claim; issue 5 asked for 3 %). Measured (2026-12-14, as
/// shipped: `laplacian-transpose`, `c dt / h <= 2`): series 1 front within 0.34 %, flow
/// distance at 5 s 0.0192 m explicit, 0.0197 m implicit; series 2 front within 0.62 %, flow
/// distance within 0.89 %, 0.3516 m and 0.3508 m at 5 s. At `c dt / h <= 1`: series 1 front
/// within 0.21 %, 0.0195 m at 5 s. With `sph.viscous_operator = "laplacian"`: 0.23 %,
/// 0.2659 m in both. Backward Euler over 0-3 s: 0.26 % at `c dt / h <= 0.5`, 2.2 %
/// at 1, 4.3 % with the step set by the flow speed (and 32 % at 8 s). The test takes about
/// 8 minutes on 1 thread (the two explicit runs):
/// `cargo test --release --test studies -- --ignored lflow::full_`.
#[test]
#[ignore]
fn full_lflow_implicit_matches_explicit() {
    for name in ["series1_vgm", "series2_vgm"] {
        let de = explicit_run(name, 5.0, "full");
        let di = implicit_run(name, 5.0, "full", PressureScheme::Implicit, None, 0.5);
        let (fe, fi) = (column(&de, "front_m"), column(&di, "front_m"));
        assert_eq!(fe.len(), fi.len());
        let worst = fe
            .iter()
            .zip(&fi)
            .map(|(e, i)| (i.1 - e.1).abs() / e.1)
            .fold(0.0, f64::max);
        let (de_d, di_d) = (
            column(&de, "flow_distance_m"),
            column(&di, "flow_distance_m"),
        );
        let worst_d = de_d
            .iter()
            .zip(&di_d)
            .filter(|(e, _)| e.1 > 0.05)
            .map(|(e, i)| (i.1 - e.1).abs() / e.1)
            .fold(0.0, f64::max);
        let (de5, di5) = (de_d.last().expect("row").1, di_d.last().expect("row").1);
        eprintln!(
            "{name}: front within {worst:.4}, flow distance (> 0.05 m) within {worst_d:.4}; \
             flow distance at 5 s: explicit {de5:.4} m, implicit {di5:.4} m"
        );
        assert!(worst < 0.01, "{name}: front differs by {worst:.4}");
        assert!(
            worst_d < 0.01,
            "{name}: flow distance differs by {worst_d:.4}"
        );
    }
}

/// Issue 4's one-command report, end to end at a very coarse resolution (dx = 20 mm, 1 s):
/// `rheosph lflow` runs the nine cases and writes `report.md` with one table row per run, the
/// 13 statements of `lflow::statements` (each yes, no, not decidable or holding by
/// construction, beside the paper's words; the count in the header is theirs; the "why"
/// section derived from the runs: the slip effect as the table measures it) and the PNG plots it
/// links, all present under their usual names. Issue 17 item 5: the report stands alone (the
/// sections a concrete technologist needs, Tables 1-2, the geometry, the resolution warning of
/// a coarse run, no pointers to files outside the report folder).
#[test]
fn lflow_report_end_to_end_coarse() {
    use rheosph_studies::lflow::report::{run_lflow, LflowOptions};
    let dir = out_dir("lflow-report");
    let runs = run_lflow(&LflowOptions {
        out_dir: dir.clone(),
        dx_m: Some(0.02),
        end_time_s: Some(1.0),
        jobs: 2,
        threads_per_job: 1,
        only: Vec::new(),
    })
    .expect("report");
    assert_eq!(runs.len(), 9);
    let md = std::fs::read_to_string(dir.join("report.md")).expect("report.md");
    for (name, _) in CASES {
        assert!(
            md.lines().any(|l| l.starts_with(&format!("| {name} |"))),
            "row of {name}"
        );
        for file in ["summary.json", "timeseries.csv", "particles.pvd"] {
            assert!(
                dir.join("runs").join(name).join(file).exists(),
                "{name}/{file}"
            );
        }
    }
    // The sections of a report that stands alone, in order.
    let mut at = 0;
    for heading in [
        "## The test",
        "## The mortars (Tables 1 and 2)",
        "## How the flow is simulated",
        "## Geometry and its assumptions",
        "## Resolution and its known effect",
        "## Results",
        "## The paper's findings",
        "## Why some findings are not reproduced",
        "## Figures",
        "## The files in this folder",
    ] {
        let k = md[at..]
            .find(&format!("\n{heading}\n"))
            .unwrap_or_else(|| panic!("section {heading:?} missing or out of order"));
        at += k + 1;
    }
    // Nothing outside the report folder is pointed to.
    for outside in ["validation.md", "docs/", "README", ".rs", "cases/"] {
        assert!(!md.contains(outside), "report points to {outside:?}");
    }
    // Tables 1 and 2 (W/C, unit masses, spreads; the VGM, Bingham and slip parameters).
    for row in [
        "| 1 | 0.40 | 2.0 | 0.5 | 258.6 | 646.6 | 1293.2 | 3.2 | 2201.6 | 168 |",
        "| 2 | 0.45 | 2.0 | 0.5 | 281.5 | 625.4 | 1250.9 | 3.1 | 2160.9 | 205 |",
        "| 3 | 0.55 | 2.0 | 0.5 | 322.9 | 587 | 1174 | 2.9 | 2086.8 | 208 |",
        "| 1 | 1538 | 0.2 | 772 | 400 | 0.157 | 0.284 | 2.2 | 2412 | 1254 | 833 | 2 | 100 |",
        "| 2 | 569 | 0.18 | 558 | 150 | 0.054 | 0.121 | 1.5 | 2372 | 379 | 560 | 1 | 40 |",
        "| 3 | 302 | 0.16 | 455 | 90 | 0.03 | 0.062 | 0.7 | 2300 | 111 | 457 | 0.2 | 5 |",
    ] {
        assert!(md.lines().any(|l| l == row), "table row {row:?}");
    }
    // The geometry's assumptions and a coarse run's resolution warning.
    for text in [
        "gives no dimensions",
        "| channel, gate to end wall | 0.9 m | assumed",
        "2.50 l, the paper's 2.5 l",
        "dx = 20.0 mm, 6.2 times coarser than the paper's 3.2 mm",
        "do not converge with the spacing",
    ] {
        assert!(md.contains(text), "report lacks {text:?}");
    }
    let section = md
        .split("## The paper's findings")
        .nth(1)
        .expect("findings section");
    let findings: Vec<&str> = section[..section.find("\n## ").expect("next section")]
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| finding"))
        .collect();
    assert_eq!(findings.len(), 13, "{findings:?}");
    for l in &findings {
        assert_eq!(l.matches(" | ").count(), 4, "five columns: {l}");
        let paper = l.split(" | ").nth(1).expect("the paper's column");
        assert!(
            paper.starts_with('"') && paper.contains("\" (4."),
            "the paper's words with their section: {l}"
        );
        assert!(
            l.ends_with("| yes |")
                || l.ends_with("| **no** |")
                || l.contains("| not decidable: ")
                || l.ends_with("| holds by construction (not counted) |"),
            "verdict: {l}"
        );
    }
    assert_eq!(
        findings
            .iter()
            .filter(|l| l.ends_with("| holds by construction (not counted) |"))
            .count(),
        1,
        "ηt of No.2-3 holds by construction"
    );
    // The count of the header is the table's.
    let yes = findings.iter().filter(|l| l.ends_with("| yes |")).count();
    assert!(
        md.contains(&format!(
            "{yes} of the paper's 12 testable statements reproduced"
        )),
        "header count"
    );
    // "Why": the slip effect as measured, from the runs' own distances.
    let why = md
        .split("## Why some findings are not reproduced")
        .nth(1)
        .expect("why section");
    let why = &why[..why.find("\n## ").expect("next section")];
    for k in 1..=3 {
        let d = |n: &str| {
            runs.iter()
                .find(|r| r.name == n)
                .map(|r| r.summary.final_flow_distance_m)
                .expect("run")
        };
        let (v, n) = (
            d(&format!("series{k}_vgm")),
            d(&format!("series{k}_vgm_noslip")),
        );
        let want = format!("No.{k} {:+.0} %", 100.0 * (n - v) / v);
        assert!(
            why.contains(&want) || !((n - v) / v).is_finite(),
            "{want} in {why}"
        );
    }
    assert!(!why.contains("a few per cent at most"), "{why}");
    assert!(why.contains("How the runs ended"), "{why}");
    // The figures under their usual names, each once, all PNG files.
    let pngs: Vec<&str> = md
        .lines()
        .filter_map(|l| l.strip_prefix("![").and_then(|r| r.split(']').next()))
        .collect();
    let mut want = vec![
        "fig8_flow_distance.png".to_string(),
        "fig9_flow_velocity.png".to_string(),
        "fig12_tau_f_star.png".to_string(),
        "fig12_eta_t.png".to_string(),
    ];
    for k in 1..=3 {
        want.push(format!("fig7_final_shape_series{k}.png"));
        want.push(format!("fig10_series{k}_tau_f_star_t1.00.png"));
        want.push(format!("fig11_series{k}_eta_t_t1.00.png"));
    }
    let mut got: Vec<String> = pngs.iter().map(|p| p.to_string()).collect();
    got.sort();
    want.sort();
    assert_eq!(got, want);
    for p in pngs {
        let bytes = std::fs::read(dir.join(p)).expect("png");
        assert!(bytes.starts_with(b"\x89PNG"), "{p} is a PNG");
    }
}

/// A shipped L-flow case as it ships (the paper's dx 3.2 mm, to 10 s, the stop rule on), at
/// `dx_m` if given; returns (final flow distance (m), flow stop time (s), front at the end wall).
fn shipped_run(name: &str, dx_m: Option<f64>) -> (f64, Option<f64>, bool) {
    let text = CASES
        .iter()
        .find(|c| c.0 == name)
        .map(|c| c.1)
        .expect("case");
    let mut cf = CaseFile::from_toml(text, Path::new(name)).expect("parse");
    cf.case.output.vtk = false;
    if let Some(dx) = dx_m {
        cf.case.dx_m = dx;
    }
    let dir = out_dir(&format!("lflow-full-{name}"));
    let s = run_file(&cf, &dir, None);
    let front = read_timeseries(&dir.join("timeseries.csv"), "front_m").expect("front");
    let end_wall = front.last().expect("rows").1 >= 0.1 + 0.03 + 0.9 - 2.0 * cf.case.dx_m;
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!(
        "{name}: {:.4} m, stop {:?} s, end wall {end_wall}",
        s.final_flow_distance_m, s.flow_stop_time_s
    );
    (s.final_flow_distance_m, s.flow_stop_time_s, end_wall)
}

/// `got` (m) is the README's figure `figure` (m, printed to 1 mm) within the regression band
/// (1 %) plus half the printed figure's last digit (0.5 mm).
fn assert_figure(what: &str, got: f64, figure: f64) {
    assert!(
        (got - figure).abs() < REGRESSION_BAND * figure + 0.0005,
        "{what}: {got:.4} m against the README's {figure} m"
    );
}

/// The README's L-flow figures at the paper's resolution (dx 3.2 mm, the nine shipped cases to
/// 10 s; docs/validation.md "The gate's lower end"): No.1 0.091 m (VGM and Bingham, creeping to
/// 10 s without a flow stop), No.2 0.239 m (VGM, stop 9.35 s) and 0.186 m (Bingham), No.3 0.466
/// and 0.462 m, without slip resistance 0.130 m, 0.771 m and the end wall; so VGM against
/// Bingham +0 %, +28 %, +1 % and the slip resistance +42 % (No.1) and +223 % (No.2). Each
/// distance within 1 % (the regression band) plus 0.5 mm (the figures' rounding), the stop
/// within 0.1 s (two outputs). About 25 minutes on 2 threads (2093 s of run time on one).
#[test]
#[ignore]
fn full_lflow_paper_resolution() {
    let mut d = std::collections::HashMap::new();
    for (name, figure) in [
        ("series1_vgm", 0.091),
        ("series2_vgm", 0.239),
        ("series3_vgm", 0.466),
        ("series1_bingham", 0.091),
        ("series2_bingham", 0.186),
        ("series3_bingham", 0.462),
        ("series1_vgm_noslip", 0.130),
        ("series2_vgm_noslip", 0.771),
    ] {
        let (dist, stop, end_wall) = shipped_run(name, None);
        assert!(!end_wall, "{name} reached the end wall");
        assert_figure(name, dist, figure);
        d.insert(name, (dist, stop));
    }
    let (_, _, end_wall) = shipped_run("series3_vgm_noslip", None);
    assert!(
        end_wall,
        "series3_vgm_noslip no longer reaches the end wall"
    );
    assert_eq!(d["series1_vgm"].1, None, "No.1 VGM creeps to 10 s");
    assert_eq!(d["series1_bingham"].1, None, "No.1 Bingham creeps to 10 s");
    let stop2 = d["series2_vgm"].1.expect("No.2 VGM stops");
    assert!(
        (stop2 - 9.35).abs() <= 0.1 + 1e-9,
        "No.2 VGM stops at {stop2} s"
    );
    // The ratios the README quotes, from the same runs (each within the two distances' bands).
    let ratio = |a: &str, b: &str| d[a].0 / d[b].0 - 1.0;
    for (a, b, quoted) in [
        ("series1_vgm", "series1_bingham", 0.00),
        ("series2_vgm", "series2_bingham", 0.28),
        ("series3_vgm", "series3_bingham", 0.01),
        ("series1_vgm_noslip", "series1_vgm", 0.42),
        ("series2_vgm_noslip", "series2_vgm", 2.23),
    ] {
        let r = ratio(a, b);
        assert!(
            (r - quoted).abs() < 0.03 * (1.0 + quoted) + 0.005,
            "{a} against {b}: {:+.1} %, the README's {:+.0} %",
            100.0 * r,
            100.0 * quoted
        );
    }
}

/// The README's convergence claim: series 2 VGM at half the paper's spacing (dx 1.6 mm) flows
/// 0.239 m and stops at 8.95 s, as at 3.2 mm (0.239 m, 9.35 s; `full_lflow_paper_resolution`).
/// The distance within 1 % plus 0.5 mm, the stop within 0.1 s. About an hour on 2 threads.
#[test]
#[ignore]
fn full_lflow_series2_vgm_at_half_dx() {
    let (dist, stop, end_wall) = shipped_run("series2_vgm", Some(0.0016));
    assert!(!end_wall);
    assert_figure("series2_vgm at dx 1.6 mm", dist, 0.239);
    let stop = stop.expect("stops");
    assert!((stop - 8.95).abs() <= 0.1 + 1e-9, "stops at {stop} s");
}
