//! Fluid that leaves the domain (docs/case-format.md `[health]`, `leaving_domain`): by default
//! the run stops as diverged; with `"remove"` the particles leave the run at the end of the
//! step, the mass that stays plus the mass removed is the initial mass, and the share removed
//! is bounded by `removed_mass_fraction_max`.

use rheosph_engine::case::{Case, HealthConfig, LeavingDomain};
use rheosph_engine::run::{run_case, RunError, RunOptions};
use std::path::{Path, PathBuf};

/// `cases/outflow_shelf_2d.toml`: a 0.1 m x 0.05 m block of water (dx = 10 mm, 50 particles)
/// on a shelf 0.1 m long in a domain that ends 0.1 m below it; it runs off both ends and falls
/// out of the domain from about 0.25 s on. As shipped it removes them (`leaving_domain =
/// "remove"`, any share of the mass).
const SHELF: &str = include_str!("../../../../cases/outflow_shelf_2d.toml");

fn out_dir(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("rheosph-outflow-{name}-{}", std::process::id()))
}

fn shelf(health: impl FnOnce(&mut HealthConfig)) -> Case {
    let mut case =
        Case::from_toml(SHELF, Path::new("shelf.toml")).unwrap_or_else(|e| panic!("{e}"));
    health(&mut case.health);
    case
}

fn run(name: &str, case: &Case) -> Result<rheosph_engine::run::RunSummary, RunError> {
    let dir = out_dir(name);
    let opts = RunOptions {
        out_dir: dir.clone(),
        threads: Some(1),
        end_time_s: None,
        overwrite: true,
        checkpoint_every_s: None,
    };
    let r = run_case(case, Path::new("shelf.toml"), &opts);
    let _ = std::fs::remove_dir_all(&dir);
    r
}

/// Default: the first particle below the domain stops the run as diverged, naming it.
#[test]
fn leaving_the_domain_stops_the_run_by_default() {
    let case = shelf(|h| *h = HealthConfig::default());
    match run("stop", &case) {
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
    let case = shelf(|_| ());
    assert_eq!(case.health.leaving_domain, LeavingDomain::Remove);
    let s = run("remove", &case).unwrap_or_else(|e| panic!("{e}"));
    let rm = s
        .removed
        .expect("summary.removed with leaving_domain = remove");
    assert!(
        (s.final_time_s - 0.6).abs() < 1e-9,
        "ended at {}",
        s.final_time_s
    );
    assert!(rm.particles > 0, "nothing fell off the shelf");
    assert_eq!(s.fluid_particles + rm.particles, 50);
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
    let case =
        shelf(|h| h.removed_mass_fraction_max = HealthConfig::default().removed_mass_fraction_max);
    match run("bound", &case) {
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
