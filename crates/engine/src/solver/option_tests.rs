//! Tests of the numerical options that no shipped case sets (docs/case-format.md documents
//! each as a supported choice): each does what its documentation says, on a shipped case.

use crate::base::kernel::Kernel;
use crate::case::Case;
use crate::setup::Setup;
use crate::solver::Simulation;
use std::path::{Path, PathBuf};

fn shipped(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases")
        .join(name)
}

/// A solver for the shipped 2D case `name` with `edit` applied to its case.
fn sim_of(name: &str, edit: impl FnOnce(&mut Case)) -> Simulation<2> {
    let file = shipped(name);
    let mut case = Case::load(&file).expect("a shipped case");
    edit(&mut case);
    let setup = Setup::<2>::new(&case, &file).expect("a valid case");
    Simulation::new(setup).expect("a solver")
}

/// `sph.cfl` scales the step of Eq. 24: the hydrostatic tank's first step is set by the
/// Courant limit, so halving cfl halves it (to round-off, 1e-12 relative).
#[test]
fn cfl_scales_the_courant_step() {
    let (dt, lim) = sim_of("hydrostatic_2d.toml", |_| {}).next_dt();
    let (half, lim_half) = sim_of("hydrostatic_2d.toml", |c| c.sph.cfl = 0.15).next_dt();
    assert_eq!(lim, lim_half);
    assert!((half - 0.5 * dt).abs() < 1e-12 * dt, "{half:e} vs {dt:e}");
}

/// `sph.expected_speed_m_s` sets the default sound speed `c0 = 10 max(U, sqrt(2 g H))`: the
/// tank's head is 0.2 m (sqrt(2 g H) = 1.981 m/s), so U = 5 m/s gives c0 = 50 m/s, and
/// U = 1 m/s leaves the head's 19.81 m/s (1e-12 relative).
#[test]
fn expected_speed_sets_the_default_sound_speed() {
    let c0 = |u: f64| {
        sim_of("hydrostatic_2d.toml", |c| {
            c.sph.expected_speed_m_s = Some(u)
        })
        .setup
        .eos
        .c0_m_s
    };
    assert!((c0(5.0) - 50.0).abs() < 1e-12 * 50.0, "{}", c0(5.0));
    let head = 10.0 * (2.0 * 9.81 * 0.2f64).sqrt();
    assert!(
        (c0(1.0) - head).abs() < 1e-9 * head,
        "{} vs {head}",
        c0(1.0)
    );
}

/// `lattice_origin_m` shifts the lattice: the particles sit at `origin + (i + 1/2) dx`, so
/// with the origin at dx/4 the lowest fluid particle of the tank (block from 0) is at 3 dx/4
/// (1e-12 m).
#[test]
fn lattice_origin_shifts_the_particles() {
    let sim = sim_of("hydrostatic_2d.toml", |c| {
        c.lattice_origin_m = Some(vec![0.25 * c.dx_m, 0.25 * c.dx_m])
    });
    let dx = sim.setup.dx;
    let lowest = sim
        .setup
        .fluid
        .x
        .iter()
        .map(|x| x[1])
        .fold(f64::INFINITY, f64::min);
    assert!((lowest - 0.75 * dx).abs() < 1e-12, "{lowest}");
}

/// `health.dt_floor_s`: a floor above the natural step stops the first step as diverged,
/// naming the floor.
#[test]
fn a_time_step_below_the_floor_stops_the_run() {
    let (dt, _) = sim_of("hydrostatic_2d.toml", |_| {}).next_dt();
    let mut sim = sim_of("hydrostatic_2d.toml", |c| c.health.dt_floor_s = 2.0 * dt);
    let e = sim.step(f64::INFINITY).expect_err("below the floor");
    assert!(e.what.contains("fell below the floor"), "{}", e.what);
    assert_eq!(sim.step, 0);
}

/// `sph.skin_over_h` sets how often the neighbour lists are rebuilt, not the physics: pairs
/// in the skin beyond the support give zero terms. Over 60 steps of the dam break a thin skin
/// rebuilds more often, and the particles end within 1e-9 dx of the default skin's (only the
/// summation order of the lists differs).
#[test]
fn the_skin_changes_the_rebuilds_not_the_flow() {
    let run = |skin: f64| {
        let mut s = sim_of("dam_break_2d.toml", |c| c.sph.skin_over_h = skin);
        for _ in 0..60 {
            s.step(f64::INFINITY).expect("a step");
        }
        s
    };
    let (thin, thick) = (run(0.02), run(0.3));
    assert!(
        thin.rebuilds > thick.rebuilds,
        "{} vs {}",
        thin.rebuilds,
        thick.rebuilds
    );
    assert_eq!(thin.time_s.to_bits(), thick.time_s.to_bits());
    let by_id = |s: &Simulation<2>| {
        let mut x = vec![crate::base::dim::Vector::<2>::zeros(); s.n_fluid()];
        for (i, &id) in s.setup.fluid.id.iter().enumerate() {
            x[id as usize] = s.setup.fluid.x[i];
        }
        x
    };
    let dx = thin.setup.dx;
    let worst = by_id(&thin)
        .iter()
        .zip(&by_id(&thick))
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9 * dx, "{worst:e} m");
    assert!(thin.setup.kernel.support_radius() > 0.0);
}

/// The implicit scheme's solver controls on the shipped implicit Bingham Poiseuille case:
/// without the coarse level (`coarse_level = false`, block Jacobi alone) and without the
/// Anderson acceleration (`picard_acceleration = false`) the velocities after 5 steps match
/// the defaults' within 10 picard_tolerance (the Picard stop, 1e-4 of the velocity), while a
/// cap of one CG iteration (`max_iterations = 1`) stops the step, naming the cap.
#[test]
fn implicit_solver_controls_change_the_cost_not_the_solution() {
    let run = |edit: &dyn Fn(&mut Case)| {
        let mut s = sim_of("poiseuille_bingham_2d_implicit.toml", |c| edit(c));
        for _ in 0..5 {
            s.step(f64::INFINITY).expect("a step");
        }
        s
    };
    let base = run(&|_| {});
    let vmax = base
        .setup
        .fluid
        .v
        .iter()
        .map(|v| v.norm())
        .fold(0.0, f64::max);
    assert!(vmax > 0.0);
    for (what, edit) in [
        (
            "coarse_level = false",
            &(|c: &mut Case| c.sph.implicit.coarse_level = false) as &dyn Fn(&mut Case),
        ),
        ("picard_acceleration = false", &|c: &mut Case| {
            c.sph.implicit.picard_acceleration = false
        }),
    ] {
        let other = run(edit);
        let worst = base
            .setup
            .fluid
            .v
            .iter()
            .zip(&other.setup.fluid.v)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        assert!(worst < 1e-3 * vmax, "{what}: {worst:e} of {vmax:e} m/s");
    }
    let mut capped = sim_of("poiseuille_bingham_2d_implicit.toml", |c| {
        c.sph.implicit.max_iterations = 1
    });
    let e = capped.step(f64::INFINITY).expect_err("one CG iteration");
    assert!(
        e.what.contains("sph.implicit.max_iterations = 1"),
        "{}",
        e.what
    );
}
