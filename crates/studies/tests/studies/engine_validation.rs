//! Coarse versions of the engine's validation cases (validation.md section 2), fast enough
//! for the default suite. The full-resolution comparisons run with `rheosph validate`.

use crate::common;

use common::{
    assert_hydrostatic, assert_volume_kept, load, out_dir, run, run_with_volume,
    VOLUME_DRIFT_TOLERANCE,
};
use rheosph_studies::validation::closed_form::{
    front_errors, martin_moyce, poiseuille_exact, profile_l2_errors, read_probe, read_timeseries,
    settled_kinetic_energy_ratio,
};

/// validation.md 2.1: a tank at rest. Source: p = rho g depth. Tolerance: 3 % at every probe
/// point at least 2h below the free surface (top of the fluid block, y = 0.2 m) and 2h above
/// the floor, at t = 0.5, 1 and 2 s; kinetic energy settles (over the last quarter of the run
/// below a tenth of its maximum, `settled_kinetic_energy_ratio`); the volume `sum m/rho` within
/// 1 % of its start (`common::worst_volume_drift`: c0 = 10 sqrt(2 g H) keeps the density within
/// about 1 % of rho0); no particle leaves the tank.
#[test]
fn hydrostatic_2d_coarse() {
    let mut case = load("hydrostatic_2d.toml");
    case.dx_m = 0.01;
    let dir = out_dir("hydro2d");
    let (_, volume) = run_with_volume(&case, &dir, None);
    assert_volume_kept("hydrostatic 2D", &volume, VOLUME_DRIFT_TOLERANCE);
    let h = 1.3 * case.dx_m;
    let samples = read_probe(&dir.join("probes/vertical.csv")).expect("probe");
    for t in [0.5, 1.0, 2.0] {
        assert_hydrostatic(&samples, t, 1, 0.2, 2.0 * h, 10);
    }
    let ke = read_timeseries(&dir.join("timeseries.csv"), "kinetic_energy_J").expect("ke");
    let settled = settled_kinetic_energy_ratio(&ke);
    assert!(
        settled < 0.1,
        "kinetic energy settles: late/max {settled:.3e}"
    );
    let front = read_timeseries(&dir.join("timeseries.csv"), "front_m").expect("front");
    // front_m is the rightmost particle centre + dx/2.
    assert!(
        front.iter().all(|f| f.1 - 0.5 * case.dx_m <= 0.2),
        "no particle beyond the right wall"
    );
}

/// validation.md 2.1 at the shipped resolution (dx = 5 mm, h/dx = 1.3, 1600 particles, 2 s):
/// the tank settles and stays at rest. Source: p = rho g depth, and a fluid at rest stays at
/// rest. Tolerances: the 3 % on the pressure at 2 s; the kinetic energy over the last
/// quarter below a tenth of its maximum (measured 0.036 with `artificial_pressure = 0.05`).
/// The control run without the artificial pressure must show the compressive lattice
/// instability (docs/equations.md "Artificial pressure"): its kinetic energy over 0.6-1.5 s
/// exceeds ten times its largest settling value over 0-0.5 s; with it, the kinetic energy over
/// 0.6-1 s stays below that over 0-0.5 s. Measured values are in docs/validation.md.
#[test]
fn hydrostatic_2d_stays_at_rest() {
    let mut case = load("hydrostatic_2d.toml");
    case.output.vtk = false;
    let dir = out_dir("hydro2d-rest");
    run(&case, &dir, None);
    let samples = read_probe(&dir.join("probes/vertical.csv")).expect("probe");
    assert_hydrostatic(&samples, 2.0, 1, 0.2, 2.6 * case.dx_m, 30);
    let ke = read_timeseries(&dir.join("timeseries.csv"), "kinetic_energy_J").expect("ke");
    let settled = settled_kinetic_energy_ratio(&ke);
    let window = |ke: &[(f64, f64)], a: f64, b: f64| {
        ke.iter()
            .filter(|r| r.0 >= a && r.0 <= b)
            .map(|r| r.1)
            .fold(0.0, f64::max)
    };
    let growth = window(&ke, 0.6, 1.0) / window(&ke, 0.0, 0.5);
    eprintln!("with artificial pressure: late/max {settled:.3e}, growth {growth:.3}");
    assert!(settled < 0.1, "late/max {settled:.3e}");
    assert!(growth < 1.0, "{growth}");

    case.sph.artificial_pressure = 0.0;
    case.end_time_s = 1.5;
    case.probes[0].times_s = vec![1.5];
    let dir = out_dir("hydro2d-rest-control");
    run(&case, &dir, None);
    let ke = read_timeseries(&dir.join("timeseries.csv"), "kinetic_energy_J").expect("ke");
    let growth = window(&ke, 0.6, 1.5) / window(&ke, 0.0, 0.5);
    eprintln!("without: growth {growth:.3}");
    assert!(
        growth > 10.0,
        "the lattice instability no longer shows: {growth}"
    );
}

/// validation.md 2.1 in 3D, coarse (dx = 1 cm, 1000 particles, the case's 1.5 s): 3 % below
/// 2h at 0.5 and 1.5 s; the tank settles (kinetic energy over the last quarter below a tenth
/// of its maximum; measured 2.2e-3 with the case's artificial pressure, 1.7e-2 without: at
/// this resolution the lattice instability does not show within 1.5 s, so this is a settling
/// check; `hydrostatic_2d_stays_at_rest` has the control run).
#[test]
fn hydrostatic_3d_coarse() {
    let mut case = load("hydrostatic_3d.toml");
    case.dx_m = 0.01;
    case.output.vtk = false;
    let dir = out_dir("hydro3d");
    run(&case, &dir, None);
    let samples = read_probe(&dir.join("probes/vertical.csv")).expect("probe");
    for t in [0.5, 1.5] {
        assert_hydrostatic(&samples, t, 2, 0.1, 2.0 * 1.3 * case.dx_m, 3);
    }
    let ke = read_timeseries(&dir.join("timeseries.csv"), "kinetic_energy_J").expect("ke");
    let settled = settled_kinetic_energy_ratio(&ke);
    assert!(settled < 0.1, "late/max {settled:.3e}");
}

/// validation.md 2.2, Morris et al. (1997) start-up Poiseuille at L/40 (Morris' own
/// resolution): L2 error below 2 % at every probe time (the tolerance; measured
/// 0.03-0.18 % since the ghost-velocity distance fix).
#[test]
fn poiseuille_2d_coarse() {
    let mut case = load("poiseuille_2d.toml");
    case.dx_m = 2.5e-5;
    let dir = out_dir("poiseuille");
    run(&case, &dir, None);
    let samples = read_probe(&dir.join("probes/profile.csv")).expect("probe");
    let errs = profile_l2_errors(&samples, 1, 0, 0.0, 1e-3, |y, t| {
        poiseuille_exact(y, t, 1e-3, 2e-4, 1e-6)
    });
    eprintln!("poiseuille L2 errors {errs:?}");
    assert_eq!(errs.len(), 5);
    for (t, e) in errs {
        assert!(e < 0.02, "t = {t}: L2 error {e:.4}");
    }
}

/// validation.md 2.4, Martin & Moyce (1952) at a/20 (half the shipped resolution). Source:
/// the experimental front; tolerance from the issue: mean error below 13 % unshifted and below
/// 4 % at every point after the best shift |s| <= 0.3, for 0.5 <= T <= 3.
#[test]
fn dam_break_2d_coarse() {
    let mut case = load("dam_break_2d.toml");
    case.dx_m = 0.05715 / 20.0;
    case.output.vtk = false;
    let dir = out_dir("dambreak");
    run(&case, &dir, None);
    let a: f64 = 0.05715;
    let scale = (2.0 * 9.81 / a).sqrt();
    let sim: Vec<(f64, f64)> = read_timeseries(&dir.join("timeseries.csv"), "front_m")
        .expect("front")
        .into_iter()
        .map(|(t, x)| (t * scale, x / a))
        .collect();
    let e = front_errors(&sim, &martin_moyce(), 0.5, 3.0, 0.3).expect("overlap");
    assert!(
        e.mean_unshifted < 0.13,
        "mean unshifted error {:.4}",
        e.mean_unshifted
    );
    assert!(
        e.max_shifted < 0.04,
        "max error {:.4} after shift {:.3}",
        e.max_shifted,
        e.best_shift
    );
}

/// The 3D dam break (cases/dam_break_3d.toml: a/10, a slice a/2 wide between free-slip walls,
/// so the same flow as the 2D case) against Martin & Moyce (1952), for 0.5 <= T <= 3: mean
/// error below 13 % unshifted (the 2D test's tolerance) and below 5 % at every point after the
/// best shift |s| <= 0.3 (the 2D test's 4 % at a/20; the shipped 3D case is twice as coarse,
/// measured 6.9 % and 4.83 % after the shift -0.145); the volume `sum m/rho` within 1 % of its
/// start (`common::worst_volume_drift`; measured 0.37 %); nothing beyond the far wall.
#[test]
fn dam_break_3d_front_and_volume() {
    let mut case = load("dam_break_3d.toml");
    case.output.vtk = false;
    let dir = out_dir("dambreak3d");
    let (s, volume) = run_with_volume(&case, &dir, None);
    assert!(s.final_time_s >= 0.162 - 1e-9);
    assert_volume_kept("dam break 3D", &volume, VOLUME_DRIFT_TOLERANCE);
    let a: f64 = 0.05715;
    let front = read_timeseries(&dir.join("timeseries.csv"), "front_m").expect("front");
    assert!(
        front.iter().all(|f| f.1 - 0.5 * case.dx_m <= 6.0 * a),
        "nothing beyond the far wall"
    );
    let scale = (2.0 * 9.81 / a).sqrt();
    let sim: Vec<(f64, f64)> = front.into_iter().map(|(t, x)| (t * scale, x / a)).collect();
    let e = front_errors(&sim, &martin_moyce(), 0.5, 3.0, 0.3).expect("overlap");
    eprintln!(
        "3D dam break: mean unshifted {:.4}, max shifted {:.4} (shift {:.3})",
        e.mean_unshifted, e.max_shifted, e.best_shift
    );
    assert!(
        e.mean_unshifted < 0.13,
        "mean unshifted error {:.4}",
        e.mean_unshifted
    );
    assert!(
        e.max_shifted < 0.05,
        "max error {:.4} after shift {:.3}",
        e.max_shifted,
        e.best_shift
    );
}
