//! The L-flow test at coarse resolution (dx = 10 mm, 3 s, the shipped cases) for the default
//! suite: the gate opens, the
//! mortar flows into the channel, the flow distance grows after the gate clears, mass is
//! conserved, no particle leaves the box, and the three series are ordered as in the paper
//! (final distance No.1 < No.2 <= No.3 at equal time). The paper's resolution runs with
//! `rheosph lflow`.

use crate::common;

use common::{out_dir, run_file};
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
    let s = run_file(&case, &dir, None);
    let ts = dir.join("timeseries.csv");
    let dist = read_timeseries(&ts, "flow_distance_m").expect("flow distance");
    let mass = read_timeseries(&ts, "mass_kg").expect("mass");
    assert!(
        mass.iter().all(|m| m.1 == mass[0].1),
        "{name}: mass conserved exactly"
    );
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
    dist
}

/// The coarse runs to 6 s, the shipped reading (a 1.6 mm slip layer, a smooth gate, no tension
/// at the free surface): 0.023, 0.154 and 0.321 m past the gate at 6 s for No.1-3 (session 13;
/// docs/lflow-reading-study.md).
#[test]
fn lflow_coarse_series_ordering() {
    let t = 6.0;
    let d: Vec<f64> = ["series1_vgm", "series2_vgm", "series3_vgm"]
        .iter()
        .map(|n| check_run(n, t).last().expect("rows").1)
        .collect();
    eprintln!("coarse flow distances at {t} s: {d:?}");
    assert!(
        d[0] < d[1] && d[1] <= d[2] + 0.01,
        "ordering No.1 < No.2 <= No.3: {d:?}"
    );
}

/// The L-flow geometry in 3D (coarse case shipped in cases/lflow_3d/): the mortar block is
/// 10 x 25 x 10 particles, the gate moves, one step runs and conserves mass.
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
    let m0: f64 = sim.setup.fluid.mass.iter().sum();
    for _ in 0..3 {
        sim.step(case.end_time_s).expect("step");
    }
    let m1: f64 = sim.setup.fluid.mass.iter().sum();
    assert_eq!(m0, m1);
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
/// the front (`front_m`) within 3 % (the tolerance) of the explicit front at every
/// output time, and the flow distance too once it exceeds 5 dx. Measured (2026-12-14, as
/// shipped: `laplacian-transpose`, `c dt / h <= 2`): series 1 front within 0.34 %, flow
/// distance at 5 s 0.0192 m explicit, 0.0197 m implicit; series 2 front within 0.62 %, flow
/// distance within 0.89 %, 0.3516 m and 0.3508 m at 5 s. At `c dt / h <= 1`: series 1 front
/// within 0.21 %, 0.0195 m at 5 s. With the Laplacian operator (session 5): 0.23 %,
/// 0.2659 m in both. Backward Euler (session 4) over 0-3 s: 0.26 % at `c dt / h <= 0.5`, 2.2 %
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
        assert!(worst < 0.03, "{name}: front differs by {worst:.4}");
        assert!(
            worst_d < 0.03,
            "{name}: flow distance differs by {worst_d:.4}"
        );
    }
}

/// Issue 4's one-command report, end to end at a very coarse resolution (dx = 20 mm, 1 s):
/// `rheosph lflow` runs the nine cases and writes `report.md` with one table row per run, the
/// 17 findings (each yes, no or not decidable, beside the paper's words) and the PNG plots it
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
        "No.2 outruns No.3",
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
    assert_eq!(findings.len(), 17, "{findings:?}");
    for l in &findings {
        assert_eq!(l.matches(" | ").count(), 4, "five columns: {l}");
        let paper = l.split(" | ").nth(1).expect("the paper's column");
        assert!(
            paper.starts_with('"') && paper.contains("\" (4."),
            "the paper's words with their section: {l}"
        );
        assert!(
            l.ends_with("| yes |") || l.ends_with("| **no** |") || l.contains("| not decidable: "),
            "verdict: {l}"
        );
    }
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
