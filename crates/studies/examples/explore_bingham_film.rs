//! Exploration of the Bingham film (cases/bingham_film_2d.toml, docs/validation.md "Bingham
//! film"), not a check: runs the case at `DX` (default 2.5 mm) to `END` (default 1 s) and prints
//! the surface speed against `bingham_film_surface_speed`; also `BETA`, `TAU0`, `SHIFT`
//! (sph.shifting), `JITTER` (shuffle by up to that many dx), `LAPL`, `STRESS` (viscous
//! operator), `EXPL` (explicit scheme), `MEAN` (sph.viscosity_mean). The guards are
//! `rheology_validation::bingham_film_with_harmonic_pair_viscosity` and
//! `shuffled_newtonian_film_needs_shifting`.
//!
//! ```text
//! DX=0.00125 cargo run --release -p rheosph-studies --example explore_bingham_film
//! ```

use rheosph_engine::case::Case;
use std::path::{Path, PathBuf};

/// The path of a shipped case file.
fn case_path(name: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .join("cases")
        .join(name)
}

/// Loads a shipped case.
fn load(name: &str) -> Case {
    Case::load(&case_path(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// The `MEAN` switch: `sph.viscosity_mean` from the environment
/// (`arithmetic`, `harmonic` or `geometric`), the case's own when unset.
fn mean_from_env(case: &mut rheosph_engine::case::Case) {
    use rheosph_engine::forces::ViscosityMean;
    if let Ok(v) = std::env::var("MEAN") {
        case.sph.viscosity_mean = match v.as_str() {
            "arithmetic" => ViscosityMean::Arithmetic,
            "geometric" => ViscosityMean::Geometric,
            "harmonic" => ViscosityMean::Harmonic,
            other => panic!("MEAN = {other}: expected arithmetic, harmonic or geometric"),
        };
    }
}

fn main() {
    let mut case = load("bingham_film_2d.toml");
    case.dx_m = std::env::var("DX").map_or(0.0025, |v| v.parse().expect("DX"));
    if let Ok(v) = std::env::var("END") {
        case.end_time_s = v.parse().expect("END");
    }
    if let Ok(v) = std::env::var("BETA") {
        case.material.set("beta_s", v.parse::<f64>().expect("BETA"));
    }
    if let Ok(v) = std::env::var("TAU0") {
        case.material
            .set("tau0_pa", v.parse::<f64>().expect("TAU0"));
    }
    if std::env::var("LAPL").is_ok() {
        case.sph.viscous_operator = rheosph_engine::forces::ViscousOperator::Laplacian;
    }
    mean_from_env(&mut case);
    if let Ok(v) = std::env::var("SHIFT") {
        case.sph.shifting = v.parse().expect("SHIFT");
    }
    if std::env::var("STRESS").is_ok() {
        case.sph.viscous_operator = rheosph_engine::forces::ViscousOperator::Stress;
    }
    if std::env::var("EXPL").is_ok() {
        case.sph.scheme = rheosph_engine::case::Scheme::ExplicitWcsph;
    }
    let jitter = std::env::var("JITTER").map_or(0.0, |v| v.parse().expect("JITTER"));
    let r = rheosph_studies::validation::rheology_cases::bingham_film_shuffled(&case, jitter)
        .expect("run");
    eprintln!(
        "dx {} m: surface speed {:.4e} m/s, exact {:.4e} m/s ({:+.1} %)",
        case.dx_m,
        r.surface_speed_m_s,
        r.exact_m_s,
        100.0 * (r.surface_speed_m_s / r.exact_m_s - 1.0)
    );
}
