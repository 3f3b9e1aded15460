//! Closed triangle meshes read from STL files (3D only): the closedness, orientation and
//! degeneracy checks, inside/outside by the generalised winding number, the wall particles on
//! the lattice within `layers` dx of the surface, and the fill of the inside.

use super::{lattice_nodes, Candidate, Problem, MAX_SHAPE_NODES};
use crate::base::dim::Vector;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// A closed, consistently oriented triangle mesh (m), read from an STL file and checked.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    /// The file it came from (for messages).
    pub file: PathBuf,
    /// Vertices (m).
    pub vertices: Vec<Vector<3>>,
    /// Triangles: vertex indices, counter-clockwise seen from outside.
    pub triangles: Vec<[usize; 3]>,
}

pub(super) fn cross(a: &Vector<3>, b: &Vector<3>) -> Vector<3> {
    a.cross(b)
}

impl Mesh {
    /// Reads an ASCII or binary STL file and checks it ([`Mesh::new`]); a message names the
    /// file and the problem.
    pub fn load(path: &Path) -> Result<Mesh, String> {
        let bytes = std::fs::read(path)
            .map_err(|e| format!("STL file {}: cannot be read: {e}", path.display()))?;
        let mut cur = std::io::Cursor::new(bytes);
        let m = stl_io::read_stl(&mut cur)
            .map_err(|e| format!("STL file {}: not a valid STL file: {e}", path.display()))?;
        let vertices = m
            .vertices
            .iter()
            .map(|v| Vector::<3>::new(v[0] as f64, v[1] as f64, v[2] as f64))
            .collect();
        let triangles = m.faces.iter().map(|f| f.vertices).collect();
        Mesh::new(path, vertices, triangles)
    }

    /// A mesh from vertices and triangles, checked: finite vertices, no zero-area triangle,
    /// closed (every edge in exactly two triangles), consistently oriented (each edge run once
    /// each way), positive signed volume (outward normals).
    pub fn new(
        file: &Path,
        vertices: Vec<Vector<3>>,
        triangles: Vec<[usize; 3]>,
    ) -> Result<Mesh, String> {
        let f = file.display();
        if triangles.is_empty() {
            return Err(format!("STL file {f}: holds no triangle"));
        }
        if let Some(v) = vertices.iter().find(|v| !v.iter().all(|c| c.is_finite())) {
            return Err(format!(
                "STL file {f}: vertex {:?} is not finite",
                v.as_slice()
            ));
        }
        let mut lo = Vector::<3>::from_element(f64::INFINITY);
        let mut hi = Vector::<3>::from_element(f64::NEG_INFINITY);
        for v in &vertices {
            lo = lo.inf(v);
            hi = hi.sup(v);
        }
        let size = (hi - lo).norm();
        for (k, t) in triangles.iter().enumerate() {
            if t.iter().any(|&i| i >= vertices.len()) {
                return Err(format!("STL file {f}: triangle {k} names a missing vertex"));
            }
            let [a, b, c] = t.map(|i| vertices[i]);
            let area = 0.5 * cross(&(b - a), &(c - a)).norm();
            // NaN areas count as degenerate too.
            if area.is_nan() || area <= 1e-12 * size * size {
                return Err(format!(
                    "STL file {f}: degenerate triangle {k} (zero area) with vertices {:?}, {:?}, {:?}",
                    a.as_slice(),
                    b.as_slice(),
                    c.as_slice()
                ));
            }
        }
        // Directed edge -> how often it is run.
        let mut edges: HashMap<(usize, usize), usize> = HashMap::new();
        for t in &triangles {
            for k in 0..3 {
                *edges.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
            }
        }
        let pt = |i: usize| vertices[i].as_slice().to_vec();
        let mut keys: Vec<&(usize, usize)> = edges.keys().collect();
        keys.sort();
        for &&(a, b) in &keys {
            let fwd = edges[&(a, b)];
            let back = edges.get(&(b, a)).copied().unwrap_or(0);
            if fwd + back != 2 {
                return Err(format!(
                    "STL file {f}: the mesh is open: the edge {:?}-{:?} is shared by {} triangle(s), a closed mesh needs exactly 2",
                    pt(a),
                    pt(b),
                    fwd + back
                ));
            }
            if fwd != 1 {
                return Err(format!(
                    "STL file {f}: inconsistent orientation: the two triangles at the edge {:?}-{:?} run it the same way (some normals are inverted)",
                    pt(a),
                    pt(b)
                ));
            }
        }
        let mesh = Mesh {
            file: file.to_path_buf(),
            vertices,
            triangles,
        };
        let vol = mesh.signed_volume();
        if vol.is_nan() || vol <= 0.0 {
            return Err(format!(
                "STL file {f}: inverted normals: the signed volume is {vol:e} m^3 (negative: the triangles' vertex order gives inward normals; reverse it)"
            ));
        }
        Ok(mesh)
    }

    /// The signed volume (m^3): positive for outward normals.
    pub fn signed_volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.vertices[i]);
                a.dot(&cross(&b, &c)) / 6.0
            })
            .sum()
    }

    /// The axis-aligned bounding box (m).
    pub fn bounds(&self) -> (Vector<3>, Vector<3>) {
        let mut lo = Vector::<3>::from_element(f64::INFINITY);
        let mut hi = Vector::<3>::from_element(f64::NEG_INFINITY);
        for v in &self.vertices {
            lo = lo.inf(v);
            hi = hi.sup(v);
        }
        (lo, hi)
    }

    /// The generalised winding number of the mesh about `p`: 1 inside, 0 outside (the sum of
    /// the triangles' signed solid angles over 4 pi; van Oosterom & Strackee 1983).
    pub fn winding(&self, p: &Vector<3>) -> f64 {
        let mut sum = 0.0;
        for t in &self.triangles {
            let [a, b, c] = t.map(|i| self.vertices[i] - p);
            let (la, lb, lc) = (a.norm(), b.norm(), c.norm());
            let num = a.dot(&cross(&b, &c));
            let den = la * lb * lc + a.dot(&b) * lc + b.dot(&c) * la + c.dot(&a) * lb;
            sum += 2.0 * num.atan2(den);
        }
        sum / (4.0 * std::f64::consts::PI)
    }

    /// Whether `p` is inside the mesh.
    pub fn contains(&self, p: &Vector<3>) -> bool {
        self.winding(p) > 0.5
    }

    /// The nearest surface point to `p` and its distance (m), over the triangles whose
    /// bounding box lies within `reach` of `p` (`None` when none does).
    pub fn nearest(&self, p: &Vector<3>, reach: f64) -> Option<(Vector<3>, f64)> {
        let mut best: Option<(Vector<3>, f64)> = None;
        for t in &self.triangles {
            let [a, b, c] = t.map(|i| self.vertices[i]);
            let lo = a.inf(&b).inf(&c).add_scalar(-reach);
            let hi = a.sup(&b).sup(&c).add_scalar(reach);
            if (0..3).any(|k| p[k] < lo[k] || p[k] > hi[k]) {
                continue;
            }
            let q = closest_on_triangle(p, &a, &b, &c);
            let d = (q - p).norm();
            if best.is_none_or(|(_, bd)| d < bd) {
                best = Some((q, d));
            }
        }
        best
    }
}

/// The point of triangle abc nearest to p (Ericson, Real-Time Collision Detection, 5.1.5).
pub(super) fn closest_on_triangle(
    p: &Vector<3>,
    a: &Vector<3>,
    b: &Vector<3>,
    c: &Vector<3>,
) -> Vector<3> {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return *a;
    }
    let bp = p - b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        return *b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        return *c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

/// The wall particles of a mesh: the lattice nodes on the wall side within `layers` dx of the
/// surface, with their distance to it as depth and the unit vector to the nearest surface
/// point as normal (into the fluid).
pub fn mesh_candidates(
    mesh: &Mesh,
    dx: f64,
    origin: &Vector<3>,
    layers: usize,
    fluid_inside: bool,
) -> Result<Vec<Candidate<3>>, String> {
    use rayon::prelude::*;
    let thick = layers as f64 * dx;
    let (lo, hi) = mesh.bounds();
    let nodes = lattice_nodes(
        &lo.add_scalar(-thick),
        &hi.add_scalar(thick),
        origin,
        dx,
        MAX_SHAPE_NODES,
    )
    .ok_or_else(|| "mesh too large for dx: over 5e7 lattice nodes".to_string())?;
    Ok(nodes
        .par_iter()
        .filter_map(|x| {
            let (q, d) = mesh.nearest(x, thick)?;
            if d <= 1e-9 * dx || d > thick || mesh.contains(x) == fluid_inside {
                return None;
            }
            Some((*x, (q - x) / d, d))
        })
        .collect())
}

/// The lattice nodes inside a mesh (the fluid fill).
pub fn mesh_fill(mesh: &Mesh, dx: f64, origin: &Vector<3>) -> Result<Vec<Vector<3>>, String> {
    use rayon::prelude::*;
    let (lo, hi) = mesh.bounds();
    let nodes = lattice_nodes(&lo, &hi, origin, dx, MAX_SHAPE_NODES)
        .ok_or_else(|| "mesh too large for dx: over 5e7 lattice nodes".to_string())?;
    Ok(nodes.into_par_iter().filter(|x| mesh.contains(x)).collect())
}

/// The wall particles of a mesh wall (3D only).
#[allow(clippy::too_many_arguments)]
pub(super) fn mesh_wall<const D: usize>(
    keys: &crate::model::walls::ShapeKeys,
    prefix: &str,
    dx: f64,
    lattice_origin: &Vector<D>,
    layers: usize,
    fluid_inside: bool,
    base_dir: &Path,
    errs: &mut Vec<Problem>,
) -> Vec<Candidate<D>> {
    let k = |name: &str| format!("{prefix}.{name}");
    for (given, name) in [
        (keys.axis_m.is_some(), "axis_m"),
        (keys.normal_m.is_some(), "normal_m"),
        (keys.radius_m.is_some(), "radius_m"),
        (keys.bottom_radius_m.is_some(), "bottom_radius_m"),
        (keys.top_radius_m.is_some(), "top_radius_m"),
        (keys.height_m.is_some(), "height_m"),
    ] {
        if given {
            errs.push((k(name), "is not a key of a mesh".into()));
        }
    }
    let Some(mesh) = load_mesh_key::<D>(&keys.stl, &k("stl"), base_dir, errs) else {
        return Vec::new();
    };
    let o = Vector::<3>::from_fn(|i, _| lattice_origin[i]);
    match mesh_candidates(&mesh, dx, &o, layers, fluid_inside) {
        Ok(c) => c
            .into_iter()
            .map(|(x, n, d)| {
                (
                    Vector::<D>::from_fn(|i, _| x[i]),
                    Vector::<D>::from_fn(|i, _| n[i]),
                    d,
                )
            })
            .collect(),
        Err(e) => {
            errs.push((prefix.into(), e));
            Vec::new()
        }
    }
}

/// Reads the mesh named by an `stl` key (relative to `base_dir`), 3D only.
pub fn load_mesh_key<const D: usize>(
    stl: &Option<String>,
    key: &str,
    base_dir: &Path,
    errs: &mut Vec<Problem>,
) -> Option<Mesh> {
    if D != 3 {
        errs.push((key.into(), "a mesh is 3D only (dimension = 3)".into()));
        return None;
    }
    let Some(file) = stl else {
        errs.push((
            key.into(),
            "missing: the STL file, relative to the case file".into(),
        ));
        return None;
    };
    match Mesh::load(&base_dir.join(file)) {
        Ok(m) => Some(m),
        Err(e) => {
            errs.push((key.into(), format!("= {file:?}: {e}")));
            None
        }
    }
}
