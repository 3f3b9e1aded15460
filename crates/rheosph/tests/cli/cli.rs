//! The command line: bad case files give one line per problem naming the key, exit status 2;
//! `check` prints counts and the first time step; `run` writes the documented outputs.

use std::path::PathBuf;
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rheosph"))
}

fn case_text() -> String {
    std::fs::read_to_string(
        PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
            .join("cases/hydrostatic_2d.toml"),
    )
    .expect("case")
}

fn write_case(tag: &str, text: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("rheosph-cli-{tag}-{}.toml", std::process::id()));
    std::fs::write(&p, text).expect("write");
    p
}

/// Runs `rheosph check` on a mutated case and returns (status, stderr).
fn check(tag: &str, text: &str) -> (i32, String) {
    let p = write_case(tag, text);
    let out = bin().arg("check").arg(&p).output().expect("run");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn missing_key_is_named() {
    let (code, err) = check("missing", &case_text().replace("dx_m = 0.005", ""));
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("dx_m"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

#[test]
fn wrong_type_is_named() {
    let (code, err) = check(
        "type",
        &case_text().replace("dx_m = 0.005", "dx_m = \"fine\""),
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("dx_m") || err.contains("line 3"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

#[test]
fn negative_dx_is_named_with_value_and_range() {
    let (code, err) = check(
        "negdx",
        &case_text().replace("dx_m = 0.005", "dx_m = -0.005"),
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("dx_m") && err.contains("-0.005") && err.contains("> 0"),
        "{err}"
    );
}

#[test]
fn unknown_key_is_named() {
    let (code, err) = check(
        "unknown",
        &case_text().replace("dx_m = 0.005", "dx_m = 0.005\nd_x_m = 1"),
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("d_x_m"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

#[test]
fn several_problems_are_reported_at_once() {
    let text = case_text()
        .replace("h_over_dx = 1.3", "h_over_dx = 9.0")
        .replace("end_time_s = 2.0", "end_time_s = -1.0");
    let (code, err) = check("several", &text);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("h_over_dx") && err.contains("end_time_s"),
        "{err}"
    );
}

#[test]
fn check_prints_counts_and_first_dt() {
    let out = bin()
        .arg("check")
        .arg(
            PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
                .join("cases/hydrostatic_2d.toml"),
        )
        .output()
        .expect("run");
    assert!(out.status.success());
    let s = String::from_utf8_lossy(&out.stdout);
    // 0.2 m x 0.2 m at dx = 5 mm: 40 x 40 particles.
    assert!(s.contains("fluid particles: 1600"), "{s}");
    assert!(s.contains("first time step") && s.contains("limit"), "{s}");
    assert!(s.contains("estimated steps"), "{s}");
}

#[test]
fn run_writes_the_documented_outputs() {
    let text = case_text()
        .replace("dx_m = 0.005", "dx_m = 0.02")
        .replace("end_time_s = 2.0", "end_time_s = 0.1")
        .replace("times_s = [0.5, 1.0, 2.0]", "times_s = [0.05, 0.1]");
    let p = write_case("run", &text);
    let out_dir = std::env::temp_dir().join(format!("rheosph-cli-out-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out_dir);
    let out = bin()
        .arg("run")
        .arg(&p)
        .arg("--out")
        .arg(&out_dir)
        .arg("--quiet")
        .output()
        .expect("run");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let ts = std::fs::read_to_string(out_dir.join("timeseries.csv")).expect("timeseries");
    assert!(ts.starts_with("time_s,step,dt_s,"), "{ts}");
    for col in ["kinetic_energy_J", "max_speed_m_s", "mass_kg", "front_m"] {
        assert!(ts.lines().next().unwrap_or("").contains(col), "{col}");
    }
    let probe = std::fs::read_to_string(out_dir.join("probes/vertical.csv")).expect("probe");
    assert!(
        probe.starts_with("time_s,x_m,y_m,vx_m_s,vy_m_s,p_Pa"),
        "{probe}"
    );
    assert!(out_dir.join("particles.pvd").exists() && out_dir.join("walls.pvd").exists());
    let summary = std::fs::read_to_string(out_dir.join("summary.json")).expect("summary");
    assert!(
        summary.contains("particle_steps_per_s") && summary.contains("\"steps\""),
        "{summary}"
    );
}
