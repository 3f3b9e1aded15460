//! The viscous traction at a free surface: a Newtonian sheet on a free-slip floor stretches at
//! `rho g h / (8 mu)` (plane strain, Trouton viscosity `4 mu`; derivation in
//! `validation_rheology::sheet_stretch_rate_exact` and docs/validation.md, "Viscous sheet").
//! This is the balance that sets how fast the L-flow mortar creeps once it has stopped failing
//! (the pre-failure branch of Eq. 19 is a Newtonian viscosity).

use crate::common;

use common::load;
use rheosph_engine::base::dim::{Tensor, Vector};
use rheosph_engine::case::{Case, Scheme};
use rheosph_engine::forces::{transpose_stress, ViscousOperator};
use rheosph_engine::run::build;
use rheosph_studies::validation::rheology_cases::{viscous_sheet, SheetSample};
use std::path::Path;

/// Largest relative error of the stretching rate against the closed form: 6 %. The largest
/// error is in the start-up after the release from rest (the shipped case: 0.946 of the closed
/// form at 0.1 s, 5.4 %); from 0.2 to 1 s 1.4-4.3 % at dx = 5 mm, 8 particles across the
/// sheet.
const TOLERANCE: f64 = 0.06;

fn worst(samples: &[SheetSample]) -> f64 {
    samples
        .iter()
        .map(|s| (s.stretch_rate_s / s.exact_s - 1.0).abs())
        .fold(0.0, f64::max)
}

/// `T + eta L = 2 eta dev(sym L)` for any L (Eq. 3 with the Laplacian's `eta L`), in 2D and 3D.
#[test]
fn transpose_stress_completes_the_deviatoric_stress() {
    fn check<const D: usize>() {
        let eta = 7.5;
        let l = Tensor::<D>::from_fn(|a, b| 0.3 + 1.7 * a as f64 - 0.9 * b as f64 + (a * b) as f64);
        let full = transpose_stress(eta, &l) + l * eta;
        let sym = (l + l.transpose()) * 0.5;
        let dev = sym - Tensor::<D>::identity() * (sym.trace() / D as f64);
        assert!((full - dev * (2.0 * eta)).norm() < 1e-12 * eta * l.norm());
    }
    check::<2>();
    check::<3>();
}

/// The shipped case (implicit, `laplacian-transpose`): within 6 % of `rho g h/(8 mu)` at every
/// output over 1 s (the sheet thins from 40 to 34 mm).
#[test]
fn viscous_sheet_stretches_at_the_closed_form_rate() {
    let case = load("viscous_sheet_2d.toml");
    let s = viscous_sheet(&case).expect("run");
    assert!(s.len() >= 10);
    let e = worst(&s);
    assert!(e < TOLERANCE, "worst {e:.4}: {s:?}");
    // The sheet thins as dh/dt = -eps h: 40 mm to about 33.7 mm over 1 s.
    let last = s.last().expect("sample");
    assert!(
        last.thickness_m < 0.035 && last.thickness_m > 0.032,
        "{last:?}"
    );
}

/// The explicit scheme with the same operator, over the first 0.2 s (it needs the viscous
/// step limit, 2e-5 s; outputs every 0.05 s): the same tolerance (measured 0.940, 0.946,
/// 0.992, 0.984 of the closed form at 0.05, 0.1, 0.15, 0.2 s).
#[test]
fn viscous_sheet_explicit_matches_too() {
    let mut case = load("viscous_sheet_2d.toml");
    case.sph.scheme = Scheme::ExplicitWcsph;
    case.end_time_s = 0.2;
    case.output_interval_s = 0.05;
    let s = viscous_sheet(&case).expect("run");
    let e = worst(&s);
    assert!(e < TOLERANCE, "worst {e:.4}: {s:?}");
}

/// The Morris Laplacian alone misses the `eta (grad v)^T . n` part of the traction at the free
/// surface and lets the sheet stretch 1.5-1.8 times too fast (why the default operator is
/// `laplacian-transpose`).
#[test]
fn laplacian_alone_stretches_the_sheet_too_fast() {
    let mut case = load("viscous_sheet_2d.toml");
    case.sph.viscous_operator = ViscousOperator::Laplacian;
    case.end_time_s = 0.4;
    let s = viscous_sheet(&case).expect("run");
    for x in &s {
        assert!(x.stretch_rate_s > 1.4 * x.exact_s, "{x:?}");
    }
}

/// The implicit operator with the transposed-gradient term stays symmetric (the condition for
/// CG): `sum_i m_i u_i . a_i(v) = sum_i m_i v_i . a_i(u)` for two arbitrary velocity fields, with
/// no-slip and free-slip walls (tolerance 1e-10 of the terms), and it dissipates:
/// `-sum_i m_i v_i . a_i(v) >= 0`.
#[test]
fn implicit_operator_with_transpose_is_symmetric_and_dissipative() {
    let text = r#"
dimension = 2
dx_m = 0.01
gravity_m_s2 = [0.0, -9.81]
end_time_s = 1.0
output_interval_s = 1.0
[material]
model = "newtonian"
mu_pa_s = 10.0
density_kg_m3 = 1000.0
[sph]
scheme = "implicit"
viscous_operator = "laplacian-transpose"
[[fluid]]
min_m = [0.0, 0.0]
max_m = [0.2, 0.1]
[[walls]]
kind = "panel"
origin_m = [-0.05, 0.0]
edges_m = [[0.4, 0.0]]
condition = "no-slip"
[[walls]]
kind = "panel"
origin_m = [0.0, 0.2]
edges_m = [[0.0, -0.2]]
condition = "free-slip"
[output]
vtk = false
"#;
    let case = Case::from_toml(text, Path::new("t.toml")).expect("case");
    let mut sim = build::<2>(&case, Path::new("t.toml")).expect("build");
    let n = sim.setup.fluid.len();
    let field = |a: f64, b: f64| -> Vec<Vector<2>> {
        (0..n)
            .map(|i| {
                let x = sim.setup.fluid.x[i];
                Vector::<2>::new(
                    (a * x[0] + 3.0 * x[1]).sin() + 0.1 * ((i * 7919) % 13) as f64,
                    (b * x[1] - x[0]).cos() - 0.05 * ((i * 104729) % 11) as f64,
                )
            })
            .collect()
    };
    let (u, v) = (field(31.0, 17.0), field(11.0, 43.0));
    let au = sim.implicit_viscous_acceleration(&u);
    let av = sim.implicit_viscous_acceleration(&v);
    let m = sim.setup.fluid.mass.clone();
    let (mut uav, mut vau, mut scale, mut vav) = (0.0, 0.0, 0.0, 0.0);
    for i in 0..n {
        uav += m[i] * u[i].dot(&av[i]);
        vau += m[i] * v[i].dot(&au[i]);
        vav += m[i] * v[i].dot(&av[i]);
        scale += m[i] * (u[i].norm() * av[i].norm() + v[i].norm() * au[i].norm());
    }
    assert!(
        (uav - vau).abs() < 1e-10 * scale,
        "{uav} vs {vau} (scale {scale})"
    );
    assert!(vav < 0.0, "energy rate {vav}");
}
