//! Robustness (issue 6): every bad input gives exit status 2 and names its key; a run made to
//! blow up stops with exit status 3 and a readable last good snapshot; checkpoints resume bit
//! for bit; SIGTERM writes a checkpoint and exits 130; 1 and 2 threads give identical
//! results; the volume sum m/rho is kept within 1-2 % and the momentum of a free blob to
//! round-off; existing output folders are refused without --overwrite.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rheosph"))
}

fn shipped(name: &str) -> String {
    std::fs::read_to_string(
        Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
            .join("cases")
            .join(name),
    )
    .expect("case")
}

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rheosph-robust-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch");
    d
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write");
    p
}

fn code(o: &Output) -> i32 {
    o.status.code().unwrap_or(-1)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn run(args: &[&dyn AsRef<std::ffi::OsStr>]) -> Output {
    let mut c = bin();
    for a in args {
        c.arg(a);
    }
    c.output().expect("spawn")
}

fn check_text(dir: &Path, tag: &str, text: &str) -> (i32, String) {
    let p = write(dir, &format!("{tag}.toml"), text);
    let o = run(&[&"check", &p]);
    (code(&o), stderr(&o))
}

/// The hydrostatic tank at dx = 2 cm with binary output times (exact sums of the interval).
fn small_tank() -> String {
    shipped("hydrostatic_2d.toml")
        .replace("dx_m = 0.005", "dx_m = 0.02")
        .replace("end_time_s = 2.0", "end_time_s = 0.0625")
        .replace("output_interval_s = 0.05", "output_interval_s = 0.0078125")
        .replace("times_s = [0.5, 1.0, 2.0]", "times_s = [0.03, 0.06]")
}

/// The Martin & Moyce dam break at a/16, to 2^-4 s with outputs every 2^-7 s.
fn small_dam_break() -> String {
    shipped("dam_break_2d.toml")
        .replace("dx_m = 0.00142875", "dx_m = 0.003571875")
        .replace("end_time_s = 0.19", "end_time_s = 0.0625")
        .replace(
            "output_interval_s = 0.0025",
            "output_interval_s = 0.0078125",
        )
}

/// Every file under `dir` (relative path -> bytes), except `summary.json` (wall time) and
/// `checkpoint/` (its Recorder state names no wall time, but it is compared separately).
fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    fn walk(base: &Path, d: &Path, out: &mut Vec<(String, Vec<u8>)>) {
        let mut entries: Vec<_> = std::fs::read_dir(d)
            .expect("read_dir")
            .map(|e| e.expect("entry").path())
            .collect();
        entries.sort();
        for p in entries {
            let rel = p.strip_prefix(base).expect("prefix").display().to_string();
            if rel == "summary.json" || rel.starts_with("checkpoint") {
                continue;
            }
            if p.is_dir() {
                walk(base, &p, out);
            } else {
                out.push((rel, std::fs::read(&p).expect("read")));
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out
}

fn assert_same_outputs(a: &Path, b: &Path) {
    let (oa, ob) = (outputs(a), outputs(b));
    let names = |o: &[(String, Vec<u8>)]| o.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&oa), names(&ob), "different files");
    for ((n, x), (_, y)) in oa.iter().zip(&ob) {
        assert!(
            x == y,
            "{n} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

// ---------------------------------------------------------------------------------------
// Bad input
// ---------------------------------------------------------------------------------------

/// Each bad value gives exit status 2 and a message naming its key (and the value or the
/// rule where one applies).
#[test]
fn bad_values_are_named_with_exit_2() {
    let dir = scratch("bad");
    let tank = shipped("hydrostatic_2d.toml");
    let cases: Vec<(&str, String, &[&str])> = vec![
        (
            "dx0",
            tank.replace("dx_m = 0.005", "dx_m = 0.0"),
            &["dx_m", "> 0"],
        ),
        (
            "density",
            tank.replace("density_kg_m3 = 1000.0", "density_kg_m3 = -1000.0"),
            &["material.density_kg_m3", "-1000"],
        ),
        (
            "viscosity",
            tank.replace("mu_pa_s = 1.0e-3", "mu_pa_s = -1.0e-3"),
            &["material.mu_pa_s", "-0.001"],
        ),
        (
            "h_small",
            tank.replace("h_over_dx = 1.3", "h_over_dx = 0.5"),
            &["h_over_dx", "[1.0, 2.5]"],
        ),
        (
            "h_large",
            tank.replace("h_over_dx = 1.3", "h_over_dx = 4.0"),
            &["h_over_dx", "[1.0, 2.5]"],
        ),
        (
            "end0",
            tank.replace("end_time_s = 2.0", "end_time_s = 0.0"),
            &["end_time_s", "> 0"],
        ),
        (
            "end_negative",
            tank.replace("end_time_s = 2.0", "end_time_s = -2.0"),
            &["end_time_s", "-2"],
        ),
        (
            "artificial_pressure_range",
            tank.replace("artificial_pressure = 0.05", "artificial_pressure = 0.9"),
            &["sph.artificial_pressure", "0.9", "[0, 0.5]"],
        ),
        (
            "artificial_pressure_implicit",
            tank.replace(
                "artificial_pressure = 0.05",
                "artificial_pressure = 0.05\nscheme = \"implicit\"\n[sph.implicit]\npressure = \"implicit\"",
            ),
            &["sph.artificial_pressure", "implicit"],
        ),
        (
            "outside_walls",
            tank.replace("max_m = [0.2, 0.2]", "max_m = [0.35, 0.2]"),
            &["fluid[0]", "outside the walls"],
        ),
        (
            "outside_domain",
            tank.replace(
                "[material]",
                "[domain]\nmin_m = [-0.1, -0.1]\nmax_m = [0.15, 0.5]\n\n[material]",
            ),
            &["fluid[0]", "outside the domain"],
        ),
        (
            "overlap",
            format!(
                "{tank}\n[[walls]]\nname = \"pier\"\nkind = \"block\"\nmin_m = [0.08, 0.0]\n\
                 max_m = [0.12, 0.1]\n"
            ),
            &["fluid", "overlaps walls[1]"],
        ),
        (
            "empty",
            tank.replace("[[fluid]]\nmin_m = [0.0, 0.0]\nmax_m = [0.2, 0.2]\n", ""),
            &["fluid", "empty"],
        ),
        (
            "health",
            format!("{tank}\n[health]\ndensity_ratio_min = 1.2\n"),
            &["health.density_ratio_min", "(0, 1)"],
        ),
        (
            "probe_points",
            tank.replace("points = 41", "points = 100000000000"),
            &["probes[0].points", "100000000000"],
        ),
    ];
    let mut failures = Vec::new();
    for (tag, text, needles) in &cases {
        let (c, err) = check_text(&dir, tag, text);
        if c != 2 || !needles.iter().all(|n| err.contains(n)) || !err.contains(".toml") {
            failures.push(format!(
                "{tag}: exit {c}, expected 2 and {needles:?} in:\n{err}"
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

/// A case far too large for the memory is refused before anything is allocated, naming
/// `dx_m`, the particle count and the memory needed and available.
#[test]
fn too_many_particles_for_the_memory() {
    let dir = scratch("memory");
    // A 1 m^3 blob at dx = 1 mm: 1e9 particles (under the 2^32 id limit), about 1 TB.
    let text = r#"
dimension = 3
dx_m = 0.001
gravity_m_s2 = [0.0, 0.0, 0.0]
end_time_s = 0.1
output_interval_s = 0.01
[material]
model = "newtonian"
mu_pa_s = 0.001
density_kg_m3 = 1000.0
[sph]
sound_speed_m_s = 10.0
[[fluid]]
min_m = [0.0, 0.0, 0.0]
max_m = [1.0, 1.0, 1.0]
"#;
    let t0 = Instant::now();
    let (c, err) = check_text(&dir, "big", text);
    assert_eq!(c, 2, "{err}");
    assert!(
        err.contains("dx_m") && err.contains("GiB") && err.contains("MemAvailable"),
        "{err}"
    );
    assert!(
        t0.elapsed() < Duration::from_secs(10),
        "took {:?}",
        t0.elapsed()
    );
}

/// Schema errors (wrong type, unknown keys) in one file are reported together, one line
/// each with its line number.
#[test]
fn several_schema_errors_at_once() {
    let dir = scratch("schema");
    let text = shipped("hydrostatic_2d.toml")
        .replace("dx_m = 0.005", "dx_m = \"fine\"\nspeling = 1")
        .replace("alpha = 0.1", "alpha = 0.1\ncfl_typo = 0.2");
    let (c, err) = check_text(&dir, "schema", &text);
    assert_eq!(c, 2, "{err}");
    for k in ["dx_m", "speling", "cfl_typo"] {
        assert!(err.contains(k), "{k} missing in\n{err}");
    }
    assert_eq!(err.trim().lines().count(), 3, "{err}");
    assert!(err.lines().all(|l| l.contains("line ")), "{err}");
}

/// Bad run options are usage errors (exit 2) naming the option.
#[test]
fn bad_run_options_exit_2() {
    let dir = scratch("options");
    let case = write(&dir, "c.toml", &small_tank());
    let o = run(&[&"run", &case, &"--out", &dir.join("a"), &"--end-time=-1"]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("--end-time"), "{}", stderr(&o));
    let o = run(&[
        &"run",
        &case,
        &"--out",
        &dir.join("b"),
        &"--checkpoint-every",
        &"0",
    ]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("--checkpoint-every"), "{}", stderr(&o));
    let o = run(&[&"run", &"--resume", &dir.join("nothing-here")]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("no checkpoint"), "{}", stderr(&o));
}

// ---------------------------------------------------------------------------------------
// Diverging runs
// ---------------------------------------------------------------------------------------

/// Parses the header of a VTU snapshot: (NumberOfPoints, file length).
fn vtu_points(path: &Path) -> (usize, usize) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let head = String::from_utf8_lossy(&bytes[..bytes.len().min(4096)]).into_owned();
    assert!(
        head.contains("<VTKFile") && head.contains("UnstructuredGrid"),
        "{head}"
    );
    assert!(head.contains("AppendedData"), "{head}");
    let n = head
        .split("NumberOfPoints=\"")
        .nth(1)
        .and_then(|r| r.split('"').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no NumberOfPoints in {head}"));
    (n, bytes.len())
}

/// A tank with a sound speed of 5 cm/s cannot hold its weight: the density band trips. The
/// run exits 3, says what tripped, which particle, where and when, and leaves a readable
/// last good snapshot.
#[test]
fn a_run_made_to_blow_up_exits_3_with_a_last_good_snapshot() {
    let dir = scratch("blowup");
    let text = small_tank().replace("alpha = 0.1", "alpha = 0.1\nsound_speed_m_s = 0.05");
    let case = write(&dir, "c.toml", &text);
    let out = dir.join("out");
    let o = run(&[&"run", &case, &"--out", &out, &"--quiet"]);
    let err = stderr(&o);
    assert_eq!(code(&o), 3, "{err}");
    for needle in [
        "diverged",
        "t = ",
        "step",
        "particle ",
        " at [",
        "density ratio",
    ] {
        assert!(err.contains(needle), "{needle:?} missing in {err}");
    }
    let snap = out.join("last_good/particles/particles_last_good.vtu");
    let (n, len) = vtu_points(&snap);
    assert_eq!(n, 100, "10 x 10 particles");
    assert!(len > n * 3 * 8, "{len} bytes for {n} points");
}

/// The density band comes from `[health]`: a band narrower than the initial hydrostatic
/// compression trips at once and the message shows the configured bound.
#[test]
fn the_density_band_is_configurable() {
    let dir = scratch("band");
    let text = format!("{}\n[health]\ndensity_ratio_max = 1.0001\n", small_tank());
    let case = write(&dir, "c.toml", &text);
    let o = run(&[&"run", &case, &"--out", &dir.join("out"), &"--quiet"]);
    let err = stderr(&o);
    assert_eq!(code(&o), 3, "{err}");
    assert!(err.contains("1.0001"), "{err}");
}

// ---------------------------------------------------------------------------------------
// Checkpoints and resume
// ---------------------------------------------------------------------------------------

/// A dam break run to T in one go and one run to T/2 with a checkpoint, then resumed to T
/// (on another thread count), give byte-identical outputs (time series, probe and every VTU
/// snapshot and PVD index) and identical final checkpoints (all particle arrays, the Verlet
/// references, clock and counters, compared exactly).
#[test]
fn resume_is_bit_for_bit() {
    let _ = check_resume("resume", &small_dam_break(), 0.01, 0.03125, 0.0625, 9);
}

/// The same for the implicit scheme on the coarse L-flow (series 1 VGM, Murata walls, the
/// rising gate, the implicit pressure by the trapezoidal rule and the two-level viscous
/// preconditioner, whose aggregates come from the Verlet reference kept in the checkpoint and
/// whose coarse factor is redone every step): the solver state a checkpoint does not hold
/// must not change the result.
#[test]
fn resume_is_bit_for_bit_implicit() {
    let text = shipped("lflow/series1_vgm.toml")
        .replace("dx_m = 0.0032", "dx_m = 0.01")
        .replace("end_time_s = 10.0", "end_time_s = 0.4");
    assert!(text.contains("end_time_s = 0.4") && text.contains("pressure_theta"));
    let _ = check_resume("resume-implicit", &text, 0.05, 0.2, 0.4, 9);
}

/// The same for a run that takes particles out (`cases/outflow_shelf_2d.toml`: water running
/// off both ends of a shelf 0.1 m long falls out of the domain from about 0.25 s on);
/// the checkpoint at 0.4 s holds fewer particles than the case makes, and the resumed run
/// ends as the run in one go.
#[test]
fn resume_is_bit_for_bit_after_particles_left_the_run() {
    let text = shipped("outflow_shelf_2d.toml");
    let (mid, end) = check_resume("resume-outflow", &text, 0.1, 0.4, 0.6, 7);
    assert!(
        mid < 50,
        "no particle had left at the checkpoint: {mid} of 50"
    );
    assert!(
        end < mid,
        "no particle left after the checkpoint: {end} of {mid}"
    );
}

/// Returns the fluid particles in the checkpoint the resume starts from and in the last one.
fn check_resume(
    tag: &str,
    text: &str,
    every: f64,
    half_t: f64,
    end_t: f64,
    rows: usize,
) -> (usize, usize) {
    let dir = scratch(tag);
    let case = write(&dir, "c.toml", text);
    let full = dir.join("full");
    let half = dir.join("half");
    let every = every.to_string();
    let half_s = half_t.to_string();
    let o = run(&[
        &"run",
        &case,
        &"--out",
        &full,
        &"--quiet",
        &"--checkpoint-every",
        &every,
        &"--threads",
        &"2",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let o = run(&[
        &"run",
        &case,
        &"--out",
        &half,
        &"--quiet",
        &"--checkpoint-every",
        &every,
        &"--end-time",
        &half_s,
        &"--threads",
        &"2",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let mid =
        rheosph_engine::io::checkpoint::read(&half.join("checkpoint/latest.bin")).expect("mid");
    assert!((mid.sim.time_s - half_t).abs() < 1e-9, "{}", mid.sim.time_s);
    let o = run(&[&"run", &"--resume", &half, &"--quiet", &"--threads", &"1"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_same_outputs(&full, &half);
    let a =
        rheosph_engine::io::checkpoint::read(&full.join("checkpoint/latest.bin")).expect("full");
    let b =
        rheosph_engine::io::checkpoint::read(&half.join("checkpoint/latest.bin")).expect("half");
    assert!((a.sim.time_s - end_t).abs() < 1e-9, "{}", a.sim.time_s);
    assert!(a.sim == b.sim, "final solver states differ");
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a.sim.x), bits(&b.sim.x));
    assert_eq!(bits(&a.sim.v), bits(&b.sim.v));
    assert_eq!(bits(&a.sim.rho), bits(&b.sim.rho));
    assert_eq!(a.sim.id, b.sim.id);
    // Debug strings: NaN fields (no moving particles) compare equal this way, bit for bit.
    assert_eq!(format!("{:?}", a.recorder), format!("{:?}", b.recorder));
    // No duplicate rows: times strictly increase.
    let ts = std::fs::read_to_string(half.join("timeseries.csv")).expect("ts");
    let times: Vec<f64> = ts
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap_or("").parse().expect("time"))
        .collect();
    assert!(times.windows(2).all(|w| w[1] > w[0]), "{times:?}");
    assert_eq!(times.len(), rows);
    (mid.sim.id.len(), a.sim.id.len())
}

/// A checkpoint is refused for another case, and a damaged latest checkpoint falls back to
/// the previous one (which still resumes to the same final state).
#[test]
fn resume_refuses_another_case_and_survives_a_damaged_checkpoint() {
    let dir = scratch("refuse");
    let text = small_tank();
    let case = write(&dir, "c.toml", &text);
    let out = dir.join("out");
    let full = dir.join("full");
    let o = run(&[&"run", &case, &"--out", &full, &"--quiet"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let o = run(&[
        &"run",
        &case,
        &"--out",
        &out,
        &"--quiet",
        &"--end-time",
        &"0.03125",
        &"--checkpoint-every",
        &"0.015625",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    // Another case (alpha changed) is refused; the same case with other comments is not.
    let other = write(
        &dir,
        "other.toml",
        &text.replace("alpha = 0.1", "alpha = 0.2"),
    );
    let o = run(&[&"run", &other, &"--resume", &out, &"--quiet"]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("differs"), "{}", stderr(&o));
    // Damage latest.bin: resume falls back to previous.bin (t = 1/64 s).
    let latest = out.join("checkpoint/latest.bin");
    let bytes = std::fs::read(&latest).expect("latest");
    std::fs::write(&latest, &bytes[..bytes.len() / 2]).expect("truncate");
    let same = write(&dir, "same.toml", &format!("# a comment\n{text}"));
    let o = run(&[&"run", &same, &"--resume", &out, &"--quiet"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_same_outputs(&full, &out);
}

/// SIGTERM mid-run: the run writes a checkpoint, says how to resume and exits 130; the
/// resumed run ends in exactly the state of an uninterrupted one.
#[test]
fn sigterm_writes_a_checkpoint_and_resume_completes() {
    let dir = scratch("signal");
    // About 2 s of CPU: long enough to be caught mid-run.
    let text = shipped("hydrostatic_2d.toml")
        .replace("dx_m = 0.005", "dx_m = 0.01")
        .replace("times_s = [0.5, 1.0, 2.0]", "times_s = [0.1]");
    let case = write(&dir, "c.toml", &text);
    let out = dir.join("out");
    let child = bin()
        .arg("run")
        .arg(&case)
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    // Wait until the run is in its time loop (two output rows written).
    let t0 = Instant::now();
    loop {
        let rows = std::fs::read_to_string(out.join("timeseries.csv"))
            .map(|t| t.lines().count())
            .unwrap_or(0);
        if rows >= 3 {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(60), "run did not start");
        std::thread::sleep(Duration::from_millis(10));
    }
    let st = Command::new("kill")
        .arg("-TERM")
        .arg(child.id().to_string())
        .status()
        .expect("kill");
    assert!(st.success());
    let o = child.wait_with_output().expect("wait");
    let err = stderr(&o);
    assert_eq!(code(&o), 130, "{err}");
    assert!(
        err.contains("interrupted") && err.contains("--resume"),
        "{err}"
    );
    let ck = rheosph_engine::io::checkpoint::read(&out.join("checkpoint/latest.bin"))
        .expect("checkpoint");
    assert!(
        ck.sim.time_s > 0.0 && ck.sim.time_s < 2.0,
        "{}",
        ck.sim.time_s
    );
    // Resume to 0.5 s (past the interruption point, which may be anywhere before 2 s) ...
    let end = format!("{}", (ck.sim.time_s + 0.1).max(0.3));
    let o = run(&[&"run", &"--resume", &out, &"--quiet", &"--end-time", &end]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    // ... and compare with an uninterrupted run to the same time.
    let reference = dir.join("reference");
    let o = run(&[
        &"run",
        &case,
        &"--out",
        &reference,
        &"--quiet",
        &"--end-time",
        &end,
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_same_outputs(&reference, &out);
}

// ---------------------------------------------------------------------------------------
// Determinism and conservation
// ---------------------------------------------------------------------------------------

/// The dam break gives byte-identical outputs with 1 and 2 threads and on a repeated run.
#[test]
fn one_and_two_threads_give_identical_results() {
    let dir = scratch("threads");
    let case = write(&dir, "c.toml", &small_dam_break());
    let mut outs = Vec::new();
    for (k, threads) in ["1", "2", "2"].iter().enumerate() {
        let out = dir.join(format!("out{k}"));
        let o = run(&[
            &"run",
            &case,
            &"--out",
            &out,
            &"--quiet",
            &"--threads",
            threads,
        ]);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        outs.push(out);
    }
    assert_same_outputs(&outs[0], &outs[1]);
    assert_same_outputs(&outs[1], &outs[2]);
    // The volume sum m/rho of the same case, run in-process, within 1 % of its start (measured
    // 0.75 %).
    let drift = volume_drift(&case, &dir.join("volume"));
    assert!(
        drift < 0.01,
        "volume sum m/rho drifts by {:.3} %",
        100.0 * drift
    );
}

/// The largest relative drift of the fluid's volume `sum m/rho` from its start over the output
/// times of the case file `case`, run in-process into `out`. The masses are fixed, so the total
/// mass cannot fail; the volume follows the density of the continuity equation and the Tait
/// EOS, which with the shipped `c0 = 10 u_max` (density variation `(u/c0)^2` and `g H / c0^2`,
/// each 1/200) stays within about 1 % of rho0: a wrong continuity term or EOS moves it by more.
fn volume_drift(case: &Path, out: &Path) -> f64 {
    use rheosph_engine::run::{Control, OnOutput, RunInput, RunOptions};
    let c = rheosph_engine::case::Case::load(case).unwrap_or_else(|e| panic!("{e}"));
    let mut volume: Vec<f64> = Vec::new();
    rheosph_engine::run::run(
        &RunInput::plain(&c, case),
        &RunOptions {
            out_dir: out.to_path_buf(),
            threads: Some(1),
            end_time_s: None,
            overwrite: true,
            checkpoint_every_s: None,
        },
        &mut OnOutput(|obs: &rheosph_engine::run::Observation<'_>| {
            volume.push(obs.snapshot().volume.iter().sum());
            Control::Continue
        }),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert!(volume.len() > 2, "{volume:?}");
    volume
        .iter()
        .map(|v| (v / volume[0] - 1.0).abs())
        .fold(0.0, f64::max)
}

fn column(ts: &str, name: &str) -> Vec<f64> {
    let header: Vec<&str> = ts.lines().next().unwrap_or("").split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == name)
        .unwrap_or_else(|| panic!("no {name} in {header:?}"));
    ts.lines()
        .skip(1)
        .map(|l| l.split(',').nth(col).unwrap_or("").parse().expect("number"))
        .collect()
}

/// Two blobs of fluid with different velocities collide with no walls and no gravity: the
/// pairwise forces are antisymmetric, so the total momentum keeps its initial value to
/// round-off (relative to the momentum scale M |v|max), while the blobs exchange momentum.
/// The volume `sum m/rho` stays within 2 % of its start; the energy columns add up.
#[test]
fn a_free_blob_conserves_momentum() {
    let dir = scratch("blob");
    let text = r#"
name = "free_blob"
dimension = 2
dx_m = 0.005
gravity_m_s2 = [0.0, 0.0]
end_time_s = 0.04
output_interval_s = 0.01
[material]
model = "newtonian"
mu_pa_s = 0.01
density_kg_m3 = 1000.0
[sph]
sound_speed_m_s = 10.0
[[fluid]]
min_m = [0.0, 0.0]
max_m = [0.05, 0.05]
velocity_m_s = [0.5, 0.1]
[[fluid]]
min_m = [0.05, 0.0]
max_m = [0.1, 0.05]
velocity_m_s = [-0.3, 0.2]
"#;
    let case = write(&dir, "blob.toml", text);
    let out = dir.join("out");
    let o = run(&[&"run", &case, &"--out", &out, &"--quiet"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let ts = std::fs::read_to_string(out.join("timeseries.csv")).expect("ts");
    let (px, py) = (
        column(&ts, "momentum_x_kg_m_s"),
        column(&ts, "momentum_y_kg_m_s"),
    );
    let mass = column(&ts, "mass_kg");
    let vmax = column(&ts, "max_speed_m_s");
    let scale = mass[0] * vmax[0];
    // Initial momentum: M/2 (0.5 - 0.3, 0.1 + 0.2).
    assert!((px[0] - mass[0] * 0.1).abs() < 1e-12 * scale, "{}", px[0]);
    assert!((py[0] - mass[0] * 0.15).abs() < 1e-12 * scale, "{}", py[0]);
    for k in 1..px.len() {
        let err = ((px[k] - px[0]).powi(2) + (py[k] - py[0]).powi(2)).sqrt() / scale;
        assert!(err < 1e-10, "row {k}: relative momentum change {err:e}");
    }
    // The volume sum m/rho within 2 % of its start (`volume_drift`): the blobs meet at 0.8 m/s
    // with c0 = 10 m/s, and the impact compresses the fluid behind its front by about
    // u_rel / (2 c0) = 4 %, over at most half of the fluid at a time (measured 0.90 %, at the
    // first output after the impact).
    let drift = volume_drift(&case, &dir.join("volume"));
    assert!(
        drift < 0.02,
        "volume sum m/rho drifts by {:.3} %",
        100.0 * drift
    );
    // The collision changes the velocities (the test is not trivially at rest).
    let ke = column(&ts, "kinetic_energy_J");
    assert!(ke.last().copied().unwrap_or(0.0) < 0.99 * ke[0], "{ke:?}");
    let pe = column(&ts, "potential_energy_J");
    let total = column(&ts, "total_energy_J");
    for k in 0..ke.len() {
        assert_eq!(pe[k], 0.0);
        assert!((total[k] - ke[k]).abs() <= 1e-12 * ke[0]);
    }
}

// ---------------------------------------------------------------------------------------
// Output folder safety
// ---------------------------------------------------------------------------------------

/// A second run into the same folder is refused (exit 2, naming --overwrite); with
/// --overwrite it runs, removing the old run outputs but not other files.
#[test]
fn an_existing_output_folder_needs_overwrite() {
    let dir = scratch("overwrite");
    let case = write(&dir, "c.toml", &small_tank());
    let out = dir.join("out");
    let o = run(&[&"run", &case, &"--out", &out, &"--quiet"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    std::fs::write(out.join("notes.txt"), "mine").expect("notes");
    std::fs::write(out.join("particles/particles_999999.vtu"), "stale").expect("stale");
    let o = run(&[&"run", &case, &"--out", &out, &"--quiet"]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("--overwrite"), "{}", stderr(&o));
    let o = run(&[&"run", &case, &"--out", &out, &"--quiet", &"--overwrite"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(out.join("notes.txt").exists());
    assert!(!out.join("particles/particles_999999.vtu").exists());
    assert!(out.join("timeseries.csv").exists());
    // An empty existing folder is fine.
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).expect("mkdir");
    let o = run(&[&"run", &case, &"--out", &empty, &"--quiet"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
}
