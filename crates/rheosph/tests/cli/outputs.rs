//! What a run leaves and what the program says about it: `summary.json`'s `moved`,
//! `stop_reason` (a code, never null) and `stop_message`; `timeseries.png` beside every run and
//! `rheosph plot DIR`; the wall-time estimate of `rheosph check`.

use std::ffi::OsStr;
use std::path::PathBuf;
use std::process::Command;

fn cmd(args: &[&OsStr]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_rheosph"))
        .args(args)
        .output()
        .expect("run");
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

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rheosph-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Runs a shipped case coarse and short (one thread, quiet) into a fresh folder; returns the
/// folder and its summary.
fn run(case: &str, tag: &str, sets: &[&str], end_s: &str) -> (PathBuf, serde_json::Value) {
    let dir = tmp(tag);
    let case = shipped(case);
    let mut args: Vec<&OsStr> = vec![
        "run".as_ref(),
        case.as_os_str(),
        "--out".as_ref(),
        dir.as_os_str(),
        "--quiet".as_ref(),
        "--threads".as_ref(),
        "1".as_ref(),
        "--end-time".as_ref(),
        end_s.as_ref(),
    ];
    for s in sets {
        args.push("--set".as_ref());
        args.push(s.as_ref());
    }
    let (code, out, err) = cmd(&args);
    assert_eq!(code, 0, "{out}\n{err}");
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json");
    (dir, serde_json::from_str(&text).expect("json"))
}

/// A tank at rest does not move, a dam break does (its front travels 68 mm, 7 spacings, in
/// 0.1 s at dx 10 mm); both ran to their end time: `stop_reason` "end_time" with the sentence
/// in `stop_message`; `flowed` is kept beside `moved`.
#[test]
fn summary_says_moved_and_why_the_run_ended() {
    let (a, s) = run("hydrostatic_2d.toml", "moved-tank", &["dx_m=0.02"], "0.05");
    assert_eq!(s["moved"], false, "{s}");
    assert_eq!(s["flowed"], false, "{s}");
    assert_eq!(s["stop_reason"], "end_time", "{s}");
    assert_eq!(s["stop_message"], "end time 0.05 s reached", "{s}");
    let (b, s) = run("dam_break_2d.toml", "moved-dam", &["dx_m=0.01"], "0.1");
    assert_eq!(s["moved"], true, "{s}");
    assert!(s["final_flow_distance_m"]
        .as_f64()
        .is_some_and(|d| d > 0.02));
    assert_eq!(s["stop_reason"], "end_time", "{s}");
    for d in [a, b] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// An L-flow whose stop rule ends it: a 0.2 m channel (series 3 VGM, dx 10 mm) is crossed
/// before 3 s, `stop_reason` "end_wall" with its sentence.
#[test]
fn an_lflow_that_reaches_the_end_wall_says_end_wall() {
    let (d, s) = run(
        "lflow/series3_vgm.toml",
        "end-wall",
        &["dx_m=0.01", "lflow.channel_length_m=0.2"],
        "3",
    );
    assert_eq!(s["stop_reason"], "end_wall", "{s}");
    assert!(
        s["stop_message"]
            .as_str()
            .is_some_and(|m| m.starts_with("the front reached the end wall of the channel at")),
        "{s}"
    );
    assert_eq!((&s["moved"], &s["flowed"]), (&true.into(), &true.into()));
    let _ = std::fs::remove_dir_all(d);
}

/// `run` draws `timeseries.png` into its folder (and lists it with the outputs); `plot DIR` redraws it from
/// `timeseries.csv` alone; a folder without `timeseries.csv` is refused by name, exit 2.
#[test]
fn run_draws_timeseries_png_and_plot_redraws_it() {
    let dir = tmp("plot");
    let case = shipped("hydrostatic_2d.toml");
    let (code, out, err) = cmd(&[
        "run".as_ref(),
        case.as_os_str(),
        "--out".as_ref(),
        dir.as_os_str(),
        "--threads".as_ref(),
        "1".as_ref(),
        "--set".as_ref(),
        "dx_m=0.02".as_ref(),
        "--end-time".as_ref(),
        "0.02".as_ref(),
    ]);
    assert_eq!(code, 0, "{err}");
    let png = dir.join("timeseries.png");
    assert!(
        out.lines()
            .any(|l| l.starts_with("outputs: ") && l.contains("timeseries.csv, timeseries.png")),
        "{out}"
    );
    assert!(std::fs::read(&png).expect("png").starts_with(b"\x89PNG"));
    std::fs::remove_file(&png).expect("remove");
    let (code, out, err) = cmd(&["plot".as_ref(), dir.as_os_str()]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(out.trim(), png.display().to_string());
    assert!(std::fs::read(&png).expect("png").starts_with(b"\x89PNG"));
    let empty = tmp("plot-empty");
    std::fs::create_dir_all(&empty).expect("dir");
    let (code, _, err) = cmd(&["plot".as_ref(), empty.as_os_str()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("has no timeseries.csv"), "{err}");
    assert!(!empty.join("timeseries.png").exists());
    for d in [dir, empty] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// `check` times a few steps on the threads asked for and prints the estimated wall time:
/// "estimated wall time: about N s (from K timed steps on 1 thread)", in its one line too.
#[test]
fn check_estimates_the_wall_time_from_timed_steps() {
    let case = shipped("lflow/series1_vgm.toml");
    let (code, out, err) = cmd(&[
        "check".as_ref(),
        case.as_os_str(),
        "--threads".as_ref(),
        "1".as_ref(),
        "--set".as_ref(),
        "dx_m=0.02".as_ref(),
    ]);
    assert_eq!(code, 0, "{err}");
    let line = out
        .lines()
        .find(|l| l.starts_with("estimated wall time: about "))
        .unwrap_or_else(|| panic!("no wall time in\n{out}"));
    assert!(line.ends_with("(from 5 timed steps on 1 thread)"), "{line}");
    let n: f64 = line
        .trim_start_matches("estimated wall time: about ")
        .split(' ')
        .next()
        .and_then(|x| x.parse().ok())
        .unwrap_or_else(|| panic!("{line}"));
    assert!(n > 0.0, "{line}");
    let (code, out, err) = cmd(&[
        "--quiet".as_ref(),
        "check".as_ref(),
        case.as_os_str(),
        "--threads".as_ref(),
        "2".as_ref(),
        "--set".as_ref(),
        "dx_m=0.02".as_ref(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(out.lines().count(), 1, "{out}");
    assert!(
        out.contains("estimated wall time about ") && out.contains("on 2 threads)"),
        "{out}"
    );
}
