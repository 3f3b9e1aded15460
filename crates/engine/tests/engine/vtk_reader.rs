//! Round-trip test of `rheosph_engine::io::vtk` against an independent reader:
//! writes a small two-snapshot `.pvd` series and validates it with
//! `scripts/check_vtk.py`, which reads it with VTK's own
//! `vtkXMLUnstructuredGridReader` (the reader ParaView uses), comparing the
//! values read back exactly.
//!
//! The series has 12 point-data fields in the layout of a real run (a
//! vector, nine scalars, two ints), each with values no other field has, and
//! every field is dumped back by name. This catches readers that attach a
//! name to another array's data: meshio 5.3.5 returns `pressure` and
//! `gamma_dot` swapped for such files.
//!
//! The Python interpreter is `$RHEOSPH_PYTHON` if set, else `python3`; it
//! needs `vtk` and `numpy` (`pip install vtk numpy`). The tests fail, rather
//! than skip, when they are missing.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};

use rheosph_engine::io::vtk::{write_vtu_at_time, Field, FieldData, PvdSeries};

const INSTALL_HINT: &str = "pip install vtk numpy";

/// A fresh directory under the system temp dir, unique to this test run.
fn temp_dir(tag: &str) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    let dir = std::env::temp_dir().join(format!(
        "rheosph_vtk_reader_{tag}_{}_{nanos}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).expect("create temp dir");
    dir
}

fn script() -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")).join("scripts/check_vtk.py")
}

/// The Python interpreter: `$RHEOSPH_PYTHON`, else `python3`.
fn python() -> String {
    std::env::var("RHEOSPH_PYTHON")
        .ok()
        .filter(|s| !s.trim().is_empty())
        .unwrap_or_else(|| "python3".to_string())
}

/// Panics with an installation hint unless the interpreter can import
/// vtk+numpy.
fn require_vtk() {
    let py = python();
    let out = Command::new(&py)
        .args(["-c", "import vtk, numpy"])
        .output()
        .unwrap_or_else(|e| {
            panic!(
                "cannot run Python interpreter {py:?} ({e}); install Python 3 and then \
                 `{INSTALL_HINT}`, or point RHEOSPH_PYTHON at one that has them"
            )
        });
    assert!(
        out.status.success(),
        "{py} cannot import vtk/numpy; run `{INSTALL_HINT}` (or set RHEOSPH_PYTHON to an \
         interpreter that has them)\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn spawn_check(pvd: &Path, extra: &[&str]) -> Child {
    Command::new(python())
        .arg(script())
        .arg(pvd)
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("run {} scripts/check_vtk.py: {e}", python()))
}

fn run_check(pvd: &Path, extra: &[&str]) -> Output {
    spawn_check(pvd, extra)
        .wait_with_output()
        .expect("wait for scripts/check_vtk.py")
}

fn describe(out: &Output) -> String {
    format!(
        "status {:?}\n--- stdout\n{}\n--- stderr\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// Parses the `DUMP [...]` line into a flat list of numbers.
fn dumped(out: &Output) -> Vec<f64> {
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout
        .lines()
        .find_map(|l| l.strip_prefix("DUMP "))
        .unwrap_or_else(|| panic!("no DUMP line in output:\n{}", describe(out)));
    line.split([',', '[', ']'])
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<f64>()
                .unwrap_or_else(|e| panic!("bad number {s:?} in DUMP: {e}"))
        })
        .collect()
}

/// Names of the nine scalar fields, in write order (after `velocity`).
const SCALARS: [&str; 9] = [
    "pressure",
    "density",
    "gamma_dot",
    "viscosity",
    "tau",
    "sigma_n",
    "tau_f_star",
    "eta_t",
    "theta",
];

struct Snapshot {
    time: f64,
    points: Vec<[f64; 3]>,
    velocity: Vec<[f64; 3]>,
    scalars: Vec<Vec<f64>>,
    failed: Vec<i32>,
    id: Vec<i32>,
}

/// 2-D style particle data (z = 0) with values that are not exact in decimal
/// and that differ between every pair of fields (scalar `j` lies in
/// `[1000 (j + 1), 1000 (j + 1) + n)`, velocity components are below 100 in
/// magnitude and not integers, ints are in disjoint ranges).
fn snapshot(step: usize, n: usize) -> Snapshot {
    let s = step as f64;
    Snapshot {
        time: 0.05 * s,
        points: (0..n)
            .map(|i| [0.1 * i as f64 + 0.01 * s, (i as f64 / 3.0).sin(), 0.0])
            .collect(),
        velocity: (0..n)
            .map(|i| [1.0 / (i as f64 + 1.5), -(i as f64) * 0.3 - s - 0.25, 0.0])
            .collect(),
        scalars: (0..SCALARS.len())
            .map(|j| {
                let base = 1000.0 * (j as f64 + 1.0);
                (0..n)
                    .map(|i| base + i as f64 / 7.0 + 1.0 / (j as f64 + 3.0) - 1e-9 * s)
                    .collect()
            })
            .collect(),
        failed: (0..n)
            .map(|i| -((i % 2) as i32) - 10 - step as i32)
            .collect(),
        id: (0..n)
            .map(|i| 100_000 + i as i32 + 1000 * step as i32)
            .collect(),
    }
}

impl Snapshot {
    /// Fields in the order of a real run: vector, scalars, int, int.
    fn fields(&self) -> Vec<Field<'_>> {
        let mut fields = vec![Field {
            name: "velocity",
            data: FieldData::Vector(&self.velocity),
        }];
        fields.extend(SCALARS.iter().zip(&self.scalars).map(|(&name, v)| Field {
            name,
            data: FieldData::Scalar(v),
        }));
        fields.push(Field {
            name: "failed",
            data: FieldData::Int(&self.failed),
        });
        fields.push(Field {
            name: "id",
            data: FieldData::Int(&self.id),
        });
        fields
    }

    /// Every field's name with its values as the checker dumps them.
    fn expected(&self) -> Vec<(&'static str, Vec<f64>)> {
        let mut out = vec![("velocity", self.velocity.as_flattened().to_vec())];
        out.extend(SCALARS.iter().copied().zip(self.scalars.iter().cloned()));
        out.push((
            "failed",
            self.failed.iter().map(|&k| f64::from(k)).collect(),
        ));
        out.push(("id", self.id.iter().map(|&k| f64::from(k)).collect()));
        out
    }
}

fn write_series(dir: &Path, snaps: &[Snapshot]) -> PathBuf {
    let mut series = PvdSeries::new();
    for (k, s) in snaps.iter().enumerate() {
        let name = format!("snap_{k:04}.vtu");
        write_vtu_at_time(&dir.join(&name), s.time, &s.points, &s.fields()).expect("write vtu");
        series.push(s.time, &name);
    }
    let pvd = dir.join("series.pvd");
    series.write(&pvd).expect("write pvd");
    pvd
}

#[test]
fn vtk_reads_back_exact_values_under_the_right_names() {
    require_vtk();
    let dir = temp_dir("ok");
    let n = 7;
    let snaps = [snapshot(0, n), snapshot(1, n)];
    let pvd = write_series(&dir, &snaps);
    let expected = snaps[0].expected();
    assert_eq!(expected.len(), 12);
    // The fixture itself must give every field values of its own.
    for (a, (name_a, va)) in expected.iter().enumerate() {
        for (name_b, vb) in &expected[a + 1..] {
            assert!(
                va.iter().all(|x| !vb.contains(x)),
                "fixture fields {name_a} and {name_b} share values"
            );
        }
    }

    let all_fields = expected
        .iter()
        .map(|(name, _)| *name)
        .collect::<Vec<_>>()
        .join(",");
    let n_txt = n.to_string();
    let base = [
        "--expect-fields",
        all_fields.as_str(),
        "--expect-points",
        n_txt.as_str(),
    ];
    let out = run_check(&pvd, &base);
    assert!(
        out.status.success(),
        "check_vtk.py failed:\n{}",
        describe(&out)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let summary = stdout
        .lines()
        .find(|l| l.starts_with("check_vtk: OK"))
        .unwrap_or_else(|| panic!("no summary line:\n{}", describe(&out)));
    println!("{summary}");
    assert!(summary.contains("2 snapshots"), "{summary}");

    // Dump every field by name (the checker runs concurrently, one process
    // per field) and compare with what was written under that name. This
    // includes the 2nd (`pressure`) and 4th (`gamma_dot`) fields.
    let children: Vec<(&str, Child)> = expected
        .iter()
        .map(|(name, _)| {
            let mut args = base.to_vec();
            args.extend(["--dump-first", name]);
            (*name, spawn_check(&pvd, &args))
        })
        .collect();
    for ((name, child), (_, want)) in children.into_iter().zip(&expected) {
        let out = child.wait_with_output().expect("wait for check_vtk.py");
        assert!(
            out.status.success(),
            "dump {name} failed:\n{}",
            describe(&out)
        );
        let got = dumped(&out);
        if &got != want {
            let owner = expected
                .iter()
                .find(|(_, v)| v == &got)
                .map(|(other, _)| format!(" (these are the values written as {other:?})"));
            panic!(
                "field {name:?} read back wrong{}:\n got  {got:?}\n want {want:?}",
                owner.unwrap_or_default()
            );
        }
    }

    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn vtk_reads_zero_point_snapshot() {
    require_vtk();
    let dir = temp_dir("empty");
    let pvd = write_series(&dir, &[snapshot(0, 0), snapshot(1, 3)]);
    let out = run_check(&pvd, &["--expect-fields", "velocity,pressure,id"]);
    assert!(out.status.success(), "{}", describe(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("points 0..3"), "{}", describe(&out));

    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn checker_rejects_bad_series() {
    require_vtk();
    let dir = temp_dir("bad");
    let pvd = write_series(&dir, &[snapshot(0, 4), snapshot(1, 4)]);

    // Missing field and wrong point count must be reported.
    let out = run_check(&pvd, &["--expect-fields", "pressure,nonexistent"]);
    assert_eq!(out.status.code(), Some(1), "{}", describe(&out));
    assert!(String::from_utf8_lossy(&out.stderr).contains("nonexistent"));
    let out = run_check(&pvd, &["--expect-points", "5"]);
    assert_eq!(out.status.code(), Some(1), "{}", describe(&out));

    // Non-increasing times must be reported.
    let mut series = PvdSeries::new();
    series.push(0.1, "snap_0000.vtu");
    series.push(0.1, "snap_0001.vtu");
    let bad_pvd = dir.join("bad_times.pvd");
    series.write(&bad_pvd).expect("write pvd");
    let out = run_check(&bad_pvd, &[]);
    assert_eq!(out.status.code(), Some(1), "{}", describe(&out));
    assert!(String::from_utf8_lossy(&out.stderr).contains("strictly increasing"));

    // A missing snapshot file must be reported.
    let mut series = PvdSeries::new();
    series.push(0.0, "snap_0000.vtu");
    series.push(1.0, "nope.vtu");
    let missing_pvd = dir.join("missing.pvd");
    series.write(&missing_pvd).expect("write pvd");
    let out = run_check(&missing_pvd, &[]);
    assert_eq!(out.status.code(), Some(1), "{}", describe(&out));

    // A truncated snapshot must be reported as unreadable.
    let good = std::fs::read(dir.join("snap_0001.vtu")).expect("read vtu");
    std::fs::write(dir.join("snap_0001.vtu"), &good[..good.len() - 200]).expect("truncate");
    let out = run_check(&pvd, &[]);
    assert_eq!(out.status.code(), Some(1), "{}", describe(&out));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("snap_0001.vtu"),
        "{}",
        describe(&out)
    );

    std::fs::remove_dir_all(&dir).ok();
}
