//! Exploration of the released Bingham cylinder, 3D (docs/validation.md "Slump and spread of a
//! released cylinder"), not a check: runs `CASE` (default `slump_spread_3d.toml`) at `DX` to
//! `END` and prints the history and the deposit's measures against the closed forms; `ETA_B`,
//! `BETA`: the material's; `TENSION=clip`, `clip-surface` or `allow`: `sph.tension`; `DD`:
//! `sph.density_diffusion`; `MIN_TIME`: no stop before it (s, default 0.5). The guards are
//! `slump::spread_coarse`, `slump_coarse`, `full_slump_spread` and `full_slump_pashias`.
//!
//! ```text
//! CASE=slump_pashias_3d.toml DX=5e-3 RAYON_NUM_THREADS=1 cargo run --release -p rheosph-studies --example explore_slump
//! ```

use rheosph_engine::case::{Case, Tension};
use rheosph_studies::validation::slump::release;
use std::path::{Path, PathBuf};

fn case_path(name: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .join("cases")
        .join(name)
}

fn env_f64(key: &str) -> Option<f64> {
    std::env::var(key).ok().map(|v| v.parse().expect(key))
}

fn main() {
    let name = std::env::var("CASE").unwrap_or_else(|_| "slump_spread_3d.toml".into());
    let mut case = Case::load(&case_path(&name)).unwrap_or_else(|e| panic!("{e}"));
    if let Some(v) = env_f64("ETA_B") {
        case.material.set("eta_b_pa_s", v);
    }
    if let Some(v) = env_f64("BETA") {
        case.material.set("beta_s", v);
    }
    if let Some(v) = env_f64("DD") {
        case.sph.density_diffusion = v;
    }
    match std::env::var("TENSION").as_deref() {
        Ok("clip") => case.sph.tension = Tension::Clip,
        Ok("clip-surface") => case.sph.tension = Tension::ClipSurface,
        Ok("allow") => case.sph.tension = Tension::Allow,
        _ => {}
    }
    if let Some(dx) = env_f64("DX") {
        case.dx_m = dx;
    }
    if let Some(end) = env_f64("END") {
        case.end_time_s = end;
    }
    case.output.vtk = false;
    // The stop rule of the slump tests: 1 mm/s over 0.25 s, not before MIN_TIME.
    let d = release(
        &case,
        &case_path(&name),
        1e-3,
        0.25,
        env_f64("MIN_TIME").unwrap_or(0.5),
        |row| {
            eprintln!(
                "t {:.2} s: r99 {:.4} m, axis height {:.4} m, max speed {:.4} m/s",
                row.0, row.1, row.2, row.3
            );
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    eprintln!(
        "{name} dx {}: {} particles (quarter {}), volume {:.4e} m^3, H {:.4} m; arrested {} at {} s; \
         r99 {:.4} m, footprint {:.4} m, R {:.4} m vs Roussel-Coussot {:.4} m ({:+.2} %); \
         slump/H from the top {:.4} vs Pashias as printed (Tresca) {:.4} and von Mises {:.4}",
        case.dx_m,
        d.particles,
        d.quarter,
        d.volume_m3,
        d.height0_m,
        d.arrested,
        d.arrest_time_s,
        d.r99_m,
        d.footprint_m,
        d.spread_radius_m(),
        d.spread_radius_exact_m(),
        100.0 * d.spread_error(),
        d.slump_from_top(),
        d.slump_exact(),
        d.slump_exact_von_mises(),
    );
    for (z, ratio) in &d.axis_layers {
        eprintln!("axis column at z = {z:.4} m: {ratio:.3} of a full layer");
    }
}
