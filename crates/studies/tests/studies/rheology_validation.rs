//! Coarse versions of the rheology and wall-law validation cases (the fresh-concrete rheology
//! issue), fast enough for the default suite. Full resolution: `rheosph validate`.

use crate::common;

use common::load;
use rheosph_engine::model::walls::slip::SlipLaw;
use rheosph_engine::model::walls::WallCondition;
use rheosph_studies::validation::rheology_cases::{
    arrest, bingham_poiseuille, couette_vgm, gate_release, slip_block, SlipBlock,
};

/// Eq. 20 closed form: the terminal slip velocity within 3 % (the slip-block tests' tolerance).
fn assert_terminal_slip(r: &rheosph_studies::validation::rheology_cases::SlipBlock) {
    let e = (r.v_slip_m_s - r.v_expected_m_s) / r.v_expected_m_s;
    assert!(
        e.abs() < 0.03,
        "slip velocity {} vs {}",
        r.v_slip_m_s,
        r.v_expected_m_s
    );
}

/// validation.md 2.3: the plug half-width within 5 % (the tolerance).
fn assert_plug_width(r: &rheosph_studies::validation::rheology_cases::BinghamPoiseuille) {
    let e = (r.y0_m - r.y0_exact_m) / r.y0_exact_m;
    assert!(
        e.abs() < 0.05,
        "plug half-width {:.4e} m vs {:.4e} m",
        r.y0_m,
        r.y0_exact_m
    );
}

/// validation.md 2.3: steady Bingham Poiseuille (Buckingham), coarse 2H/20 (the shipped case,
/// 2H/40, runs in `full_bingham_poiseuille`). Plug half-width within 5 % (the issue's
/// tolerance). Profile: the bound is the analytic profile's own uncertainty at this resolution:
/// the no-slip wall lies dx/2 beyond the last fluid row, and where between the two the ghost
/// velocities' extrapolation puts the zero of the velocity is known to half that, dx/4; the
/// bound is the L2 distance, over the same rows, between the Buckingham profile of the channel
/// and that of a channel dx/4 wider (computed here: about 10 % at 2H/20). Measured 6.7 %.
#[test]
fn bingham_poiseuille_coarse() {
    use rheosph_studies::validation::rheology_cases::bingham_poiseuille_exact;
    let mut case = load("poiseuille_bingham_2d.toml");
    case.dx_m *= 2.0;
    case.end_time_s = 0.04;
    case.probes.clear();
    let r = bingham_poiseuille(&case).expect("run");
    eprintln!("{r:#?}");
    assert!(r.unsteadiness < 0.01, "steady: {:.3e}", r.unsteadiness);
    assert_plug_width(&r);
    let block = &case.fluid[0];
    let h = 0.5 * (block.max_m[1] - block.min_m[1]);
    let g = 1000.0 * case.gravity_m_s2[0];
    let (tau0, mu_p) = (
        case.material
            .param("tau0_pa")
            .and_then(|v| v.number())
            .expect("tau0"),
        case.material
            .param("eta_b_pa_s")
            .and_then(|v| v.number())
            .expect("eta_b"),
    );
    let (num, den) = r.profile.iter().fold((0.0, 0.0), |(n, d), &(y, _, ue)| {
        let wider = bingham_poiseuille_exact(y, h + 0.25 * case.dx_m, g, mu_p, tau0);
        (n + (wider - ue).powi(2), d + ue * ue)
    });
    let bound = (num / den).sqrt();
    eprintln!("profile L2 {:.4}, bound {bound:.4}", r.l2_error);
    assert!(
        r.l2_error < bound,
        "profile L2 {:.4} (bound {bound:.4})",
        r.l2_error
    );
}

/// Murata's law (Eq. 20): a layer driven by tau_drive = rho F_x H = 200 Pa on a wall with
/// tau_sy = 100 Pa, eta_s = 1000 Pa s/m slides at (tau_drive - tau_sy)/eta_s = 0.1 m/s
/// (closed form; tolerance 3 %: the time constant rho H/eta_s = 0.1 s leaves e^-6 after 0.6 s).
/// Coarse dx = 10 mm (the shipped case: 5 mm).
#[test]
fn slip_block_terminal_velocity() {
    let mut case = load("slip_block_2d.toml");
    case.dx_m = 0.01;
    let r = slip_block::<2>(&case).expect("run");
    eprintln!("{r:?}");
    assert_terminal_slip(&r);
}

/// The slip block with Eq. 20 as printed (`slip_law = "pa-s-over-delta"`, eta_s in Pa s):
/// `v = (tau_drive - tau_sy) delta / eta_s` (closed form) within the Pa s/m test's 3 %.
fn slip_block_pa_s(slip_layer_m: Option<f64>, eta_s: f64, implicit: bool) -> SlipBlock {
    let mut case = load("slip_block_2d.toml");
    case.dx_m = 0.01;
    case.walls[0].condition = WallCondition::Murata {
        tau_sy_pa: 100.0,
        eta_s,
        slip_law: SlipLaw::PaSOverDelta,
        slip_layer_m,
    };
    if implicit {
        case.sph.scheme = rheosph_engine::case::Scheme::Implicit;
    }
    let r = slip_block::<2>(&case).expect("run");
    eprintln!("{:?} {:?} {:?}", r.delta_m, r.v_slip_m_s, r.v_expected_m_s);
    assert_terminal_slip(&r);
    r
}

/// Pa s law with the SPH delta (the first row's wall distance, dx/2 = 5 mm at dx = 10 mm):
/// eta_s = 5 Pa s gives eta_s/delta = 1000 Pa s/m, the Pa s/m case's 0.1 m/s; the delta the
/// closed form uses is the measured mean wall distance of the first row, which must be dx/2
/// within 2 % (the layer stays in place).
#[test]
fn slip_block_pa_s_over_delta_sph_delta() {
    let r = slip_block_pa_s(None, 5.0, false);
    let d = r.delta_m.expect("delta");
    assert!((d - 0.005).abs() < 0.02 * 0.005, "delta {d}");
}

/// Pa s law with a physical slip layer, delta = 2 mm, eta_s = 2 Pa s: 0.1 m/s.
#[test]
fn slip_block_pa_s_over_delta_slip_layer() {
    let r = slip_block_pa_s(Some(0.002), 2.0, false);
    assert_eq!(r.delta_m, Some(0.002));
}

/// The implicit scheme's Murata drag (backward Euler) with the Pa s law and the SPH delta:
/// the same closed form and tolerance.
#[test]
fn slip_block_pa_s_over_delta_implicit() {
    slip_block_pa_s(None, 5.0, true);
}

/// The slip block in 3D (periodic in x and z, dx = 10 mm): the same closed form and tolerance.
#[test]
fn slip_block_terminal_velocity_3d() {
    let case = load("slip_block_3d.toml");
    let r = slip_block::<3>(&case).expect("run");
    eprintln!("{r:?}");
    assert_terminal_slip(&r);
}

/// Eq. 20 below the slip yield stress: tau_drive = 80 Pa < tau_sy = 100 Pa, so the wall row
/// must not slip at all (|v_slip| < 1e-6 m/s, 1e-5 of the sliding case's velocity).
#[test]
fn slip_block_sticks_below_tau_sy() {
    let mut case = load("slip_block_2d.toml");
    case.dx_m = 0.01;
    case.gravity_m_s2[0] = 0.8;
    case.end_time_s = 0.3;
    let r = slip_block::<2>(&case).expect("run");
    eprintln!("{r:?}");
    assert_eq!(r.v_expected_m_s, 0.0);
    assert!(
        r.v_slip_max_m_s < 1e-6,
        "slip velocity {:.3e}",
        r.v_slip_max_m_s
    );
}

/// The gate of the paper (0.1 m/s, stops after 0.25 m) holds the column until it starts to
/// rise (t = 0.2 s): no flow (speeds below 1 cm/s, under 1 % of the release speed
/// sqrt(2 g H) = 2.2 m/s, allowing the weakly compressible column to settle; the front does
/// not move by more than
/// dx/10); afterwards particles cross the gate plane only below the gate's lower edge, none
/// escapes the box, and fluid flows into the channel.
#[test]
fn gate_release_holds_then_releases() {
    let mut case = load("gate_release_2d.toml");
    case.dx_m = 0.01;
    case.walls[1].max_m = Some(vec![0.13, 0.3]);
    case.end_time_s = 1.0;
    let r = gate_release(&case, 1, 0).expect("run");
    eprintln!("{r:?}");
    assert!(
        r.max_speed_before_s < 0.01,
        "speed before the gate moves {}",
        r.max_speed_before_s
    );
    let (f0, f1) = r.front_at_start_m;
    assert!(
        (f1 - f0).abs() < 0.1 * case.dx_m,
        "front moved {f0} -> {f1} before the gate rose"
    );
    assert_eq!(r.gate_crossings, 0, "particles passed through the gate");
    assert_eq!(r.wall_escapes, 0, "particles left the box");
    assert!(
        r.downstream_at_end > 50,
        "fluid in the channel: {}",
        r.downstream_at_end
    );
    let end = r.front.last().expect("front").1;
    assert!(end > 0.4, "front at the end {end}");
}

/// Simple shear of a VGM material (Eq. 17 with Eq. 26 as read in validation.md): the mean shear
/// stress follows tau_f*(theta) + eta_t(theta) gamma_dot with theta = theta_f exp(-kappa
/// gamma_dot t), falling from tau_f towards sigma_n tan(phi) + C_w1. Tolerance 2 % at every
/// output (the rate is set by kappa: a wrong kappa or strain measure misses by far more).
/// Coarse dx = 2 mm (shipped: 1 mm).
#[test]
fn couette_vgm_stress_decays_with_strain() {
    let mut case = load("couette_vgm_2d.toml");
    case.dx_m = 0.002;
    case.domain.as_mut().expect("domain").max_m[0] = 0.02;
    case.fluid[0].max_m[0] = 0.02;
    case.walls[0].edges_m = Some(vec![vec![0.02, 0.0]]);
    case.walls[1].origin_m = Some(vec![0.02, 0.02]);
    case.walls[1].edges_m = Some(vec![vec![-0.02, 0.0]]);
    let r = couette_vgm(&case).expect("run");
    eprintln!("{r:#?}");
    assert!(r.max_rel_error < 0.02, "max error {:.4}", r.max_rel_error);
    let first = r.samples.first().expect("samples");
    let last = r.samples.last().expect("samples");
    assert!(
        first.2 > last.2 + 0.5 * (r.tau_f_pa - r.tau_inf_pa),
        "stress falls: {first:?} -> {last:?}"
    );
}

/// validation.md 2.5 (Coussot et al. 1996): an arrested Bingham heap, coarse (dx = 5 mm, 4
/// particle rows in the final deposit). Source: x_f = (3A/2)^(2/3) (rho g / (2 tau0))^(1/3) =
/// 0.302 m. Tolerance: the README's 5 % on x_f (measured -3.1 %, arrested at 6.05 s), and the
/// heap must have stopped (front slower than 1 mm/s) before the end (20 s). The height profile
/// is checked at full resolution only (`full_arrest_bingham`): at 5 mm one particle row is 25 %
/// of the deposit. Without the shear-rate correction, shifting or the harmonic pair viscosity it
/// stopped at 0.24-0.26 m (docs/validation.md "The arrest case").
#[test]
fn arrest_bingham_front_coarse() {
    let mut case = load("arrest_bingham_2d.toml");
    case.dx_m = 0.005;
    case.output.vtk = false;
    let r = arrest(&case, 1e-3).expect("run");
    eprintln!(
        "x_f {} vs {}, arrest {} s, height error {}",
        r.x_f_m, r.x_f_exact_m, r.arrest_time_s, r.max_height_error
    );
    let e = (r.x_f_m - r.x_f_exact_m) / r.x_f_exact_m;
    assert!(
        e.abs() < 0.05,
        "front {} vs {} ({:+.2} %)",
        r.x_f_m,
        r.x_f_exact_m,
        100.0 * e
    );
    assert!(
        r.arrest_time_s < case.end_time_s,
        "not arrested by {} s (front speed {} m/s)",
        case.end_time_s,
        r.front_speed_m_s
    );
}

/// Full resolution (the shipped case, 2H/40): the tolerances, plug half-width within
/// 5 % and profile L2 within 3 %. `cargo test --release -- --ignored full_`.
#[test]
#[ignore]
fn full_bingham_poiseuille() {
    let mut case = load("poiseuille_bingham_2d.toml");
    case.probes.clear();
    let r = bingham_poiseuille(&case).expect("run");
    eprintln!("{r:#?}");
    assert_plug_width(&r);
    assert!(r.l2_error < 0.03, "profile L2 {:.4}", r.l2_error);
}

/// Full resolution of the arrest case (the shipped dx = 1.25 mm; about 10 minutes): x_f within
/// 5 % and h(x) over 0.05-0.8 x_f within 10 % (the README's; measured -2.0 % and 9.65 %, arrest
/// at 12.55 s; docs/validation.md "The arrest case").
#[test]
#[ignore]
fn full_arrest_bingham() {
    let case = load("arrest_bingham_2d.toml");
    let r = arrest(&case, 1e-3).expect("run");
    eprintln!(
        "x_f {} vs {}, height error {}, arrest {} s",
        r.x_f_m, r.x_f_exact_m, r.max_height_error, r.arrest_time_s
    );
    let e = (r.x_f_m - r.x_f_exact_m) / r.x_f_exact_m;
    assert!(e.abs() < 0.05, "front {} vs {}", r.x_f_m, r.x_f_exact_m);
    assert!(
        r.max_height_error < 0.1,
        "height error {:.3}",
        r.max_height_error
    );
}

/// Full resolution of the slip, gate and Couette cases with the coarse tests' tolerances.
#[test]
#[ignore]
fn full_slip_gate_couette() {
    let case = load("slip_block_2d.toml");
    let r = slip_block::<2>(&case).expect("run");
    assert_terminal_slip(&r);
    let case = load("gate_release_2d.toml");
    let r = gate_release(&case, 1, 0).expect("run");
    assert!(r.max_speed_before_s < 0.01, "{}", r.max_speed_before_s);
    assert_eq!(r.gate_crossings, 0);
    assert_eq!(r.wall_escapes, 0);
    let case = load("couette_vgm_2d.toml");
    let r = couette_vgm(&case).expect("run");
    assert!(r.max_rel_error < 0.02, "max error {:.4}", r.max_rel_error);
}

/// The semi-analytical film speed against its two closed-form limits: a Newtonian film
/// (tau0 = 0) has the surface speed `G h^2 / (2 eta_b)`; a Bingham film (beta -> inf) has
/// `G y0^2 / (2 eta_b)` with `y0 = h - tau0 / G` (validation.md 2.3's half channel). For the
/// shipped film (G = 750 Pa/m, h = 20 mm, eta_b = 2 Pa s, tau0 = 10 Pa): 0.075 and 8.33e-3
/// m/s. Tolerance 1e-4 relative (the quadrature's midpoint error and, for beta = 1e6 s, the
/// regularisation's `tau0 / (beta G)`).
#[test]
fn bingham_film_speed_matches_its_limits() {
    use rheosph_engine::model::rheology::Bingham;
    use rheosph_studies::validation::rheology_cases::bingham_film_surface_speed;
    let (rho, g, h, eta_b) = (1000.0, 0.75, 0.02, 2.0);
    let newtonian = Bingham {
        tau0_pa: 0.0,
        eta_b_pa_s: eta_b,
        beta_s: 10.0,
    };
    let u = bingham_film_surface_speed(rho, g, h, &newtonian);
    let exact = rho * g * h * h / (2.0 * eta_b);
    assert!(((u - exact) / exact).abs() < 1e-4, "{u} vs {exact}");
    let bingham = Bingham {
        tau0_pa: 10.0,
        eta_b_pa_s: eta_b,
        beta_s: 1e6,
    };
    let u = bingham_film_surface_speed(rho, g, h, &bingham);
    let y0 = h - 10.0 / (rho * g);
    let exact = rho * g * y0 * y0 / (2.0 * eta_b);
    assert!(((u - exact) / exact).abs() < 1e-4, "{u} vs {exact}");
    // beta = 10 s (the shipped case): faster than the Bingham limit (the regularised plug
    // still shears): 9.67e-3 m/s.
    let reg = Bingham {
        beta_s: 10.0,
        ..bingham
    };
    let u = bingham_film_surface_speed(rho, g, h, &reg);
    assert!((u - 9.667e-3).abs() < 1e-5, "{u}");
}

/// The Bingham film (`cases/bingham_film_2d.toml`, beta = 10 s, dx 1.25 mm, 1 s) against its
/// semi-analytical surface speed (`bingham_film_surface_speed`, 9.67e-3 m/s): within 3 % with
/// the harmonic pair viscosity (measured +0.9 %); the arithmetic mean (the default) locks the
/// sheared layer (measured -17 %). docs/equations.md "Pair viscosity".
#[test]
fn bingham_film_with_harmonic_pair_viscosity() {
    use rheosph_engine::forces::ViscosityMean;
    let mut case = load("bingham_film_2d.toml");
    case.dx_m = 0.00125;
    case.sph.viscosity_mean = ViscosityMean::Harmonic;
    let r = rheosph_studies::validation::rheology_cases::bingham_film(&case).expect("run");
    let e = r.surface_speed_m_s / r.exact_m_s - 1.0;
    eprintln!(
        "harmonic: {:.4e} vs {:.4e} ({e:+.4})",
        r.surface_speed_m_s, r.exact_m_s
    );
    assert!(
        e.abs() < 0.03,
        "harmonic mean: surface speed off by {e:+.4}"
    );
    case.sph.viscosity_mean = ViscosityMean::Arithmetic;
    let r = rheosph_studies::validation::rheology_cases::bingham_film(&case).expect("run");
    let e = r.surface_speed_m_s / r.exact_m_s - 1.0;
    eprintln!("arithmetic: {e:+.4}");
    assert!(
        e < -0.1,
        "the arithmetic mean was expected to lock the film: {e:+.4}"
    );
}

/// A Newtonian film (the Bingham film with tau0 = 0: surface speed `G h^2 / (2 mu)` =
/// 0.075 m/s, dx 1.25 mm, 1 s) from a shuffled start (every particle moved by up to 0.2 dx):
/// within 3 % with particle shifting A = 2 (measured -1.1 %); without it the Laplacian on the
/// disordered particles resists shear (measured -35.6 %). docs/equations.md "Particle
/// shifting".
#[test]
fn shuffled_newtonian_film_needs_shifting() {
    let mut case = load("bingham_film_2d.toml");
    case.dx_m = 0.00125;
    case.material.set("tau0_pa", 0.0);
    let exact = 1000.0 * 0.75 * 0.02 * 0.02 / (2.0 * 2.0);
    case.sph.shifting = 2.0;
    let r = rheosph_studies::validation::rheology_cases::bingham_film_shuffled(&case, 0.2)
        .expect("run");
    assert!(
        (r.exact_m_s - exact).abs() < 1e-4 * exact,
        "{}",
        r.exact_m_s
    );
    let e = r.surface_speed_m_s / exact - 1.0;
    eprintln!("shifting 2: {e:+.4}");
    assert!(
        e.abs() < 0.03,
        "with shifting: surface speed off by {e:+.4}"
    );
    case.sph.shifting = 0.0;
    let r = rheosph_studies::validation::rheology_cases::bingham_film_shuffled(&case, 0.2)
        .expect("run");
    let e = r.surface_speed_m_s / exact - 1.0;
    eprintln!("no shifting: {e:+.4}");
    assert!(
        e < -0.2,
        "without shifting the shuffled film was expected to be slow: {e:+.4}"
    );
}

/// Issue 18, item 5a: a Bingham heap near its yield stress on a level Murata floor with weak
/// slip resistance (`cases/plug_at_rest_2d.toml`) must not slide: a level floor exerts no net
/// horizontal force. Measured from `momentum_x / mass` at every output: with the split wall
/// pressure (the case's) |mean velocity| <= 4.1 mm/s over 3 s (the heap's own creep, whose
/// local speeds are 3-5 mm/s) and the front within 1.1 mm of its start; bound 5 mm/s and dx/2.
/// The same heap with Adami's Shepard pressure slides at 40 mm/s after 3 s, and this test checks
/// that it still does (> 20 mm/s), so that the case keeps showing the defect it guards against.
#[test]
fn plug_at_rest_on_a_level_murata_floor() {
    let base = load("plug_at_rest_2d.toml");
    let mean_vx = |case: &rheosph_engine::case::Case, tag: &str| -> (Vec<f64>, f64) {
        let dir = common::out_dir(tag);
        common::run(case, &dir, None);
        let ts = dir.join("timeseries.csv");
        let col = |c: &str| {
            rheosph_studies::validation::closed_form::read_timeseries(&ts, c)
                .unwrap_or_else(|e| panic!("{e}"))
        };
        let m = col("mass_kg")[0].1;
        let v: Vec<f64> = col("momentum_x_kg_m_s").iter().map(|p| p.1 / m).collect();
        let front = col("front_m").last().expect("rows").1;
        let _ = std::fs::remove_dir_all(&dir);
        (v, front - 0.2)
    };
    let (v, moved) = mean_vx(&base, "plug-split");
    let worst = v.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    assert!(
        worst < 5e-3,
        "split: mean velocity up to {worst:.2e} m/s: {v:?}"
    );
    assert!(
        moved.abs() < 0.5 * base.dx_m,
        "split: front moved {moved:.2e} m"
    );
    let mut shepard = base.clone();
    shepard.sph.wall_pressure = rheosph_engine::forces::WallPressure::Shepard;
    let (v, _) = mean_vx(&shepard, "plug-shepard");
    let last = *v.last().expect("rows");
    assert!(
        last > 0.02,
        "shepard no longer slides ({last:.2e} m/s): update the case's comment"
    );
}
