//! The fluid-shape fill (`[[fluid_shape]]`): the lattice nodes inside a frustum, a cylinder or
//! a closed STL mesh, on the same lattice as the fluid blocks.

use super::{lattice_nodes, load_mesh_key, mesh_fill, revolved_from_keys, Problem, RevolvedKind};
use crate::base::dim::Vector;
use serde::Deserialize;
use std::path::Path;

/// `[[fluid_shape]] shape`: the solid a fluid fill takes.
#[derive(Clone, Copy, Debug, Deserialize, serde::Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum FluidShapeKind {
    /// `origin_m`, `axis_m`, `radius_m`, `height_m`.
    Cylinder,
    /// `origin_m`, `axis_m`, `bottom_radius_m`, `top_radius_m`, `height_m`.
    Frustum,
    /// `stl` (3D only).
    Mesh,
}

/// `[[fluid_shape]]`: the lattice nodes inside a solid filled with fluid (at rest or at
/// `velocity_m_s`). The keys are those of the wall of the same shape.
#[derive(Clone, Debug, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FluidShapeConfig {
    /// "cylinder", "frustum" or "mesh".
    pub shape: FluidShapeKind,
    /// Centre of the bottom end (m), cylinder and frustum.
    #[serde(default)]
    pub origin_m: Option<Vec<f64>>,
    /// Axis from the bottom end to the top (any length), cylinder and frustum.
    #[serde(default)]
    pub axis_m: Option<Vec<f64>>,
    /// Radius (m), cylinder.
    #[serde(default)]
    pub radius_m: Option<f64>,
    /// Bottom radius (m), frustum.
    #[serde(default)]
    pub bottom_radius_m: Option<f64>,
    /// Top radius (m), frustum.
    #[serde(default)]
    pub top_radius_m: Option<f64>,
    /// Height along the axis (m), cylinder and frustum.
    #[serde(default)]
    pub height_m: Option<f64>,
    /// The STL file (ASCII or binary, closed), relative to the case file, mesh.
    #[serde(default)]
    pub stl: Option<String>,
    /// Initial velocity (m/s), default zero.
    #[serde(default)]
    pub velocity_m_s: Option<Vec<f64>>,
    /// Only the nodes with every coordinate at or above this corner (m), e.g. the quarter
    /// `x >= 0, y >= 0` of a fill between symmetry planes. Left out of the case's JSON when not
    /// given, so that older cases write the same bytes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clip_min_m: Option<Vec<f64>>,
    /// Only the nodes with every coordinate at or below this corner (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clip_max_m: Option<Vec<f64>>,
}

impl FluidShapeConfig {
    /// The clip box's corners as vectors (a missing corner: unbounded); a corner that is not
    /// `D` finite numbers is pushed as a problem naming its key.
    pub(super) fn clip_box<const D: usize>(
        &self,
        prefix: &str,
        errs: &mut Vec<Problem>,
    ) -> Option<(Vector<D>, Vector<D>)> {
        let corner = |v: &Option<Vec<f64>>, key: &str, fill: f64, errs: &mut Vec<Problem>| match v {
            None => Some(Vector::<D>::from_element(fill)),
            Some(c) => match crate::base::dim::from_slice::<D>(c) {
                Some(x) if x.iter().all(|x| x.is_finite()) => Some(x),
                _ => {
                    errs.push((
                        format!("{prefix}.{key}"),
                        format!("= {c:?}: must be {D} finite numbers (m)"),
                    ));
                    None
                }
            },
        };
        let lo = corner(&self.clip_min_m, "clip_min_m", f64::NEG_INFINITY, errs);
        let hi = corner(&self.clip_max_m, "clip_max_m", f64::INFINITY, errs);
        Some((lo?, hi?))
    }
}

/// The lattice nodes inside a `[[fluid_shape]]` solid and its bounding box (m); problems are
/// pushed naming the key (`prefix`: "fluid_shape[k]").
pub fn fluid_shape_nodes<const D: usize>(
    f: &FluidShapeConfig,
    prefix: &str,
    dx: f64,
    lattice_origin: &Vector<D>,
    base_dir: &Path,
    errs: &mut Vec<Problem>,
) -> Option<(Vec<Vector<D>>, Vector<D>, Vector<D>)> {
    let keys = crate::model::walls::ShapeKeys {
        axis_m: f.axis_m.clone(),
        normal_m: None,
        radius_m: f.radius_m,
        bottom_radius_m: f.bottom_radius_m,
        top_radius_m: f.top_radius_m,
        height_m: f.height_m,
        fluid_side: None,
        stl: f.stl.clone(),
    };
    let too_many = || format!("too large for dx: over {MAX_FILL_NODES:e} lattice nodes in its box");
    let (clip_lo, clip_hi) = f.clip_box::<D>(prefix, errs)?;
    let clipped = |x: &Vector<D>| (0..D).all(|k| x[k] >= clip_lo[k] && x[k] <= clip_hi[k]);
    let (nodes, lo, hi) = match f.shape {
        FluidShapeKind::Mesh => {
            for (given, name) in [
                (f.origin_m.is_some(), "origin_m"),
                (f.axis_m.is_some(), "axis_m"),
                (f.radius_m.is_some(), "radius_m"),
                (f.bottom_radius_m.is_some(), "bottom_radius_m"),
                (f.top_radius_m.is_some(), "top_radius_m"),
                (f.height_m.is_some(), "height_m"),
            ] {
                if given {
                    errs.push((format!("{prefix}.{name}"), "is not a key of a mesh".into()));
                }
            }
            let mesh = load_mesh_key::<D>(&f.stl, &format!("{prefix}.stl"), base_dir, errs)?;
            let o = Vector::<3>::from_fn(|i, _| lattice_origin[i]);
            let (lo, hi) = mesh.bounds();
            if lattice_nodes(&lo, &hi, &o, dx, MAX_FILL_NODES).is_none() {
                errs.push((prefix.into(), too_many()));
                return None;
            }
            let nodes = mesh_fill(&mesh, dx, &o).ok()?;
            let to_d = |x: &Vector<3>| Vector::<D>::from_fn(|i, _| x[i]);
            (nodes.iter().map(to_d).collect(), to_d(&lo), to_d(&hi))
        }
        FluidShapeKind::Cylinder | FluidShapeKind::Frustum => {
            let kind = if f.shape == FluidShapeKind::Cylinder {
                RevolvedKind::Cylinder
            } else {
                RevolvedKind::Frustum
            };
            let shape = revolved_from_keys::<D>(
                kind,
                prefix,
                &f.origin_m,
                &keys,
                false,
                false,
                true,
                errs,
            )?;
            let (lo, hi) = shape.bounds();
            let Some(nodes) = lattice_nodes(&lo, &hi, lattice_origin, dx, MAX_FILL_NODES) else {
                errs.push((prefix.into(), too_many()));
                return None;
            };
            let tol = 1e-9 * dx;
            let nodes: Vec<Vector<D>> = nodes
                .into_iter()
                .filter(|x| shape.contains(x, tol))
                .collect();
            (nodes, lo, hi)
        }
    };
    Some((nodes.into_iter().filter(clipped).collect(), lo, hi))
}

/// The most lattice nodes the box of a fluid fill may hold.
pub const MAX_FILL_NODES: usize = 20_000_000;
