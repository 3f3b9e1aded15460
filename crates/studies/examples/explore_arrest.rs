//! Exploration of the 2D Bingham arrest case (cases/arrest_bingham_2d.toml, docs/validation.md
//! "The arrest case"), not a check: prints the front and profile for `ETA_B`, `BETA`, `TAU0`,
//! `DX`, `END`, `MEAN` (sph.viscosity_mean), `SHIFT` (sph.shifting), `SRC` (1: shear-rate
//! correction on, 0: off), `IMPLICIT` (implicit viscosity, explicit pressure), `ACOUSTIC`
//! (implicit viscosity and pressure at that acoustic Courant number) and `PROJ` from the
//! environment; the shipped case otherwise, at dx = 5 mm. The guards are
//! `rheology_validation::arrest_bingham_front_coarse` and `full_arrest_bingham`.
//!
//! ```text
//! ETA_B=20 IMPLICIT=1 cargo run --release -p rheosph-studies --example explore_arrest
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
use rheosph_studies::validation::rheology_cases::arrest;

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
    let mut case = load("arrest_bingham_2d.toml");
    case.dx_m = 0.005;
    if let Ok(v) = std::env::var("ETA_B") {
        case.material.set("eta_b_pa_s", v.parse::<f64>().unwrap());
    }
    if let Ok(v) = std::env::var("BETA") {
        case.material.set("beta_s", v.parse::<f64>().unwrap());
    }
    if let Ok(v) = std::env::var("TAU0") {
        case.material.set("tau0_pa", v.parse::<f64>().unwrap());
    }
    if let Ok(v) = std::env::var("SHIFT") {
        case.sph.shifting = v.parse().unwrap();
    }
    mean_from_env(&mut case);
    if std::env::var("IMPLICIT").is_ok() {
        case.sph.scheme = rheosph_engine::case::Scheme::Implicit;
    }
    if let Ok(v) = std::env::var("SRC") {
        case.sph.shear_rate_correction = v == "1";
    }
    if let Ok(v) = std::env::var("ACOUSTIC") {
        case.sph.scheme = rheosph_engine::case::Scheme::Implicit;
        case.sph.implicit.pressure = rheosph_engine::case::PressureScheme::Implicit;
        case.sph.implicit.acoustic_courant = v.parse().unwrap();
    }
    if std::env::var("PROJ").is_ok() {
        case.sph.wall_pressure_projection = true;
    }
    if let Ok(v) = std::env::var("END") {
        case.end_time_s = v.parse().unwrap();
    }
    if let Ok(v) = std::env::var("DX") {
        case.dx_m = v.parse().unwrap();
    }
    let r = arrest(&case, 1e-3).expect("run");
    let fr: Vec<_> = r.front.iter().step_by(10).collect();
    eprintln!(
        "x_f {} vs {}, height error {}, arrest {} s v {}\nfront {fr:?}\nprofile {:?}",
        r.x_f_m, r.x_f_exact_m, r.max_height_error, r.arrest_time_s, r.front_speed_m_s, r.profile
    );
}
