//! The wall particles' pressure and density (Adami et al. 2012), extrapolated from the fluid
//! with the body force and the wall's acceleration.

use super::ForceContext;
use crate::base::dim::Vector;
use crate::base::kernel::Kernel;
use crate::base::parallel::{FORCE_MAX_CHUNK as MAX_CHUNK, MIN_CHUNK};
use crate::particles::neighbours::NeighbourList;
use crate::particles::{Derived, Fluid, Walls};
use rayon::prelude::*;
use serde::Deserialize;

/// `[sph] wall_pressure`: which pressure a wall particle carries in the pressure term of
/// Eq. 10 against a fluid particle (docs/equations.md "Wall pressure").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum WallPressure {
    /// Adami, Hu & Adams (2012), Eq. 27: one pressure per wall particle, the Shepard average of
    /// its fluid neighbours plus the hydrostatic increment ([`wall_pressure`]).
    #[default]
    Shepard,
    /// Per pair: the wall particle mirrors the fluid particle it acts on, with its pressure
    /// extrapolated hydrostatically, `p_w = p_i + rho_i g . (x_w - x_i)`, and its density
    /// `rho_i` ([`mirror_pressure`]). A flat wall then pushes only along its normal where the
    /// pressure varies along it; but each particle's wall force follows its own pressure
    /// only, which lets a tank slosh (docs/equations.md "Wall pressure").
    Mirror,
    /// Along the wall normal Adami's Shepard pressure, along the wall (the rest of the
    /// kernel gradient) the mirrored one ([`split_gradient`]): the wall pushes with the
    /// smooth wall pressure and exerts no net along-wall force under a varying pressure; the
    /// hydrostatic support beside a side wall is the mirrored fluid's.
    Split,
    /// Adami's Shepard pressure, with the wall particle's half of the pressure term (`p_w /
    /// rho_w^2`) along the wall normal and gravity only ([`wall_pressure_direction`]) and the
    /// fluid particle's half (`p_i / rho_i^2`) along the whole gradient.
    ShepardNormal,
}

impl WallPressure {
    /// The case-file name.
    pub fn name(self) -> &'static str {
        match self {
            WallPressure::Shepard => "shepard",
            WallPressure::Mirror => "mirror",
            WallPressure::Split => "split",
            WallPressure::ShepardNormal => "shepard-normal",
        }
    }
}

/// The parts of the kernel gradient `g` of a fluid-wall pair (fluid particle at `r = x_i -
/// x_w`, wall normal `n`) that carry the three pressures of the pair term of Eq. 10
/// ([`WallPressure`]): `own` carries `p_i / rho_i^2` and `wall` carries `p_w / rho_w^2` (both
/// times the Shepard wall mass `rho_w V`), `mirror` carries `(p_i + p_m) / rho_i^2` (times
/// `rho_i V`, `p_m` the mirrored pressure).
#[derive(Clone, Copy, Debug)]
pub struct PressureParts<const D: usize> {
    /// Carries the fluid particle's pressure against the Shepard wall mass.
    pub own: Vector<D>,
    /// Carries the Shepard wall pressure.
    pub wall: Vector<D>,
    /// Carries the mirrored pair.
    pub mirror: Vector<D>,
}

/// [`PressureParts`] of the gradient `g` under `mode`.
#[inline]
pub fn split_gradient<const D: usize>(
    mode: WallPressure,
    g: &Vector<D>,
    r: &Vector<D>,
    n: &Vector<D>,
    gravity: &Vector<D>,
) -> PressureParts<D> {
    let z = Vector::<D>::zeros();
    match mode {
        WallPressure::Shepard => PressureParts {
            own: *g,
            wall: *g,
            mirror: z,
        },
        WallPressure::Mirror => PressureParts {
            own: z,
            wall: z,
            mirror: *g,
        },
        WallPressure::Split => {
            let gn = n * n.dot(g);
            PressureParts {
                own: gn,
                wall: gn,
                mirror: g - gn,
            }
        }
        WallPressure::ShepardNormal => PressureParts {
            own: *g,
            wall: wall_pressure_direction(g, r, n, gravity),
            mirror: z,
        },
    }
}

/// The mirrored wall pressure of [`WallPressure::Mirror`] (Pa): the pressure `p_i` of fluid
/// particle `i` extrapolated to the wall particle at `x_w = x_i - r` through the hydrostatic
/// gradient `rho_i g`, i.e. `p_w = p_i - rho_i g . r`. The wall particle's density is `rho_i`.
///
/// Why: with Eq. 27's one pressure per wall particle, the wall particles beyond the ends of a
/// heap (under its back face, under a sloping surface) carry the pressure of the deep fluid on
/// one side only, and their pressure term has a net component along the wall: `~ h rho g dH`
/// per unit width from the deep end towards the shallow one, which pushed heaps below their
/// yield stress along a level floor (docs/equations.md "Wall pressure"). Per pair, the wall
/// force on `i` is `-(V/rho_i) sum_w (p_i + p_w) grad_i W_iw`, whose along-wall part sums to
/// zero over a flat lattice of wall particles whatever the pressure field, and whose normal
/// part and hydrostatic support are those of the mirrored fluid.
#[inline]
pub fn mirror_pressure<const D: usize>(
    p_i: f64,
    rho_i: f64,
    gravity: &Vector<D>,
    r: &Vector<D>,
) -> f64 {
    p_i - rho_i * gravity.dot(r)
}

/// Wall pressure (Adami, Hu & Adams 2012, Eq. 27): each wall particle takes the
/// Shepard-weighted pressure of its fluid neighbours plus the hydrostatic increment to its
/// position, `p_w = [sum_f p_f W_wf + (g - a_w) . sum_f rho_f (x_w - x_f) W_wf] / sum_f W_wf`,
/// and the density of that pressure (Eq. 11 inverted). `a_w` is the acceleration of the
/// wall's motion law ([`Walls::a`]; zero for fixed walls and constant velocity, and then
/// `g - a_w = g` exactly). Writes `(p_w, rho_w)` per wall particle.
pub fn wall_pressure<const D: usize>(
    ctx: &ForceContext<'_, D>,
    fluid: &Fluid<D>,
    derived: &[Derived<D>],
    walls: &Walls<D>,
    wall_fluid: &NeighbourList,
    out: &mut [(f64, f64)],
) {
    let rc2 = ctx.kernel.support_radius().powi(2);
    out.par_iter_mut()
        .with_min_len(MIN_CHUNK)
        .with_max_len(MAX_CHUNK)
        .enumerate()
        .for_each(|(w, o)| {
            let xw = walls.x[w];
            let mut sw = 0.0;
            let mut sp = 0.0;
            let mut sr = Vector::<D>::zeros();
            for &f in wall_fluid.of(w) {
                let f = f as usize;
                let r = ctx.domain.displacement(&xw, &fluid.x[f]);
                let r2 = r.norm_squared();
                if r2 >= rc2 {
                    continue;
                }
                let wk = ctx.kernel.w(r2.sqrt());
                sw += wk;
                sp += derived[f].p * wk;
                sr += r * (fluid.rho[f] * wk);
            }
            *o = if sw > 0.0 {
                let p = (sp + body_force(ctx.gravity, walls, w).dot(&sr)) / sw;
                (p, ctx.eos.density(p))
            } else {
                (0.0, ctx.eos.rho0_kg_m3)
            };
        });
}

/// `g - a_w` of Eq. 27 for wall particle `w`: gravity less the wall's acceleration (`g` when
/// the wall has no acceleration entry).
#[inline]
pub fn body_force<const D: usize>(gravity: Vector<D>, walls: &Walls<D>, w: usize) -> Vector<D> {
    match walls.a.get(w) {
        Some(a) => gravity - a,
        None => gravity,
    }
}

/// The part of the kernel gradient `gw` (fluid particle at offset `r = x_i - x_w` from a wall
/// particle with normal `n`) that carries the wall pressure force of Eq. 10: its projection on
/// the plane spanned by `n` and gravity `g` for a particle in front of the wall particle
/// (`r . n > |r| / 2`), all of `gw` beside or behind it (the edges and corners of blocks, as
/// for the repulsion). With `g` along `n` (a floor) or `g = 0` it is the projection on `n`.
///
/// The wall particles complete the kernel of a fluid particle next to the wall. Along
/// gravity this completion is the hydrostatic support the particle needs (without it the
/// particles along a side wall sink). Along the wall and across gravity it is the along-wall
/// pressure gradient, whose sum over the wall is a net force that a flat wall cannot exert (its
/// pressure acts along its normal): under a heap whose depth falls towards its front the
/// Shepard wall pressure pushed a plug sliding on the floor forward, `~ h rho g dH` per unit
/// width, and on the L-flow it ran away (docs/equations.md "Wall pressure").
#[inline]
pub fn wall_pressure_direction<const D: usize>(
    gw: &Vector<D>,
    r: &Vector<D>,
    n: &Vector<D>,
    gravity: &Vector<D>,
) -> Vector<D> {
    if r.dot(n) <= 0.5 * r.norm() {
        return *gw;
    }
    let mut out = n * n.dot(gw);
    let t = gravity - n * n.dot(gravity);
    let t2 = t.norm_squared();
    if t2 > 1e-12 * gravity.norm_squared() && t2 > 0.0 {
        out += t * (t.dot(gw) / t2);
    }
    out
}
