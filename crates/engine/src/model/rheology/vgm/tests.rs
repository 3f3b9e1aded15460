//! Unit tests of the VGM model: Table 2 vectors, Fig. 2's curve shapes, one per reading variant.

use super::*;
use crate::model::rheology::Preset;

const SERIES: [Preset; 3] = [Preset::Series1, Preset::Series2, Preset::Series3];
/// validation.md section 1 test vectors, per series: tau_f at sigma_n = 1000 Pa; tau_f* and eta_t
/// at Gamma = 1 with Table 2 sigma_n; tau_f* as Gamma -> inf. Tolerance 0.01 Pa / 0.01 Pa*s.
const TABLE: [[f64; 4]; 3] = [
    [872.00, 860.04, 772.38, 781.83],
    [326.81, 342.55, 558.20, 278.21],
    [182.26, 229.99, 455.22, 159.02],
];
const TOL: f64 = 0.01;

fn fresh(m: &Vgm) -> VgmState {
    VgmState {
        theta_rad: m.theta_f_rad,
        failed: false,
        ever_failed: false,
    }
}

/// Drives `advance` at constant gd and dt for `steps` steps; returns the state.
fn drive(m: &Vgm, state: &mut VgmState, gd: f64, sigma: f64, dt: f64, steps: usize) {
    for _ in 0..steps {
        m.advance(state, gd, sigma, dt);
    }
}

#[test]
fn tau_f_at_1000_pa_matches_validation_table() {
    for (p, row) in SERIES.iter().zip(TABLE) {
        let m = p.vgm();
        assert!(
            (m.tau_f(1000.0) - row[0]).abs() < TOL,
            "{p:?}: {}",
            m.tau_f(1000.0)
        );
    }
}

#[test]
fn closed_form_after_unit_strain_and_infinite_strain() {
    for (p, row) in SERIES.iter().zip(TABLE) {
        let m = p.vgm();
        let sn = p.data().sigma_n_pa;
        let th1 = m.theta_after_strain(1.0);
        assert!((m.yield_stress(sn, th1) - row[1]).abs() < TOL, "{p:?}");
        assert!((m.eta_t(th1) - row[2]).abs() < TOL, "{p:?}");
        let th_inf = m.theta_after_strain(1e4);
        assert_eq!(th_inf, 0.0);
        assert!((m.yield_stress(sn, th_inf) - row[3]).abs() < TOL, "{p:?}");
        // limit value: sigma_n tan(phi) + C_w1
        assert!((m.yield_stress(sn, 0.0) - (sn * m.phi_rad.tan() + m.c_w1_pa)).abs() < 1e-9);
    }
}

/// `advance` at gd = 2 1/s, dt = 1 ms, 500 steps: sum gd dt = 1 after failure (the first step
/// fails, gd_x ~ 0.22 1/s, and counts). Same table, same 0.01 tolerance.
#[test]
fn advance_reproduces_table_after_unit_strain() {
    for (p, row) in SERIES.iter().zip(TABLE) {
        let m = p.vgm();
        let sn = p.data().sigma_n_pa;
        let mut s = fresh(&m);
        assert!(m.switch_shear_rate(sn, &s) < 2.0);
        drive(&m, &mut s, 2.0, sn, 1e-3, 500);
        assert!(s.failed && s.ever_failed);
        assert!((s.theta_rad - m.theta_after_strain(1.0)).abs() < 1e-12);
        let r = m.response(2.0, sn, &s);
        assert!(r.yielded);
        assert!(
            (r.yield_stress_pa - row[1]).abs() < TOL,
            "{p:?}: {}",
            r.yield_stress_pa
        );
        assert!(
            (r.eta_t_pa_s - row[2]).abs() < TOL,
            "{p:?}: {}",
            r.eta_t_pa_s
        );
        // Eq. 17 on the yielded branch: tau = tau_f* + eta_t gd
        assert!((r.tau_pa - (row[1] + row[2] * 2.0)).abs() < 3.0 * TOL);
        // long flow: Gamma = 10 * 0.1 * 2000 = 2000
        drive(&m, &mut s, 10.0, sn, 0.1, 2000);
        let r = m.response(10.0, sn, &s);
        assert!((r.yield_stress_pa - row[3]).abs() < TOL, "{p:?}");
        assert!((r.eta_t_pa_s - m.eta_pa_s).abs() < TOL);
    }
}

/// Eq. 19 slope tau_f/gamma_dot_f at Table 2 sigma_n: 7690, 3161, 1888 Pa*s (validation.md),
/// within 0.5 %.
#[test]
fn pre_failure_slope() {
    for (p, slope) in SERIES.iter().zip([7690.0, 3161.0, 1888.0]) {
        let m = p.vgm();
        let sn = p.data().sigma_n_pa;
        let eta_pre = m.pre_failure_viscosity(sn);
        assert!((eta_pre - slope).abs() < 0.005 * slope, "{p:?}: {eta_pre}");
        assert_eq!(m.max_viscosity(sn), eta_pre);
        let r = m.response(0.5 * m.gamma_dot_f_s, sn, &fresh(&m));
        assert!(!r.yielded);
        assert_eq!(r.viscosity_pa_s, eta_pre);
        assert_eq!(r.yield_stress_pa, m.tau_f(sn));
    }
}

/// The switch at gd_x = tau_f / (eta_pre - eta_t): below, Eq. 19 (unyielded); above, Eq. 17
/// (yielded, tau = tau_f + eta_t gd); the stress is continuous there (1e-9 relative) and the
/// viscosity is min(eta_pre, Y/gd + eta_t) everywhere (1e-12 relative).
#[test]
fn failure_switch_is_continuous() {
    for p in SERIES {
        let m = p.vgm();
        let sn = p.data().sigma_n_pa;
        let s = fresh(&m);
        let (tau_f, eta_pre, eta_t) = (
            m.tau_f(sn),
            m.pre_failure_viscosity(sn),
            m.eta_t(m.theta_f_rad),
        );
        let gd_x = tau_f / (eta_pre - eta_t);
        assert!((m.switch_shear_rate(sn, &s) - gd_x).abs() < 1e-12 * gd_x);
        assert!(gd_x > m.gamma_dot_f_s);
        let below = m.response(gd_x * (1.0 - 1e-9), sn, &s);
        let above = m.response(gd_x * (1.0 + 1e-9), sn, &s);
        assert!(!below.yielded && above.yielded, "{p:?}");
        assert!((above.tau_pa - below.tau_pa).abs() < 1e-8 * tau_f);
        assert!((above.tau_pa - (tau_f + eta_t * gd_x * (1.0 + 1e-9))).abs() < 1e-9 * tau_f);
        // literal Eq. 19 range: at gamma_dot_f (tau = tau_f) still unyielded, see module docs
        assert!(!m.response(m.gamma_dot_f_s, sn, &s).yielded);
        for k in 1..200 {
            let gd = 0.01 * k as f64;
            let r = m.response(gd, sn, &s);
            let expected = eta_pre.min(tau_f / gd + eta_t);
            assert!((r.viscosity_pa_s - expected).abs() <= 1e-12 * expected);
            assert!(r.viscosity_pa_s <= eta_pre);
        }
    }
}

/// Below the switch nothing happens to the state; kappa = 0 never decays theta.
#[test]
fn no_failure_no_decay() {
    let m = Preset::Series1.vgm();
    let mut s = fresh(&m);
    drive(&m, &mut s, 0.15, 2412.0, 1e-3, 1000);
    assert_eq!(s, fresh(&m));
    let m0 = Vgm { kappa: 0.0, ..m };
    drive(&m0, &mut s, 5.0, 2412.0, 1e-3, 1000);
    assert!(s.failed && s.ever_failed);
    assert_eq!(s.theta_rad, m.theta_f_rad);
}

/// Fail, unload, reload: after failure and Gamma = 1 the particle unloads to gd = 0.05 (below
/// its new switch rate): back on the stiff pre-failure line, failed = false, theta kept (decaying
/// only with the small strain 0.05 * 1 s). On reloading it re-yields at a shear rate where a fresh
/// particle is still unyielded, with yield stress tau_f*(theta) < tau_f (closed form, 1e-9 Pa).
#[test]
fn unload_and_reload_reyields_at_reduced_tau_f_star() {
    for p in SERIES {
        let m = p.vgm();
        let sn = p.data().sigma_n_pa;
        let mut s = fresh(&m);
        drive(&m, &mut s, 2.0, sn, 1e-3, 500);
        assert!(s.failed);
        // unload
        drive(&m, &mut s, 0.05, sn, 1e-3, 1000);
        assert!(!s.failed && s.ever_failed);
        let gamma_total = 1.0 + 0.05 * 1e-3 * 1000.0;
        let theta = m.theta_after_strain(gamma_total);
        assert!((s.theta_rad - theta).abs() < 1e-12, "{p:?}");
        let r = m.response(0.05, sn, &s);
        assert!(!r.yielded);
        assert_eq!(r.viscosity_pa_s, m.pre_failure_viscosity(sn));
        // reload between the reduced and the fresh switch rates
        let gd_fresh = m.switch_shear_rate(sn, &fresh(&m));
        let gd_re = m.switch_shear_rate(sn, &s);
        assert!(gd_re < gd_fresh);
        let gd = 0.5 * (gd_re + gd_fresh);
        assert!(!m.response(gd, sn, &fresh(&m)).yielded);
        let r = m.response(gd, sn, &s);
        assert!(r.yielded, "{p:?}");
        let tau_f_star = sn * (theta + m.phi_rad).tan() + m.c_w1_pa;
        assert!((r.yield_stress_pa - tau_f_star).abs() < 1e-9);
        assert!(r.yield_stress_pa < m.tau_f(sn));
        m.advance(&mut s, gd, sn, 1e-3);
        assert!(s.failed);
    }
}

/// sigma_n = 0 and C_w1 = 0 (refused by validate, but must not produce NaN): gd = 0 gives
/// viscosity 0, no division by zero; negative sigma_n counts as 0.
#[test]
fn degenerate_inputs_do_not_divide_by_zero() {
    let m = Vgm {
        c_w1_pa: 0.0,
        ..Preset::Series1.vgm()
    };
    let r = m.response(0.0, 0.0, &fresh(&m));
    assert_eq!((r.viscosity_pa_s, r.tau_pa, r.yielded), (0.0, 0.0, false));
    assert!(m.response(1.0, 0.0, &fresh(&m)).viscosity_pa_s.is_finite());
    let p = Preset::Series1.vgm();
    assert_eq!(
        p.response(0.3, -50.0, &fresh(&p)),
        p.response(0.3, 0.0, &fresh(&p))
    );
    assert!(m.validate().is_err());
}

#[test]
fn presets_are_valid_and_self_consistent() {
    for p in SERIES {
        let m = p.vgm();
        assert_eq!(m.validate(), Ok(()));
        assert!(m.reference_error().unwrap() < 1e-3, "{p:?}");
    }
}

#[test]
fn validation_names_the_key() {
    let base = Preset::Series1.vgm();
    let keys = |m: Vgm| -> Vec<String> {
        m.validate()
            .unwrap_err()
            .into_iter()
            .map(|e| e.key)
            .collect()
    };
    assert_eq!(
        keys(Vgm {
            gamma_dot_f_s: 0.0,
            ..base
        }),
        ["material.gamma_dot_f_s"]
    );
    assert_eq!(
        keys(Vgm {
            kappa: -1.0,
            ..base
        }),
        ["material.kappa"]
    );
    assert_eq!(
        keys(Vgm {
            phi_rad: -0.1,
            ..base
        }),
        ["material.phi_rad"]
    );
    assert_eq!(
        keys(Vgm {
            c_w1_pa: -1.0,
            ..base
        }),
        ["material.c_w1_pa"]
    );
    assert_eq!(
        keys(Vgm {
            eta_pa_s: f64::NAN,
            ..base
        }),
        ["material.eta_pa_s"]
    );
    let e = Vgm {
        theta_f_rad: 1.5,
        ..base
    }
    .validate()
    .unwrap_err();
    assert_eq!(e[0].key, "material.theta_f_rad");
    assert!(e[0].to_string().contains("must be < pi/2"), "{}", e[0]);
    // eta/cos(theta_f) >= C_w1/gamma_dot_f = 2000 Pa*s
    let e = Vgm {
        eta_pa_s: 2000.0,
        ..base
    }
    .validate()
    .unwrap_err();
    assert_eq!(e.len(), 1);
    assert!(e[0]
        .to_string()
        .starts_with("material.eta_pa_s = 2000: eta_pa_s / cos(theta_f_rad)"));
    // reference pair: mismatch and incomplete
    let e = Vgm {
        tau_f_ref_pa: Some(1600.0),
        ..base
    }
    .validate()
    .unwrap_err();
    assert_eq!(e[0].key, "material.tau_f_pa");
    assert!(
        e[0].to_string().contains("Eq. 18 gives 1538.5 Pa"),
        "{}",
        e[0]
    );
    assert_eq!(
        keys(Vgm {
            sigma_n_ref_pa: None,
            ..base
        }),
        ["material.sigma_n_pa"]
    );
    let none = Vgm {
        tau_f_ref_pa: None,
        sigma_n_ref_pa: None,
        ..base
    };
    assert_eq!(none.validate(), Ok(()));
}

fn with(m: Vgm, f: impl FnOnce(&mut VgmOptions)) -> Vgm {
    let mut v = m;
    f(&mut v.options);
    v
}

/// Fails a fresh particle (gd = 2 1/s for 0.5 s: Gamma = 1 after failure) and returns it.
fn failed_after_unit_strain(m: &Vgm, sn: f64) -> VgmState {
    let mut s = fresh(m);
    drive(m, &mut s, 2.0, sn, 1e-3, 500);
    assert!(s.failed && s.ever_failed);
    s
}

/// The stress on a log grid of gd in [1e-6, 1e3] 1/s (and gd = 0) for a fixed state.
fn curve(m: &Vgm, sn: f64, s: &VgmState) -> Vec<(f64, Response)> {
    let mut out = vec![(0.0, m.response(0.0, sn, s))];
    for k in 0..=900 {
        let gd = 10f64.powf(-6.0 + 9.0 * k as f64 / 900.0);
        out.push((gd, m.response(gd, sn, s)));
    }
    out
}

/// Non-decreasing stress along the curve (Fig. 2: the stress grows with the shear rate on
/// every branch; exact, no slack) and tau = eta_app gd (1e-12 relative).
fn assert_monotone(c: &[(f64, Response)], what: &str) {
    for w in c.windows(2) {
        assert!(
            w[1].1.tau_pa >= w[0].1.tau_pa,
            "{what}: not monotone at gd = {}",
            w[1].0
        );
    }
    for (gd, r) in c {
        let tau = r.viscosity_pa_s * gd;
        assert!(
            (r.tau_pa - tau).abs() <= 1e-12 * tau.max(1.0),
            "{what}: gd = {gd}"
        );
    }
}

/// Variant `unloading = "regularised-plug"` (Eq. 17 with a Papanastasiou plug, as Eq. 15 /
/// Fig. 2(a) for Bingham): once failed, tau = tau_f* (1 - exp(-m gd)) + eta_t gd at every
/// shear rate (1e-9 Pa): 0 at rest, slope m tau_f* + eta_t there, monotone, the Eq. 17
/// line tau_f* + eta_t gd beyond gd = 10/m (within tau_f* e^-10), never back on Eq. 19
/// (the particle stays failed while unloading); the plateau tau_f* -> sigma_n tan(phi) +
/// C_w1 (validation.md's last column, 0.01 Pa). At the first failure (gd just above gd_x)
/// the stress drops from tau_f + eta_t gd to tau_f (1 - exp(-m gd)) + eta_t gd (1e-9 Pa).
#[test]
fn variant_regularised_plug_curve() {
    for (p, row) in SERIES.iter().zip(TABLE) {
        let m = with(p.vgm(), |o| o.unloading = Unloading::RegularisedPlug);
        assert_eq!(m.validate(), Ok(()));
        let sn = p.data().sigma_n_pa;
        let mm = m.options.plug_m_s;
        assert_eq!(mm, DEFAULT_PLUG_M_S);
        // first failure
        let gd_x = m.switch_shear_rate(sn, &fresh(&m)) * (1.0 + 1e-6);
        let before = m.response(gd_x, sn, &fresh(&m));
        let mut s = fresh(&m);
        m.advance(&mut s, gd_x, sn, 0.0);
        let after = m.response(gd_x, sn, &s);
        let tau_f = m.tau_f(sn);
        let eta_t = m.eta_t(m.theta_f_rad);
        assert!(
            (before.tau_pa - (tau_f + eta_t * gd_x)).abs() < 1e-9,
            "{p:?}"
        );
        let plug = tau_f * (1.0 - (-mm * gd_x).exp()) + eta_t * gd_x;
        assert!((after.tau_pa - plug).abs() < 1e-9, "{p:?}");
        // the curve of a particle after Gamma = 1
        let s = failed_after_unit_strain(&m, sn);
        let y = row[1];
        let eta_t = row[2];
        let c = curve(&m, sn, &s);
        assert_monotone(&c, "plug");
        for (gd, r) in &c {
            assert!(r.yielded);
            let exact = r.yield_stress_pa * (1.0 - (-mm * gd).exp()) + r.eta_t_pa_s * gd;
            assert!(
                (r.tau_pa - exact).abs() < 1e-9 * exact.max(1.0),
                "{p:?} gd = {gd}"
            );
            if *gd >= 10.0 / mm {
                let line = r.yield_stress_pa + r.eta_t_pa_s * gd;
                assert!((line - r.tau_pa) <= r.yield_stress_pa * (-10.0f64).exp() * 1.0001);
            }
        }
        assert_eq!(c[0].1.tau_pa, 0.0);
        let r0 = &c[0].1;
        assert!((r0.viscosity_pa_s - (mm * r0.yield_stress_pa + r0.eta_t_pa_s)).abs() < 1e-9);
        assert!((r0.yield_stress_pa - y).abs() < TOL && (r0.eta_t_pa_s - eta_t).abs() < TOL);
        eprintln!(
            "{p:?}: first-failure drop {:.1} Pa ({:.1} % of tau_f), plug slope at rest {:.0} Pa s",
            before.tau_pa - after.tau_pa,
            100.0 * (before.tau_pa - after.tau_pa) / tau_f,
            r0.viscosity_pa_s
        );
        // unloading keeps it failed, on the plug
        let mut s2 = s;
        drive(&m, &mut s2, 0.01, sn, 1e-3, 1000);
        assert!(s2.failed, "{p:?}");
        // plateau
        drive(&m, &mut s2, 10.0, sn, 0.1, 2000);
        assert!((m.response(1.0, sn, &s2).yield_stress_pa - row[3]).abs() < TOL);
        assert!(m.max_viscosity(sn) >= mm * m.tau_f(sn) + m.eta_t(m.theta_f_rad));
    }
}

/// Variant `failure_switch = "stress"` (the paper's test tau >= tau_f on the Eq. 19 trial
/// stress): a fresh particle is on Eq. 19 up to gamma_dot_f (tau -> tau_f from below) and
/// on Eq. 17 from there (tau_f + eta_t gamma_dot_f): the stress jumps by eta_t gamma_dot_f
/// (10 %, 18 %, 24 % of tau_f for No. 1-3, 1e-6 relative); the stress is monotone and the
/// viscosity stays below max_viscosity = eta_pre + eta_t(theta_f). A failed particle returns
/// to Eq. 19 below tau_f*/eta_pre (reversible).
#[test]
fn variant_stress_switch_curve() {
    for (p, jump) in SERIES.iter().zip([0.10, 0.18, 0.24]) {
        let m = with(p.vgm(), |o| o.failure_switch = FailureSwitch::Stress);
        let sn = p.data().sigma_n_pa;
        let s = fresh(&m);
        let (tau_f, gd_f) = (m.tau_f(sn), m.gamma_dot_f_s);
        assert!((m.switch_shear_rate(sn, &s) - gd_f).abs() < 1e-12);
        let below = m.response(gd_f * (1.0 - 1e-9), sn, &s);
        let above = m.response(gd_f * (1.0 + 1e-9), sn, &s);
        assert!(!below.yielded && above.yielded, "{p:?}");
        assert!((below.tau_pa - tau_f).abs() < 1e-6 * tau_f);
        let eta_t = m.eta_t(m.theta_f_rad);
        assert!((above.tau_pa - (tau_f + eta_t * gd_f)).abs() < 1e-6 * tau_f);
        let rel = (above.tau_pa - below.tau_pa) / tau_f;
        assert!((rel - jump).abs() < 0.01, "{p:?}: jump {rel}");
        eprintln!(
            "{p:?}: stress-switch jump {:.1} Pa = {:.3} tau_f",
            above.tau_pa - below.tau_pa,
            rel
        );
        let bound = m.max_viscosity(sn);
        assert!((bound - (m.pre_failure_viscosity(sn) + eta_t)).abs() < 1e-9);
        let c = curve(&m, sn, &s);
        assert_monotone(&c, "stress switch");
        assert!(c
            .iter()
            .all(|(_, r)| r.viscosity_pa_s <= bound * (1.0 + 1e-12)));
        // a failed particle unloads to Eq. 19 below tau_f*/eta_pre
        let f = failed_after_unit_strain(&m, sn);
        let gd_s = m.switch_shear_rate(sn, &f);
        let y = m.yield_stress(sn, f.theta_rad);
        assert!((gd_s - y / m.pre_failure_viscosity(sn)).abs() < 1e-12);
        assert!(!m.response(0.99 * gd_s, sn, &f).yielded);
        assert!(m.response(1.01 * gd_s, sn, &f).yielded);
        assert_monotone(&curve(&m, sn, &f), "stress switch, failed");
    }
}

/// Variant `failure = "irreversible"`: once failed the particle stays failed. With the min
/// switch its stress is today's (exactly: Eq. 17 capped at the Eq. 19 slope is the min
/// form); with the stress switch it is min((eta_pre + eta_t) gd, tau_f* + eta_t gd):
/// continuous at gd = tau_f*/eta_pre (1e-9 relative), monotone, never back on Eq. 19.
#[test]
fn variant_irreversible_failure() {
    for p in SERIES {
        let sn = p.data().sigma_n_pa;
        let base = p.vgm();
        let m = with(base, |o| o.failure = Failure::Irreversible);
        let mut s = failed_after_unit_strain(&m, sn);
        let mut s0 = failed_after_unit_strain(&base, sn);
        drive(&m, &mut s, 0.05, sn, 1e-3, 1000);
        drive(&base, &mut s0, 0.05, sn, 1e-3, 1000);
        assert!(s.failed && !s0.failed, "{p:?}");
        assert_eq!(s.theta_rad, s0.theta_rad);
        for (gd, r) in curve(&m, sn, &s) {
            let r0 = base.response(gd, sn, &s0);
            assert_eq!((r.tau_pa, r.viscosity_pa_s), (r0.tau_pa, r0.viscosity_pa_s));
            assert!(r.yielded);
        }
        let ms = with(m, |o| o.failure_switch = FailureSwitch::Stress);
        let f = failed_after_unit_strain(&ms, sn);
        let y = ms.yield_stress(sn, f.theta_rad);
        let (eta_pre, eta_t) = (ms.pre_failure_viscosity(sn), ms.eta_t(f.theta_rad));
        let gd_c = y / eta_pre;
        let lo = ms.response(gd_c * (1.0 - 1e-9), sn, &f);
        let hi = ms.response(gd_c * (1.0 + 1e-9), sn, &f);
        assert!((hi.tau_pa - lo.tau_pa).abs() < 1e-8 * y, "{p:?}");
        let r = ms.response(0.5 * gd_c, sn, &f);
        assert!(r.yielded);
        assert!((r.tau_pa - (eta_pre + eta_t) * 0.5 * gd_c).abs() < 1e-9 * y);
        let c = curve(&ms, sn, &f);
        assert_monotone(&c, "irreversible, stress");
        let bound = ms.max_viscosity(sn);
        assert!(c
            .iter()
            .all(|(_, r)| r.viscosity_pa_s <= bound * (1.0 + 1e-12)));
    }
}

/// Variant `failure_sigma_n = "table2"` (the hybrid reading): at any local sigma_n the fresh
/// particle's failure limit is Table 2's tau_f and its Eq. 19 slope tau_f/gamma_dot_f
/// (7690, 3161, 1888 Pa*s within 0.5 %); the switch (min form) is continuous (1e-8
/// relative); after failure tau_f* uses the local sigma_n: at Table 2's sigma_n and
/// Gamma = 1 it is validation.md's 860.04, 342.55, 229.99 Pa (0.01 Pa), at sigma_n = 1000 Pa
/// and theta = theta_f the local Eq. 18, 872.00, 326.81, 182.26 Pa. Without Table 2's
/// tau_f the variant is refused.
#[test]
fn variant_table2_failure_limit() {
    for ((p, row), slope) in SERIES.iter().zip(TABLE).zip([7690.0, 3161.0, 1888.0]) {
        let m = with(p.vgm(), |o| o.failure_sigma_n = FailureSigmaN::Table2);
        assert_eq!(m.validate(), Ok(()));
        let t2 = p.data().tau_f_pa;
        for sn in [0.0, 500.0, 1000.0, 5000.0] {
            let s = fresh(&m);
            assert_eq!(m.failure_limit(sn), t2);
            let eta_pre = m.pre_failure_viscosity(sn);
            assert!((eta_pre - slope).abs() < 0.005 * slope);
            let r = m.response(0.5 * m.gamma_dot_f_s, sn, &s);
            assert!(!r.yielded);
            assert_eq!(r.yield_stress_pa, t2);
            let gd_x = m.switch_shear_rate(sn, &s);
            let lo = m.response(gd_x * (1.0 - 1e-9), sn, &s);
            let hi = m.response(gd_x * (1.0 + 1e-9), sn, &s);
            assert!(!lo.yielded && hi.yielded);
            assert!((hi.tau_pa - lo.tau_pa).abs() < 1e-8 * t2);
            assert_monotone(&curve(&m, sn, &s), "table2");
        }
        let sn = p.data().sigma_n_pa;
        let f = failed_after_unit_strain(&m, sn);
        assert!((m.response(2.0, sn, &f).yield_stress_pa - row[1]).abs() < TOL);
        let mut f1 = fresh(&m);
        m.advance(&mut f1, 2.0, 1000.0, 0.0);
        assert!(f1.ever_failed);
        assert!((m.response(2.0, 1000.0, &f1).yield_stress_pa - row[0]).abs() < TOL);
        assert_monotone(&curve(&m, 1000.0, &f1), "table2, failed");
        let none = Vgm {
            tau_f_ref_pa: None,
            sigma_n_ref_pa: None,
            ..m
        };
        assert_eq!(
            none.validate().unwrap_err()[0].key,
            "material.failure_sigma_n"
        );
    }
}

/// Variant `shear_clock = "failed-time"` (Eq. 17's t - t_f counting only time in the failed
/// state): a particle failed for Gamma = 1 and then unloaded onto Eq. 19 keeps
/// theta_f exp(-1) (1e-12), so its tau_f* stays validation.md's Gamma = 1 value (0.01 Pa);
/// today's clock decays it further, to theta_f exp(-1.05).
#[test]
fn variant_failed_time_clock() {
    for (p, row) in SERIES.iter().zip(TABLE) {
        let sn = p.data().sigma_n_pa;
        let m = with(p.vgm(), |o| o.shear_clock = ShearClock::FailedTime);
        let mut s = failed_after_unit_strain(&m, sn);
        assert!((s.theta_rad - m.theta_after_strain(1.0)).abs() < 1e-12);
        drive(&m, &mut s, 0.05, sn, 1e-3, 1000);
        assert!(!s.failed);
        assert!(
            (s.theta_rad - m.theta_after_strain(1.0)).abs() < 1e-12,
            "{p:?}"
        );
        assert!((m.yield_stress(sn, s.theta_rad) - row[1]).abs() < TOL);
        let base = p.vgm();
        let mut s0 = failed_after_unit_strain(&base, sn);
        drive(&base, &mut s0, 0.05, sn, 1e-3, 1000);
        assert!((s0.theta_rad - base.theta_after_strain(1.05)).abs() < 1e-12);
        // the curve itself is today's (the clock changes only the state)
        for (gd, r) in curve(&m, sn, &s) {
            assert_eq!(r, base.response(gd, sn, &s));
        }
    }
}

/// Every combination of the variants: tau = eta_app gd, and eta_app <= max_viscosity over a
/// sweep that fails and softens the particle (sigma_n in [0, 5000] Pa; 1e-12 relative).
#[test]
fn variants_bounded_by_max_viscosity() {
    let sigma_max = 5000.0;
    for p in SERIES {
        for sw in [FailureSwitch::Min, FailureSwitch::Stress] {
            for un in [Unloading::PreFailureLine, Unloading::RegularisedPlug] {
                for fa in [Failure::Reversible, Failure::Irreversible] {
                    for fs in [FailureSigmaN::Local, FailureSigmaN::Table2] {
                        let m = with(p.vgm(), |o| {
                            o.failure_switch = sw;
                            o.unloading = un;
                            o.failure = fa;
                            o.failure_sigma_n = fs;
                        });
                        let bound = m.max_viscosity(sigma_max);
                        let mut st = fresh(&m);
                        for k in 0..=300 {
                            let gd = 10f64.powf(-6.0 + 9.0 * k as f64 / 300.0);
                            for j in 0..=10 {
                                let sn = sigma_max * j as f64 / 10.0;
                                let r = m.response(gd, sn, &st);
                                assert!(r.viscosity_pa_s.is_finite() && r.viscosity_pa_s > 0.0);
                                assert!(
                                    r.viscosity_pa_s <= bound * (1.0 + 1e-12),
                                    "{:?} gd={gd} sn={sn}",
                                    m.options
                                );
                                let tau = r.viscosity_pa_s * gd;
                                assert!((r.tau_pa - tau).abs() <= 1e-12 * tau.max(1.0));
                            }
                            m.advance(&mut st, gd, sigma_max, 1e-3);
                        }
                    }
                }
            }
        }
    }
}
