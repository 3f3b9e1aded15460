//! The momentum equation, Eq. 10: pressure and viscous stress, Monaghan's artificial viscosity
//! (Eq. 12), gravity, the wall coupling (pressure, ghost-velocity viscosity), Monaghan's
//! repulsive force (Section 2.6) and Murata's slip traction (Eq. 20).

use super::viscous::wall_laplacian_weight;
use super::viscous::ViscousOperator;
use super::wall_pressure::{
    body_force, mirror_pressure, split_gradient, wall_pressure_direction, WallPressure,
};
use super::ForceContext;
use super::MomentumNeighbour;
use super::PairTerms;
use crate::base::dim::Vector;
use crate::base::kernel::Kernel;
use crate::base::parallel::{FORCE_MAX_CHUNK as MAX_CHUNK, MIN_CHUNK};
use crate::model::walls::slip::{murata_acceleration, NearestSlipWall};
use crate::model::walls::WallCondition;
use crate::particles::neighbours::NeighbourList;
use crate::particles::{Derived, Fluid, Walls};
use rayon::prelude::*;

/// Pass 2: the momentum equation (Eq. 10) with artificial viscosity (Eq. 12), wall coupling,
/// repulsion (Section 2.6), slip traction (Eq. 20) and gravity; also the XSPH correction.
/// `momentum` and `pair` are pass 1's.
#[allow(clippy::too_many_arguments)]
pub fn momentum<const D: usize>(
    ctx: &ForceContext<'_, D>,
    fluid: &Fluid<D>,
    walls: &Walls<D>,
    fluid_fluid: &NeighbourList,
    fluid_wall: &NeighbourList,
    derived: &[Derived<D>],
    momentum: &[MomentumNeighbour<D>],
    pair: &[PairTerms],
    wall_p: &[(f64, f64)],
    acc: &mut [Vector<D>],
    xsph: &mut [Vector<D>],
) {
    if ctx.domain.any_periodic() {
        momentum_as::<D, true>(
            ctx,
            fluid,
            walls,
            fluid_fluid,
            fluid_wall,
            derived,
            momentum,
            pair,
            wall_p,
            acc,
            xsph,
        );
    } else {
        momentum_as::<D, false>(
            ctx,
            fluid,
            walls,
            fluid_fluid,
            fluid_wall,
            derived,
            momentum,
            pair,
            wall_p,
            acc,
            xsph,
        );
    }
}

/// What the pair terms of fluid particle `i` read of `i` itself, gathered once per particle.
struct Own<'a, const D: usize> {
    /// Position, velocity, density, p / rho^2, c, 1 / rho, viscosity (pass 1's record).
    n: MomentumNeighbour<D>,
    /// Pass 1's per-particle results (pressure, extra stress, transposed-gradient stress).
    d: &'a Derived<D>,
    /// 1 / rho^2.
    inv_rho2: f64,
    /// The extra stress over rho^2, `tau / rho^2`.
    tau_over_rho2: crate::base::dim::Tensor<D>,
}

/// The constants of every pair of one force evaluation.
struct PairConstants {
    /// Support radius squared (m^2).
    rc2: f64,
    /// Smoothing length (m).
    h: f64,
    /// `eta^2 = 0.01 h^2` (m^2, [`crate::base::kernel::pair_eta2`]).
    eta2: f64,
    /// `alpha h` of Eq. 12 (m).
    alpha_h: f64,
    /// Volume of a wall particle, `dx^D` (m^D): its mass is `rho_w dx^D`.
    wall_volume: f64,
    /// `dx/2` (m), the smallest distance of a fluid particle to a wall surface.
    half_dx: f64,
}

/// Pass 2: the momentum equation for one set of periodic axes (`PERIODIC`: any); one gather
/// loop over each particle's neighbours (fluid pairs, then wall pairs) that sums every term of
/// Eq. 10 in registers, each term a function below inlined into it.
#[allow(clippy::too_many_arguments)]
pub(crate) fn momentum_as<const D: usize, const PERIODIC: bool>(
    ctx: &ForceContext<'_, D>,
    fluid: &Fluid<D>,
    walls: &Walls<D>,
    fluid_fluid: &NeighbourList,
    fluid_wall: &NeighbourList,
    derived: &[Derived<D>],
    momentum: &[MomentumNeighbour<D>],
    pair: &[PairTerms],
    wall_p: &[(f64, f64)],
    acc: &mut [Vector<D>],
    xsph: &mut [Vector<D>],
) {
    let h = ctx.kernel.smoothing_length();
    let k = PairConstants {
        rc2: ctx.kernel.support_radius().powi(2),
        h,
        eta2: crate::base::kernel::pair_eta2(h),
        alpha_h: ctx.alpha * h,
        wall_volume: ctx.dx.powi(D as i32),
        half_dx: 0.5 * ctx.dx,
    };
    acc.par_iter_mut()
        .zip(xsph.par_iter_mut())
        .with_min_len(MIN_CHUNK)
        .with_max_len(MAX_CHUNK)
        .enumerate()
        .for_each(|(i, (a_out, xs_out))| {
            let ni = momentum[i];
            let inv_rho2 = ni.inv_rho * ni.inv_rho;
            let own = Own {
                n: ni,
                d: &derived[i],
                inv_rho2,
                tau_over_rho2: derived[i].tau * inv_rho2,
            };
            let xi = fluid.x[i];
            let mut a = ctx.gravity;
            let mut xs = Vector::<D>::zeros();
            for (&j, t) in fluid_fluid.of(i).iter().zip(&pair[fluid_fluid.range(i)]) {
                let j = j as usize;
                let nj = &momentum[j];
                let r = ctx.domain.displacement_as::<PERIODIC>(&xi, &nj.x);
                fluid_pair(ctx, &k, &own, nj, &derived[j], t, &r, &mut a, &mut xs);
            }
            // Walls: viscous coupling (fluid stress mirrored), pressure, repulsion, slip.
            let mut nearest_slip = NearestSlipWall::default();
            for &w in fluid_wall.of(i) {
                let w = w as usize;
                let r = ctx.domain.displacement_as::<PERIODIC>(&xi, &walls.x[w]);
                let r2 = r.norm_squared();
                if r2 >= k.rc2 {
                    continue;
                }
                wall_pair(ctx, &k, &own, walls, w, wall_p[w], &r, r2, &mut a);
                if let WallCondition::Murata { .. } = ctx.wall_conditions[walls.wall[w] as usize] {
                    let d_i = r.dot(&walls.normal[w]) - walls.depth[w];
                    nearest_slip.offer(w, r2, d_i, ctx.dx);
                }
            }
            if let (Some((w, d_i)), true) = (nearest_slip.contact(ctx.dx), ctx.viscous_explicit) {
                if let Some(slip) = slip_traction(ctx, &k, &own, walls, w, d_i, fluid.mass[i], &a) {
                    a += slip;
                }
            }
            *a_out = a;
            *xs_out = xs * ctx.xsph_epsilon;
        });
}

/// The terms of Eq. 10 between fluid particles `i` (`own`) and `j` (`nj`, `dj`) at `r = x_i -
/// x_j` with pass 1's kernel factors `t`: pressure (with the artificial pressure), Monaghan's
/// artificial viscosity (Eq. 12) and the viscous force of the operator, added to `a`; the XSPH
/// sum to `xs`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn fluid_pair<const D: usize>(
    ctx: &ForceContext<'_, D>,
    k: &PairConstants,
    own: &Own<'_, D>,
    nj: &MomentumNeighbour<D>,
    dj: &Derived<D>,
    t: &PairTerms,
    r: &Vector<D>,
    a: &mut Vector<D>,
    xs: &mut Vector<D>,
) {
    let ni = &own.n;
    let ap = ctx.artificial_pressure;
    // Pass 1's kernel terms; both 0 beyond the support, where every term below vanishes.
    let gw = r * t.grad_factor;
    let mj = nj.mass;
    let vij = ni.v - nj.v;
    let vr = vij.dot(r);
    // Eq. 12: Monaghan's artificial viscosity, only for approaching pairs (vr < 0), with
    // c_bar = (c_i + c_j)/2 and rho_bar = (rho_i + rho_j)/2.
    let pi_ij = k.alpha_h * (ni.c + nj.c) * (-vr).max(0.0) * t.inv_r2_eta2 / (ni.rho + nj.rho);
    // With the implicit pressure only the artificial viscosity stays here.
    let scalar = if ctx.pressure_explicit {
        let extra = if ap.is_on() {
            ap.pair(ctx.kernel.w(r.norm()), ni.p_over_rho2, nj.p_over_rho2)
        } else {
            0.0
        };
        ni.p_over_rho2 + nj.p_over_rho2 + pi_ij + extra
    } else {
        pi_ij
    };
    match ctx.viscous {
        ViscousOperator::Laplacian | ViscousOperator::LaplacianTranspose
            if !ctx.viscous_explicit =>
        {
            *a -= gw * (scalar * mj);
        }
        ViscousOperator::Laplacian | ViscousOperator::LaplacianTranspose => {
            // r . grad W = r^2 (dW/dr)/r.
            let kv = ctx.viscosity_mean.pair_sum(ni.viscosity, nj.viscosity)
                * ni.inv_rho
                * nj.inv_rho
                * r.norm_squared()
                * t.grad_factor
                * t.inv_r2_eta2;
            *a += (vij * kv - gw * scalar) * mj;
            if ctx.viscous == ViscousOperator::LaplacianTranspose {
                // 1/rho_i V_j (T_i + T_j) . grad W, with V_j = m_j / rho_j.
                *a += ((own.d.t_hat + dj.t_hat) * gw) * (ni.inv_rho * mj * nj.inv_rho);
            }
        }
        ViscousOperator::Stress => {
            let stress = own.tau_over_rho2 + dj.tau * (nj.inv_rho * nj.inv_rho);
            *a += (stress * gw - gw * scalar) * mj;
        }
    }
    if ctx.xsph_epsilon > 0.0 {
        let r2 = r.norm_squared();
        if r2 < k.rc2 {
            *xs -= vij * (mj / (0.5 * (ni.rho + nj.rho)) * ctx.kernel.w(r2.sqrt()));
        }
    }
}

/// The terms of Eq. 10 between fluid particle `i` (`own`) and wall particle `w` at `r = x_i -
/// x_w` inside the support (`r2 = |r|^2`), added to `a`: the viscous coupling, the artificial
/// viscosity against the moving wall, the wall pressure and Monaghan's repulsion.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn wall_pair<const D: usize>(
    ctx: &ForceContext<'_, D>,
    k: &PairConstants,
    own: &Own<'_, D>,
    walls: &Walls<D>,
    w: usize,
    wall_p: (f64, f64),
    r: &Vector<D>,
    r2: f64,
    a: &mut Vector<D>,
) {
    let ni = &own.n;
    let rr = r2.sqrt();
    let gw = r * ctx.kernel.grad_factor(rr);
    wall_viscous(ctx, k, own, walls, w, r, r2, &gw, a);
    // Eq. 12 against the wall particle (moving with the wall) damps wall-normal oscillations
    // as between fluid particles.
    let viw = ni.v - walls.v[w];
    let vr = viw.dot(r);
    let pi_iw = if vr < 0.0 {
        -ctx.alpha * own.d.c * k.h * vr / (ni.rho * (r2 + k.eta2))
    } else {
        0.0
    };
    // Eq. 10 against the wall particle of mass rho_w V, with Adami's Shepard pressure of the
    // wall particle and/or the fluid particle's own mirrored one (`sph.wall_pressure`: the
    // gradient's parts that carry each); with `wall_projection` along the wall normal and
    // gravity only.
    let (p_w, rho_w) = match ctx.wall_pressure {
        WallPressure::Mirror => (0.0, ni.rho),
        _ => wall_p,
    };
    if ctx.pressure_explicit {
        wall_pressure_force(ctx, k, own, walls, w, p_w, rho_w, r, rr, &gw, a);
    }
    *a -= gw * (pi_iw * rho_w * k.wall_volume);
    let n = &walls.normal[w];
    if rr < ctx.repulsive.r0 {
        // Monaghan's force projected on the wall normal for a particle in front of the wall
        // particle: no tangential (friction-like) component from the particle corrugation.
        // Beside or behind it (at the edges and corners of blocks, such as the bottom of a
        // rising gate) the normal says nothing about the approach direction: there the force
        // is Monaghan's radial one.
        let rn = r.dot(n);
        if rn > 0.5 * rr {
            *a += n * (rn * ctx.repulsive.factor(rr));
        } else {
            *a += r * ctx.repulsive.factor(rr);
        }
    }
}

/// The viscous coupling of fluid particle `i` to wall particle `w` (kernel gradient `gw`),
/// added to `a`: the Laplacian form against the wall particle's ghost velocity (with the
/// adjoint of the wall part of the transposed term), or (stress route) the fluid particle's
/// extra stress mirrored onto it. Nothing when the viscosity is implicit.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn wall_viscous<const D: usize>(
    ctx: &ForceContext<'_, D>,
    k: &PairConstants,
    own: &Own<'_, D>,
    walls: &Walls<D>,
    w: usize,
    r: &Vector<D>,
    r2: f64,
    gw: &Vector<D>,
    a: &mut Vector<D>,
) {
    let ni = &own.n;
    match ctx.viscous {
        ViscousOperator::Laplacian | ViscousOperator::LaplacianTranspose
            if !ctx.viscous_explicit => {}
        ViscousOperator::Laplacian | ViscousOperator::LaplacianTranspose => {
            let n = walls.normal[w];
            let d_i = (r.dot(&n) - walls.depth[w]).max(k.half_dx);
            let cond = ctx.wall_conditions[walls.wall[w] as usize];
            let ghost = cond.ghost_velocity(&ni.v, &walls.v[w], &n, walls.depth[w], d_i);
            let kw = wall_laplacian_weight(own.d.viscosity, ni.rho, r.dot(gw), r2 + k.eta2);
            *a += (ni.v - ghost) * (kw * k.wall_volume);
            if ctx.viscous == ViscousOperator::LaplacianTranspose {
                // 1/rho_i V_w B_iw T_i . grad W (the adjoint of the wall part of L).
                let b = cond.ghost_coupling(&walls.v[w], &n, walls.depth[w], d_i);
                *a += (b * (own.d.t_hat * gw)) * (ni.inv_rho * k.wall_volume);
            }
        }
        ViscousOperator::Stress => *a += (own.tau_over_rho2 * gw) * (2.0 * ni.rho * k.wall_volume),
    }
}

/// The pressure force of Eq. 10 of wall particle `w` (pressure `p_w`, density `rho_w`) on
/// fluid particle `i`, added to `a`: the parts of the kernel gradient `gw` (projected with
/// `wall_projection`) that carry the fluid particle's, the Shepard wall and the mirrored
/// pressure (`sph.wall_pressure`, [`split_gradient`]), with the artificial pressure.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn wall_pressure_force<const D: usize>(
    ctx: &ForceContext<'_, D>,
    k: &PairConstants,
    own: &Own<'_, D>,
    walls: &Walls<D>,
    w: usize,
    p_w: f64,
    rho_w: f64,
    r: &Vector<D>,
    rr: f64,
    gw: &Vector<D>,
    a: &mut Vector<D>,
) {
    let ni = &own.n;
    let p_i = ni.p_over_rho2;
    let ap = ctx.artificial_pressure;
    let gp = if ctx.wall_projection {
        wall_pressure_direction(gw, r, &walls.normal[w], &ctx.gravity)
    } else {
        *gw
    };
    let parts = split_gradient(ctx.wall_pressure, &gp, r, &walls.normal[w], &ctx.gravity);
    let extra = |p_w2: f64| {
        if ap.is_on() {
            ap.pair(ctx.kernel.w(rr), p_i, p_w2)
        } else {
            0.0
        }
    };
    let p_w2 = p_w / (rho_w * rho_w);
    match ctx.wall_pressure {
        // Adami's Eq. 27 term as written, one product of the whole gradient.
        WallPressure::Shepard => *a -= gp * ((p_i + p_w2 + extra(p_w2)) * rho_w * k.wall_volume),
        WallPressure::Mirror => {}
        _ => *a -= (parts.own * (p_i + extra(p_w2)) + parts.wall * p_w2) * (rho_w * k.wall_volume),
    }
    if matches!(
        ctx.wall_pressure,
        WallPressure::Mirror | WallPressure::Split
    ) {
        // (p_i/rho_i^2 + p_m/rho_i^2) rho_i V, the mirror's density rho_i.
        let p_m = mirror_pressure(own.d.p, ni.rho, &body_force(ctx.gravity, walls, w), r);
        let p_m2 = p_m * own.inv_rho2;
        *a -= parts.mirror * ((p_i + p_m2 + extra(p_m2)) * ni.rho * k.wall_volume);
    }
}

/// Murata's slip traction (Eq. 20) of the wall particle `w` in contact (`d_i` from the wall
/// surface) on fluid particle `i` of mass `mass_kg`, given its other acceleration `a`: the
/// wall's slip law (model::walls::slip: delta from d_i) on the tangential velocity; `None`
/// where the law exerts none.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn slip_traction<const D: usize>(
    ctx: &ForceContext<'_, D>,
    k: &PairConstants,
    own: &Own<'_, D>,
    walls: &Walls<D>,
    w: usize,
    d_i: f64,
    mass_kg: f64,
    a: &Vector<D>,
) -> Option<Vector<D>> {
    let (tau_sy_pa, k_s) =
        ctx.wall_conditions[walls.wall[w] as usize].murata_law(d_i, k.half_dx)?;
    let n = walls.normal[w];
    let rel = own.n.v - walls.v[w];
    let u_t = rel - n * rel.dot(&n);
    let a_t = a - n * a.dot(&n);
    Some(murata_acceleration(
        tau_sy_pa,
        k_s,
        &u_t,
        &a_t,
        ctx.dx.powi(D as i32 - 1) / mass_kg,
        ctx.dt_s,
    ))
}
