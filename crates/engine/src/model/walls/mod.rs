//! Walls: boundary particles built from geometric primitives, their tangential condition and
//! their prescribed motion (Section 2.6 of Cao & Li 2017).
//!
//! - [`repulsive`]: Monaghan's repulsive force, which keeps fluid particles out of walls.
//! - [`slip`]: the tangential condition per wall (free-slip, no-slip, Murata's slip law Eq. 20).
//! - [`motion`]: prescribed wall motion (the L-flow gate).
//! - [`shapes`]: cylinders, frustums, discs and STL meshes (walls and fluid fill).
//!
//! Geometry. Wall particles sit on the fluid lattice (cell-centred, spacing dx) behind the wall
//! surface, in `layers` rows at depths dx/2, 3dx/2, ... so that a fluid particle next to a wall
//! has a complete kernel support (fluid plus wall). Each wall particle stores the unit normal of
//! its wall surface (pointing into the fluid) and its depth behind the surface: the slip
//! conditions use them to extrapolate ghost velocities (Morris et al. 1997).

pub mod motion;
pub mod repulsive;
pub mod shapes;
pub mod slip;

use crate::base::dim::{from_slice, Vector};
use crate::particles::Walls;
use serde::Deserialize;
use std::collections::HashSet;
use std::path::Path;

pub use motion::MotionConfig;
pub use shapes::FluidSide;
pub use slip::WallCondition;

/// The shape of a wall. The curved and meshed shapes carry their own keys ([`ShapeKeys`]),
/// written beside `kind` in the case file (`kind = "frustum"`, `bottom_radius_m = 0.05`, ...).
#[derive(Clone, Debug, PartialEq)]
pub enum WallShape {
    /// A hollow container whose inside, the box `min_m..max_m`, holds the fluid; `open` lists
    /// faces without a wall, e.g. `["+y"]` for an open top.
    Tank,
    /// A solid box `min_m..max_m`; the fluid is outside.
    Block,
    /// A flat panel: in 2D a segment from `origin_m` along `edges_m[0]`, in 3D a rectangle
    /// spanned by `edges_m[0]` and `edges_m[1]`. The fluid is on the side of the normal
    /// (2D: the edge rotated +90 degrees; 3D: edge0 x edge1).
    Panel,
    /// A cylinder: `origin_m` (centre of the bottom end), `axis_m`, `radius_m`, `height_m`;
    /// `open` may list "bottom" and "top"; `fluid_side`.
    Cylinder(ShapeKeys),
    /// A frustum (truncated cone): `origin_m`, `axis_m`, `bottom_radius_m`, `top_radius_m`,
    /// `height_m`; `open` may list "bottom" and "top"; `fluid_side`.
    Frustum(ShapeKeys),
    /// A flat circular plate: `origin_m` (centre), `normal_m`, `radius_m`; the fluid on the
    /// side of the normal.
    Disc(ShapeKeys),
    /// A closed triangle mesh: `stl` (path relative to the case file), `fluid_side` (3D only).
    Mesh(ShapeKeys),
}

/// The keys of the curved and meshed wall shapes (each shape reads its own; any other given is
/// refused, naming it).
#[derive(Clone, Debug, Default, Deserialize, serde::Serialize, PartialEq)]
pub struct ShapeKeys {
    /// Axis direction from the bottom end to the top (any length), cylinder and frustum.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis_m: Option<Vec<f64>>,
    /// Normal of a disc (any length), pointing into the fluid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal_m: Option<Vec<f64>>,
    /// Radius (m), cylinder and disc.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_m: Option<f64>,
    /// Bottom radius (m), frustum.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bottom_radius_m: Option<f64>,
    /// Top radius (m), frustum.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub top_radius_m: Option<f64>,
    /// Height along the axis (m), cylinder and frustum.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height_m: Option<f64>,
    /// "inside" (default) or "outside", cylinder, frustum and mesh.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fluid_side: Option<FluidSide>,
    /// The STL file (ASCII or binary), relative to the case file, mesh.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stl: Option<String>,
}

/// The `kind` key as written.
#[derive(Clone, Copy, Debug, Deserialize, serde::Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
enum WallKind {
    Tank,
    Block,
    Panel,
    Cylinder,
    Frustum,
    Disc,
    Mesh,
}

/// One `[[walls]]` entry of a case file (read and written through [`WallConfigToml`], the
/// flat form with the shape keys beside `kind`).
#[derive(Clone, Debug, Deserialize, serde::Serialize, PartialEq)]
#[serde(try_from = "WallConfigToml", into = "WallConfigToml")]
pub struct WallConfig {
    /// A name for messages and outputs.
    #[serde(default)]
    pub name: Option<String>,
    /// The primitive.
    pub kind: WallShape,
    /// Lower corner (m), tank and block.
    #[serde(default)]
    pub min_m: Option<Vec<f64>>,
    /// Upper corner (m), tank and block.
    #[serde(default)]
    pub max_m: Option<Vec<f64>>,
    /// Faces without a wall (tank): "+x", "-x", "+y", "-y", "+z", "-z".
    #[serde(default)]
    pub open: Vec<String>,
    /// Panel origin (m).
    #[serde(default)]
    pub origin_m: Option<Vec<f64>>,
    /// Panel edges (m).
    #[serde(default)]
    pub edges_m: Option<Vec<Vec<f64>>>,
    /// Rows of wall particles behind the surface (default: enough to cover the kernel support).
    #[serde(default)]
    pub layers: Option<usize>,
    /// Tangential condition.
    #[serde(default)]
    pub condition: WallCondition,
    /// Prescribed motion (none: fixed).
    #[serde(default)]
    pub motion: Option<MotionConfig>,
    /// Velocity of the wall surface (m/s) of a wall that does not move, like a conveyor belt or
    /// the plates of a Couette cell: the fluid sees it through the tangential condition and the
    /// wall terms; the particles stay in place. Tangential to the wall; not with `motion`.
    #[serde(default)]
    pub surface_velocity_m_s: Option<Vec<f64>>,
    /// Only the wall particles with every coordinate at or above this corner (m), e.g. a table
    /// cut to the quarter of a run between symmetry planes (a corner a kernel support beyond
    /// the planes, so that the fluid sees the same wall). Missing: unbounded.
    #[serde(default)]
    pub clip_min_m: Option<Vec<f64>>,
    /// Only the wall particles with every coordinate at or below this corner (m).
    #[serde(default)]
    pub clip_max_m: Option<Vec<f64>>,
}

/// A `[[walls]]` entry as written: [`WallConfig`]'s keys with the shape keys beside `kind`
/// (unknown keys refused).
#[derive(Clone, Debug, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WallConfigToml {
    #[serde(default)]
    name: Option<String>,
    kind: WallKind,
    #[serde(default)]
    min_m: Option<Vec<f64>>,
    #[serde(default)]
    max_m: Option<Vec<f64>>,
    #[serde(default)]
    open: Vec<String>,
    #[serde(default)]
    origin_m: Option<Vec<f64>>,
    #[serde(default)]
    edges_m: Option<Vec<Vec<f64>>>,
    #[serde(default)]
    layers: Option<usize>,
    #[serde(default)]
    condition: WallCondition,
    #[serde(default)]
    motion: Option<MotionConfig>,
    #[serde(default)]
    surface_velocity_m_s: Option<Vec<f64>>,
    // The shape keys last and only when given, so that the JSON of a case without them is
    // byte for byte what it was before they existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    axis_m: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    normal_m: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    radius_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    bottom_radius_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    top_radius_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    height_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    fluid_side: Option<FluidSide>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    stl: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    clip_min_m: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    clip_max_m: Option<Vec<f64>>,
}

impl TryFrom<WallConfigToml> for WallConfig {
    type Error = String;
    fn try_from(t: WallConfigToml) -> Result<Self, String> {
        let keys = ShapeKeys {
            axis_m: t.axis_m,
            normal_m: t.normal_m,
            radius_m: t.radius_m,
            bottom_radius_m: t.bottom_radius_m,
            top_radius_m: t.top_radius_m,
            height_m: t.height_m,
            fluid_side: t.fluid_side,
            stl: t.stl,
        };
        if matches!(t.kind, WallKind::Tank | WallKind::Block | WallKind::Panel) {
            let given = [
                (keys.axis_m.is_some(), "axis_m"),
                (keys.normal_m.is_some(), "normal_m"),
                (keys.radius_m.is_some(), "radius_m"),
                (keys.bottom_radius_m.is_some(), "bottom_radius_m"),
                (keys.top_radius_m.is_some(), "top_radius_m"),
                (keys.height_m.is_some(), "height_m"),
                (keys.fluid_side.is_some(), "fluid_side"),
                (keys.stl.is_some(), "stl"),
            ];
            if let Some((_, name)) = given.iter().find(|g| g.0) {
                return Err(format!(
                    "key `{name}` is not a key of kind = \"{}\" (it belongs to cylinder, frustum, disc or mesh walls)",
                    format!("{:?}", t.kind).to_lowercase()
                ));
            }
        }
        let kind = match t.kind {
            WallKind::Tank => WallShape::Tank,
            WallKind::Block => WallShape::Block,
            WallKind::Panel => WallShape::Panel,
            WallKind::Cylinder => WallShape::Cylinder(keys),
            WallKind::Frustum => WallShape::Frustum(keys),
            WallKind::Disc => WallShape::Disc(keys),
            WallKind::Mesh => WallShape::Mesh(keys),
        };
        Ok(WallConfig {
            name: t.name,
            kind,
            min_m: t.min_m,
            max_m: t.max_m,
            open: t.open,
            origin_m: t.origin_m,
            edges_m: t.edges_m,
            layers: t.layers,
            condition: t.condition,
            motion: t.motion,
            surface_velocity_m_s: t.surface_velocity_m_s,
            clip_min_m: t.clip_min_m,
            clip_max_m: t.clip_max_m,
        })
    }
}

impl From<WallConfig> for WallConfigToml {
    fn from(w: WallConfig) -> Self {
        let (kind, k) = match w.kind {
            WallShape::Tank => (WallKind::Tank, ShapeKeys::default()),
            WallShape::Block => (WallKind::Block, ShapeKeys::default()),
            WallShape::Panel => (WallKind::Panel, ShapeKeys::default()),
            WallShape::Cylinder(k) => (WallKind::Cylinder, k),
            WallShape::Frustum(k) => (WallKind::Frustum, k),
            WallShape::Disc(k) => (WallKind::Disc, k),
            WallShape::Mesh(k) => (WallKind::Mesh, k),
        };
        WallConfigToml {
            name: w.name,
            kind,
            min_m: w.min_m,
            max_m: w.max_m,
            open: w.open,
            origin_m: w.origin_m,
            edges_m: w.edges_m,
            axis_m: k.axis_m,
            normal_m: k.normal_m,
            radius_m: k.radius_m,
            bottom_radius_m: k.bottom_radius_m,
            top_radius_m: k.top_radius_m,
            height_m: k.height_m,
            fluid_side: k.fluid_side,
            stl: k.stl,
            layers: w.layers,
            condition: w.condition,
            motion: w.motion,
            surface_velocity_m_s: w.surface_velocity_m_s,
            clip_min_m: w.clip_min_m,
            clip_max_m: w.clip_max_m,
        }
    }
}

/// A problem with a wall entry: (key, message).
pub type GeometryError = (String, String);

fn vec_key<const D: usize>(
    v: &Option<Vec<f64>>,
    key: &str,
    errs: &mut Vec<GeometryError>,
) -> Option<Vector<D>> {
    match v {
        None => {
            errs.push((key.into(), "missing".into()));
            None
        }
        Some(s) => match from_slice::<D>(s) {
            Some(x) if x.iter().all(|c| c.is_finite()) => Some(x),
            _ => {
                errs.push((key.into(), format!("{s:?}: must be {D} finite numbers (m)")));
                None
            }
        },
    }
}

/// Parses a face name like "+y" into (axis, is_max_side).
fn face(name: &str, dims: usize) -> Option<(usize, bool)> {
    let mut ch = name.chars();
    let sign = ch.next()?;
    let axis = match ch.next()? {
        'x' => 0,
        'y' => 1,
        'z' => 2,
        _ => return None,
    };
    if ch.next().is_some() || axis >= dims {
        return None;
    }
    match sign {
        '+' => Some((axis, true)),
        '-' => Some((axis, false)),
        _ => None,
    }
}

/// A wall particle candidate: position, normal into the fluid, depth behind the surface.
type Candidate<const D: usize> = (Vector<D>, Vector<D>, f64);

/// Builds the wall particles of one wall entry: its layers checked, then the shape's own
/// builder.
fn wall_candidates<const D: usize>(
    w: &WallConfig,
    index: usize,
    dx: f64,
    lattice_origin: &Vector<D>,
    default_layers: usize,
    base_dir: &Path,
    errs: &mut Vec<GeometryError>,
) -> Vec<Candidate<D>> {
    let p = format!("walls[{index}]");
    let layers = w.layers.unwrap_or(default_layers);
    if layers == 0 || layers > 20 {
        errs.push((format!("{p}.layers"), format!("{layers}: must be 1..=20")));
        return Vec::new();
    }
    match w.kind {
        WallShape::Tank | WallShape::Block => {
            box_candidates::<D>(w, &p, dx, lattice_origin, layers as f64 * dx, errs)
        }
        WallShape::Panel => panel_candidates::<D>(w, &p, dx, layers, errs),
        WallShape::Cylinder(ref keys)
        | WallShape::Frustum(ref keys)
        | WallShape::Disc(ref keys)
        | WallShape::Mesh(ref keys) => shapes::wall_shape_candidates::<D>(
            w,
            keys,
            &p,
            dx,
            lattice_origin,
            layers,
            base_dir,
            errs,
        ),
    }
}

/// The wall particles of a tank (a shell of `thick` around the box `min_m..max_m`, without
/// its open faces) or a block (the box's nodes within `thick` of its faces), on the lattice.
fn box_candidates<const D: usize>(
    w: &WallConfig,
    p: &str,
    dx: f64,
    lattice_origin: &Vector<D>,
    thick: f64,
    errs: &mut Vec<GeometryError>,
) -> Vec<Candidate<D>> {
    let mut out = Vec::new();
    let (Some(lo), Some(hi)) = (
        vec_key::<D>(&w.min_m, &format!("{p}.min_m"), errs),
        vec_key::<D>(&w.max_m, &format!("{p}.max_m"), errs),
    ) else {
        return out;
    };
    if (0..D).any(|k| hi[k] <= lo[k]) {
        errs.push((
            format!("{p}.max_m"),
            format!(
                "{:?}: must exceed min_m {:?} on every axis",
                hi.as_slice(),
                lo.as_slice()
            ),
        ));
        return out;
    }
    let mut open = Vec::new();
    for o in &w.open {
        match face(o, D) {
            Some(f) => open.push(f),
            None => errs.push((
                format!("{p}.open"),
                format!(
                    "{o:?}: allowed faces are +x -x +y -y{}",
                    if D == 3 { " +z -z" } else { "" }
                ),
            )),
        }
    }
    let is_tank = w.kind == WallShape::Tank;
    let (glo, ghi) = if is_tank {
        (lo.add_scalar(-thick), hi.add_scalar(thick))
    } else {
        (lo, hi)
    };
    // Lattice nodes x = origin + (i + 1/2) dx covering [glo, ghi].
    let mut i0 = [0i64; D];
    let mut n = [0i64; D];
    for k in 0..D {
        i0[k] = ((glo[k] - lattice_origin[k]) / dx - 0.5).ceil() as i64;
        let i1 = ((ghi[k] - lattice_origin[k]) / dx - 0.5).floor() as i64;
        n[k] = (i1 - i0[k] + 1).max(0);
    }
    let total: i64 = n.iter().product();
    if total > 50_000_000 {
        errs.push((
            p.to_string(),
            "wall too large for dx: over 5e7 lattice nodes".into(),
        ));
        return out;
    }
    let mut idx = [0i64; D];
    for _ in 0..total {
        let x = Vector::<D>::from_fn(|k, _| {
            lattice_origin[k] + (i0[k] + idx[k]) as f64 * dx + 0.5 * dx
        });
        // advance the multi-index
        for k in 0..D {
            idx[k] += 1;
            if idx[k] < n[k] {
                break;
            }
            idx[k] = 0;
        }
        let node = if is_tank {
            tank_node(&x, &lo, &hi, &open)
        } else {
            block_node(&x, &lo, &hi, thick)
        };
        out.extend(node);
    }
    out
}

/// A tank's wall particle at lattice node `x`, if it is one: outside the inner box `lo..hi`,
/// not beyond an open face (`open`: (axis, the max side)); its normal points back into the
/// box, its depth is the distance to it.
fn tank_node<const D: usize>(
    x: &Vector<D>,
    lo: &Vector<D>,
    hi: &Vector<D>,
    open: &[(usize, bool)],
) -> Option<Candidate<D>> {
    let mut out_vec = Vector::<D>::zeros();
    for k in 0..D {
        if x[k] < lo[k] {
            out_vec[k] = x[k] - lo[k];
        } else if x[k] > hi[k] {
            out_vec[k] = x[k] - hi[k];
        }
    }
    for &(a, max_side) in open {
        if (max_side && x[a] > hi[a]) || (!max_side && x[a] < lo[a]) {
            return None;
        }
    }
    let depth = out_vec.norm();
    if depth == 0.0 {
        return None;
    }
    Some((*x, -out_vec / depth, depth))
}

/// A block's wall particle at lattice node `x`, if it is one: inside the box `lo..hi`, within
/// `thick` of its nearest face, whose outward normal it takes.
fn block_node<const D: usize>(
    x: &Vector<D>,
    lo: &Vector<D>,
    hi: &Vector<D>,
    thick: f64,
) -> Option<Candidate<D>> {
    let mut best = (f64::INFINITY, 0usize, false);
    for k in 0..D {
        let dl = x[k] - lo[k];
        let dh = hi[k] - x[k];
        if dl < best.0 {
            best = (dl, k, false);
        }
        if dh < best.0 {
            best = (dh, k, true);
        }
    }
    if best.0 <= 0.0 || best.0 > thick {
        return None;
    }
    let mut nrm = Vector::<D>::zeros();
    nrm[best.1] = if best.2 { 1.0 } else { -1.0 };
    Some((*x, nrm, best.0))
}

/// The wall particles of a panel: a parallelogram (2D: a segment) from `origin_m` along
/// `edges_m`, sampled at about dx, `layers` deep behind it.
fn panel_candidates<const D: usize>(
    w: &WallConfig,
    p: &str,
    dx: f64,
    layers: usize,
    errs: &mut Vec<GeometryError>,
) -> Vec<Candidate<D>> {
    let mut out = Vec::new();
    let Some(o) = vec_key::<D>(&w.origin_m, &format!("{p}.origin_m"), errs) else {
        return out;
    };
    let edges: Vec<Vector<D>> = match &w.edges_m {
        Some(e) if e.len() == D - 1 => {
            let mut v = Vec::new();
            for (k, s) in e.iter().enumerate() {
                match vec_key::<D>(&Some(s.clone()), &format!("{p}.edges_m[{k}]"), errs) {
                    Some(x) if x.norm() > 0.0 => v.push(x),
                    Some(_) => errs.push((format!("{p}.edges_m[{k}]"), "zero length".into())),
                    None => {}
                }
            }
            v
        }
        _ => {
            errs.push((
                format!("{p}.edges_m"),
                format!("must list {} edge vector(s) of {D} numbers (m)", D - 1),
            ));
            Vec::new()
        }
    };
    if edges.len() != D - 1 {
        return out;
    }
    let normal = panel_normal::<D>(&edges);
    let counts: Vec<usize> = edges
        .iter()
        .map(|e| ((e.norm() / dx).round() as usize).max(1))
        .collect();
    let total: usize = counts.iter().product();
    for flat in 0..total {
        let mut rem = flat;
        let mut x = o;
        for (e, &c) in edges.iter().zip(&counts) {
            let a = rem % c;
            rem /= c;
            x += e * ((a as f64 + 0.5) / c as f64);
        }
        for l in 0..layers {
            let depth = (l as f64 + 0.5) * dx;
            out.push((x - normal * depth, normal, depth));
        }
    }
    out
}

/// The unit normal of a panel: 2D, the edge rotated by +90 degrees; 3D, edge0 x edge1.
fn panel_normal<const D: usize>(edges: &[Vector<D>]) -> Vector<D> {
    let mut n = Vector::<D>::zeros();
    if D == 2 {
        n[0] = -edges[0][1];
        n[1] = edges[0][0];
    } else if D == 3 {
        let (a, b) = (&edges[0], &edges[1]);
        n[0] = a[1] * b[2] - a[2] * b[1];
        n[1] = a[2] * b[0] - a[0] * b[2];
        n[2] = a[0] * b[1] - a[1] * b[0];
    }
    n / n.norm()
}

/// The clip box of wall `index` (`clip_min_m`, `clip_max_m`; a missing corner: unbounded); a
/// corner that is not `D` finite numbers is pushed as a problem naming its key.
fn clip_box<const D: usize>(
    w: &WallConfig,
    index: usize,
    errs: &mut Vec<GeometryError>,
) -> (Vector<D>, Vector<D>) {
    let mut corner = |v: &Option<Vec<f64>>, key: &str, fill: f64| match v {
        None => Vector::<D>::from_element(fill),
        Some(_) => vec_key::<D>(v, &format!("walls[{index}].{key}"), errs)
            .unwrap_or_else(|| Vector::<D>::from_element(fill)),
    };
    let lo = corner(&w.clip_min_m, "clip_min_m", f64::NEG_INFINITY);
    let hi = corner(&w.clip_max_m, "clip_max_m", f64::INFINITY);
    (lo, hi)
}

/// Builds all wall particles. Particles of later walls that coincide (within dx/4) with an
/// earlier one are dropped, so walls may overlap at corners. A mesh's `stl` path is taken
/// relative to the working folder ([`build_walls_in`] takes it relative to a case file's).
pub fn build_walls<const D: usize>(
    walls: &[WallConfig],
    dx: f64,
    lattice_origin: &Vector<D>,
    default_layers: usize,
) -> Result<Walls<D>, Vec<GeometryError>> {
    build_walls_in(walls, dx, lattice_origin, default_layers, Path::new(""))
}

/// [`build_walls`], with the `stl` paths of meshes relative to `base_dir` (the case file's
/// folder).
pub fn build_walls_in<const D: usize>(
    walls: &[WallConfig],
    dx: f64,
    lattice_origin: &Vector<D>,
    default_layers: usize,
    base_dir: &Path,
) -> Result<Walls<D>, Vec<GeometryError>> {
    let mut errs = Vec::new();
    let mut out = Walls::<D>::default();
    let mut seen: HashSet<[i64; D]> = HashSet::new();
    for (wi, w) in walls.iter().enumerate() {
        let (lo, hi) = clip_box::<D>(w, wi, &mut errs);
        for (x, n, depth) in wall_candidates(
            w,
            wi,
            dx,
            lattice_origin,
            default_layers,
            base_dir,
            &mut errs,
        ) {
            if (0..D).any(|k| x[k] < lo[k] || x[k] > hi[k]) {
                continue;
            }
            let key: [i64; D] =
                std::array::from_fn(|k| ((x[k] - lattice_origin[k]) / (0.25 * dx)).round() as i64);
            if !seen.insert(key) {
                continue;
            }
            out.x.push(x);
            out.x0.push(x);
            out.v.push(Vector::<D>::zeros());
            out.normal.push(n);
            out.depth.push(depth);
            out.wall.push(wi as u16);
        }
    }
    if errs.is_empty() {
        Ok(out)
    } else {
        Err(errs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tank(open: &[&str]) -> WallConfig {
        WallConfig {
            name: None,
            kind: WallShape::Tank,
            min_m: Some(vec![0.0, 0.0]),
            max_m: Some(vec![1.0, 0.5]),
            open: open.iter().map(|s| s.to_string()).collect(),
            origin_m: None,
            edges_m: None,
            layers: Some(3),
            condition: WallCondition::NoSlip,
            motion: None,
            surface_velocity_m_s: None,
            clip_min_m: None,
            clip_max_m: None,
        }
    }

    /// A 1 m x 0.5 m open-top tank at dx = 0.1 with 3 layers: floor 16 x 3 (incl. corners) plus
    /// two side walls 3 x 5: 48 + 30 = 78 particles, depths dx/2..5dx/2, normals into the fluid.
    #[test]
    fn open_tank_counts_and_normals() {
        let w = build_walls::<2>(&[tank(&["+y"])], 0.1, &Vector::<2>::zeros(), 3).expect("walls");
        assert_eq!(w.len(), 78);
        for i in 0..w.len() {
            let x = w.x[i];
            assert!(x[1] <= 0.5, "no particle above an open top");
            if x[0] > 0.0 && x[0] < 1.0 {
                assert!((w.normal[i] - Vector::<2>::new(0.0, 1.0)).norm() < 1e-12);
                assert!((w.depth[i] + x[1]).abs() < 1e-12);
            }
        }
        let closed = build_walls::<2>(&[tank(&[])], 0.1, &Vector::<2>::zeros(), 3).expect("walls");
        assert_eq!(closed.len(), 16 * 11 - 10 * 5);
    }

    /// A 2D panel along +x has normal +y and its particles lie below it.
    #[test]
    fn panel_normal_and_depth() {
        let p = WallConfig {
            kind: WallShape::Panel,
            origin_m: Some(vec![0.0, 0.0]),
            edges_m: Some(vec![vec![1.0, 0.0]]),
            min_m: None,
            max_m: None,
            layers: Some(2),
            ..tank(&[])
        };
        let w = build_walls::<2>(&[p], 0.1, &Vector::<2>::zeros(), 2).expect("walls");
        assert_eq!(w.len(), 20);
        assert!(w.x.iter().all(|x| x[1] < 0.0));
        assert!(w
            .normal
            .iter()
            .all(|n| (n - Vector::<2>::new(0.0, 1.0)).norm() < 1e-12));
    }

    /// A clip box keeps exactly the particles of the uncut wall that lie in it (same positions,
    /// same order); a corner that is not `D` finite numbers is refused naming its key.
    #[test]
    fn a_clipped_wall_is_the_whole_wall_cut_to_the_box() {
        let whole = build_walls::<2>(&[tank(&["+y"])], 0.1, &Vector::<2>::zeros(), 3).expect("w");
        let cut = WallConfig {
            clip_min_m: Some(vec![0.3, -1.0]),
            clip_max_m: Some(vec![2.0, 0.2]),
            ..tank(&["+y"])
        };
        let w = build_walls::<2>(&[cut], 0.1, &Vector::<2>::zeros(), 3).expect("walls");
        let inside: Vec<Vector<2>> = whole
            .x
            .iter()
            .filter(|x| x[0] >= 0.3 && x[1] <= 0.2)
            .copied()
            .collect();
        assert!(!inside.is_empty() && inside.len() < whole.len());
        assert_eq!(w.x, inside);
        let bad = WallConfig {
            clip_min_m: Some(vec![0.0, f64::NAN]),
            ..tank(&[])
        };
        let e = build_walls::<2>(&[tank(&[]), bad], 0.1, &Vector::<2>::zeros(), 3).unwrap_err();
        assert!(e.iter().any(|(k, _)| k == "walls[1].clip_min_m"), "{e:?}");
    }

    #[test]
    fn bad_geometry_names_the_key() {
        let mut t = tank(&["+q"]);
        t.max_m = Some(vec![-1.0, 0.5]);
        let e = build_walls::<2>(&[t], 0.1, &Vector::<2>::zeros(), 3).unwrap_err();
        assert!(e.iter().any(|(k, _)| k == "walls[0].max_m"), "{e:?}");
    }

    const SHAPES_CASE: &str = r#"
dimension = 3
dx_m = 0.005
gravity_m_s2 = [0.0, 0.0, -9.81]
end_time_s = 0.01
output_interval_s = 0.005
[material]
model = "newtonian"
mu_pa_s = 1.0
density_kg_m3 = 2300.0
[[fluid_shape]]
shape = "frustum"
origin_m = [0.0, 0.0, 0.0]
axis_m = [0.0, 0.0, 1.0]
bottom_radius_m = 0.05
top_radius_m = 0.035
height_m = 0.06
[[walls]]
kind = "frustum"
origin_m = [0.0, 0.0, 0.0]
axis_m = [0.0, 0.0, 1.0]
bottom_radius_m = 0.05
top_radius_m = 0.035
height_m = 0.06
open = ["bottom", "top"]
[[walls]]
kind = "disc"
origin_m = [0.0, 0.0, 0.0]
normal_m = [0.0, 0.0, 1.0]
radius_m = 0.15
"#;

    /// A frustum of fluid in an open frustum mould on a disc sets up (no overlap), its fill
    /// holds the frustum's volume within 2 %, and the walls survive a JSON round trip (as in
    /// `summary.json` and checkpoints).
    #[test]
    fn shape_walls_and_fill_from_a_case() {
        use crate::case::Case;
        let case = Case::from_toml(SHAPES_CASE, Path::new("s.toml")).expect("parses");
        let s = crate::setup::Setup::<3>::new(&case, Path::new("s.toml")).expect("sets up");
        let exact = std::f64::consts::PI * 0.06 * (0.0025 + 0.05 * 0.035 + 0.035 * 0.035) / 3.0;
        let vol = s.fluid.len() as f64 * 0.005f64.powi(3);
        assert!((vol - exact).abs() / exact < 0.02, "{vol} vs {exact}");
        assert!(s.walls.wall.contains(&0) && s.walls.wall.contains(&1));
        let json = serde_json::to_string(&case).expect("json");
        let back: Case = serde_json::from_str(&json).expect("back");
        assert_eq!(back, case);
        // A case without shapes writes the same JSON as before they existed: no new key.
        let plain = Case::from_toml(
            &SHAPES_CASE.split("[[fluid_shape]]").next().unwrap_or("").replace(
                "density_kg_m3 = 2300.0",
                "density_kg_m3 = 2300.0\n[[walls]]\nkind = \"tank\"\nmin_m = [0, 0, 0]\nmax_m = [1, 1, 1]",
            ),
            Path::new("p.toml"),
        )
        .expect("plain");
        let j = serde_json::to_string(&plain).expect("json");
        assert!(
            !j.contains("fluid_shape") && !j.contains("radius_m") && !j.contains("stl"),
            "{j}"
        );
    }

    /// A mesh wall whose STL file is open is a case error naming the key, the file and the
    /// problem; a mesh in 2D and a radius on a tank are refused naming the key.
    #[test]
    fn bad_mesh_and_stray_keys_are_case_errors() {
        use crate::case::Case;
        let dir = std::env::temp_dir().join(format!("rheosph-walls-mesh-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        // A tetrahedron with one face missing.
        std::fs::write(
            dir.join("open.stl"),
            "solid t\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 0 1 0\nvertex 1 0 0\nendloop\nendfacet\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 0 1\nendloop\nendfacet\nendsolid t\n",
        )
        .expect("write");
        let text = SHAPES_CASE.replace(
            "kind = \"disc\"\norigin_m = [0.0, 0.0, 0.0]\nnormal_m = [0.0, 0.0, 1.0]\nradius_m = 0.15",
            "kind = \"mesh\"\nstl = \"open.stl\"",
        );
        let file = dir.join("case.toml");
        let case = Case::from_toml(&text, &file).expect("parses");
        let e = crate::setup::Setup::<3>::new(&case, &file)
            .expect_err("open mesh")
            .to_string();
        assert!(
            e.contains("walls[1].stl") && e.contains("open.stl") && e.contains("open"),
            "{e}"
        );
        let e = crate::setup::Setup::<2>::new(&case, &file)
            .expect_err("2D mesh")
            .to_string();
        assert!(e.contains("3D only"), "{e}");
        let e = Case::from_toml(
            &SHAPES_CASE.replace("kind = \"disc\"", "kind = \"tank\""),
            Path::new("t.toml"),
        )
        .expect_err("radius on a tank")
        .to_string();
        assert!(e.contains("normal_m") || e.contains("radius_m"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
