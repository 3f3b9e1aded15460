//! `sph.tension = "clip-surface"` (docs/equations.md section 6) on a slumped heap at rest, with
//! the L-flow's solver (implicit viscosity and pressure, trapezoidal rule, acoustic Courant
//! number 2, density diffusion 0.1).

use rheosph_engine::case::{Case, Tension};
use rheosph_engine::solver::Simulation;
use std::path::Path;

const TANK: &str = r#"
name = "bingham_heap_2d"
dimension = 2
dx_m = 0.005
h_over_dx = 1.3
gravity_m_s2 = [0.0, -9.81]
end_time_s = 2.0
output_interval_s = 0.5

[material]
model = "bingham"
density_kg_m3 = 2000.0
tau0_pa = 200.0
eta_b_pa_s = 20.0
beta_s = 10.0

[sph]
density_diffusion = 0.1
scheme = "implicit"

[sph.implicit]
pressure = "implicit"
pressure_theta = 0.5
acoustic_courant = 2.0

[[fluid]]
min_m = [0.0, 0.0]
max_m = [0.1, 0.15]

[[walls]]
name = "tank"
kind = "tank"
min_m = [0.0, 0.0]
max_m = [0.5, 0.3]
open = ["+y"]
condition = "no-slip"
"#;

fn settled(tension: Tension) -> Simulation<2> {
    let mut case = Case::from_toml(TANK, Path::new("tank.toml")).unwrap_or_else(|e| panic!("{e}"));
    case.sph.tension = tension;
    let mut sim = rheosph_engine::run::build::<2>(&case, Path::new("tank.toml"))
        .unwrap_or_else(|e| panic!("{e}"));
    while sim.time_s < 2.0 - 1e-12 {
        sim.step(2.0).unwrap_or_else(|e| panic!("{e}"));
    }
    sim
}

/// (share of particles with p < 0, mean pressure of the bottom row (Pa), front x (m), top y
/// (m), largest speed (m/s)).
fn measure(sim: &Simulation<2>) -> (f64, f64, f64, f64, f64) {
    let f = &sim.setup.fluid;
    let n = f.len();
    let tension = (0..n).filter(|&i| sim.derived[i].p < 0.0).count() as f64 / n as f64;
    let bottom: Vec<f64> = (0..n)
        .filter(|&i| f.x[i][1] < 0.005)
        .map(|i| sim.derived[i].p)
        .collect();
    let max = |v: &mut dyn Iterator<Item = f64>| v.fold(f64::NEG_INFINITY, f64::max);
    (
        tension,
        bottom.iter().sum::<f64>() / bottom.len() as f64,
        max(&mut f.x.iter().map(|x| x[0])),
        max(&mut f.x.iter().map(|x| x[1])),
        max(&mut f.v.iter().map(|v| v.norm())),
    )
}

/// A Bingham column (0.1 m x 0.15 m, tau0 = 200 Pa, rho = 2000 kg/m^3, dx = 5 mm, 600
/// particles) slumps on the floor of a wide tank and comes to rest by 2 s. As the L-flow at
/// rest, Eq. 11 as it is leaves 8.8 % of its particles in tension (the L-flow: 8.4-8.8 % at
/// 3.2 mm), all at the free surface. With `"clip-surface"`: every flagged particle has
/// `p >= 0`, under 5 % of the particles are in tension (the issue's criterion), and the heap is
/// the same (front and top within one dx, the floor row's mean pressure within 2 %).
#[test]
fn clipping_at_the_free_surface_removes_its_tension_and_keeps_the_heap() {
    let allow = settled(Tension::Allow);
    let clip = settled(Tension::ClipSurface);
    let flags = clip.free_surface_flags();
    assert_eq!(flags.len(), clip.n_fluid());
    assert!(flags.iter().any(|&s| s));
    for (i, &s) in flags.iter().enumerate() {
        if s {
            assert!(
                clip.derived[i].p >= 0.0,
                "surface particle {i}: p = {}",
                clip.derived[i].p
            );
        }
    }
    let a = measure(&allow);
    let c = measure(&clip);
    eprintln!("allow {a:?}\nclip-surface {c:?}");
    for m in [a, c] {
        // At rest: slower than the paper's flow-stop speed, 0.015 m/s.
        assert!(m.4 < 0.015, "not at rest: {m:?}");
    }
    // Without the clip the surface is in tension (the test has something to remove).
    assert!(a.0 > 0.05, "allow: {:.1} % in tension", 100.0 * a.0);
    assert!(c.0 < 0.05, "clip-surface: {:.1} % in tension", 100.0 * c.0);
    assert!(
        (c.1 - a.1).abs() < 0.02 * a.1,
        "floor row {} against {} Pa",
        c.1,
        a.1
    );
    assert!(
        (c.2 - a.2).abs() <= 0.005 && (c.3 - a.3).abs() <= 0.005,
        "{c:?} against {a:?}"
    );
}
