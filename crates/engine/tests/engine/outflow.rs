//! Fluid that leaves the domain (docs/case-format.md `[health]`, `leaving_domain`): by default
//! the run stops as diverged; with `"remove"` the particles leave the run at the end of the
//! step, the mass that stays plus the mass removed is the initial mass, and the share removed
//! is bounded by `removed_mass_fraction_max`.

use rheosph_engine::case::Case;
use rheosph_engine::run::{run_case, RunError, RunOptions};
use std::path::{Path, PathBuf};

/// A 0.1 m x 0.05 m block of water (dx = 10 mm, 50 particles) on a shelf 0.1 m long (a panel)
/// in a domain that ends 0.1 m below it: the block collapses both ways (`sqrt(2 g H)` = 1 m/s),
/// runs off both ends and falls; a particle falling from the shelf leaves the domain after
/// about 0.15 s of fall. `HEALTH` is replaced by the `[health]` table.
const SHELF: &str = r#"
dimension = 2
dx_m = 0.01
h_over_dx = 1.3
gravity_m_s2 = [0.0, -9.81]
end_time_s = 0.6
output_interval_s = 0.1
[domain]
min_m = [-0.2, -0.1]
max_m = [0.3, 0.2]
[material]
model = "newtonian"
mu_pa_s = 1.0e-3
density_kg_m3 = 1000.0
[sph]
alpha = 0.1
[[fluid]]
min_m = [0.0, 0.0]
max_m = [0.1, 0.05]
[[walls]]
kind = "panel"
origin_m = [0.0, 0.0]
edges_m = [[0.1, 0.0]]
condition = "no-slip"
HEALTH
[output]
vtk = false
"#;

fn out_dir(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("rheosph-outflow-{name}-{}", std::process::id()))
}

fn run(name: &str, health: &str) -> Result<rheosph_engine::run::RunSummary, RunError> {
    let text = SHELF.replace("HEALTH", health);
    let case = Case::from_toml(&text, Path::new("shelf.toml")).unwrap_or_else(|e| panic!("{e}"));
    let dir = out_dir(name);
    let opts = RunOptions {
        out_dir: dir.clone(),
        threads: Some(1),
        end_time_s: None,
        overwrite: true,
        checkpoint_every_s: None,
    };
    let r = run_case(&case, Path::new("shelf.toml"), &opts);
    let _ = std::fs::remove_dir_all(&dir);
    r
}

/// Default: the first particle below the domain stops the run as diverged, naming it.
#[test]
fn leaving_the_domain_stops_the_run_by_default() {
    match run("stop", "") {
        Err(RunError::Diverged(d)) => {
            assert!(d.what.contains("left the domain"), "{}", d.what);
            assert!(d.time_s > 0.1, "left at {} s", d.time_s);
        }
        other => panic!("expected a divergence, got {other:?}"),
    }
}

/// `"remove"`: the run reaches its end time; particles were removed; the fluid's mass in the
/// last row plus the mass removed is the initial mass (50 particles of about 1000 kg/m^3 x
/// dx^2 = 0.1 kg/m each, as the setup makes them) to rounding (1e-12 relative); the removed
/// count is the drop in particles.
#[test]
fn removed_particles_leave_the_run_and_their_mass_is_counted() {
    let s = run(
        "remove",
        "[health]\nleaving_domain = \"remove\"\nremoved_mass_fraction_max = 1.0",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let rm = s.removed.expect("summary.removed with leaving_domain = remove");
    assert!(
        (s.final_time_s - 0.6).abs() < 1e-9,
        "ended at {}",
        s.final_time_s
    );
    assert!(rm.particles > 0, "nothing fell off the shelf");
    assert_eq!(s.fluid_particles + rm.particles, 50);
    let text = SHELF.replace("HEALTH", "");
    let case = Case::from_toml(&text, Path::new("shelf.toml")).unwrap_or_else(|e| panic!("{e}"));
    let setup = rheosph_engine::run::build::<2>(&case, Path::new("shelf.toml"))
        .unwrap_or_else(|e| panic!("{e}"));
    let m0: f64 = setup.setup.fluid.mass.iter().sum();
    assert!((m0 - 5.0).abs() < 0.05, "initial mass {m0}");
    let total = s.last.mass_kg + rm.mass_kg;
    assert!(
        ((total - m0) / m0).abs() < 1e-12,
        "mass {} + removed {} != {m0}",
        s.last.mass_kg,
        rm.mass_kg
    );
    assert!((rm.mass_fraction - rm.mass_kg / m0).abs() < 1e-12);
}

/// `"remove"` with the default bound (5 % of the mass): more of the block falls than that, and
/// the run stops as diverged with a message naming the key.
#[test]
fn removing_more_than_the_bound_diverges() {
    match run("bound", "[health]\nleaving_domain = \"remove\"") {
        Err(RunError::Diverged(d)) => {
            assert!(
                d.what.contains("health.removed_mass_fraction_max"),
                "{}",
                d.what
            );
        }
        other => panic!("expected a divergence, got {other:?}"),
    }
}
