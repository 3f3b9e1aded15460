//! Unit tests of the `[material]` table against Tables 1-2 and the resolution rules.

use super::*;
use crate::model::rheology::herschel_bulkley::DEFAULT_GAMMA_DOT_MIN_S;
use crate::model::rheology::model_names;
use crate::model::rheology::presets::SERIES;
use crate::model::rheology::vgm::VgmState;
use crate::model::rheology::{MaterialState, Newtonian, Vgm};
use crate::model::walls::slip::SlipLaw;

#[derive(Deserialize)]
struct Case {
    material: MaterialConfig,
}

fn parse(s: &str) -> MaterialConfig {
    toml::from_str::<Case>(s).unwrap().material
}

fn err_strings(c: &MaterialConfig) -> Vec<String> {
    c.build()
        .unwrap_err()
        .iter()
        .map(|e| e.to_string())
        .collect()
}

/// validation.md: densities are the sums of Table 1's unit masses (1e-9 kg/m^3).
#[test]
fn densities_are_table1_sums() {
    for (d, expected) in SERIES.iter().zip([2201.6, 2160.9, 2086.8]) {
        let sum: f64 = d.unit_masses_kg_m3.iter().sum();
        assert!((sum - expected).abs() < 1e-9);
        assert_eq!(d.density_kg_m3, expected);
    }
}

/// The vgm preset reproduces Table 2's tau_f at Table 2's sigma_n (Eq. 18) within 0.1 %.
#[test]
fn vgm_preset_reproduces_table2_tau_f() {
    for p in [Preset::Series1, Preset::Series2, Preset::Series3] {
        let cfg = MaterialConfig {
            model: Some(ModelKind::Vgm),
            preset: Some(p),
            ..MaterialConfig::default()
        };
        let (m, rho, slip) = cfg.build().unwrap();
        let Rheology::Vgm(v) = m else { panic!() };
        let d = p.data();
        assert!(
            (v.tau_f(d.sigma_n_pa) - d.tau_f_pa).abs() < 1e-3 * d.tau_f_pa,
            "{p:?}"
        );
        assert_eq!(v, p.vgm());
        assert_eq!(rho, d.density_kg_m3);
        assert_eq!(slip, Some(p.slip()));
    }
}

#[test]
fn toml_preset_with_override() {
    let cfg = parse(
        r#"
        [material]
        density_kg_m3 = 2201.6
        model = "vgm"            # "newtonian" | "bingham" | "herschel-bulkley" | "vgm"
        preset = "series1"
        kappa = 2.0
        "#,
    );
    let (m, rho, slip) = cfg.build().unwrap();
    assert_eq!(
        m,
        Rheology::Vgm(Vgm {
            kappa: 2.0,
            ..Preset::Series1.vgm()
        })
    );
    assert_eq!(m.name(), "vgm");
    assert_eq!(rho, 2201.6);
    assert_eq!(
        slip,
        Some(WallCondition::Murata {
            tau_sy_pa: 2.0,
            eta_s: 100.0,
            slip_law: SlipLaw::PaSPerM,
            slip_layer_m: None,
        })
    );
    // an override of a strength parameter drops the preset's reference pair
    let cfg = parse("[material]\nmodel = \"vgm\"\npreset = \"series2\"\nphi_rad = 0.2\n");
    let (m, _, _) = cfg.build().unwrap();
    let Rheology::Vgm(v) = m else { panic!() };
    assert_eq!(
        (v.phi_rad, v.tau_f_ref_pa, v.sigma_n_ref_pa),
        (0.2, None, None)
    );
    // ... unless the user gives a reference, which is then checked
    let cfg = parse(
        "[material]\nmodel = \"vgm\"\npreset = \"series2\"\nphi_rad = 0.2\nsigma_n_pa = 2000.0\n",
    );
    let e = cfg.build().unwrap_err();
    assert_eq!(e.len(), 1);
    assert_eq!(e[0].key, "material.tau_f_pa");
}

#[test]
fn bingham_preset_needs_beta() {
    let cfg = parse("[material]\nmodel = \"bingham\"\npreset = \"series1\"\n");
    assert_eq!(
        err_strings(&cfg),
        ["material.beta_s: missing; expected a number > 0 (s), the Eq. 15 regularization (no preset gives it)"]
    );
    let cfg = parse("[material]\nmodel = \"bingham\"\npreset = \"series3\"\nbeta_s = 5.0\n");
    let (m, rho, slip) = cfg.build().unwrap();
    assert_eq!(m, Rheology::Bingham(Preset::Series3.bingham(5.0)));
    assert_eq!(rho, 2086.8);
    assert_eq!(slip, Some(Preset::Series3.slip()));
    let s = m.initial_state();
    assert_eq!(m.response(1.0, 0.0, &s).yield_stress_pa, 111.0);
}

#[test]
fn every_missing_key_reported_at_once() {
    let cfg = parse("[material]\nmodel = \"vgm\"\n");
    let keys: Vec<String> = cfg
        .build()
        .unwrap_err()
        .into_iter()
        .map(|e| e.key)
        .collect();
    assert_eq!(
        keys,
        [
            "material.density_kg_m3",
            "material.gamma_dot_f_s",
            "material.eta_pa_s",
            "material.c_w1_pa",
            "material.phi_rad",
            "material.theta_f_rad",
            "material.kappa",
        ]
    );
    let e = parse("[material]\n").build().unwrap_err();
    assert_eq!(e.len(), 2);
    assert!(e.iter().all(ParamError::is_missing));
    // the shipped models first (a test build registers the toy model after them)
    assert!(model_names()
        .starts_with("one of \"newtonian\", \"bingham\", \"herschel-bulkley\", \"vgm\""));
    assert_eq!(
        e[1].to_string(),
        format!("material.model: missing; expected {}", model_names())
    );
}

#[test]
fn missing_and_bad_values_together() {
    let cfg = parse(
        "[material]\nmodel = \"herschel-bulkley\"\ndensity_kg_m3 = -5.0\nn = 3.0\nbeta_s = -1.0\nkappa = 1.0\ntau_sy_pa = 1.0\n",
    );
    let msgs = err_strings(&cfg);
    assert_eq!(
        msgs,
        [
            "material.density_kg_m3 = -5: must be > 0",
            "material.kappa = 1: is not a parameter of model \"herschel-bulkley\" (remove it)",
            "material.tau0_pa: missing; expected a number >= 0 (Pa), or a preset",
            "material.k_pa_sn: missing; expected a number > 0 (Pa*s^n)",
            "material.eta_s_pa_s_per_m: missing; expected a number >= 0 (Pa*s/m), given together with tau_sy_pa",
            "material.n = 3: must be in (0, 2]",
            "material.beta_s = -1: must be > 0",
        ]
    );
}

#[test]
fn herschel_bulkley_and_newtonian_from_toml() {
    let cfg = parse("[material]\nmodel = \"herschel-bulkley\"\ndensity_kg_m3 = 2000.0\ntau0_pa = 50.0\nk_pa_sn = 20.0\nn = 0.5\nbeta_s = 2.0\n");
    let (m, _, slip) = cfg.build().unwrap();
    assert_eq!(slip, None);
    let Rheology::HerschelBulkley(h) = m else {
        panic!()
    };
    assert_eq!(h.gamma_dot_min_s, DEFAULT_GAMMA_DOT_MIN_S);
    let cfg = parse("[material]\nmodel = \"newtonian\"\ndensity_kg_m3 = 1000.0\nmu_pa_s = 1e-3\n");
    assert_eq!(
        cfg.build().unwrap(),
        (
            Rheology::Newtonian(Newtonian { mu_pa_s: 1e-3 }),
            1000.0,
            None
        )
    );
    // preset with newtonian: density and slip from the preset, mu still required
    let cfg = parse("[material]\nmodel = \"newtonian\"\npreset = \"series2\"\nmu_pa_s = 100.0\n");
    let (_, rho, slip) = cfg.build().unwrap();
    assert_eq!((rho, slip), (2160.9, Some(Preset::Series2.slip())));
}

#[test]
fn unknown_keys_and_names_are_refused_by_serde() {
    assert!(toml::from_str::<Case>("[material]\nmodel = \"vgm\"\nkapa = 1.0\n").is_err());
    assert!(toml::from_str::<Case>("[material]\nmodel = \"casson\"\n").is_err());
    assert!(toml::from_str::<Case>("[material]\nmodel = \"vgm\"\npreset = \"series4\"\n").is_err());
    assert!(toml::from_str::<Case>("[material]\nmodel = \"vgm\"\nkappa = \"two\"\n").is_err());
}

/// Each problem of the table is reported at its own line, naming its key, and the problems after
/// it still are: an unknown key, a model key's value of the wrong type, a common key's.
#[test]
fn problems_are_reported_at_their_keys() {
    let text = "[material]\nmodel = \"vgm\"\nkapa = 1.0\nfailure_switch = 3.0\ndensity_kg_m3 = \"heavy\"\n";
    let e = crate::case::parse_toml::<Case>(text, std::path::Path::new("m.toml"))
        .err()
        .expect("refused");
    assert_eq!(e.problems.len(), 3, "{:?}", e.problems);
    for (line, key) in [
        (3, "unknown field `kapa`"),
        (4, "`failure_switch`"),
        (5, "`density_kg_m3`"),
    ] {
        let at = format!("line {line},");
        assert!(
            e.problems
                .iter()
                .any(|p| p.starts_with(&at) && p.contains(key)),
            "{key} at line {line}: {:?}",
            e.problems
        );
    }
}

#[test]
fn serializes_back_to_the_same_table() {
    let cfg =
        parse("[material]\nmodel = \"herschel-bulkley\"\npreset = \"series1\"\nk_pa_sn = 3.0\n");
    let text = toml::to_string(&cfg).unwrap();
    assert_eq!(toml::from_str::<MaterialConfig>(&text).unwrap(), cfg);
    let cfg = parse(
        "[material]\nmodel = \"herschel-bulkley\"\npreset = \"series1\"\nk_pa_sn = 3.0\nn = 1.0\nbeta_s = 1.0\n",
    );
    let Rheology::HerschelBulkley(h) = cfg.build().unwrap().0 else {
        panic!()
    };
    assert_eq!((h.tau0_pa, h.k_pa_sn), (1254.0, 3.0));
    // the JSON form orders the keys: the common ones, the slip keys, the model keys in
    // registration order
    let json = serde_json::to_string(&cfg).unwrap();
    assert_eq!(
        json,
        r#"{"model":"herschel-bulkley","preset":"series1","beta_s":1.0,"k_pa_sn":3.0,"n":1.0}"#
    );
}

/// `slip_law = "pa-s-over-delta"`: the preset's Table 2 eta_s (100, 40, 5) is read in Pa*s
/// under the key `eta_s_pa_s`; the other law's key and a slip layer without that law are
/// refused.
#[test]
fn slip_law_reads_table2_eta_s_in_pa_s() {
    let cfg = parse("[material]\nmodel = \"vgm\"\npreset = \"series2\"\nslip_law = \"pa-s-over-delta\"\nslip_layer_m = 0.0032\n");
    let (_, _, slip) = cfg.build().unwrap();
    assert_eq!(
        slip,
        Some(WallCondition::Murata {
            tau_sy_pa: 1.0,
            eta_s: 40.0,
            slip_law: SlipLaw::PaSOverDelta,
            slip_layer_m: Some(0.0032),
        })
    );
    let cfg = parse("[material]\nmodel = \"vgm\"\npreset = \"series1\"\nslip_law = \"pa-s-over-delta\"\neta_s_pa_s = 7.0\n");
    let Some(WallCondition::Murata { eta_s, .. }) = cfg.build().unwrap().2 else {
        panic!()
    };
    assert_eq!(eta_s, 7.0);
    let cfg = parse("[material]\nmodel = \"vgm\"\npreset = \"series1\"\nslip_law = \"pa-s-over-delta\"\neta_s_pa_s_per_m = 7.0\n");
    assert_eq!(cfg.build().unwrap_err()[0].key, "material.eta_s_pa_s_per_m");
    let cfg = parse("[material]\nmodel = \"vgm\"\npreset = \"series1\"\nslip_layer_m = 0.003\n");
    assert_eq!(cfg.build().unwrap_err()[0].key, "material.slip_layer_m");
    let cfg = parse("[material]\nmodel = \"newtonian\"\ndensity_kg_m3 = 1000.0\nmu_pa_s = 1.0\nslip_law = \"pa-s-over-delta\"\ntau_sy_pa = 1.0\n");
    assert_eq!(
        err_strings(&cfg),
        ["material.eta_s_pa_s: missing; expected a number >= 0 (Pa*s), given together with tau_sy_pa (slip_law = \"pa-s-over-delta\")"]
    );
}

/// The VGM variant keys: read into the model's options (defaults otherwise), refused for
/// other models, `plug_m_s` only with the regularised plug.
#[test]
fn vgm_variant_keys() {
    use crate::model::rheology::vgm::*;
    let (m, _, _) = parse("[material]\nmodel = \"vgm\"\npreset = \"series1\"\n")
        .build()
        .unwrap();
    let Rheology::Vgm(v) = m else { panic!() };
    assert_eq!(v.options, VgmOptions::default());
    let cfg = parse(
        "[material]\nmodel = \"vgm\"\npreset = \"series1\"\nfailure_switch = \"stress\"\nunloading = \"regularised-plug\"\nplug_m_s = 20.0\nfailure = \"irreversible\"\nfailure_sigma_n = \"table2\"\nshear_clock = \"failed-time\"\n",
    );
    let (m, _, _) = cfg.build().unwrap();
    let Rheology::Vgm(v) = m else { panic!() };
    assert_eq!(
        v.options,
        VgmOptions {
            failure_switch: FailureSwitch::Stress,
            unloading: Unloading::RegularisedPlug,
            plug_m_s: 20.0,
            failure: Failure::Irreversible,
            failure_sigma_n: FailureSigmaN::Table2,
            shear_clock: ShearClock::FailedTime,
        }
    );
    let text = toml::to_string(&cfg).unwrap();
    assert_eq!(toml::from_str::<MaterialConfig>(&text).unwrap(), cfg);
    let cfg = parse("[material]\nmodel = \"bingham\"\npreset = \"series1\"\nbeta_s = 10.0\nunloading = \"regularised-plug\"\n");
    assert_eq!(cfg.build().unwrap_err()[0].key, "material.unloading");
    let cfg = parse("[material]\nmodel = \"vgm\"\npreset = \"series1\"\nplug_m_s = 20.0\n");
    assert_eq!(cfg.build().unwrap_err()[0].key, "material.plug_m_s");
    let cfg = parse("[material]\nmodel = \"vgm\"\npreset = \"series1\"\nunloading = \"regularised-plug\"\nplug_m_s = 0.0\n");
    assert_eq!(cfg.build().unwrap_err()[0].key, "material.plug_m_s");
    assert!(toml::from_str::<Case>("[material]\nmodel = \"vgm\"\nunloading = \"plug\"\n").is_err());
}

/// End-to-end: a built vgm series1 particle at Table 2's sigma_n fails and softens.
#[test]
fn built_vgm_runs() {
    let (m, _, _) = parse("[material]\nmodel = \"vgm\"\npreset = \"series1\"\n")
        .build()
        .unwrap();
    let mut s: MaterialState = m.initial_state();
    m.advance(&mut s, 1.0, 2412.0, 0.01);
    let v = VgmState::load(&s);
    assert!(v.failed && v.theta_rad < 0.284);
}
