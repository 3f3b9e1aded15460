//! Regularized Herschel-Bulkley model. Cao & Li (2017) cite it (refs. 14-15, de Larrard et al. 1998)
//! without an equation number; here its yield term is regularized exactly like Eq. 15 (Papanastasiou):
//!
//! `tau = tau0 (1 - exp(-beta gamma_dot)) + K gamma_dot^n`, `0 < n <= 2`,
//!
//! which tends to the Herschel-Bulkley law `tau = tau0 + K gamma_dot^n` as `beta gamma_dot` grows.
//!
//! # Regularization of the power-law term
//! For `n < 1` the power-law viscosity `K gamma_dot^(n-1)` is infinite at `gamma_dot = 0`. It is
//! therefore evaluated at `gd_eff = max(gamma_dot, gamma_dot_min)`:
//! `eta_app = tau0 (1 - exp(-beta gd)) / gd + K gd_eff^(n-1)` and `tau = eta_app gd`, so the law is
//! exact for `gamma_dot >= gamma_dot_min` and Newtonian with viscosity `K gamma_dot_min^(n-1)` below
//! it (for `n > 1` the cap only raises a vanishing viscosity to `K gamma_dot_min^(n-1)`; for `n = 1` it
//! has no effect). `gamma_dot_min_s` defaults to [`DEFAULT_GAMMA_DOT_MIN_S`] in case files. Like beta,
//! it sets the viscosity at rest `tau0 beta + K gamma_dot_min^(n-1)` (n <= 1) and so the explicit
//! time step: a smaller `gamma_dot_min` is more faithful and costs a smaller dt. See
//! [`crate::model::rheology::bingham`] for the choice of beta.

use super::bingham::papanastasiou_factor;
use super::bingham::BETA_EXPECTED;
use super::{check_ge0, check_gt0, result, KeyReader, MaterialState, ParamError, Response, RheologyModel};
use super::SeriesData;
use serde::{Deserialize, Serialize};

/// Default `gamma_dot_min_s` (1/s) when a case file gives none.
pub const DEFAULT_GAMMA_DOT_MIN_S: f64 = 1e-3;

/// Regularized Herschel-Bulkley fluid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HerschelBulkley {
    /// Yield stress tau0 (Pa), >= 0.
    pub tau0_pa: f64,
    /// Consistency K (Pa*s^n), > 0.
    pub k_pa_sn: f64,
    /// Flow index n, 0 < n <= 2 (n < 1 shear-thinning, n = 1 Bingham, n > 1 shear-thickening).
    pub n: f64,
    /// Papanastasiou parameter beta (s) of the yield term, > 0.
    pub beta_s: f64,
    /// Shear rate (1/s) below which the power-law viscosity is frozen, > 0.
    pub gamma_dot_min_s: f64,
}

/// The `[material]` keys of `model = "herschel-bulkley"`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HerschelBulkleyConfig {
    pub tau0_pa: Option<f64>,
    pub k_pa_sn: Option<f64>,
    pub n: Option<f64>,
    pub beta_s: Option<f64>,
    pub gamma_dot_min_s: Option<f64>,
}

impl RheologyModel for HerschelBulkley {
    const NAME: &'static str = "herschel-bulkley";
    const KEYS: &'static [&'static str] = &["tau0_pa", "k_pa_sn", "n", "beta_s", "gamma_dot_min_s"];
    type Config = HerschelBulkleyConfig;

    /// With a preset, tau0 is Table 2's Bingham tau0; `gamma_dot_min_s` defaults to
    /// [`DEFAULT_GAMMA_DOT_MIN_S`].
    fn from_config(
        c: &HerschelBulkleyConfig,
        preset: Option<&SeriesData>,
        keys: &mut KeyReader,
    ) -> Self {
        HerschelBulkley {
            tau0_pa: keys.required(
                "tau0_pa",
                c.tau0_pa.or(preset.map(|p| p.tau0_pa)),
                "a number >= 0 (Pa), or a preset",
            ),
            k_pa_sn: keys.required("k_pa_sn", c.k_pa_sn, "a number > 0 (Pa*s^n)"),
            n: keys.required("n", c.n, "a number in (0, 2]"),
            beta_s: keys.required("beta_s", c.beta_s, BETA_EXPECTED),
            gamma_dot_min_s: c.gamma_dot_min_s.unwrap_or(DEFAULT_GAMMA_DOT_MIN_S),
        }
    }

    /// Refuses tau0 < 0, K <= 0, n outside (0, 2], beta <= 0, gamma_dot_min <= 0, non-finite values.
    fn validate(&self) -> Result<(), Vec<ParamError>> {
        let mut errs = Vec::new();
        check_ge0(&mut errs, "material.tau0_pa", self.tau0_pa);
        check_gt0(&mut errs, "material.k_pa_sn", self.k_pa_sn);
        if !(self.n > 0.0 && self.n <= 2.0) {
            errs.push(ParamError::new("material.n", self.n, "must be in (0, 2]"));
        }
        check_gt0(&mut errs, "material.beta_s", self.beta_s);
        check_gt0(&mut errs, "material.gamma_dot_min_s", self.gamma_dot_min_s);
        result(errs)
    }


    #[inline]
    fn response(&self, gamma_dot: f64, _sigma_n_pa: f64, _state: &MaterialState) -> Response {
        HerschelBulkley::response(self, gamma_dot)
    }

    fn max_viscosity(&self, _sigma_n_max_pa: f64) -> f64 {
        HerschelBulkley::max_viscosity(self)
    }
}

impl HerschelBulkley {
    /// `eta_t_pa_s` is the power-law viscosity `K gd_eff^(n-1)`; `yielded` is `tau > tau0`.
    #[inline]
    pub fn response(&self, gamma_dot: f64) -> Response {
        let gd = gamma_dot.abs();
        let gd_eff = gd.max(self.gamma_dot_min_s);
        let eta_k = self.k_pa_sn * gd_eff.powf(self.n - 1.0);
        let viscosity = self.tau0_pa * papanastasiou_factor(self.beta_s, gd) + eta_k;
        let tau = viscosity * gd;
        Response {
            viscosity_pa_s: viscosity,
            tau_pa: tau,
            yield_stress_pa: self.tau0_pa,
            eta_t_pa_s: eta_k,
            yielded: tau > self.tau0_pa,
        }
    }

    /// `tau0 beta + K gamma_dot_min^(n-1)` for n <= 1 (both terms decrease with gamma_dot);
    /// `f64::INFINITY` for n > 1, where `K gamma_dot^(n-1)` is unbounded.
    pub fn max_viscosity(&self) -> f64 {
        if self.n > 1.0 {
            f64::INFINITY
        } else {
            self.tau0_pa * self.beta_s + self.k_pa_sn * self.gamma_dot_min_s.powf(self.n - 1.0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::rheology::Bingham;

    fn hb(n: f64) -> HerschelBulkley {
        HerschelBulkley {
            tau0_pa: 100.0,
            k_pa_sn: 50.0,
            n,
            beta_s: 5.0,
            gamma_dot_min_s: 1e-3,
        }
    }

    /// The regularized HB law computed independently (plain exp and powf) at gd >= gamma_dot_min,
    /// for shear-thinning, linear and thickening n. Tolerance 1e-12 relative (rounding only).
    #[test]
    fn matches_law_at_tabulated_points() {
        for n in [0.3, 0.6, 1.0, 1.5, 2.0] {
            let m = hb(n);
            for gd in [1e-3f64, 1e-2, 0.1, 1.0, 5.0, 50.0] {
                let tau = 100.0 * (1.0 - (-5.0 * gd).exp()) + 50.0 * gd.powf(n);
                let r = m.response(gd);
                assert!((r.tau_pa - tau).abs() <= 1e-12 * tau, "n={n} gd={gd}");
                assert!((r.viscosity_pa_s - tau / gd).abs() <= 1e-12 * tau / gd);
            }
        }
        // hand value: n = 0.5, gd = 4: 100 (1 - e^-20) + 50 * 2 = 199.999999794 Pa (1e-6 Pa)
        assert!((hb(0.5).response(4.0).tau_pa - 199.999_999_794).abs() < 1e-6);
    }

    /// Below gamma_dot_min the power-law viscosity is frozen at K gd_min^(n-1); gd = 0 is finite and
    /// equals tau0 beta + K gd_min^(n-1) = max_viscosity (n <= 1). Tolerance 1e-12 relative.
    #[test]
    fn regularized_below_gamma_dot_min() {
        let m = hb(0.5);
        let frozen = 50.0 * 1e-3f64.powf(-0.5);
        let r0 = m.response(0.0);
        assert_eq!(r0.tau_pa, 0.0);
        assert!((r0.viscosity_pa_s - (100.0 * 5.0 + frozen)).abs() <= 1e-12 * r0.viscosity_pa_s);
        assert_eq!(m.max_viscosity(), r0.viscosity_pa_s);
        for gd in [1e-9, 1e-6, 5e-4] {
            let expected = 100.0 * (-f64::exp_m1(-5.0 * gd)) / gd + frozen;
            let r = m.response(gd);
            assert!((r.viscosity_pa_s - expected).abs() <= 1e-12 * expected);
            assert!((r.eta_t_pa_s - frozen).abs() <= 1e-12 * frozen);
        }
        assert_eq!(hb(1.5).max_viscosity(), f64::INFINITY);
    }

    /// n = 1 is the regularized Bingham law Eq. 15 with eta_b = K (1e-12 relative).
    #[test]
    fn n_one_is_bingham() {
        let b = Bingham {
            tau0_pa: 100.0,
            eta_b_pa_s: 50.0,
            beta_s: 5.0,
        };
        for gd in [0.0, 1e-4, 0.3, 7.0] {
            let (h, b) = (hb(1.0).response(gd), b.response(gd));
            assert!((h.viscosity_pa_s - b.viscosity_pa_s).abs() <= 1e-12 * b.viscosity_pa_s);
        }
    }

    /// Large beta: tends to tau0 + K gd^n, the gap being tau0 exp(-beta gd) (1e-9 Pa).
    #[test]
    fn approaches_unregularized_hb_for_large_beta() {
        for gd in [0.01f64, 0.5, 3.0] {
            for beta in [10.0, 1e3, 1e5] {
                let m = HerschelBulkley {
                    beta_s: beta,
                    ..hb(0.5)
                };
                let exact = 100.0 + 50.0 * gd.sqrt();
                let gap = exact - m.response(gd).tau_pa;
                assert!(
                    (gap - 100.0 * (-beta * gd).exp()).abs() < 1e-9,
                    "gd={gd} beta={beta}"
                );
            }
        }
    }

    #[test]
    fn validation_names_the_key() {
        for n in [0.0, -0.5, 2.01, f64::NAN] {
            let e = hb(n).validate().unwrap_err();
            assert_eq!(e.len(), 1);
            assert_eq!(e[0].key, "material.n");
        }
        assert_eq!(
            hb(2.5).validate().unwrap_err()[0].to_string(),
            "material.n = 2.5: must be in (0, 2]"
        );
        assert!(hb(2.0).validate().is_ok());
        let bad = HerschelBulkley {
            k_pa_sn: -3.0,
            gamma_dot_min_s: 0.0,
            ..hb(0.5)
        };
        let keys: Vec<_> = bad
            .validate()
            .unwrap_err()
            .into_iter()
            .map(|e| e.key)
            .collect();
        assert_eq!(keys, ["material.k_pa_sn", "material.gamma_dot_min_s"]);
    }
}
