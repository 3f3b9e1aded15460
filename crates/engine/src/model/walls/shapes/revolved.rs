//! Cylinders, frustums and discs: surfaces of revolution, a meridian profile (a polyline in the
//! (rho, z) half-plane) turned about the axis (mirrored about it in 2D), their wall particles
//! sampled on the surface offset by each layer's depth; and their keys.

use super::{length_key, unit_key, vector_key, Candidate, Problem};
use crate::base::dim::Vector;

/// A unit vector and its perpendicular frame: `e1` (and `e2` in 3D) orthonormal to `axis`.
pub(super) fn frame<const D: usize>(axis: &Vector<D>) -> (Vector<D>, Vector<D>) {
    let mut e1 = Vector::<D>::zeros();
    let mut e2 = Vector::<D>::zeros();
    if D == 2 {
        e1[0] = axis[1];
        e1[1] = -axis[0];
    } else if D == 3 {
        // The coordinate axis least aligned with `axis`, made orthogonal to it.
        let k = (0..3)
            .min_by(|&a, &b| axis[a].abs().total_cmp(&axis[b].abs()))
            .unwrap_or(0);
        let mut t = Vector::<D>::zeros();
        t[k] = 1.0;
        let u = t - axis * axis.dot(&t);
        e1 = u / u.norm();
        e2[0] = axis[1] * e1[2] - axis[2] * e1[1];
        e2[1] = axis[2] * e1[0] - axis[0] * e1[2];
        e2[2] = axis[0] * e1[1] - axis[1] * e1[0];
    }
    (e1, e2)
}

/// A profile segment: start point, unit direction, length (m), wall-side unit normal.
pub(super) type Segment = ([f64; 2], [f64; 2], f64, [f64; 2]);

/// A surface of revolution: a meridian profile turned about an axis (mirrored in 2D).
#[derive(Clone, Debug, PartialEq)]
pub struct Revolved<const D: usize> {
    pub(super) origin: Vector<D>,
    pub(super) axis: Vector<D>,
    pub(super) e1: Vector<D>,
    pub(super) e2: Vector<D>,
    /// The profile (rho, z), counter-clockwise round the solid (the solid on its left).
    pub(super) profile: Vec<[f64; 2]>,
    /// The wall particles lie on the profile's right (outside the solid) when the fluid is
    /// inside.
    pub(super) fluid_inside: bool,
    /// The solid frustum for [`Revolved::contains`]: bottom radius, top radius, height (m).
    pub(super) solid: [f64; 3],
}

pub(super) fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

/// The distance from `p` to the segment `a`-`b` in the meridian plane.
pub(super) fn seg_dist(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let ab = sub(b, a);
    let ap = sub(p, a);
    let l2 = ab[0] * ab[0] + ab[1] * ab[1];
    let t = if l2 > 0.0 {
        ((ap[0] * ab[0] + ap[1] * ab[1]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let d = [ap[0] - t * ab[0], ap[1] - t * ab[1]];
    (d[0] * d[0] + d[1] * d[1]).sqrt()
}

impl<const D: usize> Revolved<D> {
    /// A frustum (a cylinder when `r_bottom == r_top`) of height `height` along the unit
    /// `axis` from `origin` (the centre of its bottom end); an open end has no wall.
    #[allow(clippy::too_many_arguments)]
    pub fn frustum(
        origin: Vector<D>,
        axis: Vector<D>,
        r_bottom: f64,
        r_top: f64,
        height: f64,
        open_bottom: bool,
        open_top: bool,
        fluid_inside: bool,
    ) -> Self {
        let (e1, e2) = frame(&axis);
        let mut profile = Vec::new();
        if !open_bottom {
            profile.push([0.0, 0.0]);
        }
        profile.push([r_bottom, 0.0]);
        profile.push([r_top, height]);
        if !open_top {
            profile.push([0.0, height]);
        }
        Self {
            origin,
            axis,
            e1,
            e2,
            profile,
            fluid_inside,
            solid: [r_bottom, r_top, height],
        }
    }

    /// A flat disc of radius `radius` centred on `centre`, the fluid on the side of the unit
    /// `normal`.
    pub fn disc(centre: Vector<D>, normal: Vector<D>, radius: f64) -> Self {
        let (e1, e2) = frame(&normal);
        Self {
            origin: centre,
            axis: normal,
            e1,
            e2,
            profile: vec![[0.0, 0.0], [radius, 0.0]],
            fluid_inside: true,
            solid: [0.0, 0.0, 0.0],
        }
    }

    /// (rho, z) of a point: distance from the axis and height along it (m).
    pub fn meridian(&self, x: &Vector<D>) -> [f64; 2] {
        let r = x - self.origin;
        let z = r.dot(&self.axis);
        [(r - self.axis * z).norm(), z]
    }

    /// Whether `x` lies inside the solid frustum (strictly, by more than `tol` m).
    pub fn contains(&self, x: &Vector<D>, tol: f64) -> bool {
        let [r0, r1, h] = self.solid;
        let [rho, z] = self.meridian(x);
        if h <= 0.0 || z <= tol || z >= h - tol {
            return false;
        }
        let s = (r1 - r0) / h;
        // Distance to the side along the side's normal in the meridian plane.
        (r0 + s * z - rho) / (1.0 + s * s).sqrt() > tol
    }

    /// The distance from a meridian point to the profile (m).
    pub fn profile_distance(&self, p: [f64; 2]) -> f64 {
        self.profile
            .windows(2)
            .map(|w| seg_dist(p, w[0], w[1]))
            .fold(f64::INFINITY, f64::min)
    }

    /// The axis-aligned bounding box of the solid frustum (m).
    pub fn bounds(&self) -> (Vector<D>, Vector<D>) {
        let [r0, r1, h] = self.solid;
        let r = r0.max(r1);
        let mut lo = Vector::<D>::from_element(f64::INFINITY);
        let mut hi = Vector::<D>::from_element(f64::NEG_INFINITY);
        for c in [self.origin, self.origin + self.axis * h] {
            for k in 0..D {
                // Extent of a circle of radius r normal to the axis along axis k.
                let ext = r * (1.0 - self.axis[k] * self.axis[k]).max(0.0).sqrt();
                lo[k] = lo[k].min(c[k] - ext);
                hi[k] = hi[k].max(c[k] + ext);
            }
        }
        (lo, hi)
    }

    /// The wall particles: `layers` layers at depths (l + 1/2) dx on the wall side, each
    /// sampled at spacing about dx on the offset profile and turned about the axis.
    pub fn sample(&self, dx: f64, layers: usize) -> Vec<Candidate<D>> {
        let side = if self.fluid_inside { 1.0 } else { -1.0 };
        // The wall-side unit normal of each segment (right of the travel direction when the
        // fluid is inside), its direction and its length.
        let segs: Vec<Segment> = self
            .profile
            .windows(2)
            .filter_map(|w| {
                let t = sub(w[1], w[0]);
                let len = (t[0] * t[0] + t[1] * t[1]).sqrt();
                (len > 0.0).then(|| {
                    let t = [t[0] / len, t[1] / len];
                    (w[0], t, len, [side * t[1], -side * t[0]])
                })
            })
            .collect();
        let mut out = Vec::new();
        for l in 0..layers {
            let d = (l as f64 + 0.5) * dx;
            // (meridian point, wall-side normal) of this layer.
            let mut pts: Vec<([f64; 2], [f64; 2])> = Vec::new();
            for &(a, t, len, w) in &segs {
                let n = ((len / dx).round() as usize).max(1);
                for i in 0..n {
                    let s = (i as f64 + 0.5) * len / n as f64;
                    pts.push(([a[0] + t[0] * s + w[0] * d, a[1] + t[1] * s + w[1] * d], w));
                }
            }
            // Arcs round the bends between consecutive segments.
            for k in 1..segs.len() {
                let (wa, wb) = (segs[k - 1].3, segs[k].3);
                let v = segs[k].0;
                let phi = (wa[0] * wb[1] - wa[1] * wb[0]).atan2(wa[0] * wb[0] + wa[1] * wb[1]);
                let m = (phi.abs() * d / dx).round() as usize;
                for j in 0..m {
                    let ang = (j as f64 + 0.5) / m as f64 * phi;
                    let (s, c) = ang.sin_cos();
                    let dir = [c * wa[0] - s * wa[1], s * wa[0] + c * wa[1]];
                    pts.push(([v[0] + dir[0] * d, v[1] + dir[1] * d], dir));
                }
            }
            for (p, w) in pts {
                if p[0] < -1e-12 * dx || (self.profile_distance(p) - d).abs() > 1e-6 * dx {
                    continue;
                }
                self.revolve(p, [-w[0], -w[1]], d, dx, &mut out);
            }
        }
        out
    }

    /// Turns a meridian point (rho, z) with its fluid-side normal about the axis (3D: a ring
    /// at spacing about dx; 2D: the point and its mirror image).
    pub(super) fn revolve(
        &self,
        p: [f64; 2],
        n: [f64; 2],
        depth: f64,
        dx: f64,
        out: &mut Vec<Candidate<D>>,
    ) {
        let [rho, z] = p;
        let base = self.origin + self.axis * z;
        if rho <= 1e-9 * dx {
            out.push((base, self.axis * n[1], depth));
            return;
        }
        let count = if D == 2 {
            2
        } else {
            ((2.0 * std::f64::consts::PI * rho / dx).round() as usize).max(1)
        };
        for j in 0..count {
            let radial = if D == 2 {
                self.e1 * if j == 0 { 1.0 } else { -1.0 }
            } else {
                let th = 2.0 * std::f64::consts::PI * (j as f64 + 0.5) / count as f64;
                self.e1 * th.cos() + self.e2 * th.sin()
            };
            let nrm = radial * n[0] + self.axis * n[1];
            out.push((base + radial * rho, nrm / nrm.norm(), depth));
        }
    }
}

/// Which solid of revolution a set of keys describes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RevolvedKind {
    /// `radius_m`, `height_m`, `axis_m`.
    Cylinder,
    /// `bottom_radius_m`, `top_radius_m`, `height_m`, `axis_m`.
    Frustum,
    /// `radius_m`, `normal_m`.
    Disc,
}

/// The solid of revolution a wall or a fluid fill describes, its keys checked (each problem
/// pushed as (`prefix.key`, message)): `origin_m` and, by kind, `axis_m` or `normal_m`,
/// `radius_m` or `bottom_radius_m`/`top_radius_m`, `height_m`; a key of another kind is
/// refused.
#[allow(clippy::too_many_arguments)]
pub fn revolved_from_keys<const D: usize>(
    kind: RevolvedKind,
    prefix: &str,
    origin_m: &Option<Vec<f64>>,
    keys: &crate::model::walls::ShapeKeys,
    open_bottom: bool,
    open_top: bool,
    fluid_inside: bool,
    errs: &mut Vec<Problem>,
) -> Option<Revolved<D>> {
    let n0 = errs.len();
    let k = |name: &str| format!("{prefix}.{name}");
    let mut refuse = |given: bool, name: &str| {
        if given {
            errs.push((
                k(name),
                format!(
                    "is not a key of a {}",
                    match kind {
                        RevolvedKind::Cylinder => "cylinder",
                        RevolvedKind::Frustum => "frustum",
                        RevolvedKind::Disc => "disc",
                    }
                ),
            ));
        }
    };
    let disc = kind == RevolvedKind::Disc;
    refuse(disc && keys.axis_m.is_some(), "axis_m");
    refuse(!disc && keys.normal_m.is_some(), "normal_m");
    refuse(disc && keys.height_m.is_some(), "height_m");
    refuse(
        kind == RevolvedKind::Frustum && keys.radius_m.is_some(),
        "radius_m",
    );
    refuse(
        kind != RevolvedKind::Frustum && keys.bottom_radius_m.is_some(),
        "bottom_radius_m",
    );
    refuse(
        kind != RevolvedKind::Frustum && keys.top_radius_m.is_some(),
        "top_radius_m",
    );
    refuse(disc && keys.fluid_side.is_some(), "fluid_side");
    refuse(keys.stl.is_some(), "stl");
    let origin = vector_key::<D>(origin_m, &k("origin_m"), errs);
    let axis = if disc {
        unit_key::<D>(&keys.normal_m, &k("normal_m"), errs)
    } else {
        unit_key::<D>(&keys.axis_m, &k("axis_m"), errs)
    };
    let (r0, r1) = match kind {
        RevolvedKind::Frustum => {
            let r0 = length_key(keys.bottom_radius_m, &k("bottom_radius_m"), true, errs);
            let r1 = length_key(keys.top_radius_m, &k("top_radius_m"), true, errs);
            if let (Some(a), Some(b)) = (r0, r1) {
                if a == 0.0 && b == 0.0 {
                    errs.push((
                        k("top_radius_m"),
                        "0: bottom_radius_m and top_radius_m cannot both be 0 m".into(),
                    ));
                }
            }
            (r0, r1)
        }
        _ => {
            let r = length_key(keys.radius_m, &k("radius_m"), false, errs);
            (r, r)
        }
    };
    let h = if disc {
        Some(0.0)
    } else {
        length_key(keys.height_m, &k("height_m"), false, errs)
    };
    if errs.len() > n0 {
        return None;
    }
    let (origin, axis, r0, r1, h) = (origin?, axis?, r0?, r1?, h?);
    Some(if disc {
        Revolved::disc(origin, axis, r0)
    } else {
        Revolved::frustum(origin, axis, r0, r1, h, open_bottom, open_top, fluid_inside)
    })
}
