//! sigma_n per particle (crates/engine/src/forces/sigma_n.rs) on a column of series-1 mortar at rest, against
//! the overburden rho g d (validation.md section 1: Table 2's sigma_n behaves like one).

use rheosph_engine::case::Case;
use rheosph_engine::forces::sigma_n::SigmaNMode;
use rheosph_engine::run::build;
use std::path::Path;

fn column(mode: &str) -> Case {
    let text = format!(
        r#"
dimension = 2
dx_m = 0.005
gravity_m_s2 = [0.0, -9.81]
end_time_s = 0.01
output_interval_s = 0.01
[material]
model = "vgm"
preset = "series1"
[sph]
sigma_n = "{mode}"
sound_speed_m_s = 20.0
[[fluid]]
min_m = [0.0, 0.0]
max_m = [0.1, 0.1]
[[walls]]
kind = "tank"
min_m = [0.0, 0.0]
max_m = [0.1, 0.2]
open = ["+y"]
"#
    );
    Case::from_toml(&text, Path::new("column.toml")).unwrap_or_else(|e| panic!("{e}"))
}

/// Overburden: exactly rho0 g (top - y + dx/2) (Table 1 density 2201.6 kg/m^3): 2159.8 Pa at the
/// bottom row (depth 0.1 m), 54.0 Pa in the top row (dx/2); 1e-9 relative.
#[test]
fn overburden_is_rho_g_depth() {
    let sim = build::<2>(&column("overburden"), Path::new("column.toml")).expect("builds");
    assert_eq!(sim.setup.case.sph.sigma_n, SigmaNMode::Overburden);
    let rho_g = 2201.6 * 9.81;
    for (i, x) in sim.setup.fluid.x.iter().enumerate() {
        let exact = rho_g * (0.0975 - x[1] + 0.0025);
        assert!(
            (sim.sigma_n[i] - exact).abs() <= 1e-9 * rho_g,
            "y = {}: {} vs {exact}",
            x[1],
            sim.sigma_n[i]
        );
    }
}

/// Pressure: the smoothed hydrostatic pressure of the initial state, within 5 % of rho g d at
/// least 2h below the surface (the kernel is truncated nearer to it), and never negative.
#[test]
fn pressure_mode_follows_the_hydrostatic_pressure() {
    let mut sim = build::<2>(&column("pressure"), Path::new("column.toml")).expect("builds");
    sim.update_sigma_n(); // with the pressures of the first force evaluation
    let rho_g = 2201.6 * 9.81;
    let mut checked = 0;
    for (i, x) in sim.setup.fluid.x.iter().enumerate() {
        assert!(sim.sigma_n[i] >= 0.0);
        let depth = 0.1 - x[1];
        if depth > 2.0 * 1.3 * 0.005 && x[1] > 0.02 {
            let exact = rho_g * depth;
            assert!(
                (sim.sigma_n[i] / exact - 1.0).abs() < 0.05,
                "y = {}: {} vs {exact}",
                x[1],
                sim.sigma_n[i]
            );
            checked += 1;
        }
    }
    assert!(checked > 100);
}

/// `table2`: Table 2's constant sigma_n of series 1, 2412 Pa, at every particle (exact).
#[test]
fn table2_is_the_constant_of_table2() {
    let sim = build::<2>(&column("table2"), Path::new("column.toml")).expect("builds");
    assert_eq!(sim.setup.case.sph.sigma_n, SigmaNMode::Table2);
    assert!(sim.sigma_n.iter().all(|&s| s == 2412.0));
}

/// `overburden-surcharge`: the overburden plus Table 2's apparent surcharge 252 Pa (Table 2's
/// sigma_n = rho g 0.1 m + 252 Pa, validation.md section 1): 2159.8 + 252 Pa at the bottom row;
/// 1e-9 relative, as the overburden test.
#[test]
fn overburden_surcharge_adds_252_pa() {
    let sim =
        build::<2>(&column("overburden-surcharge"), Path::new("column.toml")).expect("builds");
    let rho_g = 2201.6 * 9.81;
    for (i, x) in sim.setup.fluid.x.iter().enumerate() {
        let exact = rho_g * (0.0975 - x[1] + 0.0025) + 252.0;
        assert!(
            (sim.sigma_n[i] - exact).abs() <= 1e-9 * rho_g,
            "y = {}: {} vs {exact}",
            x[1],
            sim.sigma_n[i]
        );
    }
}

/// `table2` needs Table 2's sigma_n: refused for a VGM material without the reference pair.
#[test]
fn table2_needs_a_reference_sigma_n() {
    let mut case = column("table2");
    case.material.preset = None;
    case.material.density_kg_m3 = Some(2201.6);
    case.material.set("gamma_dot_f_s", 0.2);
    case.material.set("eta_pa_s", 772.0);
    case.material.set("c_w1_pa", 400.0);
    case.material.set("phi_rad", 0.157);
    case.material.set("theta_f_rad", 0.284);
    case.material.set("kappa", 2.2);
    let e = build::<2>(&case, Path::new("column.toml"))
        .err()
        .expect("refused")
        .to_string();
    assert!(e.contains("sph.sigma_n"), "{e}");
}
