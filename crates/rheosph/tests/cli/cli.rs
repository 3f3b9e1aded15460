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

/// Runs the program with `args` and returns (status, stdout, stderr).
fn cmd(args: &[&std::ffi::OsStr]) -> (i32, String, String) {
    let out = bin().args(args).output().expect("run");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn shipped(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .join("cases")
        .join(name)
}

/// The end of a run says why it ended, what came out and where the outputs are, in rounded
/// numbers; with --quiet in exactly one line. `--set` reaches the case (dx 20 mm: 100
/// particles) and --threads and --quiet go before or after the command.
#[test]
fn run_end_says_what_came_out() {
    let case = shipped("hydrostatic_2d.toml");
    let out_dir = std::env::temp_dir().join(format!("rheosph-cli-end-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out_dir);
    let (code, out, err) = cmd(&[
        "run".as_ref(),
        case.as_os_str(),
        "--out".as_ref(),
        out_dir.as_os_str(),
        "--set".as_ref(),
        "dx_m=0.02".as_ref(),
        "--end-time".as_ref(),
        "0.05".as_ref(),
        "--threads".as_ref(),
        "1".as_ref(),
    ]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 4, "{out}");
    assert_eq!(lines[0], "hydrostatic_2d: end time 0.05 s reached", "{out}");
    assert!(
        lines[1].starts_with("result: front at x = 0.2 m ("),
        "{out}"
    );
    assert!(
        lines[2].contains(&out_dir.display().to_string()) && lines[2].contains("timeseries.csv"),
        "{out}"
    );
    assert!(lines[3].starts_with("100 fluid particles"), "{out}");
    // No long float tails: every number has at most 4 significant digits.
    for word in out.split([' ', '(', ')', ',', ';']) {
        let digits = word.chars().filter(|c| c.is_ascii_digit()).count();
        assert!(
            digits <= 6 || word.contains('/') || word.contains("rheosph"),
            "{word} in {out}"
        );
    }
    let (code, out, err) = cmd(&[
        "--quiet".as_ref(),
        "run".as_ref(),
        case.as_os_str(),
        "--out".as_ref(),
        out_dir.as_os_str(),
        "--overwrite".as_ref(),
        "--set".as_ref(),
        "dx_m=0.02".as_ref(),
        "--end-time".as_ref(),
        "0.05".as_ref(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(out.lines().count(), 1, "{out}");
    assert!(
        out.starts_with("hydrostatic_2d: end time 0.05 s reached; front at x = 0.2 m")
            && out.contains("outputs in"),
        "{out}"
    );
    let summary = std::fs::read_to_string(out_dir.join("summary.json")).expect("summary");
    assert!(
        summary.contains("\"stop_reason\": \"end_time\""),
        "{summary}"
    );
    assert!(
        summary.contains("\"stop_message\": \"end time 0.05 s reached\""),
        "{summary}"
    );
    let _ = std::fs::remove_dir_all(&out_dir);
}

/// An L-flow that never reached the stop speed says so (series 1 VGM at dx 10 mm, 0.5 s:
/// the gate has barely risen); `check` says the run may end earlier on its stop rule.
#[test]
fn lflow_run_that_never_flowed_says_so() {
    let case = shipped("lflow/series1_vgm.toml");
    let out_dir = std::env::temp_dir().join(format!("rheosph-cli-lend-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out_dir);
    let (code, out, err) = cmd(&[
        "run".as_ref(),
        case.as_os_str(),
        "--out".as_ref(),
        out_dir.as_os_str(),
        "--quiet".as_ref(),
        "--set".as_ref(),
        "dx_m=0.01".as_ref(),
        "--end-time".as_ref(),
        "0.5".as_ref(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(out.lines().count(), 1, "{out}");
    assert!(
        out.contains("end time 0.5 s reached; the flow never reached the stop speed 0.015 m/s")
            && out.contains("flow distance 0 m past the gate"),
        "{out}"
    );
    let ts = std::fs::read_to_string(out_dir.join("timeseries.csv")).expect("timeseries");
    // The VGM has not failed: no particle qualifies for the Fig. 12 means, empty fields.
    let row = ts.lines().nth(1).expect("row");
    assert_eq!(row.split(',').nth(10), Some(""), "{row}");
    assert_eq!(row.split(',').nth(11), Some(""), "{row}");
    let (code, out, err) = cmd(&[
        "check".as_ref(),
        case.as_os_str(),
        "--set".as_ref(),
        "dx_m=0.01".as_ref(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("fluid particles: 250"), "{out}");
    assert!(
        out.contains("estimated steps: ") && out.contains("to the end time 10 s"),
        "{out}"
    );
    assert!(
        out.contains("the run may end earlier: it ends at flow stop"),
        "{out}"
    );
    let _ = std::fs::remove_dir_all(&out_dir);
}

/// `--set` on check: a bad value names the key, the value and the range; an unknown key its
/// name and the --set; a value that is not TOML says so; all exit 2, one line.
#[test]
fn check_set_refuses_bad_keys_and_values() {
    let case = shipped("hydrostatic_2d.toml");
    for (set, says) in [
        ("dx_m=-0.005", vec!["dx_m", "-0.005", "> 0"]),
        ("sph.alpah=0.1", vec!["--set sph.alpah=0.1", "alpah"]),
        (
            "material.mu_pa_s=oops",
            vec!["--set material.mu_pa_s=oops", "not a TOML value"],
        ),
    ] {
        let (code, _, err) = cmd(&[
            "check".as_ref(),
            case.as_os_str(),
            "--set".as_ref(),
            set.as_ref(),
        ]);
        assert_eq!(code, 2, "{set}: {err}");
        for s in says {
            assert!(err.contains(s), "{set}: {err}");
        }
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
    let (code, out, err) = cmd(&[
        "check".as_ref(),
        case.as_os_str(),
        "--quiet".as_ref(),
        "--set".as_ref(),
        "dx_m=0.02".as_ref(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(out.lines().count(), 1, "{out}");
    assert!(out.contains("100 fluid"), "{out}");
}

/// `lflow` takes the common flags and `--set`; a bad --set is refused before any run
/// (exit 2, no report folder); a good one reaches the cases.
#[test]
fn lflow_takes_quiet_threads_and_set() {
    let out_dir = std::env::temp_dir().join(format!("rheosph-cli-lflow-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out_dir);
    let (code, _, err) = cmd(&[
        "lflow".as_ref(),
        "--only".as_ref(),
        "series1_vgm".as_ref(),
        "--out".as_ref(),
        out_dir.as_os_str(),
        "--set".as_ref(),
        "lflow.no_such_key=1".as_ref(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--set lflow.no_such_key=1") && err.contains("no_such_key"),
        "{err}"
    );
    assert!(!out_dir.exists());
    let (code, out, err) = cmd(&[
        "lflow".as_ref(),
        "--quiet".as_ref(),
        "--threads".as_ref(),
        "1".as_ref(),
        "--only".as_ref(),
        "series1_vgm".as_ref(),
        "--dx".as_ref(),
        "0.02".as_ref(),
        "--end-time".as_ref(),
        "0.1".as_ref(),
        "--out".as_ref(),
        out_dir.as_os_str(),
        "--set".as_ref(),
        "lflow.channel_length_m=0.65".as_ref(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.starts_with("report: "), "{out}");
    let summary =
        std::fs::read_to_string(out_dir.join("runs/series1_vgm/summary.json")).expect("summary");
    assert!(summary.contains("\"channel_length_m\": 0.65"), "{summary}");
    let _ = std::fs::remove_dir_all(&out_dir);
    // bench without --implicit times 1 and 2 threads: --threads is refused there.
    let (code, _, err) = cmd(&["bench".as_ref(), "--threads".as_ref(), "2".as_ref()]);
    assert_eq!(code, 2, "{err}");
}

/// `flowtable` on a tiny configuration (dx 10 mm, 0.1 s) writes the six run folders, each
/// with `final_spread_m` in its summary, and the report with its figures; a bad --set is
/// refused before any run.
#[test]
fn flowtable_writes_six_runs_and_the_report() {
    let out_dir =
        std::env::temp_dir().join(format!("rheosph-cli-flowtable-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out_dir);
    let (code, _, err) = cmd(&[
        "flowtable".as_ref(),
        "--out".as_ref(),
        out_dir.as_os_str(),
        "--set".as_ref(),
        "flow_table.lift_speed_m_s=-1".as_ref(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("flow_table.lift_speed_m_s"), "{err}");
    assert!(!out_dir.exists());
    let (code, out, err) = cmd(&[
        "flowtable".as_ref(),
        "--quiet".as_ref(),
        "--threads".as_ref(),
        "1".as_ref(),
        "--jobs".as_ref(),
        "2".as_ref(),
        "--dx".as_ref(),
        "0.01".as_ref(),
        "--end-time".as_ref(),
        "0.1".as_ref(),
        "--out".as_ref(),
        out_dir.as_os_str(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.starts_with("report: "), "{out}");
    // The report's table carries each run's spread as its summary has it, and its error
    // against Table 1's measured spread (168, 205, 208 mm), both as the report prints numbers
    // (`format::num`, 3 significant digits).
    let md = std::fs::read_to_string(out_dir.join("report.md")).expect("report");
    for (k, measured_mm) in [(1, 168.0), (2, 205.0), (3, 208.0)] {
        for (m, model) in [("vgm", "VGM"), ("bingham", "Bingham")] {
            let p = out_dir.join(format!("runs/series{k}_{m}/summary.json"));
            let j = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            let spread_mm = 1e3 * json_number(&j, "final_spread_m");
            let num = |x: f64| rheosph_studies::format::num(x, 3);
            let row = format!("| No.{k} | {model} | {} | ", num(spread_mm));
            let line = md
                .lines()
                .find(|l| l.starts_with(&row))
                .unwrap_or_else(|| panic!("no row {row:?} in\n{md}"));
            let error = format!(" | {} | ", num(spread_mm - measured_mm));
            assert!(line.contains(&error), "{line}: no {error:?}");
        }
    }
    assert!(out_dir.join("spread.png").exists());
    assert!(out_dir.join("top_series1_vgm.png").exists());
    // At 10 mm the report warns that the spreads are not results; the spread plot's caption
    // names the measured-spread lines and says what the curves show, run by run.
    assert!(
        md.contains("Resolution of this report: particle spacing dx = 10 mm"),
        "{md}"
    );
    assert!(!md.contains("a step at each drop"), "{md}");
    assert!(md.contains("Table 1's measured spread"), "{md}");
    assert!(md.contains("- No.2 Bingham: "), "{md}");
    let _ = std::fs::remove_dir_all(&out_dir);
}

/// A run of `flowtable` that diverges does not stop the others: with a density band the
/// hydrostatic start already leaves (`health.density_ratio_max = 1.00001`), both runs diverge
/// at their first step, both are in the report as diverged (with the engine's message naming
/// the band), and the command exits 3 (diverged) after writing it.
#[test]
fn flowtable_reports_a_diverged_run_and_goes_on() {
    let out_dir =
        std::env::temp_dir().join(format!("rheosph-cli-flowtable-div-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out_dir);
    let (code, out, err) = cmd(&[
        "flowtable".as_ref(),
        "--quiet".as_ref(),
        "--threads".as_ref(),
        "1".as_ref(),
        "--jobs".as_ref(),
        "1".as_ref(),
        "--dx".as_ref(),
        "0.01".as_ref(),
        "--end-time".as_ref(),
        "0.05".as_ref(),
        "--only".as_ref(),
        "series1_vgm".as_ref(),
        "--only".as_ref(),
        "series2_bingham".as_ref(),
        "--set".as_ref(),
        "health.density_ratio_max=1.00001".as_ref(),
        "--out".as_ref(),
        out_dir.as_os_str(),
    ]);
    assert_eq!(code, 3, "{out}\n{err}");
    assert!(err.contains("2 of 2 runs diverged"), "{err}");
    let md = std::fs::read_to_string(out_dir.join("report.md")).expect("report");
    assert_eq!(md.matches("diverged after its output").count(), 2, "{md}");
    assert!(!md.contains("NaN"), "{md}");
    assert!(md.contains("1.00001"), "{md}");
    let _ = std::fs::remove_dir_all(&out_dir);
}

/// The number after `"key":` in a JSON text.
fn json_number(json: &str, key: &str) -> f64 {
    let at = json
        .find(&format!("\"{key}\""))
        .unwrap_or_else(|| panic!("no {key} in {json}"));
    let rest = json[at + key.len() + 2..]
        .trim_start()
        .trim_start_matches(':')
        .trim_start();
    let end = rest
        .find(|c: char| !(c.is_ascii_digit() || "+-.eE".contains(c)))
        .unwrap_or(rest.len());
    rest[..end]
        .parse()
        .unwrap_or_else(|e| panic!("{key}: {e} in {json}"))
}
