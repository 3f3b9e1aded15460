//! The continuity equation, Eq. 9, as the implicit scheme needs it: the change of the density
//! rate for a change of the velocities.

use super::ForceContext;
use crate::base::dim::Vector;
use crate::base::kernel::Kernel;
use crate::particles::neighbours::NeighbourList;
use crate::particles::{Fluid, Walls};

/// The change of the continuity rate of Eq. 9 of fluid particle `i` when the fluid velocities
/// change by `dv` and the walls do not: `sum_j m_j (dv_i - dv_j) . grad_i W_ij + sum_w rho_i
/// V_w (dv_i . n_w)(n_w . grad_i W_iw)` (Eq. 9 is affine in the velocities; the wall part is
/// that of [`add_wall_strain`]). The implicit scheme corrects the density with it for the
/// velocity change of its viscous solve (docs/equations.md section 12).
pub fn continuity_change<const D: usize>(
    ctx: &ForceContext<'_, D>,
    i: usize,
    fluid: &Fluid<D>,
    dv: &[Vector<D>],
    walls: &Walls<D>,
    fluid_fluid: &NeighbourList,
    fluid_wall: &NeighbourList,
) -> f64 {
    let rc2 = ctx.kernel.support_radius().powi(2);
    let xi = fluid.x[i];
    let dvi = dv[i];
    let mut drho = 0.0;
    for &j in fluid_fluid.of(i) {
        let j = j as usize;
        let r = ctx.domain.displacement(&xi, &fluid.x[j]);
        let r2 = r.norm_squared();
        if r2 < rc2 {
            let gw = r * ctx.kernel.grad_factor(r2.sqrt());
            drho += fluid.mass[j] * (dvi - dv[j]).dot(&gw);
        }
    }
    let wall_volume = ctx.dx.powi(D as i32);
    for &w in fluid_wall.of(i) {
        let w = w as usize;
        let r = ctx.domain.displacement(&xi, &walls.x[w]);
        let r2 = r.norm_squared();
        if r2 < rc2 {
            let gw = r * ctx.kernel.grad_factor(r2.sqrt());
            let n = walls.normal[w];
            drho += fluid.rho[i] * wall_volume * dvi.dot(&n) * n.dot(&gw);
        }
    }
    drho
}
