//! The rheology and wall-law validation cases (the fresh-concrete rheology issue), as library
//! functions that run a case in memory and return what was measured, so that the coarse tests
//! of the default suite and `rheosph validate` (full resolution) share one implementation.
//! Tolerances live with their callers (tests, `validate`), next to their sources.
//!
//! - [`bingham_poiseuille`]: steady plane Poiseuille of a Papanastasiou fluid against the
//!   Buckingham solution (validation.md 2.3);
//! - [`arrest`]: the deposit of a Bingham heap against the lubrication arrest profile
//!   (validation.md 2.5);
//! - [`gate_release`]: the gate holds the material until it rises, and nothing passes through
//!   it or the walls;
//! - [`slip_block`]: a layer on a Murata wall (Eq. 20) slides at `(tau_drive - tau_sy)/eta_s` (Pa s/m
//!   law) or `(tau_drive - tau_sy) delta/eta_s` (Pa s law)
//!   or sticks;
//! - [`couette_vgm`]: simple shear of a VGM material at a constant rate: the shear stress follows
//!   Eq. 17 with the contact angle decaying with the accumulated strain (Eq. 26 as read in
//!   validation.md).
//! - [`viscous_sheet`]: a Newtonian sheet spreading on a free-slip floor stretches at
//!   `rho g h / (8 mu)` (plane-strain extension, Trouton viscosity `4 mu`), the check of the
//!   viscous traction at a free surface.

use rheosph_engine::base::kernel::Kernel;
use rheosph_engine::case::Case;
use rheosph_engine::measure;
use rheosph_engine::model::rheology::Rheology;
use rheosph_engine::run::build;
use rheosph_engine::solver::Simulation;
use std::path::Path;

fn sim2(case: &Case) -> Result<Simulation<2>, String> {
    build::<2>(case, Path::new("validation.toml")).map_err(|e| e.to_string())
}

/// Advances to `t_s` (never past it).
fn advance<const D: usize>(sim: &mut Simulation<D>, t_s: f64) -> Result<(), String> {
    while sim.time_s < t_s - 1e-12 * t_s.max(1.0) {
        sim.step(t_s).map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Mean of `f` over the fluid particles whose coordinate `axis` lies in the lattice row
/// `[k dx, (k+1) dx)`, for every row with particles: (row centre (m), mean).
pub fn row_means<const D: usize>(
    sim: &Simulation<D>,
    axis: usize,
    f: impl Fn(usize) -> f64,
) -> Vec<(f64, f64)> {
    let s = &sim.setup;
    let dx = s.dx;
    let mut rows: std::collections::BTreeMap<i64, (f64, usize)> = Default::default();
    for i in 0..s.fluid.len() {
        let k = (s.fluid.x[i][axis] / dx).floor() as i64;
        let e = rows.entry(k).or_insert((0.0, 0));
        e.0 += f(i);
        e.1 += 1;
    }
    rows.into_iter()
        .map(|(k, (sum, n))| ((k as f64 + 0.5) * dx, sum / n as f64))
        .collect()
}

/// validation.md 2.3: velocity of the steady Bingham Poiseuille flow between walls at
/// `y = +-h_m` (y measured from the centre line), driving `g_pa_m = rho F`.
pub fn bingham_poiseuille_exact(y: f64, h_m: f64, g_pa_m: f64, mu_p: f64, tau0: f64) -> f64 {
    let y0 = (tau0 / g_pa_m).min(h_m);
    let a = y.abs().min(h_m);
    if a <= y0 {
        g_pa_m / (2.0 * mu_p) * (h_m - y0).powi(2)
    } else {
        g_pa_m / (2.0 * mu_p) * (h_m * h_m - a * a) - tau0 / mu_p * (h_m - a)
    }
}

/// What [`bingham_poiseuille`] measured.
#[derive(Clone, Debug)]
pub struct BinghamPoiseuille {
    /// Plug half-width tau0/G (m).
    pub y0_exact_m: f64,
    /// Plug half-width from the simulation (m): where the straight line fitted to the row-mean
    /// shear rate against |y| in the sheared layers crosses zero.
    pub y0_m: f64,
    /// Relative L2 error of the row-mean velocity against the exact profile.
    pub l2_error: f64,
    /// Rows: (y from the centre line (m), simulated u (m/s), exact u (m/s)).
    pub profile: Vec<(f64, f64, f64)>,
    /// Largest relative change of the profile over the last tenth of the run (steadiness).
    pub unsteadiness: f64,
}

/// Runs a Bingham Poiseuille case (channel `0 <= y <= 2H` between the fluid block's faces,
/// periodic in x, body force along x) to its end time and compares with validation.md 2.3.
pub fn bingham_poiseuille(case: &Case) -> Result<BinghamPoiseuille, String> {
    let mut sim = sim2(case)?;
    let (tau0, mu_p) = match &sim.setup.rheology {
        Rheology::Bingham(b) => (b.tau0_pa, b.eta_b_pa_s),
        _ => return Err("bingham_poiseuille needs a bingham material".into()),
    };
    let block = case.fluid.first().ok_or("no fluid block")?;
    let (ylo, yhi) = (block.min_m[1], block.max_m[1]);
    let (yc, h) = (0.5 * (ylo + yhi), 0.5 * (yhi - ylo));
    let g = sim.setup.eos.rho0_kg_m3 * case.gravity_m_s2[0];
    let t_end = case.end_time_s;
    advance(&mut sim, 0.9 * t_end)?;
    let before = row_means(&sim, 1, |i| sim.setup.fluid.v[i][0]);
    advance(&mut sim, t_end)?;
    let u_rows = row_means(&sim, 1, |i| sim.setup.fluid.v[i][0]);
    let gd_rows = row_means(&sim, 1, |i| sim.derived[i].gamma_dot);
    let umax = u_rows.iter().map(|r| r.1.abs()).fold(0.0, f64::max);
    let unsteadiness = before
        .iter()
        .zip(&u_rows)
        .map(|(a, b)| (a.1 - b.1).abs() / umax.max(1e-300))
        .fold(0.0, f64::max);
    let profile: Vec<(f64, f64, f64)> = u_rows
        .iter()
        .map(|&(y, u)| {
            let yr = y - yc;
            (yr, u, bingham_poiseuille_exact(yr, h, g, mu_p, tau0))
        })
        .collect();
    let (num, den) = profile.iter().fold((0.0, 0.0), |(n, d), &(_, u, ue)| {
        (n + (u - ue).powi(2), d + ue * ue)
    });
    let l2_error = (num / den.max(1e-300)).sqrt();
    // Plug edge: fit gamma_dot = a (|y| - y0) over the sheared rows, avoiding the row next to
    // each wall (kernel truncated) and the regularised corner near the plug (gamma_dot below a
    // quarter of the largest row value).
    let dx = sim.setup.dx;
    let gmax = gd_rows.iter().map(|r| r.1).fold(0.0, f64::max);
    let pts: Vec<(f64, f64)> = gd_rows
        .iter()
        .map(|&(y, gd)| ((y - yc).abs(), gd))
        .filter(|&(a, gd)| a < h - 1.5 * dx && gd > 0.25 * gmax)
        .collect();
    if pts.len() < 3 {
        return Err(format!(
            "too few sheared rows ({}) to find the plug edge",
            pts.len()
        ));
    }
    let n = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |(a, b), p| (a + p.0, b + p.1));
    let (mx, my) = (sx / n, sy / n);
    let (sxy, sxx) = pts.iter().fold((0.0, 0.0), |(a, b), p| {
        (a + (p.0 - mx) * (p.1 - my), b + (p.0 - mx).powi(2))
    });
    let slope = sxy / sxx;
    let y0_m = mx - my / slope;
    Ok(BinghamPoiseuille {
        y0_exact_m: tau0 / g,
        y0_m,
        l2_error,
        profile,
        unsteadiness,
    })
}

/// Width of the columns of the arrest case's height profile, in particle spacings.
pub const COLUMN_WIDTH_OVER_DX: f64 = 4.0;

/// validation.md 2.5: the front of an arrested 2D heap of area `area_m2` (per unit depth)
/// spreading one way from a wall.
pub fn arrest_front_exact(area_m2: f64, rho_g: f64, tau0: f64) -> f64 {
    (1.5 * area_m2).powf(2.0 / 3.0) * (rho_g / (2.0 * tau0)).powf(1.0 / 3.0)
}

/// What [`arrest`] measured.
#[derive(Clone, Debug)]
pub struct Arrest {
    /// Front from validation.md 2.5 (m).
    pub x_f_exact_m: f64,
    /// Simulated front at arrest (m), `measure::front`.
    pub x_f_m: f64,
    /// Time the front speed first fell below the threshold (s), or the end time.
    pub arrest_time_s: f64,
    /// Front speed at that time (m/s).
    pub front_speed_m_s: f64,
    /// Heights at arrest: (x (m), simulated h (m), exact h (m)) for columns of width dx; the
    /// simulated height is the particle volume in the column (`COLUMN_WIDTH_OVER_DX` dx wide) over its width.
    pub profile: Vec<(f64, f64, f64)>,
    /// Largest relative height error over `0.05 x_f <= x <= 0.8 x_f`.
    pub max_height_error: f64,
    /// Front history: (t (s), front (m)).
    pub front: Vec<(f64, f64)>,
}

/// Runs the arrest case: the heap spreads from a back wall at x = 0 along +x on the floor
/// y = 0 until the front speed falls below `arrest_speed_m_s` (checked every output interval)
/// or the end time.
pub fn arrest(case: &Case, arrest_speed_m_s: f64) -> Result<Arrest, String> {
    let mut sim = sim2(case)?;
    let tau0 = match &sim.setup.rheology {
        Rheology::Bingham(b) => b.tau0_pa,
        Rheology::HerschelBulkley(m) => m.tau0_pa,
        _ => return Err("arrest needs a bingham or herschel-bulkley material".into()),
    };
    let rho_g = sim.setup.eos.rho0_kg_m3 * sim.setup.gravity.norm();
    let dx = sim.setup.dx;
    let area: f64 = sim.setup.fluid.len() as f64 * dx * dx;
    let x_f_exact_m = arrest_front_exact(area, rho_g, tau0);
    let dt_out = case.output_interval_s;
    let mut front = vec![(0.0, measure::front(&sim, 0).unwrap_or(0.0))];
    let mut t_arr = case.end_time_s;
    let v_arr;
    let mut k = 1;
    loop {
        let t = (k as f64 * dt_out).min(case.end_time_s);
        advance(&mut sim, t)?;
        let f = measure::front(&sim, 0).unwrap_or(0.0);
        let v = (f - front[front.len() - 1].1) / dt_out;
        front.push((t, f));
        // Past the collapse (a quarter of the way to the exact front), a slow front has arrested.
        if f > 0.5 * x_f_exact_m && v.abs() < arrest_speed_m_s {
            t_arr = t;
            v_arr = v;
            break;
        }
        if t >= case.end_time_s {
            v_arr = v;
            break;
        }
        k += 1;
    }
    let x_f_m = front[front.len() - 1].1;
    // Height per column of width 4 dx: the volume of its particles (m_i / rho_i) over the
    // width, robust against the particle disorder that makes the top particle jump by a dx
    // (a column one dx wide catches 0 to 2 particles per row once the lattice has sheared).
    let width = COLUMN_WIDTH_OVER_DX * dx;
    let mut cols: std::collections::BTreeMap<i64, f64> = Default::default();
    let f = &sim.setup.fluid;
    for i in 0..f.len() {
        let c = (f.x[i][0] / width).floor() as i64;
        *cols.entry(c).or_insert(0.0) += f.mass[i] / f.rho[i] / width;
    }
    let profile: Vec<(f64, f64, f64)> = cols
        .into_iter()
        .map(|(c, hgt)| {
            let x = (c as f64 + 0.5) * width;
            let he = (2.0 * tau0 * (x_f_exact_m - x).max(0.0) / rho_g).sqrt();
            (x, hgt, he)
        })
        .collect();
    let max_height_error = profile
        .iter()
        .filter(|p| p.0 >= 0.05 * x_f_exact_m && p.0 <= 0.8 * x_f_exact_m)
        .map(|p| ((p.1 - p.2) / p.2).abs())
        .fold(0.0, f64::max);
    Ok(Arrest {
        x_f_exact_m,
        x_f_m,
        arrest_time_s: t_arr,
        front_speed_m_s: v_arr,
        profile,
        max_height_error,
        front,
    })
}

/// What [`gate_release`] measured.
#[derive(Clone, Debug)]
pub struct GateRelease {
    /// Largest fluid speed before the gate starts to move (m/s).
    pub max_speed_before_s: f64,
    /// Front (m) when the gate starts to move, and at the start (m).
    pub front_at_start_m: (f64, f64),
    /// Particles that crossed the gate plane above the gate's lower edge (count over all steps).
    pub gate_crossings: usize,
    /// Particles found outside the box (inside a wall) at any output.
    pub wall_escapes: usize,
    /// Front history (t (s), front (m)).
    pub front: Vec<(f64, f64)>,
    /// Fluid particles downstream of the gate at the end.
    pub downstream_at_end: usize,
}

/// Runs the gate-release case. `gate` is the index of the moving wall entry (a block), `box_`
/// the tank that holds everything (its inside is the allowed region).
pub fn gate_release(case: &Case, gate: usize, box_: usize) -> Result<GateRelease, String> {
    let mut sim = sim2(case)?;
    let gw = case.walls.get(gate).ok_or("no gate wall")?;
    let m = gw.motion.as_ref().ok_or("the gate has no motion")?;
    let start_s = m.start_s;
    let (glo, ghi) = match (&gw.min_m, &gw.max_m) {
        (Some(a), Some(b)) => (a.clone(), b.clone()),
        _ => return Err("the gate must be a block".into()),
    };
    let bw = case.walls.get(box_).ok_or("no box wall")?;
    let (blo, bhi) = match (&bw.min_m, &bw.max_m) {
        (Some(a), Some(b)) => (a.clone(), b.clone()),
        _ => return Err("the box must be a tank".into()),
    };
    let gate_x = glo[0];
    let gate_x1 = ghi[0];
    let motion = sim.setup.wall_motion[gate]
        .clone()
        .ok_or("gate motion missing")?;
    let f0 = measure::front(&sim, 0).unwrap_or(0.0);
    let mut out = GateRelease {
        max_speed_before_s: 0.0,
        front_at_start_m: (f0, f0),
        gate_crossings: 0,
        wall_escapes: 0,
        front: vec![(0.0, f0)],
        downstream_at_end: 0,
    };
    let dt_out = case.output_interval_s;
    let mut next_out = dt_out;
    let mut prev: Vec<(u32, f64, f64)> = Vec::new();
    while sim.time_s < case.end_time_s - 1e-12 {
        let target = next_out.min(case.end_time_s);
        // Positions by id before the step.
        prev.clear();
        let f = &sim.setup.fluid;
        prev.extend((0..f.len()).map(|i| (f.id[i], f.x[i][0], f.x[i][1])));
        prev.sort_unstable_by_key(|p| p.0);
        let t0 = sim.time_s;
        sim.step(target).map_err(|e| e.to_string())?;
        let lift = motion.displacement(sim.time_s)[1].min(motion.displacement(t0)[1]);
        let bottom = glo[1] + lift;
        let f = &sim.setup.fluid;
        for i in 0..f.len() {
            let (_, x0, y0) = prev[f.id[i] as usize];
            let (x1, y1) = (f.x[i][0], f.x[i][1]);
            // Crossing the gate's slab [gate_x, gate_x1] in x during the step: must be under it.
            let crossed = (x0 < gate_x && x1 >= gate_x) || (x0 > gate_x1 && x1 <= gate_x1);
            if crossed && y0.min(y1) > bottom {
                out.gate_crossings += 1;
            }
            if t0 < start_s {
                out.max_speed_before_s = out.max_speed_before_s.max(f.v[i].norm());
            }
        }
        if sim.time_s >= target - 1e-12 {
            let fr = measure::front(&sim, 0).unwrap_or(0.0);
            out.front.push((sim.time_s, fr));
            if sim.time_s <= start_s + 1e-12 {
                out.front_at_start_m.1 = fr;
            }
            out.wall_escapes +=
                f.x.iter()
                    .filter(|x| x[0] < blo[0] || x[0] > bhi[0] || x[1] < blo[1])
                    .count();
            next_out += dt_out;
        }
    }
    out.downstream_at_end = sim.setup.fluid.x.iter().filter(|x| x[0] > gate_x1).count();
    Ok(out)
}

/// What [`slip_block`] measured.
#[derive(Clone, Debug)]
pub struct SlipBlock {
    /// Driving shear stress on the wall, rho F_x H (Pa).
    pub tau_drive_pa: f64,
    /// Expected slip velocity max(0, tau_drive - tau_sy)/k_s (m/s), k_s = eta_s (Pa s/m law)
    /// or eta_s/delta (Pa s law).
    pub v_expected_m_s: f64,
    /// The Pa s law's delta (m): the case's slip layer, or the mean wall distance (floored at
    /// dx/2) of the row next to the wall at the end; None for the Pa s/m law.
    pub delta_m: Option<f64>,
    /// Slip velocity at the end: mean x-velocity of the row next to the wall (m/s).
    pub v_slip_m_s: f64,
    /// Largest |slip velocity| over the run (m/s).
    pub v_slip_max_m_s: f64,
    /// History (t (s), slip velocity (m/s)) at the output times.
    pub history: Vec<(f64, f64)>,
}

/// Runs a layer on a Murata floor (wall entry 0, a panel at y = 0; periodic in x; body force
/// with an x component) to the end time.
pub fn slip_block<const D: usize>(case: &Case) -> Result<SlipBlock, String> {
    let mut sim = build::<D>(case, Path::new("validation.toml")).map_err(|e| e.to_string())?;
    let (tau_sy, eta_s, law, layer) = match sim.setup.wall_conditions.first() {
        Some(rheosph_engine::model::walls::WallCondition::Murata {
            tau_sy_pa,
            eta_s,
            slip_law,
            slip_layer_m,
        }) => (*tau_sy_pa, *eta_s, *slip_law, *slip_layer_m),
        _ => return Err("wall 0 must be a murata wall".into()),
    };
    // The wall-normal axis: the largest component of the floor's normal.
    let n0 = sim.setup.walls.normal.first().ok_or("no wall particles")?;
    let up = (0..D)
        .max_by(|&a, &b| n0[a].abs().total_cmp(&n0[b].abs()))
        .unwrap_or(D - 1);
    let block = case.fluid.first().ok_or("no fluid block")?;
    let hgt = block.max_m[up] - block.min_m[up];
    let tau_drive_pa = sim.setup.eos.rho0_kg_m3 * case.gravity_m_s2[0] * hgt;
    let dx = sim.setup.dx;
    // The floor surface along `up`: behind the first wall particle by its depth.
    let surface = sim.setup.walls.x[0][up] + sim.setup.walls.depth[0] * n0[up].signum();
    let slip = |sim: &Simulation<D>| {
        let f = &sim.setup.fluid;
        let (s, n) = (0..f.len())
            .filter(|&i| f.x[i][up] < dx)
            .fold((0.0, 0usize), |(s, n), i| (s + f.v[i][0], n + 1));
        s / n.max(1) as f64
    };
    let mut history = Vec::new();
    let mut t = 0.0;
    let mut vmax: f64 = 0.0;
    while t < case.end_time_s - 1e-12 {
        t = (t + case.output_interval_s).min(case.end_time_s);
        advance(&mut sim, t)?;
        let v = slip(&sim);
        vmax = vmax.max(v.abs());
        history.push((t, v));
    }
    let delta_m = match law {
        rheosph_engine::model::walls::slip::SlipLaw::PaSPerM => None,
        rheosph_engine::model::walls::slip::SlipLaw::PaSOverDelta => {
            Some(layer.unwrap_or_else(|| {
                let f = &sim.setup.fluid;
                let (s, n) = (0..f.len())
                    .filter(|&i| f.x[i][up] < dx)
                    .fold((0.0, 0usize), |(s, n), i| {
                        (s + (f.x[i][up] - surface).max(0.5 * dx), n + 1)
                    });
                s / n.max(1) as f64
            }))
        }
    };
    let k_s = eta_s / delta_m.unwrap_or(1.0);
    let v_expected_m_s = ((tau_drive_pa.abs() - tau_sy).max(0.0) / k_s) * tau_drive_pa.signum();
    Ok(SlipBlock {
        tau_drive_pa,
        v_expected_m_s,
        delta_m,
        v_slip_m_s: history.last().map_or(0.0, |h| h.1),
        v_slip_max_m_s: vmax,
        history,
    })
}

/// What [`couette_vgm`] measured.
#[derive(Clone, Debug)]
pub struct CouetteVgm {
    /// Imposed shear rate U/L (1/s).
    pub gamma_dot_s: f64,
    /// Samples: (t (s), accumulated strain, simulated mean shear stress (Pa), Eq. 17 with
    /// theta = theta_f exp(-kappa strain) (Pa)).
    pub samples: Vec<(f64, f64, f64, f64)>,
    /// Eq. 18: tau_f at the case's sigma_n (Pa).
    pub tau_f_pa: f64,
    /// sigma_n tan(phi) + C_w1: the yield stress as the strain grows without bound (Pa).
    pub tau_inf_pa: f64,
    /// Largest relative difference between simulated and Eq. 17 stress.
    pub max_rel_error: f64,
}

/// Simple shear of a VGM material between two plates (walls 0 and 1, panels with surface
/// velocities +-U/2, periodic in x), sigma_n uniform: the mean shear stress tau_xy of the
/// particles at least 2h from the plates against Eq. 17 with the contact angle decayed by the
/// accumulated strain gamma_dot (t - t_f), t_f = the first step (the case starts from the
/// linear profile, so every particle fails at once).
pub fn couette_vgm(case: &Case) -> Result<CouetteVgm, String> {
    let mut sim = sim2(case)?;
    let vgm = match &sim.setup.rheology {
        Rheology::Vgm(v) => *v,
        _ => return Err("couette_vgm needs a vgm material".into()),
    };
    let sigma_n = match case.sph.sigma_n {
        rheosph_engine::forces::sigma_n::SigmaNMode::UniformPa(v) => v,
        _ => return Err("couette_vgm needs sph.sigma_n = { uniform_pa = ... }".into()),
    };
    let sv = |k: usize| -> Result<f64, String> {
        case.walls
            .get(k)
            .and_then(|w| w.surface_velocity_m_s.as_ref())
            .map(|v| v[0])
            .ok_or_else(|| format!("walls[{k}] needs surface_velocity_m_s"))
    };
    let (ub, ut) = (sv(0)?, sv(1)?);
    let (ylo, yhi) = (
        case.fluid
            .iter()
            .map(|b| b.min_m[1])
            .fold(f64::INFINITY, f64::min),
        case.fluid
            .iter()
            .map(|b| b.max_m[1])
            .fold(f64::NEG_INFINITY, f64::max),
    );
    let gd = (ut - ub) / (yhi - ylo);
    let h = sim.setup.kernel.smoothing_length();
    let mut samples = Vec::new();
    let mut t = 0.0;
    let mut max_rel: f64 = 0.0;
    let t_f = sim.dt_s; // first failure is recorded after the first step
    while t < case.end_time_s - 1e-12 {
        t = (t + case.output_interval_s).min(case.end_time_s);
        advance(&mut sim, t)?;
        let f = &sim.setup.fluid;
        let (s, n) = (0..f.len())
            .filter(|&i| f.x[i][1] > ylo + 2.0 * h && f.x[i][1] < yhi - 2.0 * h)
            .fold((0.0, 0usize), |(s, n), i| {
                (s + sim.derived[i].tau[(0, 1)], n + 1)
            });
        let tau_sim = s / n.max(1) as f64;
        let strain = gd.abs() * (t - t_f).max(0.0);
        let theta = vgm.theta_after_strain(strain);
        let tau_model = vgm.yield_stress(sigma_n, theta) + vgm.eta_t(theta) * gd.abs();
        max_rel = max_rel.max(((tau_sim.abs() - tau_model) / tau_model).abs());
        samples.push((t, strain, tau_sim.abs(), tau_model));
    }
    Ok(CouetteVgm {
        gamma_dot_s: gd,
        samples,
        tau_f_pa: vgm.tau_f(sigma_n),
        tau_inf_pa: vgm.yield_stress(sigma_n, 0.0),
        max_rel_error: max_rel,
    })
}

/// Stretching rate (1/s) of a thin Newtonian sheet of thickness `h_m` on a free-slip floor, in
/// plane strain: with no basal traction the depth-integrated longitudinal stress vanishes,
/// `int_0^h (-rho g (h - y) + 4 mu eps) dy = 0`, so `eps = rho g h / (8 mu)` (the sheet thins as
/// `dh/dt = -eps h`; the planar Trouton viscosity is `4 mu`). Derived here; the ice-shelf
/// spreading rate of glaciology (Weertman 1957) is the same balance.
pub fn sheet_stretch_rate_exact(rho_g: f64, h_m: f64, mu_pa_s: f64) -> f64 {
    rho_g * h_m / (8.0 * mu_pa_s)
}

/// One output of [`viscous_sheet`].
#[derive(Clone, Copy, Debug)]
pub struct SheetSample {
    /// Time (s).
    pub time_s: f64,
    /// Front: the largest particle x (m).
    pub front_m: f64,
    /// Mean thickness over `0 <= x <= front/2`: particle volume over that length (m).
    pub thickness_m: f64,
    /// Measured stretching rate: the least-squares slope of `v_x` against `x` there (1/s).
    pub stretch_rate_s: f64,
    /// [`sheet_stretch_rate_exact`] at the measured thickness (1/s).
    pub exact_s: f64,
}

/// Runs a Newtonian sheet released against a free-slip back wall at x = 0 on a free-slip floor
/// and measures, at every output time after the start, its stretching rate in the inner half
/// (away from the rounded front) against [`sheet_stretch_rate_exact`].
pub fn viscous_sheet(case: &Case) -> Result<Vec<SheetSample>, String> {
    let mut sim = sim2(case)?;
    let mu = match &sim.setup.rheology {
        Rheology::Newtonian(m) => m.mu_pa_s,
        _ => return Err("the viscous sheet needs a newtonian material".into()),
    };
    let rho_g = sim.setup.eos.rho0_kg_m3 * sim.setup.gravity.norm();
    let mut out = Vec::new();
    let mut k = 1;
    loop {
        let t = (k as f64 * case.output_interval_s).min(case.end_time_s);
        advance(&mut sim, t)?;
        let f = &sim.setup.fluid;
        let front = f.x.iter().map(|x| x[0]).fold(f64::NEG_INFINITY, f64::max);
        let half = 0.5 * front;
        let (mut n, mut sx, mut sv, mut sxx, mut sxv, mut vol) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for i in 0..f.len() {
            let (x, v) = (f.x[i][0], f.v[i][0]);
            if x <= half {
                n += 1.0;
                sx += x;
                sv += v;
                sxx += x * x;
                sxv += x * v;
                vol += f.mass[i] / f.rho[i];
            }
        }
        let slope = (n * sxv - sx * sv) / (n * sxx - sx * sx);
        let h = vol / half;
        out.push(SheetSample {
            time_s: t,
            front_m: front,
            thickness_m: h,
            stretch_rate_s: slope,
            exact_s: sheet_stretch_rate_exact(rho_g, h, mu),
        });
        if t >= case.end_time_s {
            break;
        }
        k += 1;
    }
    Ok(out)
}

/// Surface speed (m/s) of a steady, uniform film of a Papanastasiou-Bingham fluid (Eq. 15) of
/// thickness `h_m` on a no-slip plane, driven by the body force `g_along_m_s2` along the plane.
/// Force balance of the uniform film: the shear stress is `tau(y) = rho g_along (h - y)`; the
/// shear rate solves `eta_b gd + tau0 (1 - exp(-beta gd)) = tau(y)` (bisection to 1e-12 of
/// its bracket) and the surface speed is its integral over the depth (midpoint rule, 4000
/// intervals). Semi-analytical, derived here. For `beta -> inf` it is Bingham's
/// `G y0^2 / (2 eta_b)` with `G = rho g_along` and `y0 = h - tau0 / G` (the half channel of
/// validation.md 2.3).
pub fn bingham_film_surface_speed(
    rho_kg_m3: f64,
    g_along_m_s2: f64,
    h_m: f64,
    bingham: &rheosph_engine::model::rheology::Bingham,
) -> f64 {
    let (tau0, eta_b, beta) = (bingham.tau0_pa, bingham.eta_b_pa_s, bingham.beta_s);
    let g = rho_kg_m3 * g_along_m_s2;
    let shear_rate = |tau: f64| {
        let (mut lo, mut hi) = (0.0, tau / eta_b);
        for _ in 0..100 {
            let m = 0.5 * (lo + hi);
            if eta_b * m + tau0 * (1.0 - (-beta * m).exp()) < tau {
                lo = m;
            } else {
                hi = m;
            }
        }
        0.5 * (lo + hi)
    };
    let n = 4000;
    let dy = h_m / n as f64;
    (0..n)
        .map(|k| shear_rate(g * (h_m - (k as f64 + 0.5) * dy)) * dy)
        .sum()
}

/// What [`bingham_film`] measured.
#[derive(Clone, Copy, Debug)]
pub struct FilmResult {
    /// Mean x velocity of the top row of particles at the end (m/s).
    pub surface_speed_m_s: f64,
    /// [`bingham_film_surface_speed`] for the case (m/s).
    pub exact_m_s: f64,
    /// Film thickness: the top of the fluid block (m).
    pub thickness_m: f64,
}

/// Runs a Bingham film case (periodic in x, no-slip floor at y = 0, gravity with an x
/// component) to its end time and compares the surface speed with
/// [`bingham_film_surface_speed`].
pub fn bingham_film(case: &Case) -> Result<FilmResult, String> {
    bingham_film_shuffled(case, 0.0)
}

/// Moves every fluid particle by a pseudo-random offset, uniform in `[-j dx, j dx]` per axis
/// (a fixed sequence: the same offsets on every run), keeping it at least dx/2 above the floor
/// `y = 0`, and rebuilds the lists: a disordered start.
fn shuffle(sim: &mut Simulation<2>, j: f64) {
    let dx = sim.setup.dx;
    let mut seed: u64 = 12345;
    let mut offset = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        2.0 * j * dx * ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5)
    };
    for x in sim.setup.fluid.x.iter_mut() {
        x[0] += offset();
        let dy = offset();
        if x[1] + dy > 0.5 * dx {
            x[1] += dy;
        }
    }
    sim.rebuild(rheosph_engine::solver::step::Reorder::SortByCell);
}

/// [`bingham_film`] from a disordered start: every particle moved by up to
/// `jitter_over_dx` dx along each axis ([`shuffle`]) before the run.
pub fn bingham_film_shuffled(case: &Case, jitter_over_dx: f64) -> Result<FilmResult, String> {
    let mut sim = sim2(case)?;
    let b = match &sim.setup.rheology {
        Rheology::Bingham(b) => *b,
        _ => return Err("the Bingham film needs a bingham material".into()),
    };
    let h = case
        .fluid
        .first()
        .and_then(|f| f.max_m.get(1).copied())
        .ok_or("the film needs a fluid block")?;
    if jitter_over_dx > 0.0 {
        shuffle(&mut sim, jitter_over_dx);
    }
    advance(&mut sim, case.end_time_s)?;
    let f = &sim.setup.fluid;
    let top = f.x.iter().map(|x| x[1]).fold(f64::NEG_INFINITY, f64::max);
    let (mut n, mut u) = (0.0, 0.0);
    for i in 0..f.len() {
        if f.x[i][1] > top - 0.5 * sim.setup.dx {
            n += 1.0;
            u += f.v[i][0];
        }
    }
    Ok(FilmResult {
        surface_speed_m_s: u / n,
        exact_m_s: bingham_film_surface_speed(
            sim.setup.eos.rho0_kg_m3,
            sim.setup.gravity[0],
            h,
            &b,
        ),
        thickness_m: h,
    })
}
