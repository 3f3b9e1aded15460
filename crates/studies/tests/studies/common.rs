//! Helpers shared by the integration tests.
#![allow(dead_code)]

use rheosph_engine::case::Case;
use rheosph_engine::run::{
    run_case, Control, NoObserver, OnOutput, RunInput, RunOptions, RunSummary,
};
use rheosph_studies::case_file::CaseFile;
use std::path::{Path, PathBuf};

/// The path of a shipped case file.
pub fn case_path(name: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .join("cases")
        .join(name)
}

/// Loads a shipped case.
pub fn load(name: &str) -> Case {
    Case::load(&case_path(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// validation.md 2.1 at probe time `t_s`: at least `min_points` probe points `min_depth_m` below
/// the surface (`surface_m` along `axis`) and above the floor (0), each within 3 % of
/// `rho g depth` for water (the issue's tolerance).
pub fn assert_hydrostatic(
    samples: &[rheosph_studies::validation::closed_form::ProbeSample],
    t_s: f64,
    axis: usize,
    surface_m: f64,
    min_depth_m: f64,
    min_points: usize,
) {
    let errs = rheosph_studies::validation::closed_form::hydrostatic_errors(
        samples,
        t_s,
        axis,
        surface_m,
        0.0,
        1000.0 * 9.81,
        min_depth_m,
    );
    assert!(errs.len() >= min_points, "t = {t_s}: {errs:?}");
    for (x, e) in &errs {
        assert!(
            e.abs() < 0.03,
            "t = {t_s}: pressure error {e:.4} at {x} m along axis {axis}"
        );
    }
}

/// A fresh output folder under the system temp dir.
pub fn out_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rheosph-test-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Runs a case quietly into `dir`.
pub fn run(case: &Case, dir: &Path, threads: Option<usize>) -> RunSummary {
    run_case(case, Path::new("test.toml"), &quiet_opts(dir, threads))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// Run options into `dir` (replacing its outputs), to the case's end time.
fn quiet_opts(dir: &Path, threads: Option<usize>) -> RunOptions {
    RunOptions {
        out_dir: dir.to_path_buf(),
        threads,
        end_time_s: None,
        overwrite: true,
        checkpoint_every_s: None,
    }
}

/// The largest relative drift of the fluid's volume `sum m/rho` from its value at the first
/// output, over `(time_s, volume)` rows.
///
/// What the tolerance of a volume check is (`VOLUME_DRIFT_TOLERANCE`): the particle masses are
/// fixed, so the total mass cannot fail, but the volume they fill follows the density that the
/// continuity equation and the Tait EOS (Eq. 11) give. Linearised, `delta rho / rho0 = p /
/// (rho0 c0^2)`; with the shipped `c0 = 10 u_max` (u_max = sqrt(2 g H)) the hydrostatic
/// pressure `rho0 g H` is `g H / c0^2 = 1/200` of `rho0 c0^2` and the dynamic pressure
/// `rho0 u_max^2 / 2` the same 1/200: the density of a weakly compressible flow stays within
/// about 1 % of rho0 everywhere, so the total volume within 1 % of its start. A wrong continuity
/// term, a wrong EOS (a pressure that no longer holds the density near rho0), particles
/// clumping or tearing apart move it by more.
pub fn worst_volume_drift(volume: &[(f64, f64)]) -> f64 {
    let v0 = volume.first().expect("volume rows").1;
    volume
        .iter()
        .map(|r| (r.1 / v0 - 1.0).abs())
        .fold(0.0, f64::max)
}

/// The volume tolerance of a weakly compressible run with `c0 = 10 u_max`: 1 % (see
/// [`worst_volume_drift`]).
pub const VOLUME_DRIFT_TOLERANCE: f64 = 0.01;

/// Asserts the volume drift of `volume` below `tolerance`, naming the run.
pub fn assert_volume_kept(name: &str, volume: &[(f64, f64)], tolerance: f64) {
    assert!(volume.len() >= 2, "{name}: {} volume rows", volume.len());
    let d = worst_volume_drift(volume);
    eprintln!("{name}: volume sum m/rho within {d:.5} of its start");
    assert!(
        d < tolerance,
        "{name}: volume sum m/rho drifts by {:.3} % (tolerance {:.1} %)",
        100.0 * d,
        100.0 * tolerance
    );
}

/// Runs a case quietly into `dir` and records the fluid's volume `sum m/rho` (m^D) at every
/// output time.
pub fn run_with_volume(
    case: &Case,
    dir: &Path,
    threads: Option<usize>,
) -> (RunSummary, Vec<(f64, f64)>) {
    let mut volume = Vec::new();
    let s = rheosph_engine::run::run(
        &RunInput::plain(case, Path::new("test.toml")),
        &quiet_opts(dir, threads),
        &mut OnOutput(|obs: &rheosph_engine::run::Observation<'_>| {
            let snap = obs.snapshot();
            volume.push((snap.time_s, snap.volume.iter().sum::<f64>()));
            Control::Continue
        }),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    (s, volume)
}

/// Runs a case file (study sections and stop rules included) quietly into `dir` and records the
/// fluid's volume `sum m/rho` at every output time.
pub fn run_file_with_volume(
    cf: &CaseFile,
    dir: &Path,
    threads: Option<usize>,
) -> (RunSummary, Vec<(f64, f64)>) {
    let mut volume = Vec::new();
    let opts = quiet_opts(dir, threads);
    let s = rheosph_studies::runs::run_case_file(
        cf,
        Path::new("test.toml"),
        &opts,
        &mut OnOutput(|obs: &rheosph_engine::run::Observation<'_>| {
            let snap = obs.snapshot();
            volume.push((snap.time_s, snap.volume.iter().sum::<f64>()));
            Control::Continue
        }),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    (s, volume)
}

/// Loads a shipped case file with its study sections (`[lflow]`).
pub fn load_file(name: &str) -> CaseFile {
    CaseFile::load(&case_path(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// Runs a case file (study sections and stop rules included) quietly into `dir`.
pub fn run_file(cf: &CaseFile, dir: &Path, threads: Option<usize>) -> RunSummary {
    let opts = quiet_opts(dir, threads);
    rheosph_studies::runs::run_case_file(cf, Path::new("test.toml"), &opts, &mut NoObserver)
        .unwrap_or_else(|e| panic!("{e}"))
}

/// A viscous column collapse (Newtonian, mu = 100 Pa s, column 0.05 m x 0.1 m in a free-slip
/// tank, dx = 5 mm, Reynolds number about 0.1), shared by the implicit-scheme tests.
pub const COLLAPSE: &str = r#"
name = "viscous_collapse"
dimension = 2
dx_m = 0.005
gravity_m_s2 = [0.0, -9.81]
end_time_s = 0.5
output_interval_s = 0.025
flow_axis = "x"
[material]
model = "newtonian"
mu_pa_s = 100.0
density_kg_m3 = 1000.0
[sph]
alpha = 0.02
[[fluid]]
min_m = [0.0, 0.0]
max_m = [0.05, 0.1]
[[walls]]
kind = "tank"
min_m = [0.0, 0.0]
max_m = [0.3, 0.15]
open = ["+y"]
condition = "free-slip"
[output]
vtk = false
"#;

/// The largest relative difference of the front `fi` from the reference front `fe` (both
/// `(time_s, front_m)` rows of the same output times, checked) over the rows where the
/// reference front has moved more than `dx` from its start.
pub fn worst_front_difference(fe: &[(f64, f64)], fi: &[(f64, f64)], dx: f64) -> f64 {
    assert_eq!(fe.len(), fi.len());
    let x0 = fe[0].1;
    let mut worst = 0.0f64;
    for (e, i) in fe.iter().zip(fi) {
        assert!((e.0 - i.0).abs() < 1e-9);
        if e.1 - x0 > dx {
            worst = worst.max(((i.1 - e.1) / e.1).abs());
        }
    }
    worst
}
