//! Unit tests of the wall and fluid shapes.

use super::*;
use std::f64::consts::PI;
use std::path::PathBuf;

/// The JIS R 5201 mould: 100 mm bottom, 70 mm top inner diameter, 60 mm high, open ends,
/// fluid inside, dx = 2.5 mm, 4 layers.
fn mould() -> Revolved<3> {
    Revolved::frustum(
        Vector::<3>::zeros(),
        Vector::<3>::new(0.0, 0.0, 1.0),
        0.05,
        0.035,
        0.06,
        true,
        true,
        true,
    )
}

/// Sampled cone (JIS mould): each particle lies on the lateral surface offset by its depth
/// (tolerance dx/10, the brief's; measured: round-off, below 1e-12 dx), the depths are
/// (l + 1/2) dx, the normals are unit, point into the fluid (towards the axis, along the
/// inward surface normal within 1e-9) and the particles of each layer number
/// (offset area)/dx^2 within 10 % (the brief's; measured: within 1.2 %, the rounding of
/// the 24.7 generator steps to 25).
#[test]
fn frustum_wall_particles_lie_on_the_offset_surface() {
    let dx = 0.0025;
    let m = mould();
    let c = m.sample(dx, 4);
    let (r0, r1, h): (f64, f64, f64) = (0.05, 0.035, 0.06);
    let slant = ((r0 - r1) * (r0 - r1) + h * h).sqrt();
    // Unit outward normal of the side in (rho, z): (h, r0 - r1) / slant.
    let (nr, nz) = (h / slant, (r0 - r1) / slant);
    let mut worst: f64 = 0.0;
    let mut counts = [0usize; 4];
    for (x, n, d) in &c {
        let [rho, z] = m.meridian(x);
        // Signed distance from the side, outward positive.
        let s = (rho - (r0 + (r1 - r0) * z / h)) * nr;
        worst = worst.max((s - d).abs() / dx);
        let l = (d / dx - 0.5).round() as usize;
        assert!((d - (l as f64 + 0.5) * dx).abs() < 1e-12);
        counts[l] += 1;
        assert!((n.norm() - 1.0).abs() < 1e-12);
        let radial = Vector::<3>::new(x[0], x[1], 0.0) / rho;
        let inward = -(radial * nr + Vector::<3>::new(0.0, 0.0, nz));
        assert!((n - inward).norm() < 1e-9, "normal {n:?} vs {inward:?}");
    }
    assert!(worst < 0.1, "max |distance - depth| = {worst} dx");
    for (l, &k) in counts.iter().enumerate() {
        let d = (l as f64 + 0.5) * dx;
        // The offset side is a frustum with radii shifted by d nr (and ends moved by d nz).
        let area = PI * (r0 + d * nr + r1 + d * nr) * slant;
        let expect = area / (dx * dx);
        let err = (k as f64 - expect).abs() / expect;
        eprintln!(
            "layer {l}: {k} particles, area/dx^2 = {expect:.0} ({:+.2} %)",
            100.0 * (k as f64 - expect) / expect
        );
        assert!(
            err < 0.1,
            "layer {l}: {k} particles, area/dx^2 = {expect:.0}"
        );
    }
    eprintln!("max |distance from the offset surface| = {worst:e} dx");
}

/// A closed cylinder (fluid inside): every particle's distance to the closed surface equals
/// its depth (the rims filled by arcs, tolerance 1e-9 dx), and no two particles are closer
/// than dx/2.
#[test]
fn closed_cylinder_rims_are_filled_without_overlap() {
    let dx = 0.01;
    let m = Revolved::<3>::frustum(
        Vector::<3>::zeros(),
        Vector::<3>::new(0.0, 0.0, 1.0),
        0.1,
        0.1,
        0.2,
        false,
        false,
        true,
    );
    let c = m.sample(dx, 3);
    for (x, n, d) in &c {
        let [rho, z] = m.meridian(x);
        let dr = (rho - 0.1).max(0.0);
        let dz = (-z).max(z - 0.2).max(0.0);
        let dist = (dr * dr + dz * dz).sqrt();
        assert!((dist - d).abs() < 1e-9 * dx, "{x:?}: {dist} vs {d}");
        assert!((n.norm() - 1.0).abs() < 1e-12);
        assert!(dr > 0.0 || dz > 0.0, "outside the solid");
    }
    let rim = c
        .iter()
        .filter(|(x, _, _)| {
            let [rho, z] = m.meridian(x);
            rho > 0.1 && !(0.0..=0.2).contains(&z)
        })
        .count();
    assert!(rim > 0, "rim arcs present");
    for i in 0..c.len() {
        for j in i + 1..c.len() {
            assert!((c[i].0 - c[j].0).norm() > 0.5 * dx);
        }
    }
}

/// A disc: one layer is a flat disc of about pi R^2 / dx^2 particles (within 5 %) below the
/// surface, the normals along +normal.
#[test]
fn disc_layers_are_flat() {
    let dx = 0.01;
    let d = Revolved::<3>::disc(Vector::<3>::zeros(), Vector::<3>::new(0.0, 0.0, 1.0), 0.2);
    let c = d.sample(dx, 2);
    let first: Vec<_> = c.iter().filter(|p| p.2 < dx).collect();
    let expect = PI * 0.04 / (dx * dx);
    assert!(((first.len() as f64 - expect) / expect).abs() < 0.05);
    for (x, n, dep) in &c {
        assert!((x[2] + dep).abs() < 1e-12);
        assert!((n - Vector::<3>::new(0.0, 0.0, 1.0)).norm() < 1e-12);
    }
}

/// In 2D a frustum is its section: a trapezoid, mirrored about the axis.
#[test]
fn frustum_in_2d_is_a_trapezoid() {
    let dx = 0.01;
    let m = Revolved::<2>::frustum(
        Vector::<2>::zeros(),
        Vector::<2>::new(0.0, 1.0),
        0.1,
        0.05,
        0.1,
        true,
        true,
        true,
    );
    let c = m.sample(dx, 1);
    // Two sides of slant sqrt(0.05^2 + 0.1^2) = 0.1118 m: 11 points each.
    assert_eq!(c.len(), 22);
    assert!(c.iter().any(|p| p.0[0] > 0.0) && c.iter().any(|p| p.0[0] < 0.0));
    // Filling: the area of the trapezoid 0.015 m^2 within 5 %.
    let nodes = lattice_nodes(
        &Vector::<2>::new(-0.1, 0.0),
        &Vector::<2>::new(0.1, 0.1),
        &Vector::<2>::zeros(),
        0.002,
        1 << 30,
    )
    .expect("nodes");
    let n = nodes.iter().filter(|x| m.contains(x, 0.0)).count();
    assert!(((n as f64 * 4e-6 - 0.015) / 0.015).abs() < 0.02, "{n}");
}

/// A closed triangle mesh for the tests: a prism over a regular `n`-gon of radius `r`
/// (a cube for n = 4 turned by 45 degrees), height `h`, outward normals.
fn prism(n: usize, r: f64, h: f64) -> (Vec<Vector<3>>, Vec<[usize; 3]>) {
    let mut v = Vec::new();
    for z in [0.0, h] {
        for k in 0..n {
            let a = 2.0 * PI * (k as f64 + 0.5) / n as f64;
            v.push(Vector::<3>::new(r * a.cos(), r * a.sin(), z));
        }
    }
    v.push(Vector::<3>::new(0.0, 0.0, 0.0));
    v.push(Vector::<3>::new(0.0, 0.0, h));
    let (cb, ct) = (2 * n, 2 * n + 1);
    let mut t = Vec::new();
    for k in 0..n {
        let k1 = (k + 1) % n;
        t.push([cb, k1, k]);
        t.push([ct, n + k, n + k1]);
        t.push([k, k1, n + k1]);
        t.push([k, n + k1, n + k]);
    }
    (v, t)
}

fn ascii_stl(v: &[Vector<3>], t: &[[usize; 3]]) -> String {
    let mut s = String::from("solid test\n");
    for tri in t {
        s.push_str("facet normal 0 0 0\nouter loop\n");
        for &i in tri {
            s.push_str(&format!(
                "vertex {:e} {:e} {:e}\n",
                v[i][0] as f32, v[i][1] as f32, v[i][2] as f32
            ));
        }
        s.push_str("endloop\nendfacet\n");
    }
    s.push_str("endsolid test\n");
    s
}

fn binary_stl(v: &[Vector<3>], t: &[[usize; 3]]) -> Vec<u8> {
    let tris: Vec<stl_io::Triangle> = t
        .iter()
        .map(|tri| stl_io::Triangle {
            normal: stl_io::Normal::new([0.0; 3]),
            vertices: tri
                .map(|i| stl_io::Vertex::new([v[i][0] as f32, v[i][1] as f32, v[i][2] as f32])),
        })
        .collect();
    let mut out = Vec::new();
    stl_io::write_stl(&mut out, tris.iter()).expect("write");
    out
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rheosph-shapes-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// ASCII and binary STL files of the same cube (0.1 m, 12 triangles) read to the same mesh
/// and give the same wall particles; the wall particles lie outside the cube within
/// `layers` dx, their depth is their distance to it and their normal points at it; the
/// fill (particles x dx^3) matches the cube's volume within 2 % (the brief's; measured:
/// exact, the cube's faces lie between lattice planes).
#[test]
fn ascii_and_binary_stl_give_the_same_walls_and_fill() {
    let dir = temp_dir("cube");
    let (v, t) = prism(4, 0.1 / 2f64.sqrt(), 0.1);
    // Vertices at angles 45 + 90 k degrees: the square [-0.05, 0.05]^2.
    std::fs::write(dir.join("cube_a.stl"), ascii_stl(&v, &t)).expect("write");
    std::fs::write(dir.join("cube_b.stl"), binary_stl(&v, &t)).expect("write");
    let a = Mesh::load(&dir.join("cube_a.stl")).expect("ascii");
    let b = Mesh::load(&dir.join("cube_b.stl")).expect("binary");
    assert_eq!(a.vertices, b.vertices);
    assert_eq!(a.triangles, b.triangles);
    let dx = 0.01;
    let o = Vector::<3>::new(0.0, 0.0, 0.0);
    let wa = mesh_candidates(&a, dx, &o, 3, true).expect("walls");
    let wb = mesh_candidates(&b, dx, &o, 3, true).expect("walls");
    assert_eq!(wa, wb);
    assert!(!wa.is_empty());
    for (x, n, d) in &wa {
        assert!(*d > 0.0 && *d <= 3.0 * dx + 1e-12);
        assert!(!a.contains(x), "wall particle inside the fluid at {x:?}");
        assert!((n.norm() - 1.0).abs() < 1e-9);
        let q = x + n * *d;
        let (_, back) = a.nearest(&q, dx).expect("near");
        assert!(back < 1e-6, "x + n d lies on the surface");
    }
    let fill = mesh_fill(&a, dx, &o).expect("fill");
    let vol = fill.len() as f64 * dx.powi(3);
    eprintln!(
        "cube fill: {} particles, {vol:e} m^3 vs {:e} m^3 (signed volume {:e})",
        fill.len(),
        1e-3,
        a.signed_volume()
    );
    assert!((vol - 1e-3).abs() / 1e-3 < 0.02);
    std::fs::remove_dir_all(&dir).ok();
}

/// A closed 64-gon prism (a cylinder, r = 0.05 m, h = 0.1 m) fills with its volume within
/// 2 % at dx = 2.5 mm (the brief's tolerance; measured: +0.75 %).
#[test]
fn mesh_cylinder_fills_with_its_volume() {
    let (v, t) = prism(64, 0.05, 0.1);
    let m = Mesh::new(Path::new("cyl.stl"), v, t).expect("mesh");
    let exact = m.signed_volume();
    let polygon = 0.5 * 64.0 * 0.05f64.powi(2) * (2.0 * PI / 64.0).sin() * 0.1;
    assert!((exact - polygon).abs() < 1e-12);
    let dx = 0.0025;
    let fill = mesh_fill(&m, dx, &Vector::<3>::new(0.0, 0.0, 0.0)).expect("fill");
    let err = (fill.len() as f64 * dx.powi(3) - exact) / exact;
    eprintln!(
        "mesh cylinder fill: {} particles, volume error {:+.3} %",
        fill.len(),
        100.0 * err
    );
    assert!(err.abs() < 0.02);
}

/// A frustum fill (the JIS mould, R = 50 mm, r = 35 mm, h = 60 mm, dx = 2 mm) holds
/// pi h (R^2 + R r + r^2) / 3 within 2 % (the brief's; the measured error is printed).
#[test]
fn frustum_fill_volume() {
    let m = mould();
    let dx = 0.002;
    let (lo, hi) = m.bounds();
    let nodes = lattice_nodes(&lo, &hi, &Vector::<3>::zeros(), dx, 1 << 30).expect("nodes");
    let n = nodes.iter().filter(|x| m.contains(x, 1e-9 * dx)).count();
    let exact = PI * 0.06 * (0.05f64.powi(2) + 0.05 * 0.035 + 0.035f64.powi(2)) / 3.0;
    let err = (n as f64 * dx.powi(3) - exact) / exact;
    eprintln!(
        "frustum fill: {n} particles, volume error {:+.3} %",
        100.0 * err
    );
    assert!(err.abs() < 0.02);
}

/// `clip_min_m` keeps exactly the full fill's nodes in the quarter x >= 0, y >= 0 (the
/// JIS mould at dx 5 mm; the lattice `(i + 1/2) dx` has no node on a plane through the
/// axis, and the mould is symmetric, so the quarter holds a quarter of the nodes exactly);
/// `clip_max_m` bounds from above; a corner of the wrong length is refused naming its key.
#[test]
fn a_clipped_fill_is_the_full_fill_cut_to_the_box() {
    let dx = 0.005;
    let f = |min: Option<Vec<f64>>, max: Option<Vec<f64>>| FluidShapeConfig {
        shape: FluidShapeKind::Frustum,
        origin_m: Some(vec![0.0, 0.0, 0.0]),
        axis_m: Some(vec![0.0, 0.0, 1.0]),
        radius_m: None,
        bottom_radius_m: Some(0.05),
        top_radius_m: Some(0.035),
        height_m: Some(0.06),
        stl: None,
        velocity_m_s: None,
        clip_min_m: min,
        clip_max_m: max,
    };
    let nodes = |c: &FluidShapeConfig, errs: &mut Vec<Problem>| {
        fluid_shape_nodes::<3>(
            c,
            "fluid_shape[0]",
            dx,
            &Vector::zeros(),
            Path::new("."),
            errs,
        )
        .map(|n| n.0)
    };
    let mut errs = Vec::new();
    let full = nodes(&f(None, None), &mut errs).expect("full");
    let quarter = nodes(&f(Some(vec![0.0, 0.0, -1.0]), None), &mut errs).expect("quarter");
    let low = nodes(&f(None, Some(vec![1.0, 1.0, 0.03])), &mut errs).expect("low");
    assert!(errs.is_empty(), "{errs:?}");
    let in_quarter: Vec<_> = full
        .iter()
        .filter(|x| x[0] >= 0.0 && x[1] >= 0.0)
        .copied()
        .collect();
    assert_eq!(quarter, in_quarter);
    assert_eq!(4 * quarter.len(), full.len());
    assert_eq!(low.len(), full.iter().filter(|x| x[2] <= 0.03).count());
    let mut errs = Vec::new();
    assert!(nodes(&f(Some(vec![0.0, 0.0]), None), &mut errs).is_none());
    assert!(
        errs.len() == 1 && errs[0].0 == "fluid_shape[0].clip_min_m",
        "{errs:?}"
    );
}

/// Bad meshes are refused with a message naming the file and the problem: open (a
/// triangle missing), inverted (every triangle reversed), inconsistent (one reversed),
/// degenerate (a zero-area triangle), and a file that is not STL.
#[test]
fn bad_meshes_are_refused_naming_file_and_problem() {
    let (v, t) = prism(8, 0.05, 0.1);
    let f = Path::new("cases/data/bad.stl");
    let check = |v: Vec<Vector<3>>, t: Vec<[usize; 3]>, what: &str| {
        let e = Mesh::new(f, v, t).expect_err(what);
        assert!(e.contains("cases/data/bad.stl") && e.contains(what), "{e}");
    };
    check(v.clone(), t[1..].to_vec(), "open");
    check(
        v.clone(),
        t.iter().map(|x| [x[0], x[2], x[1]]).collect(),
        "inverted normals",
    );
    let mut one = t.clone();
    one[3] = [one[3][0], one[3][2], one[3][1]];
    check(v.clone(), one, "inconsistent orientation");
    let mut deg = v.clone();
    deg[0] = deg[1];
    check(deg, t.clone(), "degenerate triangle");
    let dir = temp_dir("bad");
    let p = dir.join("open.stl");
    std::fs::write(&p, ascii_stl(&v, &t[1..])).expect("write");
    let e = Mesh::load(&p).expect_err("open file");
    assert!(e.contains("open.stl") && e.contains("open"), "{e}");
    std::fs::write(&p, "not an stl").expect("write");
    let e = Mesh::load(&p).expect_err("garbage");
    assert!(e.contains("open.stl"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}
