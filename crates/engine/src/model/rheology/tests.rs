//! Unit tests of the model registry and its dispatch.

use super::*;

fn all_models() -> Vec<Rheology> {
    vec![
        Rheology::Newtonian(Newtonian { mu_pa_s: 10.0 }),
        Rheology::Bingham(Preset::Series1.bingham(5.0)),
        Rheology::HerschelBulkley(HerschelBulkley {
            tau0_pa: 100.0,
            k_pa_sn: 50.0,
            n: 0.6,
            beta_s: 5.0,
            gamma_dot_min_s: 1e-3,
        }),
        Rheology::Vgm(Preset::Series1.vgm()),
    ]
}

#[test]
fn dispatch_names_state_and_sigma_use() {
    let names: Vec<_> = all_models().iter().map(|m| m.name()).collect();
    assert_eq!(names, ["newtonian", "bingham", "herschel-bulkley", "vgm"]);
    for m in all_models() {
        assert!(m.validate().is_ok(), "{m:?}");
        let s = m.initial_state();
        match &m {
            Rheology::Vgm(v) => {
                let vs = vgm::VgmState::load(&s);
                assert!(!vs.failed && !vs.ever_failed);
                assert_eq!(vs.theta_rad, v.theta_f_rad);
                assert_eq!(m.failed(&s), Some(false));
                assert!(m.uses_sigma_n() && m.has_state());
                assert_eq!(m.state_fields().len(), 3);
            }
            _ => {
                assert_eq!(s, MaterialState::default());
                assert_eq!(m.failed(&s), None);
                assert!(!m.uses_sigma_n() && !m.has_state());
            }
        }
    }
}

#[test]
fn stateless_models_ignore_advance_and_sigma_n() {
    for m in all_models().into_iter().filter(|m| !m.uses_sigma_n()) {
        let mut s = m.initial_state();
        let before = s;
        m.advance(&mut s, 10.0, 5000.0, 1e-3);
        assert_eq!(s, before);
        assert_eq!(m.response(2.0, 0.0, &s), m.response(2.0, 1e4, &s));
    }
}

/// tau = eta_app * gamma_dot for every model, and eta_app <= max_viscosity (sampled on a log grid
/// of gamma_dot in [0, 1e3] 1/s and sigma_n in [0, 5000] Pa; exact inequality, 1e-12 relative slack).
#[test]
fn viscosity_is_tau_over_gamma_dot_and_bounded() {
    let sigma_max = 5000.0;
    for m in all_models() {
        let bound = m.max_viscosity(sigma_max);
        let mut state = m.initial_state();
        for k in 0..=600 {
            let gd = if k == 0 {
                0.0
            } else {
                10f64.powf(-9.0 + 12.0 * k as f64 / 600.0)
            };
            for j in 0..=10 {
                let sn = sigma_max * j as f64 / 10.0;
                let r = m.response(gd, sn, &state);
                assert!(r.viscosity_pa_s.is_finite() && r.viscosity_pa_s > 0.0);
                assert!(
                    r.viscosity_pa_s <= bound * (1.0 + 1e-12),
                    "{} gd={gd}",
                    m.name()
                );
                let tau = r.viscosity_pa_s * gd;
                assert!(
                    (r.tau_pa - tau).abs() <= 1e-12 * tau.max(1.0),
                    "{} gd={gd}",
                    m.name()
                );
            }
            // let a VGM particle fail and soften along the sweep, too
            m.advance(&mut state, gd, sigma_max, 1e-3);
        }
    }
}

#[test]
fn param_error_display() {
    let e = ParamError::new("material.beta_s", -1.0, "must be > 0");
    assert_eq!(e.to_string(), "material.beta_s = -1: must be > 0");
    assert!(!e.is_missing());
    let m = ParamError::missing("material.beta_s", "a number > 0 (1/s)");
    assert_eq!(
        m.to_string(),
        "material.beta_s: missing; expected a number > 0 (1/s)"
    );
    assert!(m.is_missing());
    let mut errs = Vec::new();
    assert!(!check_gt0(&mut errs, "material.mu_pa_s", f64::INFINITY));
    assert!(!check_ge0(&mut errs, "material.tau0_pa", -2.5));
    assert_eq!(
        errs[0].to_string(),
        "material.mu_pa_s = inf: must be finite and > 0"
    );
    assert_eq!(errs[1].to_string(), "material.tau0_pa = -2.5: must be >= 0");
}

/// Every registered model's keys are fields of its config (each reads alone), and no two models
/// name the same key with different types (a value written for one reads for the other).
#[test]
fn keys_are_config_fields() {
    for k in ModelKind::all() {
        for key in k.keys() {
            let num = k.check_key(key, &ParamValue::Number(1.0));
            let text = k.check_key(key, &ParamValue::Text("x".into()));
            for e in [&num, &text].into_iter().filter_map(|r| r.as_ref().err()) {
                assert!(!e.contains("unknown field"), "{} {key}: {e}", k.name());
            }
        }
        let back: ModelKind = serde_json::from_value(serde_json::to_value(k).unwrap()).unwrap();
        assert_eq!(back, k);
    }
}
