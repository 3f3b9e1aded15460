//! The implicit pressure (`[sph.implicit] pressure = "implicit"`, crates/engine/src/solver/implicit/pressure.rs,
//! docs/equations.md section 13) against closed forms, against the explicit scheme and against
//! its own equation, coarse enough for the default suite.

use crate::common;

use common::{load, out_dir, run};
use rheosph_engine::case::{Case, PressureScheme, Scheme};
use rheosph_engine::run::build;
use rheosph_engine::solver::Simulation;
use rheosph_studies::validation::closed_form::{
    poiseuille_exact, profile_l2_errors, read_probe, read_timeseries,
};
use std::path::Path;

fn implicit_pressure(mut case: Case) -> Case {
    case.sph.scheme = Scheme::Implicit;
    case.sph.implicit.pressure = PressureScheme::Implicit;
    case.output.vtk = false;
    case
}

fn last(dir: &Path, column: &str) -> f64 {
    read_timeseries(&dir.join("timeseries.csv"), column)
        .expect(column)
        .last()
        .expect("rows")
        .1
}

/// validation.md 2.1: the hydrostatic tank (cases/hydrostatic_2d.toml at dx = 1 cm) with the
/// implicit pressure: p = rho g depth within 3 % at every probe point 2h below the surface and
/// above the floor at t = 0.5 and 1 s, kinetic energy decaying, the volume `sum m/rho` within
/// 1 % of its start (`common::worst_volume_drift`; the tolerances of
/// `engine_validation::hydrostatic_2d_coarse`), at `c dt / h <= 2`: at least 5 times fewer
/// steps than the explicit scheme (0.3 h / c = 1.97e-4 s, about 5070 steps to 1 s here).
/// Measured: 0.8 % and 0.9 %, 780 steps. With the step set by the flow speed alone (363 steps)
/// the square lattice rearranges at 0.85 s (kinetic energy 8e-4 J/m, 3.8 % at 1 s), as the
/// explicit lattice does at 0.75 s without the artificial viscosity.
/// The same with density diffusion (`delta = 0.1`, its rate an explicit source in the pressure
/// equation): measured 0.8 % and 1.1 %. And with the theta rule at `pressure_theta = 0.55`
/// (docs/equations.md section 13): the pressure within the same 3 %, and the settling
/// oscillation, which the rule damps only weakly, does not grow (largest kinetic energy over
/// 0.5-1 s at most that over 0-0.5 s; at theta 0.5 it grew from 9e-6 to 1.4e-5 J/m).
#[test]
fn implicit_pressure_hydrostatic_2d_coarse() {
    for (delta, theta) in [(0.0, 1.0), (0.1, 1.0), (0.0, 0.55)] {
        hydrostatic_implicit_pressure(delta, theta);
    }
}

fn hydrostatic_implicit_pressure(delta: f64, theta: f64) {
    let mut case = load("hydrostatic_2d.toml");
    // The artificial pressure is a term of the explicit pressure force (refused with the
    // implicit pressure); this test measured the implicit pressure without it.
    case.sph.artificial_pressure = 0.0;
    let mut case = implicit_pressure(case);
    case.dx_m = 0.01;
    case.end_time_s = 1.0;
    case.probes[0].times_s = vec![0.5, 1.0];
    case.sph.implicit.acoustic_courant = 2.0;
    case.sph.implicit.pressure_theta = theta;
    case.sph.density_diffusion = delta;
    let dir = out_dir(&format!("ip-hydro2d-{delta}-{theta}"));
    let (_, volume) = common::run_with_volume(&case, &dir, None);
    common::assert_volume_kept(
        &format!("implicit pressure, delta {delta}, theta {theta}"),
        &volume,
        common::VOLUME_DRIFT_TOLERANCE,
    );
    let h = 1.3 * case.dx_m;
    let samples = read_probe(&dir.join("probes/vertical.csv")).expect("probe");
    for t in [0.5, 1.0] {
        let errs = rheosph_studies::validation::closed_form::hydrostatic_errors(
            &samples,
            t,
            1,
            0.2,
            0.0,
            1000.0 * 9.81,
            2.0 * h,
        );
        assert!(errs.len() >= 10, "{errs:?}");
        for (y, e) in &errs {
            assert!(
                e.abs() < 0.03,
                "delta {delta}, theta {theta}, t = {t}: pressure error {e:.4} at y = {y}"
            );
        }
    }
    let ke = read_timeseries(&dir.join("timeseries.csv"), "kinetic_energy_J").expect("ke");
    let ke_max = ke.iter().map(|r| r.1).fold(0.0, f64::max);
    if theta == 1.0 {
        // Backward Euler damps the settling oscillation.
        assert!(ke.last().expect("rows").1 < 0.1 * ke_max, "{ke:?}");
    } else {
        // The trapezoidal rule conserves the acoustic energy of a linear wave: the settling
        // oscillation persists (the artificial viscosity alone damps it) but must not grow.
        let max_in = |a: f64, b: f64| {
            ke.iter()
                .filter(|r| r.0 > a && r.0 <= b)
                .map(|r| r.1)
                .fold(0.0, f64::max)
        };
        assert!(max_in(0.5, 1.0) <= max_in(0.0, 0.5), "{ke:?}");
    }
    let steps = last(&dir, "step");
    assert!(steps < 5070.0 / 5.0, "{steps} steps");
}

/// validation.md 2.2, Morris et al. (1997) start-up Poiseuille at L/40 with the implicit
/// pressure and viscosity: the closed form within the implicit scheme's 4 % L2 tolerance at
/// every probe time (`implicit::implicit_poiseuille_2d_coarse` says why it is not the explicit
/// scheme's 2 %).
#[test]
fn implicit_pressure_poiseuille_2d_coarse() {
    let mut case = implicit_pressure(load("poiseuille_2d.toml"));
    case.dx_m = 2.5e-5;
    let dir = out_dir("ip-poiseuille");
    run(&case, &dir, None);
    let samples = read_probe(&dir.join("probes/profile.csv")).expect("probe");
    let errs = profile_l2_errors(&samples, 1, 0, 0.0, 1e-3, |y, t| {
        poiseuille_exact(y, t, 1e-3, 2e-4, 1e-6)
    });
    assert_eq!(errs.len(), 5);
    for (t, e) in errs {
        assert!(e < 0.04, "t = {t}: L2 error {e:.4}");
    }
}

fn collapse() -> Case {
    Case::from_toml(common::COLLAPSE, Path::new("collapse.toml")).unwrap_or_else(|e| panic!("{e}"))
}

/// The viscous column collapse of `implicit::viscous_collapse_implicit_matches_explicit`
/// (mu = 100 Pa s, Reynolds number about 0.1) with the implicit pressure and its default
/// acoustic Courant number 0.5, and with the step set by the flow speed alone
/// (`acoustic_courant = 100`). Source: the explicit run at its viscous limit. Tolerance (the
/// issue's): fronts within 3 % at every output time once the front has moved more than dx.
#[test]
fn viscous_collapse_implicit_pressure_matches_explicit() {
    let base = collapse();
    let dir_e = out_dir("ip-collapse-explicit");
    run(&base, &dir_e, None);
    let fe = read_timeseries(&dir_e.join("timeseries.csv"), "front_m").expect("front");
    let steps_e = last(&dir_e, "step");
    for courant in [0.5, 100.0] {
        let mut case = implicit_pressure(base.clone());
        case.sph.implicit.acoustic_courant = courant;
        let dir_i = out_dir(&format!("ip-collapse-{courant}"));
        run(&case, &dir_i, None);
        let fi = read_timeseries(&dir_i.join("timeseries.csv"), "front_m").expect("front");
        let worst = common::worst_front_difference(&fe, &fi, base.dx_m);
        let steps_i = last(&dir_i, "step");
        eprintln!(
            "collapse, acoustic Courant {courant}: fronts within {worst:.4}, {steps_i} steps against {steps_e}"
        );
        assert!(worst < 0.03, "acoustic Courant {courant}: {worst:.4}");
        assert!(steps_i * 4.0 < steps_e, "{steps_i} vs {steps_e}");
    }
}

/// The pressure solve satisfies its own equation: after one step from a disturbed state (a
/// column released in a tank), the density change of every particle equals the linearised
/// Eq. 11 between the start-of-step pressure and the solved one, `rho^{n+1} - rho^n = (p^theta -
/// p(rho^n)) / (theta c^2)` up to the solve's residual (`p^theta = theta p^{n+1} + (1 - theta)
/// p^n` is the pressure the solve returns; docs/equations.md section 13), for backward Euler
/// (theta = 1) and the trapezoidal rule (theta = 1/2), a Newtonian fluid with no viscous
/// correction (mu tiny) and no density diffusion. Tolerance: 1e-6 rho0 per particle, ten times
/// the tight solve tolerance (1e-8 RMS) allows for its largest local residual.
#[test]
fn pressure_solve_satisfies_its_equation() {
    for theta in [1.0, 0.5] {
        let mut case = implicit_pressure(collapse());
        case.material.set("mu_pa_s", 1e-6);
        case.sph.implicit.pressure_tolerance = 1e-8;
        case.sph.implicit.pressure_theta = theta;
        let mut sim: Simulation<2> =
            build::<2>(&case, Path::new("collapse.toml")).unwrap_or_else(|e| panic!("{e}"));
        sim.step(1.0).unwrap_or_else(|e| panic!("{e}"));
        let rho0 = sim.setup.eos.rho0_kg_m3;
        let f = &sim.setup.fluid;
        let mut rho_n = vec![0.0; f.len()];
        for (i, &id) in f.id.iter().enumerate() {
            rho_n[id as usize] = f.rho[i];
        }
        let eos = sim.setup.eos;
        sim.step(1.0).unwrap_or_else(|e| panic!("{e}"));
        let p = sim
            .last_pressure_solution()
            .expect("implicit pressure")
            .to_vec();
        let stats = sim.solve_stats();
        assert!(stats.pressure_iterations > 0 && stats.pressure_residual <= 1e-8);
        // The solve ran after any reordering of the step: p, rho and id are aligned.
        let f = &sim.setup.fluid;
        let mut worst = 0.0f64;
        let mut change = 0.0f64;
        for (i, &r_new) in f.rho.iter().enumerate() {
            let r0 = rho_n[f.id[i] as usize];
            let c = eos.sound_speed(r0);
            let predicted = r0 + (p[i] - eos.pressure(r0)) / (theta * c * c);
            worst = worst.max((r_new - predicted).abs() / rho0);
            change = change.max((r_new - r0).abs() / rho0);
        }
        eprintln!(
            "theta {theta}: pressure equation worst {worst:.3e} rho0 (largest change {change:.3e})"
        );
        assert!(
            change > 1e-5,
            "the step must change the density: {change:e}"
        );
        assert!(worst < 1e-6, "theta {theta}: {worst:e}");
    }
}

/// The implicit pressure gives bit-identical results with 1 and 2 threads (fixed-chunk dot
/// products in BiCGSTAB, gather loops).
#[test]
fn implicit_pressure_is_thread_count_independent() {
    let mut case = implicit_pressure(collapse());
    case.end_time_s = 0.05;
    let d1 = out_dir("ip-1t");
    let d2 = out_dir("ip-2t");
    run(&case, &d1, Some(1));
    run(&case, &d2, Some(2));
    let a = std::fs::read_to_string(d1.join("timeseries.csv")).expect("ts");
    let b = std::fs::read_to_string(d2.join("timeseries.csv")).expect("ts");
    assert_eq!(a, b);
}

/// Case checks: XSPH is refused with the implicit pressure, and an acoustic Courant number, a
/// pressure tolerance or a theta out of range names its key.
#[test]
fn implicit_pressure_case_errors_name_the_key() {
    fn refused(case: &Case) -> String {
        build::<2>(case, Path::new("c.toml"))
            .err()
            .expect("refused")
            .to_string()
    }
    let mut case = implicit_pressure(collapse());
    case.sph.xsph_epsilon = 0.5;
    let e = refused(&case);
    assert!(e.contains("sph.xsph_epsilon"), "{e}");
    let mut case = implicit_pressure(collapse());
    case.sph.implicit.acoustic_courant = 0.0;
    let e = refused(&case);
    assert!(e.contains("sph.implicit.acoustic_courant"), "{e}");
    let mut case = implicit_pressure(collapse());
    case.sph.implicit.pressure_tolerance = 0.5;
    let e = refused(&case);
    assert!(e.contains("sph.implicit.pressure_tolerance"), "{e}");
    let mut case = implicit_pressure(collapse());
    case.sph.implicit.pressure_theta = 0.4;
    let e = refused(&case);
    assert!(
        e.contains("sph.implicit.pressure_theta") && e.contains("0.4") && e.contains("[0.5, 1]"),
        "{e}"
    );
}
