//! Round-trip test of `rheosph::output::vtk` against an independent reader:
//! writes a small two-snapshot `.pvd` series and validates it with
//! `scripts/check_vtk.py` (meshio), comparing the values read back exactly.
//!
//! Requires `python3` with `meshio` and `numpy` (`pip install meshio numpy`);
//! the test fails, rather than skips, when they are missing.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use rheosph::output::vtk::{write_vtu_at_time, Field, FieldData, PvdSeries};

const INSTALL_HINT: &str = "pip install meshio numpy";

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
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/check_vtk.py")
}

/// Panics with an installation hint unless `python3` can import meshio+numpy.
fn require_meshio() {
    let out = Command::new("python3")
        .args(["-c", "import meshio, numpy"])
        .output()
        .unwrap_or_else(|e| {
            panic!("cannot run python3 ({e}); install Python 3 and then `{INSTALL_HINT}`")
        });
    assert!(
        out.status.success(),
        "python3 cannot import meshio/numpy; run `{INSTALL_HINT}`\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn run_check(pvd: &Path, extra: &[&str]) -> Output {
    Command::new("python3")
        .arg(script())
        .arg(pvd)
        .args(extra)
        .output()
        .expect("run python3 scripts/check_vtk.py")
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

struct Snapshot {
    time: f64,
    points: Vec<[f64; 3]>,
    pressure: Vec<f64>,
    velocity: Vec<[f64; 3]>,
    kind: Vec<i32>,
}

/// 2-D style particle data (z = 0) with values that are not exact in decimal.
fn snapshot(step: usize, n: usize) -> Snapshot {
    let s = step as f64;
    Snapshot {
        time: 0.05 * s,
        points: (0..n)
            .map(|i| [0.1 * i as f64 + 0.01 * s, (i as f64 / 3.0).sin(), 0.0])
            .collect(),
        pressure: (0..n)
            .map(|i| 101_325.0 + i as f64 / 7.0 - 1e-9 * s)
            .collect(),
        velocity: (0..n)
            .map(|i| [1.0 / (i as f64 + 1.0), -(i as f64) * 0.3 - s, 0.0])
            .collect(),
        kind: (0..n).map(|i| (i % 3) as i32 - 1 + step as i32).collect(),
    }
}

fn write_series(dir: &Path, snaps: &[Snapshot]) -> PathBuf {
    let mut series = PvdSeries::new();
    for (k, s) in snaps.iter().enumerate() {
        let name = format!("snap_{k:04}.vtu");
        let fields = [
            Field {
                name: "pressure",
                data: FieldData::Scalar(&s.pressure),
            },
            Field {
                name: "velocity",
                data: FieldData::Vector(&s.velocity),
            },
            Field {
                name: "kind",
                data: FieldData::Int(&s.kind),
            },
        ];
        write_vtu_at_time(&dir.join(&name), s.time, &s.points, &fields).expect("write vtu");
        series.push(s.time, &name);
    }
    let pvd = dir.join("series.pvd");
    series.write(&pvd).expect("write pvd");
    pvd
}

#[test]
fn meshio_reads_back_exact_values() {
    require_meshio();
    let dir = temp_dir("ok");
    let n = 7;
    let snaps = [snapshot(0, n), snapshot(1, n)];
    let pvd = write_series(&dir, &snaps);

    let n_txt = n.to_string();
    let base = [
        "--expect-fields",
        "pressure,velocity,kind",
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

    let dump = |field: &str| {
        let mut args = base.to_vec();
        args.extend(["--dump-first", field]);
        let out = run_check(&pvd, &args);
        assert!(
            out.status.success(),
            "dump {field} failed:\n{}",
            describe(&out)
        );
        dumped(&out)
    };
    let first = &snaps[0];
    assert_eq!(dump("pressure"), first.pressure);
    assert_eq!(dump("velocity"), first.velocity.as_flattened());
    let kind: Vec<f64> = first.kind.iter().map(|&k| f64::from(k)).collect();
    assert_eq!(dump("kind"), kind);

    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn checker_rejects_bad_series() {
    require_meshio();
    let dir = temp_dir("bad");
    let pvd = write_series(&dir, &[snapshot(0, 4), snapshot(1, 4)]);

    // Missing field and wrong point count must be reported.
    let out = run_check(&pvd, &["--expect-fields", "pressure,density"]);
    assert_eq!(out.status.code(), Some(1), "{}", describe(&out));
    assert!(String::from_utf8_lossy(&out.stderr).contains("density"));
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

    std::fs::remove_dir_all(&dir).ok();
}
