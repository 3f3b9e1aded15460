//! The optional corrections of the SPH operators and the step cap against their defining
//! properties (docs/equations.md "Kernel-gradient correction of the shear rate" and "Density
//! diffusion"; docs/case-format.md `max_dt_s`).

use rheosph_engine::base::dim::Vector;
use rheosph_engine::case::Case;
use rheosph_engine::run::build;
use rheosph_engine::solver::Simulation;
use std::path::Path;

/// A 0.2 m x 0.2 m block of a Newtonian fluid on a no-slip floor, free on the other sides.
const BLOCK: &str = r#"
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

fn sim_from(text: &str, edit: impl FnOnce(&mut Case)) -> Simulation<2> {
    let mut case = Case::from_toml(text, Path::new("test.toml")).unwrap_or_else(|e| panic!("{e}"));
    edit(&mut case);
    build::<2>(&case, Path::new("test.toml")).unwrap_or_else(|e| panic!("{e}"))
}

/// The shear rate of the simple shear u = (a y, 0) at the particles of the top row (the free
/// surface, away from the side corners), with and without the correction.
fn top_row_shear_rates(correct: bool) -> Vec<f64> {
    let mut sim = sim_from(BLOCK, |c| c.sph.shear_rate_correction = correct);
    let a = 3.0;
    let n = sim.n_fluid();
    for i in 0..n {
        let y = sim.setup.fluid.x[i][1];
        sim.setup.fluid.v[i] = Vector::<2>::new(a * y, 0.0);
    }
    sim.evaluate();
    let reach = 2.0 * 1.3 * 0.01;
    (0..n)
        .filter(|&i| {
            let x = sim.setup.fluid.x[i];
            x[1] > 0.19 && x[0] > reach && x[0] < 0.2 - reach
        })
        .map(|i| sim.derived[i].gamma_dot / a)
        .collect()
}

/// Bonet & Lok (1999): `L M^-1` is exact for a linear velocity field on any particle set, so at
/// the free surface the corrected shear rate of u = (a y, 0) is a (Eq. 14) to rounding
/// (tolerance 1e-9 relative). Without the correction the cut kernel gives far less (measured
/// about 0.6 a): the test would fail if the correction did nothing.
#[test]
fn corrected_shear_rate_is_exact_at_the_free_surface() {
    let plain = top_row_shear_rates(false);
    let corrected = top_row_shear_rates(true);
    assert!(corrected.len() >= 10, "{} particles", corrected.len());
    for r in &corrected {
        assert!((r - 1.0).abs() < 1e-9, "corrected gamma_dot / a = {r}");
    }
    let worst_plain = plain.iter().map(|r| (r - 1.0).abs()).fold(0.0, f64::max);
    eprintln!("plain gamma_dot / a at the surface: {plain:?}");
    assert!(
        worst_plain > 0.1,
        "plain shear rate already exact: {worst_plain}"
    );
}

/// A tank of water at rest under gravity (hydrostatic initial densities, no-slip walls).
const TANK: &str = r#"
dimension = 2
dx_m = 0.01
gravity_m_s2 = [0.0, -9.81]
end_time_s = 1.0
output_interval_s = 1.0
[material]
model = "newtonian"
mu_pa_s = 1.0e-3
density_kg_m3 = 1000.0
[sph]
density_diffusion = 0.1
[[fluid]]
min_m = [0.0, 0.0]
max_m = [0.2, 0.2]
[[walls]]
kind = "tank"
min_m = [0.0, 0.0]
max_m = [0.2, 0.3]
open = ["+y"]
condition = "no-slip"
[output]
vtk = false
"#;

/// Density diffusion with the hydrostatic part removed (Fourtakas et al. 2019): at rest, with
/// the hydrostatic densities of Eq. 11, the continuity rate stays zero (the term sees only the
/// departure from hydrostatics; tolerance 1e-3 of the rate a 1 kg/m^3 bump produces). A bump
/// of 1 kg/m^3 on one particle is diffused: its rate is negative, its neighbours' positive,
/// and the volume-weighted sum of the rates it causes is zero (the pairwise form conserves
/// sum V rho) to 1e-6 of the bump's rate (measured 1e-7: the bumped particle's own
/// hydrostatic term, rho_i g / c_i^2, moves with its density).
#[test]
fn density_diffusion_ignores_hydrostatics_and_smooths_a_bump() {
    let mut sim = sim_from(TANK, |_| {});
    let n = sim.n_fluid();
    let at_rest: Vec<f64> = (0..n).map(|i| sim.derived[i].drho).collect();
    // the particle nearest the tank centre
    let centre = (0..n)
        .min_by(|&a, &b| {
            let d = |i: usize| (sim.setup.fluid.x[i] - Vector::<2>::new(0.1, 0.1)).norm();
            d(a).total_cmp(&d(b))
        })
        .expect("particles");
    sim.setup.fluid.rho[centre] += 1.0;
    sim.evaluate();
    let bumped: Vec<f64> = (0..n).map(|i| sim.derived[i].drho - at_rest[i]).collect();
    let scale = bumped[centre].abs();
    assert!(
        bumped[centre] < 0.0,
        "the bump must decay: {}",
        bumped[centre]
    );
    let worst_rest = at_rest.iter().map(|r| r.abs()).fold(0.0, f64::max);
    assert!(
        worst_rest < 1e-3 * scale,
        "rate at rest {worst_rest:e} vs bump {scale:e}"
    );
    let f = &sim.setup.fluid;
    let sum: f64 = (0..n).map(|i| f.mass[i] / f.rho[i] * bumped[i]).sum();
    let raised = (0..n).filter(|&i| i != centre && bumped[i] > 0.0).count();
    let vol = 0.01 * 0.01;
    assert!(raised >= 8, "{raised} neighbours raised");
    assert!(sum.abs() < 1e-6 * vol * scale, "sum V drho = {sum:e}");
}

/// `sph.max_dt_s` caps the step of Eqs. 24-25 and names itself as the limit; a cap above the
/// natural step changes nothing. Source: the definition in docs/case-format.md.
#[test]
fn max_dt_caps_the_step_and_names_the_limit() {
    use rheosph_engine::solver::timestep::DtLimit;
    let natural = sim_from(BLOCK, |_| {}).next_dt();
    assert_ne!(natural.1, DtLimit::Max);
    let capped = sim_from(BLOCK, |c| c.sph.max_dt_s = Some(0.25 * natural.0)).next_dt();
    assert_eq!(capped, (0.25 * natural.0, DtLimit::Max));
    let loose = sim_from(BLOCK, |c| c.sph.max_dt_s = Some(4.0 * natural.0)).next_dt();
    assert_eq!(loose, natural);
    let mut sim = sim_from(BLOCK, |c| c.sph.max_dt_s = Some(0.25 * natural.0));
    sim.step(1.0).expect("step");
    assert_eq!(sim.dt_limit, DtLimit::Max);
    assert!((sim.dt_s - 0.25 * natural.0).abs() < 1e-15);
}
