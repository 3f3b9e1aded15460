//! Newtonian fluid, `tau = mu * gamma_dot` with the invariants of Eq. 14: the Bingham law of Eq. 13
//! with tau0 = 0. Not used by Cao & Li (2017) for mortar; it is the model of the start-up Poiseuille
//! and dam-break checks (validation.md sections 2.2 and 2.4).

use super::{check_gt0, result, KeyReader, MaterialState, ParamError, Response, RheologyModel};
use super::SeriesData;
use serde::{Deserialize, Serialize};

/// Constant viscosity `mu_pa_s` (Pa*s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Newtonian {
    pub mu_pa_s: f64,
}

/// The `[material]` keys of `model = "newtonian"`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NewtonianConfig {
    pub mu_pa_s: Option<f64>,
}

impl RheologyModel for Newtonian {
    const NAME: &'static str = "newtonian";
    const KEYS: &'static [&'static str] = &["mu_pa_s"];
    const HAS_YIELD_STRESS: bool = false;
    type Config = NewtonianConfig;

    /// `mu_pa_s` is required (no preset gives it).
    fn from_config(c: &NewtonianConfig, _preset: Option<&SeriesData>, keys: &mut KeyReader) -> Self {
        Newtonian {
            mu_pa_s: keys.required("mu_pa_s", c.mu_pa_s, "a number > 0 (Pa*s)"),
        }
    }

    /// Refuses a viscosity that is not finite and > 0.
    fn validate(&self) -> Result<(), Vec<ParamError>> {
        let mut errs = Vec::new();
        check_gt0(&mut errs, "material.mu_pa_s", self.mu_pa_s);
        result(errs)
    }

    #[inline]
    fn response(&self, gamma_dot: f64, _sigma_n_pa: f64, _state: &MaterialState) -> Response {
        Newtonian::response(self, gamma_dot)
    }

    fn max_viscosity(&self, _sigma_n_max_pa: f64) -> f64 {
        Newtonian::max_viscosity(self)
    }
}

impl Newtonian {

    /// `eta_app = mu` at every gamma_dot; a Newtonian fluid has no unyielded state (`yielded` is
    /// always true, `yield_stress_pa` is 0, `eta_t_pa_s` is mu).
    #[inline]
    pub fn response(&self, gamma_dot: f64) -> Response {
        Response {
            viscosity_pa_s: self.mu_pa_s,
            tau_pa: self.mu_pa_s * gamma_dot.abs(),
            yield_stress_pa: 0.0,
            eta_t_pa_s: self.mu_pa_s,
            yielded: true,
        }
    }

    /// mu.
    pub fn max_viscosity(&self) -> f64 {
        self.mu_pa_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// tau = mu * gamma_dot exactly (definition; tolerance: 1 ulp-level, 1e-15 relative).
    #[test]
    fn stress_is_linear() {
        let m = Newtonian { mu_pa_s: 1e-3 };
        for gd in [0.0, 1e-6, 0.5, 3.0, 1e4] {
            let r = m.response(gd);
            assert_eq!(r.viscosity_pa_s, 1e-3);
            assert!((r.tau_pa - 1e-3 * gd).abs() <= 1e-15 * (1e-3 * gd));
            assert!(r.yielded);
        }
        assert_eq!(m.max_viscosity(), 1e-3);
    }

    #[test]
    fn refuses_nonpositive_viscosity() {
        for mu in [0.0, -1.0, f64::NAN] {
            let e = Newtonian { mu_pa_s: mu }.validate().unwrap_err();
            assert_eq!(e.len(), 1);
            assert_eq!(e[0].key, "material.mu_pa_s");
        }
        assert_eq!(
            Newtonian { mu_pa_s: -1.0 }.validate().unwrap_err()[0].to_string(),
            "material.mu_pa_s = -1: must be > 0"
        );
    }
}
