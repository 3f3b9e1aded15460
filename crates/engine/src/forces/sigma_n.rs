//! The normal stress on the shear plane, sigma_n, per particle, for pressure-dependent rheology
//! (VGM, Eqs. 17-18). The paper says sigma_n varies with location and is larger lower down
//! (Section 4.2, Figs. 10-11) without saying how it is found; Table 2's values behave like an
//! overburden (validation.md section 1). Two documented choices:
//! - `overburden` (default): `sigma_n = rho0 |g| d`, with `d` the depth of the particle below the
//!   highest fluid particle of its vertical column (columns of width dx across gravity) plus
//!   dx/2 (the particle's cell reaches the free surface). A vertical normal stress, as in the
//!   rheometer where the air cylinders load the sample from above.
//! - `pressure`: the particle's compressive pressure Shepard-smoothed over its neighbours
//!   (lagged by one force evaluation), clamped at >= 0: `sigma_n = max(0, sum_j V_j p_j W_ij /
//!   sum_j V_j W_ij)` including the particle itself. The isotropic pressure is the mean normal
//!   stress; it carries the dynamic part of the pressure too.
//! - `{ uniform_pa = S }`: the same sigma_n = S everywhere (a rheometer's imposed normal load;
//!   used by the simple-shear validation).
//! - `table2`: Table 2's constant, the material's reference `sigma_n_pa` (2412, 2372 and
//!   2300 Pa for the presets) everywhere; refused for a material without one.
//! - `overburden-surcharge`: `overburden` plus Table 2's apparent surcharge
//!   [`TABLE2_SURCHARGE_PA`] = 252 Pa: Table 2's sigma_n is `rho g 0.100 m + 252 Pa` for all three
//!   series (2412 - 2159.8, 2372 - 2119.8, 2300 - 2047.2 = 252.2, 252.2, 252.8 Pa; validation.md
//!   section 1), as if the rheometer's 100 mm sample carried a 252 Pa load on top.

use crate::base::dim::Vector;
use crate::base::kernel::{CubicSpline, Kernel};
use crate::particles::neighbours::{Domain, NeighbourList};
use crate::particles::{Derived, Fluid};
use rayon::prelude::*;

pub use crate::model::rheology::{SigmaNMode, TABLE2_SURCHARGE_PA};

/// What sigma_n is computed from: the fluid, the body force and, for the `pressure` reading,
/// the neighbour lists and the pressures of the last force evaluation.
pub struct SigmaNInput<'a, const D: usize> {
    /// The fluid particles.
    pub fluid: &'a Fluid<D>,
    /// Body force (m/s^2).
    pub gravity: Vector<D>,
    /// The simulation box.
    pub domain: &'a Domain<D>,
    /// Particle spacing dx (m).
    pub dx: f64,
    /// Reference density rho0 (kg/m^3).
    pub rho0_kg_m3: f64,
    /// The kernel.
    pub kernel: &'a CubicSpline<D>,
    /// Fluid-fluid neighbour lists.
    pub neighbours: &'a NeighbourList,
    /// Per-particle results of the last force evaluation (its pressures).
    pub derived: &'a [Derived<D>],
    /// The `table2` constant of the material (Pa), if it has one.
    pub table2_pa: Option<f64>,
}

/// Computes sigma_n (Pa) for every fluid particle into `out`.
pub fn compute<const D: usize>(s: &SigmaNInput<'_, D>, mode: SigmaNMode, out: &mut Vec<f64>) {
    let f = s.fluid;
    out.resize(f.len(), 0.0);
    match mode {
        SigmaNMode::UniformPa(v) => out.iter_mut().for_each(|o| *o = v),
        SigmaNMode::Table2 => {
            let v = s.table2_pa.unwrap_or(0.0);
            out.iter_mut().for_each(|o| *o = v)
        }
        SigmaNMode::Overburden | SigmaNMode::OverburdenSurcharge => {
            let g = s.gravity.norm();
            if g == 0.0 || f.is_empty() {
                let v0 = if mode == SigmaNMode::OverburdenSurcharge {
                    TABLE2_SURCHARGE_PA
                } else {
                    0.0
                };
                out.iter_mut().for_each(|v| *v = v0);
                return;
            }
            let up = -s.gravity / g;
            // The vertical axis is the one gravity is (mostly) along; columns over the others.
            let vert = (0..D)
                .max_by(|&a, &b| up[a].abs().total_cmp(&up[b].abs()))
                .unwrap_or(D - 1);
            let dom = s.domain;
            let dx = s.dx;
            let dims: Vec<usize> = (0..D)
                .map(|k| {
                    if k == vert {
                        1
                    } else {
                        ((dom.max[k] - dom.min[k]) / dx).ceil().max(1.0) as usize
                    }
                })
                .collect();
            let column = |i: usize| {
                let mut c = 0usize;
                for k in (0..D).rev() {
                    if k == vert {
                        continue;
                    }
                    let ck = (((f.x[i][k] - dom.min[k]) / dx).floor().max(0.0) as usize)
                        .min(dims[k] - 1);
                    c = c * dims[k] + ck;
                }
                c
            };
            let ncols: usize = dims.iter().product();
            let mut top = vec![f64::NEG_INFINITY; ncols];
            for i in 0..f.len() {
                let c = column(i);
                let hgt = f.x[i].dot(&up);
                if hgt > top[c] {
                    top[c] = hgt;
                }
            }
            let rho_g = s.rho0_kg_m3 * g;
            out.par_iter_mut().enumerate().for_each(|(i, o)| {
                let depth = top[column(i)] - f.x[i].dot(&up) + 0.5 * dx;
                *o = rho_g * depth.max(0.0);
            });
            if mode == SigmaNMode::OverburdenSurcharge {
                out.iter_mut().for_each(|o| *o += TABLE2_SURCHARGE_PA);
            }
        }
        SigmaNMode::Pressure => {
            let k = s.kernel;
            let rc2 = k.support_radius().powi(2);
            let nl = s.neighbours;
            let der = s.derived;
            out.par_iter_mut().enumerate().for_each(|(i, o)| {
                let w0 = k.w(0.0) * f.mass[i] / f.rho[i];
                let (mut sw, mut sp) = (w0, w0 * der[i].p);
                for &j in nl.of(i) {
                    let j = j as usize;
                    let r2 = s.domain.displacement(&f.x[i], &f.x[j]).norm_squared();
                    if r2 < rc2 {
                        let w = k.w(r2.sqrt()) * f.mass[j] / f.rho[j];
                        sw += w;
                        sp += w * der[j].p;
                    }
                }
                *o = (sp / sw).max(0.0);
            });
        }
    }
}
