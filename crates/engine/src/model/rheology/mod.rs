//! Rheology models of fresh concrete and mortar, after Cao & Li (2017), Cem. Concr. Res. 100:263-274,
//! Sections 2.5 and 4.2: the Bingham law (Eq. 13) in its Papanastasiou-regularized form (Eq. 15), a
//! regularized Herschel-Bulkley law (the paper's refs. 14-15, no equation number), the simplified VGM
//! model (Eqs. 17, 18, 19 with the per-particle contact-angle update of Eq. 26), and a Newtonian fluid.
//!
//! # Contract with the SPH engine
//! Per particle and step the engine computes the strain-rate invariant `gamma_dot` of Eq. 14 (1/s,
//! `>= 0`), a normal stress `sigma_n_pa` (Pa, `>= 0`; only VGM reads it, negative values are treated as
//! 0, i.e. no frictional strength in tension) and the step `dt_s`. It then calls
//! [`Rheology::response`] (pure, no allocation) and uses the apparent viscosity
//! `eta_app = tau / gamma_dot` ([`Response::viscosity_pa_s`]) in the deviatoric stress
//! `tau_ij = 2 eta_app D_ij`. Once a step is accepted it calls [`Rheology::advance`] on the particle's
//! [`MaterialState`] (only VGM has state: the failure flag and the contact angle theta of Eq. 17/26).
//! [`Rheology::max_viscosity`] bounds `eta_app` from above for the explicit viscous time-step limit
//! (`dt <= 0.125 h^2 rho / eta_max`, validation.md section 1).
//!
//! Case files give a `[material]` table, read into [`MaterialConfig`] and turned into a model by
//! [`MaterialConfig::build`], which resolves the Table 1/Table 2 presets ([`Preset`]) and reports
//! every missing or bad parameter at once as [`ParamError`]s.

pub mod bingham;
pub mod herschel_bulkley;
pub mod newtonian;
pub mod presets;
pub mod vgm;

pub use bingham::Bingham;
pub use herschel_bulkley::HerschelBulkley;
pub use newtonian::Newtonian;
pub use presets::{MaterialConfig, ModelKind, Preset, SeriesData, SlipPreset};
pub use vgm::Vgm;

use std::fmt;

/// Per-particle material state carried from step to step (only VGM uses it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MaterialState {
    /// Current mean particle contact angle theta (rad); theta_f until the particle first fails.
    pub theta_rad: f64,
    /// The particle was on the yielded (Eq. 17) branch in the last accepted step.
    pub failed: bool,
    /// The particle has failed at least once; from then on theta decays with its shear strain.
    pub ever_failed: bool,
}

/// What a model says at one particle.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Response {
    /// Apparent viscosity eta_app = tau / gamma_dot (Pa*s); finite at gamma_dot = 0.
    pub viscosity_pa_s: f64,
    /// Shear stress invariant tau (Pa) of Eq. 14.
    pub tau_pa: f64,
    /// tau0 (Bingham, Herschel-Bulkley), or for VGM tau_f before the first failure, tau_f* after.
    pub yield_stress_pa: f64,
    /// Plastic viscosity of the yielded branch (eta_b, K*gd_eff^(n-1), eta/cos(theta), mu).
    pub eta_t_pa_s: f64,
    /// The particle is on the yielded (flowing) branch.
    pub yielded: bool,
}

/// A rheological model, as chosen by the case file.
#[derive(Clone, Debug, PartialEq)]
pub enum Rheology {
    Newtonian(Newtonian),
    Bingham(Bingham),
    HerschelBulkley(HerschelBulkley),
    Vgm(Vgm),
}

impl Rheology {
    /// State of a particle at rest that has never failed: theta = theta_f for VGM, 0 otherwise.
    pub fn initial_state(&self) -> MaterialState {
        let theta_rad = match self {
            Rheology::Vgm(m) => m.theta_f_rad,
            _ => 0.0,
        };
        MaterialState {
            theta_rad,
            failed: false,
            ever_failed: false,
        }
    }

    /// The model's stress and apparent viscosity at one particle. Pure; no allocation.
    #[inline]
    pub fn response(&self, gamma_dot: f64, sigma_n_pa: f64, state: &MaterialState) -> Response {
        match self {
            Rheology::Newtonian(m) => m.response(gamma_dot),
            Rheology::Bingham(m) => m.response(gamma_dot),
            Rheology::HerschelBulkley(m) => m.response(gamma_dot),
            Rheology::Vgm(m) => m.response(gamma_dot, sigma_n_pa, state),
        }
    }

    /// Advances the state over one step after the engine accepted it (VGM failure check and
    /// contact-angle decay, Eq. 26); a no-op for the state-less models.
    #[inline]
    pub fn advance(&self, state: &mut MaterialState, gamma_dot: f64, sigma_n_pa: f64, dt_s: f64) {
        if let Rheology::Vgm(m) = self {
            m.advance(state, gamma_dot, sigma_n_pa, dt_s);
        }
    }

    /// Upper bound of the apparent viscosity over all gamma_dot >= 0 and 0 <= sigma_n <=
    /// sigma_n_max (for the explicit viscous time-step limit). `f64::INFINITY` for a shear-thickening
    /// Herschel-Bulkley fluid (n > 1), whose viscosity grows without bound with gamma_dot: the engine
    /// must then bound it by the largest viscosity actually returned in the step.
    pub fn max_viscosity(&self, sigma_n_max_pa: f64) -> f64 {
        match self {
            Rheology::Newtonian(m) => m.max_viscosity(),
            Rheology::Bingham(m) => m.max_viscosity(),
            Rheology::HerschelBulkley(m) => m.max_viscosity(),
            Rheology::Vgm(m) => m.max_viscosity(sigma_n_max_pa),
        }
    }

    /// Whether [`Rheology::advance`] does anything (only VGM carries a state): the engine may
    /// skip the per-step pass over the particles.
    pub fn has_state(&self) -> bool {
        matches!(self, Rheology::Vgm(_))
    }

    /// Whether [`Rheology::response`] depends on sigma_n (only VGM): the engine may skip computing it.
    pub fn uses_sigma_n(&self) -> bool {
        matches!(self, Rheology::Vgm(_))
    }

    /// The case-file name of the model ("newtonian", "bingham", "herschel-bulkley", "vgm").
    pub fn name(&self) -> &'static str {
        match self {
            Rheology::Newtonian(_) => "newtonian",
            Rheology::Bingham(_) => "bingham",
            Rheology::HerschelBulkley(_) => "herschel-bulkley",
            Rheology::Vgm(_) => "vgm",
        }
    }

    /// Checks the parameters; every problem is reported, keyed as in the case file (`material.*`).
    pub fn validate(&self) -> Result<(), Vec<ParamError>> {
        match self {
            Rheology::Newtonian(m) => m.validate(),
            Rheology::Bingham(m) => m.validate(),
            Rheology::HerschelBulkley(m) => m.validate(),
            Rheology::Vgm(m) => m.validate(),
        }
    }
}

/// A parameter that is missing or out of its allowed range.
///
/// Displays as `material.beta_s = -1: must be > 0`, or for a missing key (built by
/// [`ParamError::missing`], `value` is NaN) as `material.beta_s: missing; expected a number > 0 (1/s)`.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamError {
    pub key: String,
    pub value: f64,
    pub allowed: String,
}

const MISSING: &str = "missing; expected ";

impl ParamError {
    pub fn new(key: impl Into<String>, value: f64, allowed: impl Into<String>) -> Self {
        ParamError {
            key: key.into(),
            value,
            allowed: allowed.into(),
        }
    }

    /// A required key that is absent; `expected` says what it should be.
    pub fn missing(key: impl Into<String>, expected: &str) -> Self {
        ParamError {
            key: key.into(),
            value: f64::NAN,
            allowed: format!("{MISSING}{expected}"),
        }
    }

    /// Whether this error reports an absent key rather than a bad value.
    pub fn is_missing(&self) -> bool {
        self.value.is_nan() && self.allowed.starts_with(MISSING)
    }
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_missing() {
            write!(f, "{}: {}", self.key, self.allowed)
        } else {
            write!(f, "{} = {}: {}", self.key, self.value, self.allowed)
        }
    }
}

impl std::error::Error for ParamError {}

/// Pushes an error unless `v` is finite and > 0; returns whether it was.
pub(crate) fn check_gt0(errs: &mut Vec<ParamError>, key: &str, v: f64) -> bool {
    let ok = v.is_finite() && v > 0.0;
    if !ok {
        let allowed = if v.is_finite() {
            "must be > 0"
        } else {
            "must be finite and > 0"
        };
        errs.push(ParamError::new(key, v, allowed));
    }
    ok
}

/// Pushes an error unless `v` is finite and >= 0; returns whether it was.
pub(crate) fn check_ge0(errs: &mut Vec<ParamError>, key: &str, v: f64) -> bool {
    let ok = v.is_finite() && v >= 0.0;
    if !ok {
        let allowed = if v.is_finite() {
            "must be >= 0"
        } else {
            "must be finite and >= 0"
        };
        errs.push(ParamError::new(key, v, allowed));
    }
    ok
}

pub(crate) fn result(errs: Vec<ParamError>) -> Result<(), Vec<ParamError>> {
    if errs.is_empty() {
        Ok(())
    } else {
        Err(errs)
    }
}

#[cfg(test)]
mod tests {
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
            assert!(!s.failed && !s.ever_failed);
            match &m {
                Rheology::Vgm(v) => {
                    assert_eq!(s.theta_rad, v.theta_f_rad);
                    assert!(m.uses_sigma_n());
                }
                _ => {
                    assert_eq!(s.theta_rad, 0.0);
                    assert!(!m.uses_sigma_n());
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
}

/// Table 2's sigma_n less the overburden of the rheometer's 100 mm sample (Pa), the mean of the
/// three series rounded (`forces::sigma_n`).
pub const TABLE2_SURCHARGE_PA: f64 = 252.0;

/// The reading of sigma_n, the normal stress on the shear plane of the pressure-dependent
/// rheology (VGM, Eqs. 17-18); computed per particle by `forces::sigma_n`.
#[derive(Clone, Copy, Debug, PartialEq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SigmaNMode {
    /// rho0 |g| times the depth below the free surface above the particle.
    #[default]
    Overburden,
    /// The smoothed compressive pressure, clamped at >= 0.
    Pressure,
    /// One value (Pa) for every particle, as in a rheometer under a set normal load (simple
    /// shear tests); `sigma_n = { uniform_pa = 1000.0 }`.
    #[serde(rename = "uniform_pa")]
    UniformPa(f64),
    /// Table 2's constant: the material's reference sigma_n everywhere.
    Table2,
    /// The overburden plus [`TABLE2_SURCHARGE_PA`].
    OverburdenSurcharge,
}

impl SigmaNMode {
    /// The constant of `table2` for this material (the VGM reference sigma_n), if any.
    pub fn table2_pa(rheology: &Rheology) -> Option<f64> {
        match rheology {
            Rheology::Vgm(v) => v.sigma_n_ref_pa,
            _ => None,
        }
    }

    /// A problem of this mode with the material, for the case check.
    pub fn check(&self, rheology: &Rheology) -> Option<String> {
        (*self == SigmaNMode::Table2
            && rheology.uses_sigma_n()
            && Self::table2_pa(rheology).is_none())
        .then(|| {
            "= \"table2\": the material has no Table 2 sigma_n (give a preset, or material.sigma_n_pa with tau_f_pa)".into()
        })
    }
}
