//! A toy model that shows the seam (test builds only): a Newtonian fluid whose viscosity grows
//! with a structural parameter lambda, `eta = mu (1 + lambda)`, lambda relaxing towards 1 at rest
//! and broken down by shear, `d lambda / dt = (1 - lambda) / t_rest - b gamma_dot lambda`
//! (a Moore-type thixotropy, not from Cao & Li). It is this one file plus its line in
//! `register_models!`; its tests read it from a case table, advance it and write its state field.

use super::{
    check_gt0, result, KeyReader, MaterialState, ParamError, Response, RheologyModel, SeriesData,
    StateField, StateSlot,
};
use serde::{Deserialize, Serialize};

/// The toy thixotropic fluid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ToyThixotropic {
    /// Viscosity of the fully broken structure (Pa*s), > 0.
    pub mu_pa_s: f64,
    /// Rebuild time at rest t_rest (s), > 0.
    pub rest_time_s: f64,
    /// Breakdown coefficient b (dimensionless), > 0.
    pub breakdown: f64,
}

/// Its `[material]` keys.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToyThixotropicConfig {
    pub mu_pa_s: Option<f64>,
    pub rest_time_s: Option<f64>,
    pub breakdown: Option<f64>,
}

impl RheologyModel for ToyThixotropic {
    const NAME: &'static str = "toy-thixotropic";
    const KEYS: &'static [&'static str] = &["mu_pa_s", "rest_time_s", "breakdown"];
    const STATE: &'static [StateField] = &[StateField {
        name: "lambda",
        unit: "1",
        slot: StateSlot::Real(0),
        vtu_name: Some("lambda"),
    }];
    const HAS_YIELD_STRESS: bool = false;
    type Config = ToyThixotropicConfig;

    fn from_config(c: &Self::Config, _preset: Option<&SeriesData>, keys: &mut KeyReader) -> Self {
        ToyThixotropic {
            mu_pa_s: keys.required("mu_pa_s", c.mu_pa_s, "a number > 0 (Pa*s)"),
            rest_time_s: keys.required("rest_time_s", c.rest_time_s, "a number > 0 (s)"),
            breakdown: keys.required("breakdown", c.breakdown, "a number > 0"),
        }
    }

    fn validate(&self) -> Result<(), Vec<ParamError>> {
        let mut errs = Vec::new();
        check_gt0(&mut errs, "material.mu_pa_s", self.mu_pa_s);
        check_gt0(&mut errs, "material.rest_time_s", self.rest_time_s);
        check_gt0(&mut errs, "material.breakdown", self.breakdown);
        result(errs)
    }

    fn response(&self, gamma_dot: f64, _sigma_n_pa: f64, state: &MaterialState) -> Response {
        let eta = self.mu_pa_s * (1.0 + state.reals[0]);
        Response {
            viscosity_pa_s: eta,
            tau_pa: eta * gamma_dot.abs(),
            yield_stress_pa: 0.0,
            eta_t_pa_s: eta,
            yielded: true,
        }
    }

    /// lambda <= 1 at all times, so `2 mu` bounds the viscosity.
    fn max_viscosity(&self, _sigma_n_max_pa: f64) -> f64 {
        2.0 * self.mu_pa_s
    }

    /// Explicit Euler step of the lambda equation.
    fn advance(&self, state: &mut MaterialState, gamma_dot: f64, _sigma_n_pa: f64, dt_s: f64) {
        let l = state.reals[0];
        let rate = (1.0 - l) / self.rest_time_s - self.breakdown * gamma_dot.abs() * l;
        state.reals[0] = (l + rate * dt_s).clamp(0.0, 1.0);
    }

    /// Fully built structure, lambda = 1.
    fn initial_state(&self) -> MaterialState {
        MaterialState {
            reals: [1.0],
            flags: 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::io::run_output::ModelFields;
    use crate::model::material::MaterialConfig;
    use crate::model::rheology::{ModelKind, Rheology};

    fn toy() -> Rheology {
        let c: MaterialConfig = toml::from_str(
            "model = \"toy-thixotropic\"\ndensity_kg_m3 = 1000.0\nmu_pa_s = 2.0\nrest_time_s = 10.0\nbreakdown = 0.5\n",
        )
        .expect("the toy's keys read");
        c.build().expect("builds").0
    }

    /// Registered by one line: its name reads from `model`, its own keys from the table, a key of
    /// another model is refused, and its state field is the snapshot's `lambda` after `eta_t`.
    #[test]
    fn one_file_and_one_line() {
        let m = toy();
        assert_eq!(m.name(), "toy-thixotropic");
        assert!(ModelKind::all().contains(&m.kind()));
        assert!(m.has_state() && !m.uses_sigma_n());
        let names = ModelFields::of(&m).names();
        assert_eq!(&names[names.len() - 2..], ["lambda", "id"]);
        let c: MaterialConfig = toml::from_str(
            "model = \"toy-thixotropic\"\ndensity_kg_m3 = 1000.0\nmu_pa_s = 2.0\nrest_time_s = 10.0\nbreakdown = 0.5\nkappa = 1.0\n",
        )
        .expect("kappa is a key of vgm");
        assert_eq!(c.build().unwrap_err()[0].key, "material.kappa");
    }

    /// eta = mu (1 + lambda): 4 Pa*s at rest (lambda = 1); under gamma_dot = 10 1/s lambda decays
    /// to its equilibrium 1 / (1 + b gd t_rest) = 1/51 (within 1e-6 after 200 s at dt = 0.01 s).
    #[test]
    fn structure_breaks_down_under_shear() {
        let m = toy();
        let mut s = m.initial_state();
        assert_eq!(m.response(1.0, 0.0, &s).viscosity_pa_s, 4.0);
        for _ in 0..20_000 {
            m.advance(&mut s, 10.0, 0.0, 0.01);
        }
        let field = m.state_fields()[0];
        assert!((field.get(&s) - 1.0 / 51.0).abs() < 1e-6, "{}", field.get(&s));
        assert!(m.response(1.0, 0.0, &s).viscosity_pa_s <= m.max_viscosity(0.0));
    }
}
