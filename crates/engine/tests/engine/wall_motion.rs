//! A moving wall carries the fluid resting on it (docs/case-format.md `motion`, segments;
//! docs/equations.md "Wall pressure", the `g - a_w` of Adami et al. 2012, Eq. 27).

use rheosph_engine::case::Case;
use rheosph_engine::run::build;
use rheosph_engine::solver::Simulation;
use std::path::Path;

/// A 0.1 m x 0.05 m block of water (dx = 10 mm, 50 particles) in an open tank 0.1 m wide.
/// `MOTION` is replaced by the tank's motion.
const TANK: &str = r#"
dimension = 2
dx_m = 0.01
h_over_dx = 1.3
gravity_m_s2 = [0.0, -9.81]
end_time_s = 0.3
output_interval_s = 0.3
[material]
model = "newtonian"
mu_pa_s = 1.0e-3
density_kg_m3 = 1000.0
[sph]
alpha = 0.1
artificial_pressure = 0.05
[[fluid]]
min_m = [0.0, 0.0]
max_m = [0.1, 0.05]
[[walls]]
kind = "tank"
min_m = [0.0, 0.0]
max_m = [0.1, 0.15]
open = ["+y"]
condition = "no-slip"
MOTION
[output]
vtk = false
"#;

fn sim(motion: &str) -> Simulation<2> {
    let text = TANK.replace("MOTION", motion);
    let case = Case::from_toml(&text, Path::new("test.toml")).unwrap_or_else(|e| panic!("{e}"));
    build::<2>(&case, Path::new("test.toml")).unwrap_or_else(|e| panic!("{e}"))
}

fn centroid_y(s: &Simulation<2>) -> f64 {
    let f = &s.setup.fluid;
    f.x.iter().map(|x| x[1]).sum::<f64>() / f.len() as f64
}

/// The tank rises 20 mm (2 dx): 2 m/s^2 up for 0.1 s, the same down for 0.1 s, then rests
/// for 0.1 s. The fluid's centroid follows the tank: its rise, less that of the same tank at
/// rest (the settling of the column, common to both), is the tank's within 1 mm (dx / 10).
/// The bound: during the rise the effective gravity is `g + a` = 1.2 g, which compresses the
/// 50 mm column by a further `a H^2 / (2 c0^2)`, and the changes of acceleration (at 0, 0.1 and
/// 0.2 s) start an acoustic oscillation of the column of that order; both are a small fraction
/// of dx. A fluid left behind by the wall would lag by the wall's displacement (up to 20 mm) or
/// penetrate it (mm before the repulsion stops it). Measured (2026-12-18): -0.02, -0.05, -0.01
/// mm during the rise, +0.07, +0.15, +0.12 mm at 0.2, 0.25, 0.3 s (after the stop).
#[test]
fn fluid_rides_on_a_rising_tank() {
    let motion = r#"motion = { segments = [
        { acceleration_m_s2 = [0.0, 2.0], duration_s = 0.1 },
        { acceleration_m_s2 = [0.0, -2.0], duration_s = 0.1 },
    ] }"#;
    let mut moving = sim(motion);
    let mut fixed = sim("");
    let (m0, f0) = (centroid_y(&moving), centroid_y(&fixed));
    let law = moving.setup.wall_motion[0].clone().expect("motion");
    let mut worst: f64 = 0.0;
    for target in [0.05, 0.1, 0.15, 0.2, 0.25, 0.3] {
        while moving.time_s < target - 1e-12 {
            moving.step(target).expect("step");
        }
        while fixed.time_s < target - 1e-12 {
            fixed.step(target).expect("step");
        }
        let rise = (centroid_y(&moving) - m0) - (centroid_y(&fixed) - f0);
        let wall = law.displacement(target)[1];
        let err = rise - wall;
        eprintln!(
            "t {target:.2} s: tank {:.4} mm, fluid {:.4} mm, difference {:.4} mm",
            wall * 1e3,
            rise * 1e3,
            err * 1e3
        );
        worst = worst.max(err.abs());
    }
    assert!((law.displacement(0.3)[1] - 0.02).abs() < 1e-15);
    assert!(worst < 1e-3, "largest difference {worst} m");
    // The walls' acceleration reached the wall particles (a_w of the wall pressure): at rest
    // now; during the rise +2 m/s^2.
    assert_eq!(moving.setup.walls.a[0][1], 0.0);
    let mut again = sim(motion);
    again.step(0.05).expect("step");
    assert!(again.setup.walls.a.iter().all(|a| a[1] == 2.0));
}
