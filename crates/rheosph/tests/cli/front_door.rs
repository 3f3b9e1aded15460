//! Issue 30 items 1-3, each reproduction of the issue as a test: no command writes into a
//! non-empty folder without --overwrite (a study continues in one with --resume), every name
//! and number a user types is checked (implausible values warned about, a run of over 1e9
//! steps refused without --force), and a problem that makes later checks meaningless is the
//! only message.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rheosph"))
}

fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn case(rel: &str) -> PathBuf {
    root().join("cases").join(rel)
}

/// A fresh scratch folder (removed first).
fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rheosph-front-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch");
    d
}

/// Runs the program in `cwd` (the scratch folder, so that default output folders land there).
fn run_in(cwd: &Path, args: &[&dyn AsRef<std::ffi::OsStr>]) -> Output {
    let mut c = bin();
    c.current_dir(cwd);
    for a in args {
        c.arg(a);
    }
    c.output().expect("run rheosph")
}

fn code(o: &Output) -> i32 {
    o.status.code().unwrap_or(-1)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A folder holding a user's notes.
fn notes(dir: &Path) -> PathBuf {
    let n = dir.join("notes");
    std::fs::create_dir_all(&n).expect("notes");
    std::fs::write(n.join("report.md"), "mine\n").expect("notes");
    n
}

const REFUSED: &str = "the output folder exists and is not empty; give --overwrite";

// ---------------------------------------------------------------------------------------
// Data loss
// ---------------------------------------------------------------------------------------

/// The reproduction: `flowtable --out notes` into a folder holding a report.md of
/// the user's is refused (exit 2) with `run`'s message, and the notes are untouched; so is
/// `lflow`. With --overwrite the study runs and replaces its report.
#[test]
fn studies_refuse_a_non_empty_folder() {
    let dir = scratch("notes");
    let n = notes(&dir);
    let o = run_in(
        &dir,
        &[
            &"flowtable",
            &"--out",
            &n,
            &"--only",
            &"series1_vgm",
            &"--dx",
            &"0.0075",
            &"--end-time",
            &"0.1",
        ],
    );
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains(REFUSED), "{}", stderr(&o));
    assert!(stderr(&o).contains("--resume"), "{}", stderr(&o));
    let o = run_in(
        &dir,
        &[
            &"lflow",
            &"--out",
            &n,
            &"--only",
            &"series1_vgm",
            &"--dx",
            &"0.02",
        ],
    );
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains(REFUSED), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(n.join("report.md")).expect("notes"),
        "mine\n"
    );
    let o = run_in(
        &dir,
        &[
            &"flowtable",
            &"--quiet",
            &"--threads",
            &"1",
            &"--out",
            &n,
            &"--only",
            &"series1_vgm",
            &"--dx",
            &"0.01",
            &"--end-time",
            &"0.02",
            &"--overwrite",
        ],
    );
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let md = std::fs::read_to_string(n.join("report.md")).expect("report");
    assert!(md.starts_with("# Flow-table test"), "{md}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `bench` and `validate` run again into their default folders (or any non-empty one) are
/// refused the same way, before anything runs.
#[test]
fn bench_and_validate_refuse_a_non_empty_folder() {
    let dir = scratch("defaults");
    for (cmd, folder) in [("bench", "bench-out"), ("validate", "validate-out")] {
        std::fs::create_dir_all(dir.join(folder)).expect("folder");
        std::fs::write(dir.join(folder).join("mine.txt"), "mine").expect("file");
        let o = run_in(&dir, &[&cmd, &"--quick"]);
        assert_eq!(code(&o), 2, "{cmd}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains(folder) && e.contains(REFUSED), "{cmd}: {e}");
        assert_eq!(e.trim().lines().count(), 1, "{cmd}: {e}");
    }
    let o = run_in(&dir, &[&"bench", &"--implicit", &"--out", &"bench-out"]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `lflow --resume` keeps the runs that finished, resumes an interrupted one from its latest
/// checkpoint to the very same result (its time series byte for byte), and refuses a folder
/// of other options.
#[test]
fn a_study_resumes_in_its_folder() {
    let dir = scratch("resume");
    let out = dir.join("study");
    let args = |extra: &[&str]| -> Vec<String> {
        let mut a: Vec<String> = [
            "lflow",
            "--quiet",
            "--threads",
            "1",
            "--jobs",
            "1",
            "--only",
            "series2_vgm",
            "--only",
            "series1_bingham",
            "--dx",
            "0.02",
            "--end-time",
            "0.3",
            "--checkpoint-every",
            "0.1",
            "--out",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        a.push(out.display().to_string());
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let go = |a: Vec<String>| {
        let mut c = bin();
        c.current_dir(&dir).args(a);
        c.output().expect("run")
    };
    let o = go(args(&[]));
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let run = out.join("runs/series2_vgm");
    let full = std::fs::read(run.join("timeseries.csv")).expect("timeseries");
    let summary = std::fs::read_to_string(run.join("summary.json")).expect("summary");
    // Again without --resume: refused.
    let o = go(args(&[]));
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains(REFUSED), "{}", stderr(&o));
    // Both finished: kept.
    let o = go(args(&["--resume"]));
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_eq!(
        stderr(&o).matches("(kept from the earlier run)").count(),
        2,
        "{}",
        stderr(&o)
    );
    // series2_vgm as if interrupted after its checkpoint at 0.2 s: no summary, the latest
    // checkpoint the one before the end.
    std::fs::remove_file(run.join("summary.json")).expect("rm");
    std::fs::rename(
        run.join("checkpoint/previous.bin"),
        run.join("checkpoint/latest.bin"),
    )
    .expect("mv");
    let o = go(args(&["--resume"]));
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("series2_vgm done") && e.contains("(resumed at 0.2 s)"),
        "{e}"
    );
    assert!(
        e.contains("series1_bingham done") && e.contains("(kept"),
        "{e}"
    );
    assert_eq!(
        std::fs::read(run.join("timeseries.csv")).expect("timeseries"),
        full
    );
    let again = std::fs::read_to_string(run.join("summary.json")).expect("summary");
    let steps = |s: &str| {
        s.lines()
            .find(|l| l.contains("\"steps\""))
            .map(str::to_string)
    };
    assert_eq!(steps(&again), steps(&summary));
    assert!(out.join("report.md").exists());
    // Other options than the first session's: refused, naming the run.
    let mut a = args(&["--resume"]);
    let k = a.iter().position(|x| x == "0.02").expect("dx");
    a[k] = "0.025".into();
    let o = go(a);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(
        stderr(&o).contains("with another case") && stderr(&o).contains("series2_vgm"),
        "{}",
        stderr(&o)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------
// Mistakes that pass
// ---------------------------------------------------------------------------------------

/// `lflow --only series1_vgn` (a typo) is refused with the nearest case named, as is every
/// unknown name beside known ones (`flowtable --only series1_vgm --only typo`); nothing is
/// written.
#[test]
fn unknown_case_names_are_refused_with_the_nearest() {
    let dir = scratch("only");
    let o = run_in(&dir, &[&"lflow", &"--only", &"series1_vgn"]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--only series1_vgn: no such case; did you mean series1_vgm?"),
        "{}",
        stderr(&o)
    );
    let o = run_in(
        &dir,
        &[&"flowtable", &"--only", &"series1_vgm", &"--only", &"typo"],
    );
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("--only typo: no such case"), "{e}");
    assert_eq!(e.trim().lines().count(), 1, "{e}");
    assert!(!dir.join("report").exists() && !dir.join("flowtable-report").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Numeric flags are checked against their ranges, negative values included (`--dx -0.01`
/// gives the range, not "unexpected argument '-0'"); `--jobs 0` and `--threads 0` are refused.
#[test]
fn numeric_flags_are_checked_with_their_ranges() {
    let dir = scratch("ranges");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["lflow", "--dx", "-0.01"],
            "must be a finite number > 0 m",
        ),
        (vec!["lflow", "--dx", "0"], "must be a finite number > 0 m"),
        (
            vec!["flowtable", "--dx", "0"],
            "must be a finite number > 0 m",
        ),
        (
            vec!["lflow", "--end-time", "-1"],
            "must be a finite number > 0 s",
        ),
        (
            vec!["flowtable", "--jobs", "0"],
            "must be a whole number >= 1",
        ),
        (vec!["lflow", "--jobs", "-2"], "must be a whole number >= 1"),
        (
            vec!["lflow", "--threads", "0"],
            "must be a whole number >= 1",
        ),
        (
            vec!["lflow", "--checkpoint-every", "-1"],
            "must be a finite number > 0 s",
        ),
        (
            vec!["bench", "--implicit", "--max-time", "-1"],
            "must be a finite number > 0 s",
        ),
    ];
    for (args, says) in cases {
        let a: Vec<&dyn AsRef<std::ffi::OsStr>> = args
            .iter()
            .map(|s| s as &dyn AsRef<std::ffi::OsStr>)
            .collect();
        let o = run_in(&dir, &a);
        let e = stderr(&o);
        assert_eq!(code(&o), 2, "{args:?}: {e}");
        assert!(
            e.contains(says) && !e.contains("unexpected argument"),
            "{args:?}: {e}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The implausible values, each warned about by `check` (exit 0) with its key:
/// 2.9e12 steps, gravity up, a density of 1e12 kg/m3, a gate at 1e6 m/s.
#[test]
fn implausible_values_are_warned_about() {
    let lflow = case("lflow/series1_vgm.toml");
    for (set, says) in [
        ("end_time_s=1e9", "about 2.9e12 steps estimated"),
        ("gravity_m_s2=[0.0, 9.81]", "does not point down"),
        (
            "material.density_kg_m3=1e12",
            "material.density_kg_m3 = 1e12: outside 500-5000",
        ),
        (
            "lflow.gate_speed_m_s=1e6",
            "lflow.gate_speed_m_s = 1e6: above 10 m/s",
        ),
    ] {
        let o = bin()
            .arg("check")
            .arg(&lflow)
            .args(["--set", set])
            .output()
            .expect("run");
        let e = stderr(&o);
        assert_eq!(code(&o), 0, "{set}: {e}");
        assert!(
            e.lines()
                .any(|l| l.starts_with("warning: ") && l.contains(says)),
            "{set}: {e}"
        );
    }
    // The shipped case itself: no warning.
    let o = bin().arg("check").arg(&lflow).output().expect("run");
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
}

/// `run` warns as `check` does, and refuses an estimate over 1e9 steps without --force
/// (exit 2, nothing written), with the estimate said once.
#[test]
fn run_warns_and_needs_force_past_1e9_steps() {
    let dir = scratch("force");
    let lflow = case("lflow/series1_vgm.toml");
    let o = run_in(
        &dir,
        &[
            &"run",
            &lflow,
            &"--out",
            &"long",
            &"--set",
            &"end_time_s=1e9",
        ],
    );
    let e = stderr(&o);
    assert_eq!(code(&o), 2, "{e}");
    assert!(e.contains("give --force") && e.contains("2.9e12"), "{e}");
    assert_eq!(e.matches("2.9e12").count(), 1, "{e}");
    assert!(!dir.join("long").exists());
    let o = run_in(
        &dir,
        &[
            &"run",
            &lflow,
            &"--quiet",
            &"--threads",
            &"1",
            &"--out",
            &"up",
            &"--end-time",
            &"0.01",
            &"--set",
            &"dx_m=0.02",
            &"--set",
            &"gravity_m_s2=[0.0, 9.81]",
        ],
    );
    let e = stderr(&o);
    assert_eq!(code(&o), 0, "{e}");
    assert!(
        e.contains("warning: ") && e.contains("does not point down"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------
// Misleading follow-on messages
// ---------------------------------------------------------------------------------------

/// The three reproductions give exactly the real problem: dx_m = 1e-6 the particle
/// count (no domain cells, no "0.000e0 wall particles"), kappa = -5 its range (no "no slip
/// parameters"), `flowtable --dx 0` the range of --dx (no sound speed, no gravity head).
#[test]
fn one_message_per_cause() {
    let lflow = case("lflow/series1_vgm.toml");
    let check = |set: &str| {
        bin()
            .arg("check")
            .arg(&lflow)
            .args(["--set", set])
            .output()
            .expect("run")
    };
    let o = check("dx_m=1e-6");
    let e = stderr(&o);
    assert_eq!(code(&o), 2, "{e}");
    assert_eq!(e.trim().lines().count(), 1, "{e}");
    assert!(
        e.contains("key `dx_m` = 0.000001: gives about 2.500e10 fluid particles"),
        "{e}"
    );
    assert!(
        !e.contains("wall particles") && !e.contains("[1.2500052"),
        "{e}"
    );
    let o = check("material.kappa=-5");
    let e = stderr(&o);
    assert_eq!(code(&o), 2, "{e}");
    assert_eq!(e.trim().lines().count(), 1, "{e}");
    assert!(e.contains("key `material.kappa` = -5: must be >= 0"), "{e}");
    let dir = scratch("dx0");
    let o = run_in(&dir, &[&"flowtable", &"--dx", &"0"]);
    let e = stderr(&o);
    assert_eq!(code(&o), 2, "{e}");
    assert!(
        e.contains("'--dx <DX>': must be a finite number > 0 m"),
        "{e}"
    );
    assert!(
        !e.contains("sound_speed") && !e.contains("gravity head"),
        "{e}"
    );
    // The same zero through a case file: the range of dx_m alone.
    let o = bin()
        .arg("check")
        .arg(case("flow_table/series1_vgm.toml"))
        .args(["--set", "dx_m=0"])
        .output()
        .expect("run");
    let e = stderr(&o);
    assert_eq!(code(&o), 2, "{e}");
    assert_eq!(e.trim().lines().count(), 1, "{e}");
    assert!(e.contains("key `dx_m` = 0: must be > 0 m"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `flowtable --resume` of a run interrupted after its checkpoint at 0.2 s draws the same
/// report: its table and its figures byte for byte (the final deposit from the particles kept
/// in `report_snapshots.bin`, the spread from the checkpoint's rows).
#[test]
fn a_resumed_flowtable_draws_the_same_report() {
    let dir = scratch("ft-resume");
    let out = dir.join("ft");
    let go = |resume: bool| {
        let mut c = bin();
        c.current_dir(&dir).args([
            "flowtable",
            "--quiet",
            "--threads",
            "1",
            "--only",
            "series1_vgm",
            "--dx",
            "0.01",
            "--end-time",
            "0.3",
            "--checkpoint-every",
            "0.1",
            "--out",
        ]);
        c.arg(&out);
        if resume {
            c.arg("--resume");
        }
        c.output().expect("run")
    };
    let o = go(false);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let read = |f: &str| std::fs::read(out.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
    let (top, spread) = (read("top_series1_vgm.png"), read("spread.png"));
    let table = |md: Vec<u8>| -> Vec<String> {
        String::from_utf8_lossy(&md)
            .lines()
            .filter(|l| l.starts_with("| No."))
            .map(str::to_string)
            .collect()
    };
    let rows = table(read("report.md"));
    assert_eq!(rows.len(), 1, "{rows:?}");
    let run = out.join("runs/series1_vgm");
    std::fs::remove_file(run.join("summary.json")).expect("rm");
    std::fs::rename(
        run.join("checkpoint/previous.bin"),
        run.join("checkpoint/latest.bin"),
    )
    .expect("mv");
    let o = go(true);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(stderr(&o).contains("(resumed at 0.2 s)"), "{}", stderr(&o));
    assert_eq!(table(read("report.md")), rows);
    assert!(read("top_series1_vgm.png") == top && read("spread.png") == spread);
    let _ = std::fs::remove_dir_all(&dir);
}

/// SIGTERM in the middle of a study: the running run writes its checkpoint, the queued one
/// does not start, the command exits 130 saying to --resume; resumed, both runs end in
/// exactly the time series of an uninterrupted study.
#[test]
fn an_interrupted_study_resumes_to_the_same_runs() {
    use std::process::Stdio;
    use std::time::{Duration, Instant};
    let dir = scratch("study-signal");
    let cmd = |out: &str, resume: bool| {
        let mut c = bin();
        c.current_dir(&dir).args([
            "lflow",
            "--quiet",
            "--threads",
            "1",
            "--jobs",
            "1",
            "--only",
            "series2_vgm",
            "--only",
            "series3_vgm",
            "--dx",
            "0.02",
            "--end-time",
            "2",
            "--checkpoint-every",
            "0.25",
            "--out",
            out,
        ]);
        if resume {
            c.arg("--resume");
        }
        c
    };
    let child = cmd("cut", false)
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let first = dir.join("cut/runs/series2_vgm/timeseries.csv");
    let t0 = Instant::now();
    while std::fs::read_to_string(&first).map_or(0, |t| t.lines().count()) < 3 {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the study did not start"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let st = Command::new("kill")
        .arg("-TERM")
        .arg(child.id().to_string())
        .status()
        .expect("kill");
    assert!(st.success());
    let o = child.wait_with_output().expect("wait");
    let e = stderr(&o);
    assert_eq!(code(&o), 130, "{e}");
    assert!(e.contains("interrupted") && e.contains("--resume"), "{e}");
    let o = cmd("cut", true).output().expect("resume");
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let o = cmd("whole", false).output().expect("reference");
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    for n in ["series2_vgm", "series3_vgm"] {
        let ts = |d: &str| {
            std::fs::read(dir.join(d).join("runs").join(n).join("timeseries.csv"))
                .unwrap_or_else(|e| panic!("{d}/{n}: {e}"))
        };
        assert!(ts("cut") == ts("whole"), "{n}: the resumed series differs");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
