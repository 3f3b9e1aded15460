//! TEMPORARY stub (Newtonian only) until the rheology module lands.
use serde::Deserialize;

#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct MaterialState { pub theta_rad: f64, pub failed: bool, pub ever_failed: bool }
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Response { pub viscosity_pa_s: f64, pub tau_pa: f64, pub yield_stress_pa: f64, pub eta_t_pa_s: f64, pub yielded: bool }
#[derive(Clone, Debug, PartialEq)]
pub struct Newtonian { pub mu_pa_s: f64 }
#[derive(Clone, Debug, PartialEq)]
pub enum Rheology { Newtonian(Newtonian) }
impl Rheology {
    pub fn initial_state(&self) -> MaterialState { MaterialState::default() }
    #[inline]
    pub fn response(&self, gamma_dot: f64, _s: f64, _st: &MaterialState) -> Response {
        let Rheology::Newtonian(n) = self;
        Response { viscosity_pa_s: n.mu_pa_s, tau_pa: n.mu_pa_s * gamma_dot, yield_stress_pa: 0.0, eta_t_pa_s: n.mu_pa_s, yielded: true }
    }
    pub fn advance(&self, _state: &mut MaterialState, _g: f64, _s: f64, _dt: f64) {}
    pub fn max_viscosity(&self, _s: f64) -> f64 { let Rheology::Newtonian(n) = self; n.mu_pa_s }
    pub fn uses_sigma_n(&self) -> bool { false }
    pub fn name(&self) -> &'static str { "newtonian" }
}
#[derive(Clone, Debug, PartialEq)]
pub struct ParamError { pub key: String, pub value: f64, pub allowed: String }
impl std::fmt::Display for ParamError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result { write!(f, "{} = {}: {}", self.key, self.value, self.allowed) }
}
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlipPreset { pub tau_sy_pa: f64, pub eta_s_pa_s_per_m: f64 }
#[derive(Clone, Debug, Deserialize, Default, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MaterialConfig { pub density_kg_m3: Option<f64>, pub model: Option<String>, pub mu_pa_s: Option<f64> }
impl MaterialConfig {
    pub fn build(&self) -> Result<(Rheology, f64, Option<SlipPreset>), Vec<ParamError>> {
        Ok((Rheology::Newtonian(Newtonian { mu_pa_s: self.mu_pa_s.unwrap_or(1e-3) }), self.density_kg_m3.unwrap_or(1000.0), None))
    }
}
