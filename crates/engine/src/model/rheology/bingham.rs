//! Regularized Bingham model of Papanastasiou, Eq. 15 of Cao & Li (2017), which tends to the Bingham
//! law of Eq. 13 (`tau = tau0 + eta_b gamma_dot` above the yield stress) as `beta * gamma_dot` grows:
//!
//! `tau = (eta_b + tau0 (1 - exp(-beta gamma_dot)) / gamma_dot) gamma_dot`, so
//! `eta_app = eta_b + tau0 (1 - exp(-beta gamma_dot)) / gamma_dot`.
//!
//! `1 - exp(-x)` is evaluated as `-exp_m1(-x)` (no cancellation at small x), and below
//! `x = beta gamma_dot = 1e-5` by its Taylor series, so that `gamma_dot = 0` gives the finite limit
//! `eta_app(0) = eta_b + tau0 beta` (the "viscosity at rest") without a division by zero.
//!
//! # Choosing beta (the paper gives no value)
//! The Bingham stress is approached to within `tau0 exp(-beta gamma_dot)`: with
//! `beta gamma_dot >= 5` the yield part is within 0.7 % of tau0. So pick `beta ~ 5 / gamma_dot_typ`
//! for the smallest shear rate whose flow must be Bingham-like (`beta gamma_dot_typ >> 1`). But the
//! viscosity at rest `eta_b + beta tau0` is the largest viscosity of the model
//! ([`Bingham::max_viscosity`]) and sets the explicit viscous time step
//! (`dt <= 0.125 h^2 rho / eta_max`): a larger beta gives a sharper yield and a proportionally smaller
//! dt. Example, series No. 1 of Table 2 (tau0 = 1254 Pa, eta_b = 833 Pa*s): beta = 5 s gives
//! eta_max = 7103 Pa*s, close to the VGM pre-failure slope 7692 Pa*s (Eq. 19), so both models then
//! run at about the same dt.

use super::{check_ge0, check_gt0, result, KeyReader, MaterialState, ParamError, Response, RheologyModel};
use super::SeriesData;
use serde::{Deserialize, Serialize};

/// Papanastasiou-regularized Bingham fluid (Eq. 15).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bingham {
    /// Yield stress tau0 (Pa), >= 0.
    pub tau0_pa: f64,
    /// Plastic viscosity eta_b (Pa*s), > 0.
    pub eta_b_pa_s: f64,
    /// Regularization parameter beta (s), > 0; see the module docs.
    pub beta_s: f64,
}

/// `(1 - exp(-beta gamma_dot)) / gamma_dot` for `gamma_dot >= 0`, with the limit `beta` at 0.
/// Shared by Eq. 15 and the Herschel-Bulkley yield term.
#[inline]
pub fn papanastasiou_factor(beta_s: f64, gamma_dot: f64) -> f64 {
    let x = beta_s * gamma_dot;
    if x < 1e-5 {
        // 1 - x/2 + x^2/6 - ...: truncation error below x^3/24 < 5e-17 relative
        beta_s * (1.0 - x * (0.5 - x / 6.0))
    } else {
        -f64::exp_m1(-x) / gamma_dot
    }
}

/// The `[material]` keys of `model = "bingham"`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BinghamConfig {
    pub tau0_pa: Option<f64>,
    pub eta_b_pa_s: Option<f64>,
    pub beta_s: Option<f64>,
}

/// What `beta_s` should be, for "missing" messages (Bingham and Herschel-Bulkley).
pub(crate) const BETA_EXPECTED: &str =
    "a number > 0 (s), the Eq. 15 regularization (no preset gives it)";

impl RheologyModel for Bingham {
    const NAME: &'static str = "bingham";
    const KEYS: &'static [&'static str] = &["tau0_pa", "eta_b_pa_s", "beta_s"];
    type Config = BinghamConfig;

    /// tau0 and eta_b from the keys or Table 2; beta always from the keys.
    fn from_config(c: &BinghamConfig, preset: Option<&SeriesData>, keys: &mut KeyReader) -> Self {
        Bingham {
            tau0_pa: keys.required(
                "tau0_pa",
                c.tau0_pa.or(preset.map(|p| p.tau0_pa)),
                "a number >= 0 (Pa), or a preset",
            ),
            eta_b_pa_s: keys.required(
                "eta_b_pa_s",
                c.eta_b_pa_s.or(preset.map(|p| p.eta_b_pa_s)),
                "a number > 0 (Pa*s), or a preset",
            ),
            beta_s: keys.required("beta_s", c.beta_s, BETA_EXPECTED),
        }
    }

    /// Refuses tau0 < 0, eta_b <= 0, beta <= 0 and non-finite values.
    fn validate(&self) -> Result<(), Vec<ParamError>> {
        let mut errs = Vec::new();
        check_ge0(&mut errs, "material.tau0_pa", self.tau0_pa);
        check_gt0(&mut errs, "material.eta_b_pa_s", self.eta_b_pa_s);
        check_gt0(&mut errs, "material.beta_s", self.beta_s);
        result(errs)
    }

    #[inline]
    fn response(&self, gamma_dot: f64, _sigma_n_pa: f64, _state: &MaterialState) -> Response {
        Bingham::response(self, gamma_dot)
    }

    fn max_viscosity(&self, _sigma_n_max_pa: f64) -> f64 {
        Bingham::max_viscosity(self)
    }
}

impl Bingham {

    /// Eq. 15. `yielded` is `tau > tau0` (the stress exceeds the Bingham yield stress of Eq. 13; the
    /// regularized law itself has no sharp switch), `yield_stress_pa` = tau0, `eta_t_pa_s` = eta_b.
    #[inline]
    pub fn response(&self, gamma_dot: f64) -> Response {
        let gd = gamma_dot.abs();
        let viscosity = self.eta_b_pa_s + self.tau0_pa * papanastasiou_factor(self.beta_s, gd);
        let tau = viscosity * gd;
        Response {
            viscosity_pa_s: viscosity,
            tau_pa: tau,
            yield_stress_pa: self.tau0_pa,
            eta_t_pa_s: self.eta_b_pa_s,
            yielded: tau > self.tau0_pa,
        }
    }

    /// `eta_b + tau0 beta`, the viscosity at rest (eta_app decreases monotonically with gamma_dot).
    pub fn max_viscosity(&self) -> f64 {
        self.eta_b_pa_s + self.tau0_pa * self.beta_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table 2 series No. 1 Bingham parameters with beta = 5 s.
    fn series1() -> Bingham {
        Bingham {
            tau0_pa: 1254.0,
            eta_b_pa_s: 833.0,
            beta_s: 5.0,
        }
    }

    /// Eq. 15 evaluated independently with the plain `exp` (source: Cao & Li 2017 Eq. 15).
    /// Tolerance 1e-12 relative: the two evaluations differ only by the rounding of 1 - exp(-x),
    /// at most ~1e-14 relative for x >= 5e-3.
    #[test]
    fn matches_eq15_at_tabulated_points() {
        let m = series1();
        for gd in [1e-3f64, 1e-2, 0.1, 0.2, 1.0, 3.0, 10.0, 100.0] {
            let eta = 833.0 + 1254.0 * (1.0 - (-5.0 * gd).exp()) / gd;
            let tau = eta * gd;
            let r = m.response(gd);
            assert!((r.viscosity_pa_s - eta).abs() <= 1e-12 * eta, "gd={gd}");
            assert!((r.tau_pa - tau).abs() <= 1e-12 * tau, "gd={gd}");
            assert_eq!(r.yield_stress_pa, 1254.0);
            assert_eq!(r.eta_t_pa_s, 833.0);
        }
        // one hand value: gd = 1/s, eta = 833 + 1254 (1 - e^-5) = 2078.5506 Pa*s (1e-4 Pa*s)
        assert!((m.response(1.0).viscosity_pa_s - 2_078.550_6).abs() < 1e-4);
    }

    /// gamma_dot -> 0: eta_app -> eta_b + tau0 beta (limit of Eq. 15), tau -> 0, no NaN at 0.
    /// Tolerance: exact at 0; 1e-12 relative at gd = 1e-15 (the limit's slope is -tau0 beta^2/2).
    #[test]
    fn limit_at_zero_shear_rate() {
        let m = series1();
        let r0 = m.response(0.0);
        assert_eq!(r0.viscosity_pa_s, 833.0 + 1254.0 * 5.0);
        assert_eq!(r0.tau_pa, 0.0);
        assert!(!r0.yielded);
        assert_eq!(m.max_viscosity(), r0.viscosity_pa_s);
        let r = m.response(1e-15);
        assert!((r.viscosity_pa_s - r0.viscosity_pa_s).abs() <= 1e-12 * r0.viscosity_pa_s);
    }

    /// The Taylor branch agrees with -exp_m1(-x)/gd just below its switch x = 1e-5 and far below
    /// (tolerance 1e-15 relative: both are accurate to a few ulp there).
    #[test]
    fn small_x_series_matches_exp_m1() {
        let beta = 2.0;
        for x in [0.999_999_9e-5, 1e-7, 1e-10] {
            let gd = x / beta;
            let exact = -f64::exp_m1(-x) / gd;
            assert!(
                (papanastasiou_factor(beta, gd) - exact).abs() <= 1e-15 * beta,
                "x={x}"
            );
        }
    }

    /// Large beta: Eq. 15 tends to the Bingham law Eq. 13, tau = tau0 + eta_b gd, and the gap is
    /// exactly tau0 exp(-beta gd) (tolerance 1e-9 Pa on the gap, 1e-12 relative for beta gd >= 40).
    #[test]
    fn approaches_eq13_for_large_beta() {
        for gd in [0.01, 0.1, 1.0, 10.0] {
            let bingham13 = 1254.0 + 833.0 * gd;
            let mut last_gap = f64::INFINITY;
            for beta in [1.0, 10.0, 100.0, 1e3, 1e4] {
                let m = Bingham {
                    beta_s: beta,
                    ..series1()
                };
                let gap = bingham13 - m.response(gd).tau_pa;
                assert!(
                    (gap - 1254.0 * (-beta * gd).exp()).abs() < 1e-9,
                    "gd={gd} beta={beta}"
                );
                assert!(gap >= -1e-9 && gap <= last_gap + 1e-9, "rounding only");
                last_gap = gap;
                if beta * gd >= 40.0 {
                    assert!(gap.abs() <= 1e-12 * bingham13);
                    assert!(m.response(gd).yielded);
                }
            }
        }
    }

    #[test]
    fn validation_names_the_key() {
        let bad = Bingham {
            tau0_pa: -1.0,
            eta_b_pa_s: 0.0,
            beta_s: -1.0,
        };
        let msgs: Vec<String> = bad
            .validate()
            .unwrap_err()
            .iter()
            .map(|e| e.to_string())
            .collect();
        assert_eq!(
            msgs,
            [
                "material.tau0_pa = -1: must be >= 0",
                "material.eta_b_pa_s = 0: must be > 0",
                "material.beta_s = -1: must be > 0",
            ]
        );
        assert!(series1().validate().is_ok());
        assert!(Bingham {
            tau0_pa: 0.0,
            ..series1()
        }
        .validate()
        .is_ok());
    }
}
