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

#[allow(clippy::too_many_arguments)]
// Long because it is the one gather loop over each particle's neighbours (fluid pairs, then
// wall pairs) that sums every term of Eq. 10 in registers; split into passes it would read
// the neighbour records once per term (the hot loop of the code: docs/performance.md).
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
    let rc2 = ctx.kernel.support_radius().powi(2);
    let h = ctx.kernel.smoothing_length();
    let eta2 = crate::base::kernel::pair_eta2(h);
    let alpha_h = ctx.alpha * h;
    let wall_mass_factor = ctx.dx.powi(D as i32);
    let contact_area = ctx.dx.powi(D as i32 - 1);
    let half_dx = 0.5 * ctx.dx;
    let r0 = ctx.repulsive.r0;
    let ap = ctx.artificial_pressure;
    acc.par_iter_mut()
        .zip(xsph.par_iter_mut())
        .with_min_len(MIN_CHUNK)
        .with_max_len(MAX_CHUNK)
        .enumerate()
        .for_each(|(i, (a_out, xs_out))| {
            let xi = fluid.x[i];
            let vi = fluid.v[i];
            let di = &derived[i];
            let ni = momentum[i];
            let rho_i = fluid.rho[i];
            let inv_rho_i = ni.inv_rho;
            let inv_rho_i2 = inv_rho_i * inv_rho_i;
            let p_i = ni.p_over_rho2;
            let tau_i = di.tau * inv_rho_i2;
            let mut a = ctx.gravity;
            let mut xs = Vector::<D>::zeros();
            for (&j, t) in fluid_fluid.of(i).iter().zip(&pair[fluid_fluid.range(i)]) {
                let j = j as usize;
                let nj = &momentum[j];
                let r = ctx.domain.displacement_as::<PERIODIC>(&xi, &nj.x);
                // Pass 1's kernel terms; both 0 beyond the support, where every term below
                // vanishes.
                let gw = r * t.grad_factor;
                let mj = nj.mass;
                let vij = vi - nj.v;
                let vr = vij.dot(&r);
                // Eq. 12: Monaghan's artificial viscosity, only for approaching pairs (vr < 0),
                // with c_bar = (c_i + c_j)/2 and rho_bar = (rho_i + rho_j)/2.
                let pi_ij =
                    alpha_h * (ni.c + nj.c) * (-vr).max(0.0) * t.inv_r2_eta2 / (rho_i + nj.rho);
                // With the implicit pressure only the artificial viscosity stays here.
                let scalar = if ctx.pressure_explicit {
                    let extra = if ap.is_on() {
                        ap.pair(ctx.kernel.w(r.norm()), p_i, nj.p_over_rho2)
                    } else {
                        0.0
                    };
                    p_i + nj.p_over_rho2 + pi_ij + extra
                } else {
                    pi_ij
                };
                match ctx.viscous {
                    ViscousOperator::Laplacian | ViscousOperator::LaplacianTranspose
                        if !ctx.viscous_explicit =>
                    {
                        a -= gw * (scalar * mj);
                    }
                    ViscousOperator::Laplacian | ViscousOperator::LaplacianTranspose => {
                        // r . grad W = r^2 (dW/dr)/r.
                        let k = ctx.viscosity_mean.pair_sum(ni.viscosity, nj.viscosity)
                            * inv_rho_i
                            * nj.inv_rho
                            * r.norm_squared()
                            * t.grad_factor
                            * t.inv_r2_eta2;
                        a += (vij * k - gw * scalar) * mj;
                        if ctx.viscous == ViscousOperator::LaplacianTranspose {
                            // 1/rho_i V_j (T_i + T_j) . grad W, with V_j = m_j / rho_j.
                            a += ((di.t_hat + derived[j].t_hat) * gw)
                                * (inv_rho_i * mj * nj.inv_rho);
                        }
                    }
                    ViscousOperator::Stress => {
                        let dj = &derived[j];
                        let stress = tau_i + dj.tau * (nj.inv_rho * nj.inv_rho);
                        a += (stress * gw - gw * scalar) * mj;
                    }
                }
                if ctx.xsph_epsilon > 0.0 {
                    let r2 = r.norm_squared();
                    if r2 < rc2 {
                        xs -= vij * (mj / (0.5 * (rho_i + nj.rho)) * ctx.kernel.w(r2.sqrt()));
                    }
                }
            }
            // Walls: viscous coupling (fluid stress mirrored), repulsion, slip traction.
            let mut nearest_slip = NearestSlipWall::default();
            for &w in fluid_wall.of(i) {
                let w = w as usize;
                let r = ctx.domain.displacement_as::<PERIODIC>(&xi, &walls.x[w]);
                let r2 = r.norm_squared();
                if r2 >= rc2 {
                    continue;
                }
                let rr = r2.sqrt();
                let gw = r * ctx.kernel.grad_factor(rr);
                // Viscous coupling: the Laplacian form against the wall particle's ghost
                // velocity, or (stress route) the fluid particle's extra stress mirrored onto it.
                match ctx.viscous {
                    ViscousOperator::Laplacian | ViscousOperator::LaplacianTranspose
                        if !ctx.viscous_explicit => {}
                    ViscousOperator::Laplacian | ViscousOperator::LaplacianTranspose => {
                        let n = walls.normal[w];
                        let d_i = (r.dot(&n) - walls.depth[w]).max(half_dx);
                        let cond = ctx.wall_conditions[walls.wall[w] as usize];
                        let ghost = cond.ghost_velocity(&vi, &walls.v[w], &n, walls.depth[w], d_i);
                        let k = wall_laplacian_weight(di.viscosity, rho_i, r.dot(&gw), r2 + eta2);
                        a += (vi - ghost) * (k * wall_mass_factor);
                        if ctx.viscous == ViscousOperator::LaplacianTranspose {
                            // 1/rho_i V_w B_iw T_i . grad W (the adjoint of the wall part of L).
                            let b = cond.ghost_coupling(&walls.v[w], &n, walls.depth[w], d_i);
                            a += (b * (di.t_hat * gw)) * (inv_rho_i * wall_mass_factor);
                        }
                    }
                    ViscousOperator::Stress => a += (tau_i * gw) * (2.0 * rho_i * wall_mass_factor),
                }
                // Eq. 12 against the wall particle (moving with the wall) damps wall-normal
                // oscillations as between fluid particles.
                let viw = vi - walls.v[w];
                let vr = viw.dot(&r);
                let pi_iw = if vr < 0.0 {
                    -ctx.alpha * di.c * h * vr / (rho_i * (r2 + eta2))
                } else {
                    0.0
                };
                // Eq. 10 against the wall particle of mass rho_w V, with Adami's Shepard
                // pressure of the wall particle and/or the fluid particle's own mirrored one
                // (`sph.wall_pressure`: the gradient's parts that carry each); with
                // `wall_projection` along the wall normal and gravity only.
                let (p_w, rho_w) = match ctx.wall_pressure {
                    WallPressure::Mirror => (0.0, rho_i),
                    _ => wall_p[w],
                };
                if ctx.pressure_explicit {
                    let gp = if ctx.wall_projection {
                        wall_pressure_direction(&gw, &r, &walls.normal[w], &ctx.gravity)
                    } else {
                        gw
                    };
                    let parts =
                        split_gradient(ctx.wall_pressure, &gp, &r, &walls.normal[w], &ctx.gravity);
                    let extra = |p_w2: f64| {
                        if ap.is_on() {
                            ap.pair(ctx.kernel.w(rr), p_i, p_w2)
                        } else {
                            0.0
                        }
                    };
                    let p_w2 = p_w / (rho_w * rho_w);
                    match ctx.wall_pressure {
                        // Adami's term as one product (the shipped cases' bits).
                        WallPressure::Shepard => {
                            a -= gp * ((p_i + p_w2 + extra(p_w2)) * rho_w * wall_mass_factor)
                        }
                        WallPressure::Mirror => {}
                        _ => {
                            a -= (parts.own * (p_i + extra(p_w2)) + parts.wall * p_w2)
                                * (rho_w * wall_mass_factor)
                        }
                    }
                    if matches!(
                        ctx.wall_pressure,
                        WallPressure::Mirror | WallPressure::Split
                    ) {
                        // (p_i/rho_i^2 + p_m/rho_i^2) rho_i V, the mirror's density rho_i.
                        let p_m =
                            mirror_pressure(di.p, rho_i, &body_force(ctx.gravity, walls, w), &r);
                        let p_m2 = p_m * inv_rho_i2;
                        a -= parts.mirror * ((p_i + p_m2 + extra(p_m2)) * rho_i * wall_mass_factor);
                    }
                }
                a -= gw * (pi_iw * rho_w * wall_mass_factor);
                let n = &walls.normal[w];
                if rr < r0 {
                    // Monaghan's force projected on the wall normal for a particle in front of
                    // the wall particle: no tangential (friction-like) component from the
                    // particle corrugation. Beside or behind it (at the edges and corners of
                    // blocks, such as the bottom of a rising gate) the normal says nothing about
                    // the approach direction: there the force is Monaghan's radial one.
                    let rn = r.dot(n);
                    if rn > 0.5 * rr {
                        a += n * (rn * ctx.repulsive.factor(rr));
                    } else {
                        a += r * ctx.repulsive.factor(rr);
                    }
                }
                if let WallCondition::Murata { .. } = ctx.wall_conditions[walls.wall[w] as usize] {
                    let d_i = r.dot(&walls.normal[w]) - walls.depth[w];
                    nearest_slip.offer(w, r2, d_i, ctx.dx);
                }
            }
            if let (Some((w, d_i)), true) = (nearest_slip.contact(ctx.dx), ctx.viscous_explicit) {
                {
                    // Eq. 20 in the wall's slip law (model::walls::slip: delta from d_i).
                    if let Some((tau_sy_pa, k_s)) =
                        ctx.wall_conditions[walls.wall[w] as usize].murata_law(d_i, half_dx)
                    {
                        let n = walls.normal[w];
                        let rel = vi - walls.v[w];
                        let u_t = rel - n * rel.dot(&n);
                        let a_t = a - n * a.dot(&n);
                        a += murata_acceleration(
                            tau_sy_pa,
                            k_s,
                            &u_t,
                            &a_t,
                            contact_area / fluid.mass[i],
                            ctx.dt_s,
                        );
                    }
                }
            }
            *a_out = a;
            *xs_out = xs * ctx.xsph_epsilon;
        });
}
