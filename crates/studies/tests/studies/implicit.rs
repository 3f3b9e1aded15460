//! The implicit scheme (`[sph] scheme = "implicit"`, crates/engine/src/solver/implicit/) against closed forms and
//! against the explicit scheme, coarse enough for the default suite.

use crate::common;

use common::{load, out_dir, run};
use rheosph_engine::base::dim::Vector;
use rheosph_engine::case::{Case, Scheme};
use rheosph_engine::run::build;
use rheosph_engine::solver::Simulation;
use rheosph_studies::validation::closed_form::{
    poiseuille_exact, profile_l2_errors, read_probe, read_timeseries,
};
use std::path::Path;

fn implicit(mut case: Case) -> Case {
    case.sph.scheme = Scheme::Implicit;
    case
}

fn sim2(case: &Case) -> Simulation<2> {
    build::<2>(case, Path::new("test.toml")).unwrap_or_else(|e| panic!("{e}"))
}

fn advance(sim: &mut Simulation<2>, t_s: f64) {
    while sim.time_s < t_s - 1e-12 {
        sim.step(t_s).unwrap_or_else(|e| panic!("{e}"));
    }
}

/// Row means of `f` over particles binned by y in rows of dx: (y centre, mean).
fn row_means(sim: &Simulation<2>, f: impl Fn(usize) -> f64) -> Vec<(f64, f64)> {
    let s = &sim.setup;
    let dx = s.dx;
    let mut rows: std::collections::BTreeMap<i64, (f64, f64, usize)> = Default::default();
    for i in 0..s.fluid.len() {
        let y = s.fluid.x[i][1];
        let e = rows.entry((y / dx).floor() as i64).or_insert((0.0, 0.0, 0));
        e.0 += y;
        e.1 += f(i);
        e.2 += 1;
    }
    rows.values()
        .map(|&(y, v, n)| (y / n as f64, v / n as f64))
        .collect()
}

/// validation.md 2.2, Morris et al. (1997) start-up Poiseuille at L/40 with the implicit
/// scheme: the closed form of `engine_validation::poiseuille_2d_coarse`, with the implicit
/// scheme's own tolerance, 4 % L2 at every probe time, not the explicit scheme's 2 %: backward
/// Euler at the Courant step (30 times the explicit viscous limit) carries a first-order time
/// error, largest at the first probe time, while the start-up flow changes fastest (measured:
/// 2.0, 1.6, 1.1, 0.6, 0.03 %; the explicit scheme 0.03-0.18 %).
#[test]
fn implicit_poiseuille_2d_coarse() {
    let mut case = implicit(load("poiseuille_2d.toml"));
    case.dx_m = 2.5e-5;
    case.output.vtk = false;
    let dir = out_dir("implicit-poiseuille");
    run(&case, &dir, None);
    let samples = read_probe(&dir.join("probes/profile.csv")).expect("probe");
    let errs = profile_l2_errors(&samples, 1, 0, 0.0, 1e-3, |y, t| {
        poiseuille_exact(y, t, 1e-3, 2e-4, 1e-6)
    });
    assert_eq!(errs.len(), 5);
    for (t, e) in errs {
        assert!(e < 0.04, "t = {t}: L2 error {e:.4}");
    }
    // The viscous limit is gone: the step is the courant one, 30 x the explicit viscous limit
    // 0.125 h^2 / nu = 1.3e-4 s.
    let dt = read_timeseries(&dir.join("timeseries.csv"), "dt_s").expect("dt");
    assert!(dt.last().expect("rows").1 > 3e-3, "{dt:?}");
}

/// Buckingham's steady Bingham Poiseuille profile (validation.md 2.3) for walls at y = +-h.
fn bingham_exact(y: f64, h: f64, g: f64, mu_p: f64, tau0: f64) -> f64 {
    let y0 = (tau0 / g).min(h);
    let a = y.abs().min(h);
    if a <= y0 {
        g / (2.0 * mu_p) * (h - y0).powi(2)
    } else {
        g / (2.0 * mu_p) * (h * h - a * a) - tau0 / mu_p * (h - a)
    }
}

/// validation.md 2.3: steady Poiseuille flow of a Papanastasiou-Bingham fluid
/// (cases/poiseuille_bingham_2d_implicit.toml, 2H/40, beta = 10 s: an explicit step of 1e-7 s,
/// the implicit one 1.9e-4 s). Source: the Buckingham profile. Tolerances from the issue: plug
/// half-width within 5 % (the zero of a straight line fitted to the row-mean shear rate against
/// |y| in the sheared rows, as main's `validation_rheology::bingham_poiseuille`) and row-mean
/// velocity L2 error within 3 %.
#[test]
fn implicit_bingham_poiseuille() {
    let case = load("poiseuille_bingham_2d_implicit.toml");
    let mut sim = sim2(&case);
    advance(&mut sim, case.end_time_s);
    let (h, yc, g, mu_p, tau0) = (0.01, 0.01, 1e4, 10.0, 50.0);
    let u = row_means(&sim, |i| sim.setup.fluid.v[i][0]);
    let (mut num, mut den) = (0.0, 0.0);
    for &(y, ui) in &u {
        let e = bingham_exact(y - yc, h, g, mu_p, tau0);
        num += (ui - e).powi(2);
        den += e * e;
    }
    let l2 = (num / den).sqrt();
    let gd = row_means(&sim, |i| sim.derived[i].gamma_dot);
    let gmax = gd.iter().map(|r| r.1).fold(0.0, f64::max);
    let dx = sim.setup.dx;
    let pts: Vec<(f64, f64)> = gd
        .iter()
        .map(|&(y, g)| ((y - yc).abs(), g))
        .filter(|&(a, g)| a < h - 1.5 * dx && g > 0.25 * gmax)
        .collect();
    assert!(pts.len() >= 3, "{gd:?}");
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let y0 = mx - my / (sxy / sxx);
    let y0_exact = tau0 / g;
    eprintln!("bingham: L2 {l2:.4}, y0 {y0:.5} m (exact {y0_exact})");
    assert!(
        ((y0 - y0_exact) / y0_exact).abs() < 0.05,
        "plug half-width {y0:.5} m, exact {y0_exact} m"
    );
    assert!(l2 < 0.03, "L2 error {l2:.4}");
}

/// A 2D viscous case from TOML (no outputs).
fn case_from(text: &str) -> Case {
    Case::from_toml(text, Path::new("test.toml")).unwrap_or_else(|e| panic!("{e}"))
}

const SHEAR_BLOCK: &str = r#"
dimension = 2
dx_m = 0.01
gravity_m_s2 = [0.0, 0.0]
end_time_s = 1.0
output_interval_s = 1.0
[material]
model = "newtonian"
mu_pa_s = 10.0
density_kg_m3 = 1000.0
[sph]
scheme = "implicit"
sound_speed_m_s = 10.0
hydrostatic_init = false
[[fluid]]
min_m = [0.0, 0.0]
max_m = [0.2, 0.2]
[[walls]]
kind = "panel"
origin_m = [0.0, 0.0]
edges_m = [[0.2, 0.0]]
condition = "no-slip"
[output]
vtk = false
"#;

/// The implicit viscous operator applied to the linear shear v = (a y, 0) over a no-slip wall at
/// y = 0 gives zero viscous force at every particle whose kernel support is complete (fluid plus
/// wall particles): the Morris Laplacian of a linear field vanishes on the lattice by symmetry,
/// and the no-slip ghost velocity is the exact extrapolation of a linear profile through zero
/// at the wall (Morris et al. 1997). The transposed-gradient term of the default operator
/// (`laplacian-transpose`) is the divergence of a uniform stress there, zero as well, but it
/// nests two sums: the neighbours' gradients must be exact too, so "complete support" means
/// 4h from the free sides (2h for the Laplacian alone). Tolerance: 1e-9 of the scale
/// mu a / (rho h) = 0.77 m/s^2 (rounding only).
#[test]
fn viscous_operator_vanishes_on_linear_shear() {
    let mut sim = sim2(&case_from(SHEAR_BLOCK));
    let a = 3.0;
    let v: Vec<Vector<2>> = sim
        .setup
        .fluid
        .x
        .iter()
        .map(|x| Vector::<2>::new(a * x[1], 0.0))
        .collect();
    let acc = sim.implicit_viscous_acceleration(&v);
    let h = 1.3 * 0.01;
    let scale = 10.0 * a / (1000.0 * h);
    // Two nested SPH sums (the transposed-gradient term): 4h from the free sides.
    let reach = 4.0 * h;
    let mut checked = 0;
    for (i, x) in sim.setup.fluid.x.iter().enumerate() {
        // complete support: away from the free sides and the top; next to the wall is fine
        if x[0] > reach && x[0] < 0.2 - reach && x[1] < 0.2 - reach {
            assert!(acc[i].norm() < 1e-9 * scale, "{:?} at {:?}", acc[i], x);
            checked += 1;
        }
    }
    assert!(checked > 100, "{checked}");
    // and it is not trivially zero: a parabola v = (a y^2, 0) gives a_x = nu 2a = 0.06 m/s^2
    // in the interior (Laplacian 2a) within 5 % (the Morris operator is second order).
    let v2: Vec<Vector<2>> = sim
        .setup
        .fluid
        .x
        .iter()
        .map(|x| Vector::<2>::new(a * x[1] * x[1], 0.0))
        .collect();
    let acc2 = sim.implicit_viscous_acceleration(&v2);
    let exact = 10.0 / 1000.0 * 2.0 * a;
    for (i, x) in sim.setup.fluid.x.iter().enumerate() {
        if x[0] > reach && x[0] < 0.2 - reach && x[1] > reach && x[1] < 0.2 - reach {
            assert!(
                ((acc2[i][0] - exact) / exact).abs() < 0.05,
                "{} vs {exact} at {:?}",
                acc2[i][0],
                x
            );
        }
    }
}

/// A decaying shear wave u = U sin(2 pi y / L) in a box periodic in x and y (L = 0.2 m, 20
/// particles per wavelength, nu = 1e-3 m^2/s): with the implicit scheme the kinetic energy never
/// grows from one output to the next (to 1e-12), and it decays as in the explicit scheme, the
/// source here: kinetic-energy ratio at t = 0.5 s within 1 % of the explicit run's (measured
/// 0.03 %). Both schemes decay faster than the Stokes solution exp(-2 nu k^2 t) = 0.373 (0.312
/// at L = 0.2 m; 0.731 against 0.781 at L = 0.4 m): a property of the shared operator and
/// particle setup, not of the implicit time integration, reported rather than tested.
#[test]
fn shear_wave_energy_is_dissipated() {
    let text = r#"
dimension = 2
dx_m = 0.01
gravity_m_s2 = [0.0, 0.0]
end_time_s = 0.5
output_interval_s = 0.05
[domain]
min_m = [0.0, 0.0]
max_m = [0.2, 0.2]
periodic = ["x", "y"]
[material]
model = "newtonian"
mu_pa_s = 1.0
density_kg_m3 = 1000.0
[sph]
scheme = "implicit"
sound_speed_m_s = 5.0
alpha = 0.0
hydrostatic_init = false
[[fluid]]
min_m = [0.0, 0.0]
max_m = [0.2, 0.2]
[output]
vtk = false
"#;
    let ratio = |scheme: Scheme| {
        let mut c = case_from(text);
        c.sph.scheme = scheme;
        let mut sim = sim2(&c);
        let k = 2.0 * std::f64::consts::PI / 0.2;
        for i in 0..sim.setup.fluid.len() {
            let y = sim.setup.fluid.x[i][1];
            sim.setup.fluid.v[i] = Vector::<2>::new(0.05 * (k * y).sin(), 0.0);
        }
        let ke = |s: &Simulation<2>| rheosph_engine::measure::bulk(s).kinetic_energy_j;
        let ke0 = ke(&sim);
        let mut last = ke0;
        for n in 1..=10 {
            advance(&mut sim, 0.05 * n as f64);
            let e = ke(&sim);
            if scheme == Scheme::Implicit {
                assert!(
                    e <= last * (1.0 + 1e-12),
                    "kinetic energy grew: {last:e} -> {e:e}"
                );
            }
            last = e;
        }
        last / ke0
    };
    let (ri, re) = (ratio(Scheme::Implicit), ratio(Scheme::ExplicitWcsph));
    eprintln!("shear wave: KE ratio implicit {ri:.4}, explicit {re:.4}");
    assert!(((ri - re) / re).abs() < 0.01, "{ri} vs {re}");
    assert!(ri < 0.5, "the wave decays: {ri}");
}

/// validation.md 2.1 with the implicit scheme: the hydrostatic tank (cases/hydrostatic_2d.toml
/// at dx = 1 cm) stays at rest with p = rho g depth within 3 % at every probe point 2h below the
/// surface and above the floor, at t = 0.5 and 1 s (the tolerance of
/// `engine_validation::hydrostatic_2d_coarse`); kinetic energy decays.
#[test]
fn implicit_hydrostatic_2d_coarse() {
    let mut case = implicit(load("hydrostatic_2d.toml"));
    case.dx_m = 0.01;
    case.end_time_s = 1.0;
    case.probes[0].times_s = vec![0.5, 1.0];
    case.output.vtk = false;
    let dir = out_dir("implicit-hydro2d");
    run(&case, &dir, None);
    let h = 1.3 * case.dx_m;
    let samples = read_probe(&dir.join("probes/vertical.csv")).expect("probe");
    for t in [0.5, 1.0] {
        common::assert_hydrostatic(&samples, t, 1, 0.2, 2.0 * h, 10);
    }
    let ke = read_timeseries(&dir.join("timeseries.csv"), "kinetic_energy_J").expect("ke");
    let ke_max = ke.iter().map(|r| r.1).fold(0.0, f64::max);
    assert!(ke.last().expect("rows").1 < 0.1 * ke_max);
}

/// A viscous column collapse (Newtonian, mu = 100 Pa s, column 0.05 m x 0.1 m, free-slip tank,
/// dx = 5 mm, Reynolds number about 0.1): the explicit scheme runs at its viscous limit
/// (5.2e-5 s), the implicit one at the courant limit (1.35e-4 s). Source: the explicit run.
/// Tolerance from the issue: the fronts agree within 3 % at every output time once the front
/// has moved more than dx (measured: at most 0.9 %).
#[test]
fn viscous_collapse_implicit_matches_explicit() {
    let case = case_from(common::COLLAPSE);
    let dir_e = out_dir("collapse-explicit");
    run(&case, &dir_e, None);
    let dir_i = out_dir("collapse-implicit");
    run(&implicit(case.clone()), &dir_i, None);
    let fe = read_timeseries(&dir_e.join("timeseries.csv"), "front_m").expect("front");
    let fi = read_timeseries(&dir_i.join("timeseries.csv"), "front_m").expect("front");
    assert_eq!(fe.len(), fi.len());
    let x0 = fe[0].1;
    let mut compared = 0;
    for (e, i) in fe.iter().zip(&fi) {
        assert!((e.0 - i.0).abs() < 1e-9);
        if e.1 - x0 > case.dx_m {
            let rel = (i.1 - e.1) / e.1;
            assert!(
                rel.abs() < 0.03,
                "t = {}: explicit {} m, implicit {} m",
                e.0,
                e.1,
                i.1
            );
            compared += 1;
        }
    }
    assert!(compared >= 15, "{compared}");
    let se = read_timeseries(&dir_e.join("timeseries.csv"), "step").expect("steps");
    let si = read_timeseries(&dir_i.join("timeseries.csv"), "step").expect("steps");
    assert!(si.last().expect("row").1 * 2.0 < se.last().expect("row").1);
}

/// The fallback of the viscous solve (`sph.implicit.transpose_term = "lagged"`: the
/// transposed-gradient term from the last Picard iterate on the right-hand side, the
/// Laplacian alone in the operator, which is positive definite) converges with the Picard
/// passes to the coupled solution: on the viscous collapse above the fronts of the two agree
/// within 0.5 % at every output once the front has moved more than dx (source: the coupled
/// run; the Picard tolerance is 1e-3 of the velocity per step), and the lagged run reports
/// `transpose_lagged` in its solve statistics. Measured: 0.004 %.
#[test]
fn lagged_transpose_term_matches_the_coupled_solve() {
    let case = implicit(case_from(common::COLLAPSE));
    let mut lagged = case.clone();
    lagged.sph.implicit.transpose_term = rheosph_engine::case::TransposeSolve::Lagged;
    let dir_c = out_dir("collapse-coupled");
    run(&case, &dir_c, None);
    let dir_l = out_dir("collapse-lagged");
    run(&lagged, &dir_l, None);
    let fc = read_timeseries(&dir_c.join("timeseries.csv"), "front_m").expect("front");
    let fl = read_timeseries(&dir_l.join("timeseries.csv"), "front_m").expect("front");
    assert_eq!(fc.len(), fl.len());
    let x0 = fc[0].1;
    let mut compared = 0;
    let mut worst = 0.0f64;
    for (c, l) in fc.iter().zip(&fl) {
        if c.1 - x0 > case.dx_m {
            worst = worst.max(((l.1 - c.1) / c.1).abs());
            compared += 1;
        }
    }
    assert!(compared >= 15, "{compared}");
    assert!(
        worst < 0.005,
        "largest front difference {:.3} %",
        100.0 * worst
    );
    let mut sim = sim2(&lagged);
    advance(&mut sim, 0.01);
    assert!(sim.solve_stats().transpose_lagged);
    let mut sim = sim2(&case);
    advance(&mut sim, 0.01);
    assert!(!sim.solve_stats().transpose_lagged);
}

/// The implicit scheme gives bit-identical results with 1 and 2 threads (fixed-chunk dot
/// products, gather loops): the time series of a short collapse match exactly.
#[test]
fn implicit_is_thread_count_independent() {
    let mut case = implicit(case_from(common::COLLAPSE));
    case.end_time_s = 0.05;
    let d1 = out_dir("implicit-1t");
    let d2 = out_dir("implicit-2t");
    run(&case, &d1, Some(1));
    run(&case, &d2, Some(2));
    let a = std::fs::read_to_string(d1.join("timeseries.csv")).expect("ts");
    let b = std::fs::read_to_string(d2.join("timeseries.csv")).expect("ts");
    assert_eq!(a, b);
}

/// Issue 5's Bingham arrest comparison: `cases/arrest_bingham_2d.toml` with Papanastasiou beta
/// = 10 s (the shipped case has 1000 s, whose plateau viscosity would hold the explicit scheme
/// at dt of 1e-7 s), eta_b = 2 Pa s, at dx = 5 mm to 2 s: the explicit scheme at its viscous
/// limit against the implicit viscosity (explicit pressure) and the implicit viscosity and
/// pressure (trapezoidal, `c dt / h <= 2`, as the L-flow cases). Source: the explicit run.
/// Tolerance from the issue: the fronts within 3 % at every output time once the front has
/// moved more than dx.
#[test]
fn bingham_arrest_implicit_matches_explicit() {
    use rheosph_engine::case::PressureScheme;
    let mut case = load("arrest_bingham_2d.toml");
    case.sph.scheme = Scheme::ExplicitWcsph;
    case.sph.implicit.pressure = PressureScheme::Explicit;
    case.material.set("beta_s", 10.0);
    case.dx_m = 0.005;
    case.end_time_s = 2.0;
    case.output_interval_s = 0.1;
    case.output.vtk = false;
    let dir_e = out_dir("arrest-explicit");
    run(&case, &dir_e, None);
    let fe = read_timeseries(&dir_e.join("timeseries.csv"), "front_m").expect("front");
    let mut ip = implicit(case.clone());
    ip.sph.implicit.pressure = PressureScheme::Implicit;
    ip.sph.implicit.pressure_theta = 0.5;
    ip.sph.implicit.acoustic_courant = 2.0;
    for (tag, c) in [("viscosity", implicit(case.clone())), ("both", ip)] {
        let dir_i = out_dir(&format!("arrest-implicit-{tag}"));
        run(&c, &dir_i, None);
        let fi = read_timeseries(&dir_i.join("timeseries.csv"), "front_m").expect("front");
        let worst = common::worst_front_difference(&fe, &fi, case.dx_m);
        eprintln!("arrest, implicit {tag}: front within {worst:.4} of the explicit run");
        assert!(worst < 0.03, "implicit {tag}: front differs by {worst:.4}");
    }
}
