//! A Bingham cylinder released on a no-slip floor, 3D (issue 16; validation.md 2.6): the spread
//! (Roussel & Coussot 2005) and the slump (Pashias et al. 1996) of its deposit. Both shipped
//! cases are the quarter x >= 0, y >= 0 between free-slip symmetry planes.
//! docs/validation.md "Slump and spread of a released cylinder (issue 16)".

use crate::common::{case_path, load};
use rheosph_studies::validation::slump::{release, Deposit};

/// The deposit counts as stopped when its 99 % radius and its axis height each move slower
/// than 1 mm/s (the 2D arrest case's threshold).
const ARREST_SPEED_M_S: f64 = 1e-3;

/// ... on average over the last 0.25 s (five output intervals): r99 advances in uneven steps,
/// and over a single 0.05 s interval a deposit spreading at 1.5 mm/s can show none.
const ARREST_WINDOW_S: f64 = 0.25;

/// Runs the shipped case `name` at `dx` to `end` (the case's when None) and measures the
/// deposit; `verbose` prints the history.
fn run(name: &str, dx: Option<f64>, end: Option<f64>, verbose: bool) -> Deposit {
    let mut case = load(name);
    if let Some(dx) = dx {
        case.dx_m = dx;
    }
    if let Some(end) = end {
        case.end_time_s = end;
    }
    case.output.vtk = false;
    let min_time = 0.5;
    let d = release(
        &case,
        &case_path(name),
        ARREST_SPEED_M_S,
        ARREST_WINDOW_S,
        min_time,
        |row| {
            if verbose {
                eprintln!(
                    "t {:.2} s: r99 {:.4} m, axis height {:.4} m, max speed {:.4} m/s",
                    row.0, row.1, row.2, row.3
                );
            }
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    eprintln!(
        "{name} dx {}: {} particles (quarter {}), volume {:.4e} m^3, H {:.4} m; arrested {} at {} s; \
         r99 {:.4} m, footprint {:.4} m, R {:.4} m vs Roussel-Coussot {:.4} m ({:+.2} %, h(0)/R {:.3}); \
         axis height {:.4} m, slump/H {:.4} (from the top {:.4}) vs Pashias as printed (Tresca) {:.4} \
         ({:+.2} % from the top) and with the von Mises criterion {:.4} ({:+.2} % from the top), tau0' {:.4}",
        case.dx_m,
        d.particles,
        d.quarter,
        d.volume_m3,
        d.height0_m,
        d.arrested,
        d.arrest_time_s,
        d.r99_m,
        d.footprint_m,
        d.spread_radius_m(),
        d.spread_radius_exact_m(),
        100.0 * d.spread_error(),
        d.spread_aspect(),
        d.axis_height_m,
        d.slump(),
        d.slump_from_top(),
        d.slump_exact(),
        100.0 * (d.slump_from_top() / d.slump_exact() - 1.0),
        d.slump_exact_von_mises(),
        100.0 * (d.slump_from_top() / d.slump_exact_von_mises() - 1.0),
        d.tau0_dimless(),
    );
    d
}

/// The deposit stopped, and its slump at the axis (`Deposit::slump_from_top`) is within
/// `tolerance` (relative) of Pashias's 1D model for the von Mises material.
fn assert_stopped_at_von_mises_slump(d: &Deposit, tolerance: f64) {
    assert!(d.arrested, "still moving at {} s", d.arrest_time_s);
    let e = d.slump_from_top() / d.slump_exact_von_mises() - 1.0;
    assert!(
        e.abs() < tolerance,
        "slump/H {} vs {} ({:+.2} %)",
        d.slump_from_top(),
        d.slump_exact_von_mises(),
        100.0 * e
    );
}

/// Coarse spread (dx = 4.5 mm, 512 particles in the quarter, about 30 s on one core): the run
/// completes, the deposit stops (1 mm/s) before the end (20 s), and its radius (r99 over the
/// closed form's r99/R = 0.9745) is within 15 % of Roussel & Coussot (2005)'s
/// R = (225 rho g Omega^2/(128 pi^2 tau0))^(1/5) = 0.0905 m. The band: at 4.5 mm the centre of
/// the deposit is 3 particles thick (h(0) = 13.6 mm), and half a particle row on its mean
/// thickness (8/15 h(0) = 7.2 mm) moves R by dx/4 / 7.2 mm = 15 % (R^2 h_mean is the volume).
/// Measured -2.99 %, stopped at 2.8 s (no tension at the free surface, the stop averaged over
/// 0.25 s).
#[test]
fn spread_coarse() {
    let d = run("slump_spread_3d.toml", Some(4.5e-3), None, false);
    assert!(d.quarter);
    assert!(d.arrested, "still moving at {} s", d.arrest_time_s);
    assert!(
        d.spread_error().abs() < 0.15,
        "R {} vs {}",
        d.spread_radius_m(),
        d.spread_radius_exact_m()
    );
}

/// Full resolution of the spread (the shipped dx = 2.25 mm, 4267 particles in the quarter, the
/// centre of the deposit 6 particles thick, h(0)/R = 0.15): R within 5 % of Roussel & Coussot
/// (2005, J. Rheol. 49:705), R = (225 rho g Omega^2/(128 pi^2 tau0))^(1/5), the deposit stopped
/// (1 mm/s over 0.25 s). Measured -4.39 %, stopped at 2.80 s, 26 minutes on one loaded core.
/// `RAYON_NUM_THREADS=1 cargo test --release -p rheosph-studies --test studies
/// slump::full_slump_spread -- --ignored --nocapture` (docs/validation.md "Slump and spread").
#[test]
#[ignore]
fn full_slump_spread() {
    let d = run("slump_spread_3d.toml", None, None, true);
    assert!(d.arrested, "still moving at {} s", d.arrest_time_s);
    assert!(
        d.spread_error().abs() < 0.05,
        "R {} vs {} ({:+.2} %)",
        d.spread_radius_m(),
        d.spread_radius_exact_m(),
        100.0 * d.spread_error()
    );
}

/// Full resolution of the slump (the shipped dx = 3 mm, 1580 particles in the quarter, H = 60
/// mm = 20 dx, R = 30 mm, tau0' = 0.15, eta_b = 50 Pa s, no tension at the free surface; about
/// 5 minutes): the slump at the axis (H minus the top of the fluid within 3 dx of the axis,
/// `Deposit::slump_from_top`: the column below the plug holds less particle volume than its
/// height, docs/validation.md) within 5 % of Pashias, Boger, Summers & Glenister (1996, J.
/// Rheol. 40:1179)'s 1D model for the material simulated: the engine's Bingham model yields by
/// von Mises (Eq. 14's invariant), so a uniaxial stress yields at sqrt(3) tau0, not at the 2 tau0
/// (Tresca) of the printed s' = 1 - 2 tau0' (1 - ln(2 tau0')) = 0.3388; with sqrt(3) in place
/// of 2, s' = 0.3900 (`pashias_slump_for`, docs/validation.md "Slump and spread"). Measured
/// 0.3923, +0.58 % (+15.8 % against the printed form), stopped at 2.55 s.
/// `RAYON_NUM_THREADS=1 cargo test --release -p rheosph-studies --test studies
/// slump::full_slump_pashias -- --ignored --nocapture`.
#[test]
#[ignore]
fn full_slump_pashias() {
    let d = run("slump_pashias_3d.toml", None, None, true);
    assert_stopped_at_von_mises_slump(&d, 0.05);
}

/// Coarse slump (dx 5 mm, H = 12 dx, 336 particles in the quarter, about 30 s on one core): the
/// column stops and its slump at the axis is within 11 % of Pashias et al.'s 1D model for the
/// von Mises material, s' = 1 - sqrt(3) tau0' (1 - ln(sqrt(3) tau0')) = 0.3900. The band: the
/// top is read as the top particle plus dx/2, within dx/2 = 4.2 % of H, 10.7 % of s'. The
/// printed (Tresca) form, 0.3388, lies 13 % below the von Mises form, outside the band.
/// Measured +1.06 %, stopped at 2.1 s (+0.5 % with a stop read over one output interval).
#[test]
fn slump_coarse() {
    let d = run("slump_pashias_3d.toml", Some(5e-3), None, false);
    assert!(d.quarter);
    assert_stopped_at_von_mises_slump(&d, 0.11);
}

/// The quarter between free-slip symmetry planes against the whole cylinder (coarse slump, dx
/// = 5 mm: 336 and 1344 particles, with eta_b = 2 Pa s, which stops in 0.2 s: about 30 s): the slump at the axis and the 99 % radius
/// agree within one particle spacing (dx/H = 0.083 on s', dx on r99). A free-slip wall is a
/// mirror only approximately (its particles carry the extrapolated pressure, not the mirrored
/// fluid), so the two are not identical.
#[test]
fn slump_quarter_matches_full() {
    use rheosph_engine::case::{FluidShapeConfig, FluidShapeKind};
    let dx = 5e-3;
    let mut case = load("slump_pashias_3d.toml");
    case.dx_m = dx;
    case.material.set("eta_b_pa_s", 2.0);
    case.output.vtk = false;
    let settle = |case: &rheosph_engine::case::Case| {
        release(
            case,
            &case_path("slump_pashias_3d.toml"),
            ARREST_SPEED_M_S,
            ARREST_WINDOW_S,
            0.5,
            |_| {},
        )
        .unwrap_or_else(|e| panic!("{e}"))
    };
    let q = settle(&case);
    case.fluid_shapes = vec![FluidShapeConfig {
        shape: FluidShapeKind::Cylinder,
        origin_m: Some(vec![0.0, 0.0, 0.0]),
        axis_m: Some(vec![0.0, 0.0, 1.0]),
        radius_m: Some(0.03),
        bottom_radius_m: None,
        top_radius_m: None,
        height_m: Some(0.06),
        stl: None,
        velocity_m_s: None,
        clip_min_m: None,
        clip_max_m: None,
    }];
    case.walls.truncate(1);
    case.walls[0].origin_m = Some(vec![-0.09, -0.09, 0.0]);
    case.walls[0].edges_m = Some(vec![vec![0.18, 0.0, 0.0], vec![0.0, 0.18, 0.0]]);
    let f = settle(&case);
    eprintln!(
        "quarter: {} particles, slump {:.4} (top {:.4}), r99 {:.4} m, stop {} s; full: {} particles, slump {:.4} (top {:.4}), r99 {:.4} m, stop {} s",
        q.particles, q.slump(), q.slump_from_top(), q.r99_m, q.arrest_time_s, f.particles, f.slump(), f.slump_from_top(), f.r99_m, f.arrest_time_s
    );
    assert!(q.quarter && !f.quarter);
    assert_eq!(4 * q.particles, f.particles);
    assert!((q.volume_m3 - f.volume_m3).abs() < 1e-9 * f.volume_m3);
    assert!(
        (q.slump() - f.slump()).abs() < dx / q.height0_m,
        "{} {}",
        q.slump(),
        f.slump()
    );
    assert!((q.r99_m - f.r99_m).abs() < dx, "{} {}", q.r99_m, f.r99_m);
}
