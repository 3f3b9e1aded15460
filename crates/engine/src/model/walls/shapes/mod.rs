//! Wall and fluid shapes beyond boxes: the cylinder, the frustum (truncated cone, e.g. the JIS
//! R 5201 flow-table mould), the disc, and closed triangle meshes read from STL files.
//!
//! - Cylinder, frustum and disc are surfaces of revolution: a meridian profile (a polyline in the
//!   (rho, z) half-plane, rho the distance from the axis, z the height along it) turned about
//!   the axis. Their wall particles are sampled on the surface offset by each layer's depth
//!   (dx/2, 3dx/2, ...), at spacing about dx along the profile and round each ring, so a layer
//!   holds about (offset area)/dx^2 particles and every particle lies on its offset surface.
//!   Where two profile segments meet with the wall on the outer side of the bend (a closed
//!   end's rim), an arc of particles at the same depth fills the corner, as the tank's corners
//!   are filled; where offset segments overlap (the inner side of a bend) the particles closer
//!   to another segment than their depth are dropped. In 2D the profile is mirrored about the
//!   axis instead of turned (the shape's section through its axis).
//! - A mesh (3D only) is checked closed (every edge shared by exactly two triangles), consistently
//!   oriented with a positive signed volume (outward normals by the right-hand rule of the vertex
//!   order) and free of zero-area triangles. Its wall particles are the lattice nodes within
//!   `layers` dx of the surface on the wall side, each with its exact distance to the surface as
//!   depth and the direction to the nearest surface point as normal, as the tank's and block's
//!   particles are built (a general mesh has sharp edges where offset faces would leave gaps).
//!   Inside/outside is the generalised winding number (sum of the triangles' solid angles over
//!   4 pi, van Oosterom & Strackee 1983): robust for points near edges and vertices, where ray
//!   parity needs care.
//! - Fluid fill: the lattice nodes inside a frustum, a cylinder or a mesh.
//!
//! The files: [`revolved`] (cylinders, frustums and discs), [`mesh`] (closed STL meshes),
//! [`fill`] (the fluid-shape fill); here the lattice, the shared key readers and the wall
//! entry's dispatch.

mod fill;
mod mesh;
mod revolved;
#[cfg(test)]
mod tests;

pub use fill::*;
pub use mesh::*;
pub use revolved::*;

use crate::base::dim::Vector;
use mesh::mesh_wall;
use revolved::seg_dist;
use serde::Deserialize;
use std::path::Path;

/// On which side of a closed wall shape the fluid is.
#[derive(Clone, Copy, Debug, Default, Deserialize, serde::Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum FluidSide {
    /// The fluid is inside (a mould, a container); the wall particles sit outside the surface.
    #[default]
    Inside,
    /// The fluid is outside (an obstacle); the wall particles sit inside the surface.
    Outside,
}

/// A wall particle candidate: position, unit normal into the fluid, depth behind the surface.
pub type Candidate<const D: usize> = (Vector<D>, Vector<D>, f64);

/// The lattice nodes `origin + (i + 1/2) dx` in the box `lo..hi` (at most `limit`; `None` when
/// there are more).
pub fn lattice_nodes<const D: usize>(
    lo: &Vector<D>,
    hi: &Vector<D>,
    origin: &Vector<D>,
    dx: f64,
    limit: usize,
) -> Option<Vec<Vector<D>>> {
    let mut i0 = [0i64; D];
    let mut n = [0i64; D];
    for k in 0..D {
        i0[k] = ((lo[k] - origin[k]) / dx - 0.5 - 1e-9).ceil() as i64;
        let i1 = ((hi[k] - origin[k]) / dx - 0.5 + 1e-9).floor() as i64;
        n[k] = (i1 - i0[k] + 1).max(0);
    }
    let total = n
        .iter()
        .try_fold(1usize, |a, &b| a.checked_mul(b as usize))?;
    if total > limit {
        return None;
    }
    let mut out = Vec::with_capacity(total);
    let mut idx = [0i64; D];
    for _ in 0..total {
        out.push(Vector::<D>::from_fn(|k, _| {
            origin[k] + ((i0[k] + idx[k]) as f64 + 0.5) * dx
        }));
        for k in 0..D {
            idx[k] += 1;
            if idx[k] < n[k] {
                break;
            }
            idx[k] = 0;
        }
    }
    Some(out)
}

/// The most lattice nodes a shape's box may hold (as for the box walls).
pub const MAX_SHAPE_NODES: usize = 50_000_000;

/// A problem: (key, message).
pub(super) type Problem = (String, String);

pub(super) fn unit_key<const D: usize>(
    v: &Option<Vec<f64>>,
    key: &str,
    errs: &mut Vec<Problem>,
) -> Option<Vector<D>> {
    let x = vector_key::<D>(v, key, errs)?;
    let n = x.norm();
    if n > 0.0 {
        Some(x / n)
    } else {
        errs.push((
            key.into(),
            format!("{:?}: must not be the zero vector", x.as_slice()),
        ));
        None
    }
}

pub(super) fn vector_key<const D: usize>(
    v: &Option<Vec<f64>>,
    key: &str,
    errs: &mut Vec<Problem>,
) -> Option<Vector<D>> {
    match v {
        None => {
            errs.push((key.into(), "missing".into()));
            None
        }
        Some(s) => match crate::base::dim::from_slice::<D>(s) {
            Some(x) if x.iter().all(|c| c.is_finite()) => Some(x),
            _ => {
                errs.push((key.into(), format!("{s:?}: must be {D} finite numbers (m)")));
                None
            }
        },
    }
}

/// A length key: finite, `> 0` (or `>= 0` when `zero_ok`).
pub(super) fn length_key(
    v: Option<f64>,
    key: &str,
    zero_ok: bool,
    errs: &mut Vec<Problem>,
) -> Option<f64> {
    match v {
        None => {
            errs.push((key.into(), "missing".into()));
            None
        }
        Some(x) if x.is_finite() && (x > 0.0 || (zero_ok && x == 0.0)) => Some(x),
        Some(x) => {
            errs.push((
                key.into(),
                format!(
                    "{x}: must be a finite length {} 0 m",
                    if zero_ok { ">=" } else { ">" }
                ),
            ));
            None
        }
    }
}

/// The wall particles of a cylinder, frustum, disc or mesh wall entry (`prefix`: "walls[k]");
/// problems are pushed naming the key. `base_dir`: the case file's folder, for `stl`.
#[allow(clippy::too_many_arguments)]
pub fn wall_shape_candidates<const D: usize>(
    w: &crate::model::walls::WallConfig,
    keys: &crate::model::walls::ShapeKeys,
    prefix: &str,
    dx: f64,
    lattice_origin: &Vector<D>,
    layers: usize,
    base_dir: &Path,
    errs: &mut Vec<Problem>,
) -> Vec<Candidate<D>> {
    use crate::model::walls::WallShape;
    let k = |name: &str| format!("{prefix}.{name}");
    let what = match w.kind {
        WallShape::Cylinder(_) => "cylinder",
        WallShape::Frustum(_) => "frustum",
        WallShape::Disc(_) => "disc",
        _ => "mesh",
    };
    for (given, name) in [
        (w.min_m.is_some(), "min_m"),
        (w.max_m.is_some(), "max_m"),
        (w.edges_m.is_some(), "edges_m"),
        (
            w.origin_m.is_some() && matches!(w.kind, WallShape::Mesh(_)),
            "origin_m",
        ),
        (
            !w.open.is_empty() && matches!(w.kind, WallShape::Disc(_) | WallShape::Mesh(_)),
            "open",
        ),
    ] {
        if given {
            errs.push((k(name), format!("is not a key of a {what}")));
        }
    }
    let fluid_inside = keys.fluid_side.unwrap_or_default() == FluidSide::Inside;
    let kind = match w.kind {
        WallShape::Cylinder(_) => RevolvedKind::Cylinder,
        WallShape::Frustum(_) => RevolvedKind::Frustum,
        WallShape::Disc(_) => RevolvedKind::Disc,
        _ => {
            return mesh_wall::<D>(
                keys,
                prefix,
                dx,
                lattice_origin,
                layers,
                fluid_inside,
                base_dir,
                errs,
            )
        }
    };
    let (mut open_bottom, mut open_top) = (false, false);
    if kind != RevolvedKind::Disc {
        for o in &w.open {
            match o.as_str() {
                "bottom" => open_bottom = true,
                "top" => open_top = true,
                _ => errs.push((
                    k("open"),
                    format!("{o:?}: allowed ends of a {what} are \"bottom\" and \"top\""),
                )),
            }
        }
    }
    let Some(shape) = revolved_from_keys::<D>(
        kind,
        prefix,
        &w.origin_m,
        keys,
        open_bottom,
        open_top,
        fluid_inside,
        errs,
    ) else {
        return Vec::new();
    };
    // Guard against a shape far too large for dx: its profile length times its largest
    // circumference over dx^2, per layer.
    let len: f64 = shape
        .profile
        .windows(2)
        .map(|p| seg_dist(p[0], p[1], p[1]))
        .sum();
    let r = shape.solid[0]
        .max(shape.solid[1])
        .max(shape.profile.iter().map(|p| p[0]).fold(0.0, f64::max));
    let ring = if D == 3 {
        2.0 * std::f64::consts::PI * (r + layers as f64 * dx) / dx
    } else {
        2.0
    };
    if (len / dx + 2.0 * layers as f64) * ring * layers as f64 > MAX_SHAPE_NODES as f64 {
        errs.push((
            prefix.into(),
            format!("{what} too large for dx: over 5e7 wall particles"),
        ));
        return Vec::new();
    }
    shape.sample(dx, layers)
}
