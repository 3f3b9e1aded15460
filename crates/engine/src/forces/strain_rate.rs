//! The velocity gradient and the strain rate of every fluid particle (fluid and wall
//! neighbours, walls with their ghost velocity), the shear-rate invariant of Eq. 14, the
//! rheology's apparent viscosity and the extra stress `tau = 2 eta_app dev(D)`, with the
//! continuity rate of Eq. 9 in the same pass; the free-surface gradient correction.

use super::viscous::transpose_stress;
use super::viscous::ViscosityMean;
use super::viscous::ViscousOperator;
use super::ForceContext;
use super::MomentumNeighbour;
use super::PairTerms;
use super::StrainNeighbour;
use crate::base::dim::{deviator, shear_rate_invariant, sym, Tensor, Vector};
use crate::base::kernel::Kernel;
use crate::base::parallel::{FORCE_MAX_CHUNK as MAX_CHUNK, MIN_CHUNK};
use crate::particles::neighbours::NeighbourList;
use crate::particles::{Derived, Fluid, Walls};
use rayon::prelude::*;

/// Pass 1: pressure, strain rate, rheology, extra stress and continuity. `sigma_n` is the
/// per-particle normal stress (Pa) for pressure-dependent rheologies; `strain` from
/// [`gather_strain_neighbours`]. Also fills the [`MomentumNeighbour`] records and the per-pair
/// [`PairTerms`] for pass 2.
#[allow(clippy::too_many_arguments)]
pub fn strain_and_stress<const D: usize>(
    ctx: &ForceContext<'_, D>,
    fluid: &Fluid<D>,
    strain: &[StrainNeighbour<D>],
    sigma_n: &[f64],
    walls: &Walls<D>,
    fluid_fluid: &NeighbourList,
    fluid_wall: &NeighbourList,
    out: &mut [Derived<D>],
    momentum: &mut [MomentumNeighbour<D>],
    pair: &mut [PairTerms],
) {
    if ctx.domain.any_periodic() {
        strain_and_stress_as::<D, true>(
            ctx,
            fluid,
            strain,
            sigma_n,
            walls,
            fluid_fluid,
            fluid_wall,
            out,
            momentum,
            pair,
        );
    } else {
        strain_and_stress_as::<D, false>(
            ctx,
            fluid,
            strain,
            sigma_n,
            walls,
            fluid_fluid,
            fluid_wall,
            out,
            momentum,
            pair,
        );
    }
}

#[allow(clippy::too_many_arguments)]
// Long for the same reason as `momentum_as`: one gather loop per particle for L, the
// continuity rate and the pair records pass 2 reuses.
pub(crate) fn strain_and_stress_as<const D: usize, const PERIODIC: bool>(
    ctx: &ForceContext<'_, D>,
    fluid: &Fluid<D>,
    strain: &[StrainNeighbour<D>],
    sigma_n: &[f64],
    walls: &Walls<D>,
    fluid_fluid: &NeighbourList,
    fluid_wall: &NeighbourList,
    out: &mut [Derived<D>],
    momentum: &mut [MomentumNeighbour<D>],
    pair: &mut [PairTerms],
) {
    let rc2 = ctx.kernel.support_radius().powi(2);
    let h = ctx.kernel.smoothing_length();
    let eta2 = crate::base::kernel::pair_eta2(h);
    // Density diffusion (Molteni & Colagrossi 2009 with the hydrostatic part removed,
    // Fourtakas et al. 2019): drho_i += 2 delta h c0 sum_j V_j (rho_j - rho_i - rho^H_ji)
    // (-r_ij . grad_i W_ij) / (r_ij^2 + 0.01 h^2), rho^H_ji = -rho_i g . r_ij / c_i^2 the
    // hydrostatic density difference (the Tait hydrostatic state has grad rho = rho g / c^2,
    // Eq. 11), so a fluid at rest under gravity feels nothing.
    let diffusion = 2.0 * ctx.density_diffusion * h * ctx.eos.c0_m_s;
    // Either option off: no per-pair work for it (the moment M, the diffusion sum).
    let (diffuse, correct) = (ctx.density_diffusion > 0.0, ctx.gradient_correction);
    let transpose_term = ctx.viscous == ViscousOperator::LaplacianTranspose && ctx.viscous_explicit;
    let body =
        |i: usize, o: &mut Derived<D>, mn: &mut MomentumNeighbour<D>, pt: &mut [PairTerms]| {
            let xi = fluid.x[i];
            let vi = fluid.v[i];
            let rho_i = fluid.rho[i];
            let hydro = if diffuse {
                let c_i = ctx.eos.sound_speed(rho_i);
                ctx.gravity * (-rho_i / (c_i * c_i))
            } else {
                Vector::<D>::zeros()
            };
            let mut l = Tensor::<D>::zeros();
            let mut m = Tensor::<D>::zeros();
            let mut drho = 0.0;
            let mut diff = 0.0;
            // max |v_ij . r_ij| / (r^2 + 0.01 h^2); times h below (Eq. 25).
            let mut vr_max: f64 = 0.0;
            for (&j, t) in fluid_fluid.of(i).iter().zip(pt.iter_mut()) {
                let nj = &strain[j as usize];
                let r = ctx.domain.displacement_as::<PERIODIC>(&xi, &nj.x);
                let r2 = r.norm_squared();
                // Listed pairs beyond the support (the Verlet skin) get zero terms: the kernel
                // gradient vanishes there, and the selected inverse distance keeps them out of
                // the Courant limit. No branch.
                let f = ctx.kernel.grad_factor(r2.sqrt());
                let inv_r2_eta2 = if r2 < rc2 { 1.0 / (r2 + eta2) } else { 0.0 };
                *t = PairTerms {
                    grad_factor: f,
                    inv_r2_eta2,
                };
                let gw = r * f;
                let vij = vi - nj.v;
                drho += nj.mass * vij.dot(&gw);
                if diffuse {
                    let rho_h = hydro.dot(&r);
                    diff += (nj.mass - nj.volume * (rho_i + rho_h)) * (-r.dot(&gw)) * inv_r2_eta2;
                }
                l -= (vij * nj.volume) * gw.transpose();
                if correct {
                    m -= (r * nj.volume) * gw.transpose();
                }
                vr_max = vr_max.max((vij.dot(&r) * inv_r2_eta2).abs());
            }
            add_wall_strain::<D, PERIODIC>(
                ctx,
                &xi,
                &vi,
                rho_i,
                walls,
                fluid_wall.of(i),
                &mut l,
                &mut m,
                &mut drho,
            );
            let l_plain = l;
            let l = corrected_gradient(ctx.gradient_correction, l, &m);
            let drho_diffusion = diffusion * diff;
            drho += drho_diffusion;
            let dev = deviator(&sym(&l));
            let gamma_dot = shear_rate_invariant(&dev);
            let state = &fluid.state[i];
            let resp = ctx.rheology.response(gamma_dot, sigma_n[i], state);
            let rho = rho_i;
            let p = crate::forces::free_surface::pressure(ctx.eos, rho, ctx.surface, i);
            let inv_rho = 1.0 / rho;
            *o = Derived {
                p,
                p_over_rho2: p * inv_rho * inv_rho,
                inv_rho,
                c: ctx.eos.sound_speed(rho),
                tau: dev * (2.0 * resp.viscosity_pa_s),
                gamma_dot,
                viscosity: resp.viscosity_pa_s,
                drho,
                drho_diffusion,
                mu_max: h * vr_max,
                t_hat: if transpose_term {
                    transpose_stress(resp.viscosity_pa_s, &l_plain)
                } else {
                    Tensor::<D>::zeros()
                },
            };
            *mn = MomentumNeighbour {
                x: xi,
                v: vi,
                mass: fluid.mass[i],
                rho,
                p_over_rho2: o.p_over_rho2,
                c: o.c,
                inv_rho,
                viscosity: o.viscosity,
            };
        };
    fluid_fluid.par_for_each_mut(
        (&mut *out, &mut *momentum),
        pair,
        MIN_CHUNK,
        &|i, (o, mn), pt| body(i, o, mn, pt),
    );
    // The transposed-gradient stress takes the viscosity of ViscosityMean::transpose_viscosity:
    // T_i scales with it, so a rescale once all viscosities are known.
    if transpose_term && ctx.viscosity_mean != ViscosityMean::Arithmetic {
        let mn: &[MomentumNeighbour<D>] = momentum;
        let pt: &[PairTerms] = pair;
        out.par_iter_mut()
            .with_min_len(MIN_CHUNK)
            .with_max_len(MAX_CHUNK)
            .enumerate()
            .for_each(|(i, o)| {
                if o.viscosity <= 0.0 {
                    return;
                }
                let range = fluid_fluid.range(i);
                let neighbours = fluid_fluid
                    .of(i)
                    .iter()
                    .zip(&pt[range])
                    .filter(|(_, t)| t.inv_r2_eta2 > 0.0)
                    .map(|(&j, _)| mn[j as usize].viscosity);
                let eta_t = ctx
                    .viscosity_mean
                    .transpose_viscosity(o.viscosity, neighbours);
                o.t_hat *= eta_t / o.viscosity;
            });
    }
}

/// The velocity gradient `L_i = -sum_j V_j v_ij (x) grad_i W_ij - sum_w V_w (v_i - v_ghost) (x)
/// grad_i W_iw` of fluid particle `i` for the velocity field `v` (fluid and walls with their
/// ghost velocities), with the continuity rate of Eq. 9 and the largest `|h v_ij . r_ij /
/// (r_ij^2 + 0.01 h^2)|` of Eq. 25 as by-products: (L, drho/dt, mu_max), for a velocity field
/// other than the particles' own (the implicit scheme's Picard passes; the explicit pass 1
/// reuses its pair records instead). The wall part is [`add_wall_strain`], as in pass 1.
#[inline]
pub fn velocity_gradient<const D: usize>(
    ctx: &ForceContext<'_, D>,
    i: usize,
    fluid: &Fluid<D>,
    v: &[Vector<D>],
    walls: &Walls<D>,
    fluid_fluid: &NeighbourList,
    fluid_wall: &NeighbourList,
) -> (Tensor<D>, f64, f64) {
    let rc2 = ctx.kernel.support_radius().powi(2);
    let h = ctx.kernel.smoothing_length();
    let xi = fluid.x[i];
    let vi = v[i];
    let mut l = Tensor::<D>::zeros();
    let mut m = Tensor::<D>::zeros();
    let mut drho = 0.0;
    let mut mu_max: f64 = 0.0;
    for &j in fluid_fluid.of(i) {
        let j = j as usize;
        let r = ctx.domain.displacement(&xi, &fluid.x[j]);
        let r2 = r.norm_squared();
        if r2 >= rc2 {
            continue;
        }
        let gw = r * ctx.kernel.grad_factor(r2.sqrt());
        let vij = vi - v[j];
        let mj = fluid.mass[j];
        drho += mj * vij.dot(&gw);
        let vol = mj / fluid.rho[j];
        l -= (vij * vol) * gw.transpose();
        if ctx.gradient_correction {
            m -= (r * vol) * gw.transpose();
        }
        let vr = vij.dot(&r);
        mu_max = mu_max.max((h * vr / (r2 + crate::base::kernel::pair_eta2(h))).abs());
    }
    add_wall_strain::<D, true>(
        ctx,
        &xi,
        &vi,
        fluid.rho[i],
        walls,
        fluid_wall.of(i),
        &mut l,
        &mut m,
        &mut drho,
    );
    (
        corrected_gradient(ctx.gradient_correction, l, &m),
        drho,
        mu_max,
    )
}

/// Smallest `det M` (of the `D x D` moment below) for which the correction is applied: a
/// particle that has lost most of its kernel support (a splash, a corner of the free surface)
/// keeps the uncorrected gradient rather than an amplified one. A flat free surface has
/// `det M` about 0.5 in 2D.
pub const GRADIENT_CORRECTION_MIN_DET: f64 = 0.1;

/// The kernel-gradient correction of Bonet & Lok (1999) / Randles & Libersky (1996) applied to
/// the velocity gradient: `L M^-1` with `M = sum_j V_j (x_j - x_i) (x) grad_i W_ij` over fluid
/// and wall particles, so that a linear velocity field gives its exact gradient even where the
/// kernel support is cut by the free surface (where the plain sum underestimates the shear
/// rate by up to half). `M` is the identity for a full support, so only particles near the
/// free surface change. `L` unchanged when `apply` is false or `det M <
/// GRADIENT_CORRECTION_MIN_DET`.
#[inline]
pub fn corrected_gradient<const D: usize>(apply: bool, l: Tensor<D>, m: &Tensor<D>) -> Tensor<D> {
    if !apply || det(m) < GRADIENT_CORRECTION_MIN_DET {
        return l;
    }
    match m.try_inverse() {
        Some(minv) => l * minv,
        None => l,
    }
}

/// Determinant of a 1x1, 2x2 or 3x3 tensor (nalgebra offers it only for typenum dimensions).
#[inline]
pub(crate) fn det<const D: usize>(m: &Tensor<D>) -> f64 {
    match D {
        1 => m[(0, 0)],
        2 => m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)],
        _ => {
            m[(0, 0)] * (m[(1, 1)] * m[(2, 2)] - m[(1, 2)] * m[(2, 1)])
                - m[(0, 1)] * (m[(1, 0)] * m[(2, 2)] - m[(1, 2)] * m[(2, 0)])
                + m[(0, 2)] * (m[(1, 0)] * m[(2, 1)] - m[(1, 1)] * m[(2, 0)])
        }
    }
}

/// Adds the wall particles' part of the velocity gradient and of the continuity rate of a fluid
/// particle at `xi` with velocity `vi` and density `rho_i`: `L -= V_w (v_i - v_ghost) (x)
/// grad_i W_iw` with the ghost velocity of the wall's condition, and Eq. 9 with the wall
/// particle as a mirror of mass `rho_i V_w` moving with the wall. Only the normal relative
/// velocity compresses the fluid: sliding along a flat wall must not (nor excite the wall's
/// particle corrugation). Shared by pass 1 and [`velocity_gradient`].
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn add_wall_strain<const D: usize, const PERIODIC: bool>(
    ctx: &ForceContext<'_, D>,
    xi: &Vector<D>,
    vi: &Vector<D>,
    rho_i: f64,
    walls: &Walls<D>,
    wall_list: &[u32],
    l: &mut Tensor<D>,
    m: &mut Tensor<D>,
    drho: &mut f64,
) {
    let rc2 = ctx.kernel.support_radius().powi(2);
    let wall_volume = ctx.dx.powi(D as i32);
    let half_dx = 0.5 * ctx.dx;
    for &w in wall_list {
        let w = w as usize;
        let r = ctx.domain.displacement_as::<PERIODIC>(xi, &walls.x[w]);
        let r2 = r.norm_squared();
        if r2 >= rc2 {
            continue;
        }
        let gw = r * ctx.kernel.grad_factor(r2.sqrt());
        let n = walls.normal[w];
        let d_i = (r.dot(&n) - walls.depth[w]).max(half_dx);
        let cond = ctx.wall_conditions[walls.wall[w] as usize];
        let ghost = cond.ghost_velocity(vi, &walls.v[w], &n, walls.depth[w], d_i);
        *l -= ((vi - ghost) * wall_volume) * gw.transpose();
        if ctx.gradient_correction {
            *m -= (r * wall_volume) * gw.transpose();
        }
        *drho += rho_i * wall_volume * (vi - walls.v[w]).dot(&n) * n.dot(&gw);
    }
}
