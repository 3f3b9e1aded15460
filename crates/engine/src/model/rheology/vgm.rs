//! Simplified VGM (viscous granular material) model as Cao & Li (2017) simulate it: Eq. 18 (shear
//! failure stress), Eq. 19 (straight pre-failure line replacing Eq. 16), Eq. 17 (post-failure flow
//! with a decaying mean contact angle) and Eq. 26 (the step-by-step update of Section 4.2), in the
//! reading of validation.md section 1.
//!
//! # Physics (our documented reading)
//! With the particle's local normal stress `sigma_n` (Pa, from the engine; negative values are taken
//! as 0) and its current mean contact angle `theta`:
//! * Eq. 18 with the local sigma_n: `tau_f(sigma_n) = sigma_n tan(theta_f + phi) + C_w1`.
//! * Eq. 19, pre-failure line: `tau = eta_pre gamma_dot` with `eta_pre = tau_f(sigma_n) / gamma_dot_f`
//!   (Pa*s; 7692, 3163 and 1889 Pa*s for series No. 1-3 at Table 2's sigma_n).
//! * Yield stress of the particle (Eq. 17): `Y = sigma_n tan(theta + phi) + C_w1`. Until the particle
//!   first fails `theta = theta_f`, so `Y = tau_f`; afterwards `Y = tau_f*`.
//! * Eq. 17, yielded line: `tau = Y + eta_t gamma_dot`, `eta_t = eta / cos(theta)`.
//! * Switch: the particle is on the yielded line iff that line lies below the pre-failure line,
//!   `Y + eta_t gd < eta_pre gd`, i.e. `gd > gd_x = Y / (eta_pre - eta_t)`. Equivalently
//!   `eta_app = min(eta_pre, Y/gd + eta_t)`, `tau = min(eta_pre gd, Y + eta_t gd)`. This is the
//!   bi-viscosity form (O'Donovan & Tanner 1984) of Fig. 2(c): continuous in gamma_dot, softening at
//!   failure, and bounded by `eta_pre`. It needs `eta_pre > eta_t`, which [`Vgm::validate`] enforces at
//!   sigma_n = 0 and theta = theta_f; it then holds for all sigma_n >= 0 and theta <= theta_f
//!   (eta_pre grows with sigma_n, eta_t shrinks with theta).
//!
//!   Note: the literal test "trial = eta_pre gd >= Y" (switch at gd = Y/eta_pre, = gamma_dot_f before
//!   failure) would put the Eq. 17 line *above* the pre-failure line just after the switch: a stress
//!   jump of `eta_t Y / eta_pre` (= eta_t gamma_dot_f: 10 %, 18 % and 24 % of tau_f for No. 1-3) and an
//!   apparent viscosity up to `eta_pre + eta_t`, above [`Vgm::max_viscosity`]. We therefore switch at
//!   the intersection gd_x. The price: a fresh particle fails at the stress
//!   `tau_f eta_pre / (eta_pre - eta_t)` (1.12, 1.22, 1.32 tau_f for No. 1-3 at Table 2's sigma_n)
//!   instead of exactly tau_f; both readings agree as gamma_dot_f -> 0, which the paper says it nearly is.
//!   The yielded branch is Eq. 17 exactly.
//! * State ([`Vgm::advance`], after each accepted step, using the state of the previous step as
//!   Eq. 26 does): `failed = yielded`; on the first failure `ever_failed = true`, `theta = theta_f`;
//!   from then on (including that step) `theta <- theta exp(-kappa |gd| dt)`, so that
//!   `theta = theta_f exp(-kappa Gamma)` with `Gamma` the shear strain accumulated since first
//!   failure (Eq. 17's `theta_f exp(-kappa gd (t - t_f))` at constant gd; Eq. 26 with a single dt
//!   would hardly change theta, see validation.md). kappa is dimensionless.
//! * Unloading: a failed particle whose shear rate falls below its `gd_x` returns to the stiff
//!   pre-failure line but keeps its reduced theta (the paper has no structural build-up term), so it
//!   re-yields at the lower `tau_f*(theta)`. Its theta keeps decaying with whatever (small, < gd_x)
//!   shear it undergoes, as Gamma counts all strain since first failure.
//! * [`Vgm::max_viscosity`]`(sigma_n_max) = tau_f(sigma_n_max) / gamma_dot_f`.
//!
//! Table 2's `tau_f` and `sigma_n` are a reference measurement only ([`Vgm::tau_f_ref_pa`],
//! [`Vgm::sigma_n_ref_pa`]): they are checked against Eq. 18 (1 %) and never enter the physics,
//! except under `failure_sigma_n = "table2"` below.
//!
//! # Variants ([`VgmOptions`], `[material]` keys of model "vgm"; defaults give the above)
//! * `failure_switch`: `"min"` (default, the intersection gd_x above) or `"stress"`: the paper's
//!   test `tau >= tau_f` applied to the Eq. 19 trial stress, yielded iff `eta_pre gd >= Y`
//!   (at `gd = gamma_dot_f` before the first failure), with the stress jump `eta_t gd` there;
//!   the apparent viscosity then reaches `eta_pre + eta_t`.
//! * `unloading`: `"pre-failure-line"` (default, above) or `"regularised-plug"`: once failed, the
//!   particle stays on Eq. 17 with a Papanastasiou plug, `tau = Y (1 - exp(-m gd)) + eta_t gd`,
//!   `m = plug_m_s` (default [`DEFAULT_PLUG_M_S`] = 10 s, the `beta_s` of the shipped L-flow
//!   Bingham cases), never returning to Eq. 19 (failure is then irreversible).
//! * `failure`: `"reversible"` (default) or `"irreversible"`: once failed, the particle stays
//!   failed (`failed` never clears) and on Eq. 17, bounded at low shear by the largest viscosity
//!   of the switch, `tau = min(eta_cap gd, Y + eta_t gd)` with `eta_cap = eta_pre` (`"min"`:
//!   the same stress as the default, only the failed flag differs) or `eta_pre + eta_t`
//!   (`"stress"`: continuous, no return to Eq. 19 at `eta_pre gd < Y`). With the plug, the plug.
//! * `failure_sigma_n`: `"local"` (default) or `"table2"`, the hybrid reading of issue 18: the
//!   failure limit and the Eq. 19 slope from Table 2's tau_f (`tau_f_pa`, measured at Table 2's
//!   sigma_n), `eta_pre = tau_f_T2 / gamma_dot_f`, `Y = tau_f_T2` until the first failure; after
//!   it `Y = tau_f*` of Eq. 17/26 with the local sigma_n.
//! * `shear_clock`: `"since-first-failure"` (default, Gamma counts all strain since the first
//!   failure) or `"failed-time"`: theta decays only in steps the particle ends failed, Eq. 17's
//!   `t - t_f` counting only time in the failed state.
//!
//! The unit tests (Fig. 2's curve shapes, one per reading variant) are in `vgm/tests.rs`.

use super::{check_ge0, check_gt0, result, KeyReader, MaterialState, ParamError, Response};
use super::{RheologyModel, SeriesData, StateField, StateSlot};
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;

/// Default Papanastasiou exponent m (s) of `unloading = "regularised-plug"`: the `beta_s` of the
/// shipped L-flow Bingham cases (cases/lflow/series*_bingham.toml), so that both models
/// regularise their yield stress alike.
pub const DEFAULT_PLUG_M_S: f64 = 10.0;

/// `failure_switch`: how a particle on Eq. 19 goes onto Eq. 17 (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FailureSwitch {
    /// The lower of the two lines (bi-viscosity), continuous.
    #[default]
    Min,
    /// The Eq. 19 trial stress reaches the yield stress, `eta_pre gd >= Y`.
    Stress,
}

/// `unloading`: what a failed particle does at low shear rate (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Unloading {
    /// Back on the Eq. 19 line when the switch says so.
    #[default]
    PreFailureLine,
    /// Eq. 17 with a Papanastasiou plug, for good.
    RegularisedPlug,
}

/// `failure`: whether the failed state can be left (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Failure {
    #[default]
    Reversible,
    Irreversible,
}

/// `failure_sigma_n`: the sigma_n of the failure limit and the Eq. 19 slope (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FailureSigmaN {
    /// Eq. 18 with the particle's sigma_n.
    #[default]
    Local,
    /// Table 2's tau_f (the reference `tau_f_pa`).
    Table2,
}

/// `shear_clock`: which strain decays theta (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShearClock {
    /// All strain since the first failure.
    #[default]
    SinceFirstFailure,
    /// Only strain in steps the particle is failed.
    FailedTime,
}

/// The reading variants of the VGM model; `Default` is the reading described first in the
/// module docs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VgmOptions {
    pub failure_switch: FailureSwitch,
    pub unloading: Unloading,
    /// Papanastasiou exponent m (s) of the regularised plug, > 0.
    pub plug_m_s: f64,
    pub failure: Failure,
    pub failure_sigma_n: FailureSigmaN,
    pub shear_clock: ShearClock,
}

impl Default for VgmOptions {
    fn default() -> Self {
        VgmOptions {
            failure_switch: FailureSwitch::Min,
            unloading: Unloading::PreFailureLine,
            plug_m_s: DEFAULT_PLUG_M_S,
            failure: Failure::Reversible,
            failure_sigma_n: FailureSigmaN::Local,
            shear_clock: ShearClock::SinceFirstFailure,
        }
    }
}

/// Relative tolerance of the self-consistency check of the reference (tau_f, sigma_n) pair against
/// Eq. 18. Table 2 itself is consistent to 0.07 % (rounding of its printed digits).
pub const REFERENCE_TOLERANCE: f64 = 0.01;

/// Simplified VGM material (Table 2 names and units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vgm {
    /// Shear rate at the failure point gamma_dot_f (1/s), > 0.
    pub gamma_dot_f_s: f64,
    /// Essential viscosity eta (Pa*s), > 0.
    pub eta_pa_s: f64,
    /// Water-bridge shear resistance C_w1 (Pa), >= 0.
    pub c_w1_pa: f64,
    /// Mean inter-particle friction angle phi (rad), >= 0.
    pub phi_rad: f64,
    /// Mean contact angle at failure theta_f (rad), >= 0, theta_f + phi < pi/2.
    pub theta_f_rad: f64,
    /// Shearing-time parameter kappa (dimensionless), >= 0.
    pub kappa: f64,
    /// Reference measurement: tau_f (Pa) measured at [`Vgm::sigma_n_ref_pa`] (Table 2). Not physics.
    pub tau_f_ref_pa: Option<f64>,
    /// Reference measurement: the sigma_n (Pa) of that tau_f (Table 2). Not physics.
    pub sigma_n_ref_pa: Option<f64>,
    /// Reading variants (module docs).
    pub options: VgmOptions,
}

/// The VGM's per-particle state, the fields [`Vgm::STATE`] names in a [`MaterialState`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VgmState {
    /// Current mean particle contact angle theta (rad); theta_f until the particle first fails.
    pub theta_rad: f64,
    /// The particle was on the yielded (Eq. 17) branch in the last accepted step.
    pub failed: bool,
    /// The particle has failed at least once; from then on theta decays with its shear strain.
    pub ever_failed: bool,
}

const THETA: usize = 0;
const FAILED: u32 = 1;
const EVER_FAILED: u32 = 2;

impl VgmState {
    /// The VGM fields of a stored state.
    #[inline]
    pub fn load(s: &MaterialState) -> Self {
        VgmState {
            theta_rad: s.reals[THETA],
            failed: s.flag(FAILED),
            ever_failed: s.flag(EVER_FAILED),
        }
    }

    /// Writes the fields into a stored state.
    #[inline]
    pub fn store(&self, s: &mut MaterialState) {
        s.reals[THETA] = self.theta_rad;
        s.set_flag(FAILED, self.failed);
        s.set_flag(EVER_FAILED, self.ever_failed);
    }
}

/// The `[material]` keys of `model = "vgm"`: the parameters of Eqs. 17-19 (Table 2 names), the
/// reference pair and the reading variants.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VgmConfig {
    pub gamma_dot_f_s: Option<f64>,
    pub eta_pa_s: Option<f64>,
    pub c_w1_pa: Option<f64>,
    pub phi_rad: Option<f64>,
    pub theta_f_rad: Option<f64>,
    pub kappa: Option<f64>,
    pub tau_f_pa: Option<f64>,
    pub sigma_n_pa: Option<f64>,
    /// Papanastasiou exponent m (s) of `unloading = "regularised-plug"`.
    pub plug_m_s: Option<f64>,
    pub failure_switch: Option<FailureSwitch>,
    pub unloading: Option<Unloading>,
    pub failure: Option<Failure>,
    pub failure_sigma_n: Option<FailureSigmaN>,
    pub shear_clock: Option<ShearClock>,
}

impl VgmConfig {
    /// The reading variants (defaults where not given).
    fn options(&self) -> VgmOptions {
        let d = VgmOptions::default();
        VgmOptions {
            failure_switch: self.failure_switch.unwrap_or(d.failure_switch),
            unloading: self.unloading.unwrap_or(d.unloading),
            plug_m_s: self.plug_m_s.unwrap_or(d.plug_m_s),
            failure: self.failure.unwrap_or(d.failure),
            failure_sigma_n: self.failure_sigma_n.unwrap_or(d.failure_sigma_n),
            shear_clock: self.shear_clock.unwrap_or(d.shear_clock),
        }
    }
}

impl RheologyModel for Vgm {
    const NAME: &'static str = "vgm";
    const KEYS: &'static [&'static str] = &[
        "gamma_dot_f_s",
        "eta_pa_s",
        "c_w1_pa",
        "phi_rad",
        "theta_f_rad",
        "kappa",
        "tau_f_pa",
        "sigma_n_pa",
        "plug_m_s",
        "failure_switch",
        "unloading",
        "failure",
        "failure_sigma_n",
        "shear_clock",
    ];
    const STATE: &'static [StateField] = &[
        StateField {
            name: "theta_rad",
            unit: "rad",
            slot: StateSlot::Real(THETA),
            vtu_name: Some("theta"),
        },
        StateField {
            name: "failed",
            unit: "1",
            slot: StateSlot::Flag(FAILED),
            vtu_name: Some("failed"),
        },
        StateField {
            name: "ever_failed",
            unit: "1",
            slot: StateSlot::Flag(EVER_FAILED),
            vtu_name: None,
        },
    ];
    const USES_SIGMA_N: bool = true;
    type Config = VgmConfig;

    /// The parameters from the keys or Table 2. The preset's reference pair (tau_f, sigma_n) is
    /// dropped when `c_w1_pa`, `phi_rad` or `theta_f_rad` is overridden and neither `tau_f_pa` nor
    /// `sigma_n_pa` is given (it no longer describes the material). `plug_m_s` needs
    /// `unloading = "regularised-plug"`.
    fn from_config(c: &VgmConfig, preset: Option<&SeriesData>, keys: &mut KeyReader) -> Self {
        if let Some(m) = c.plug_m_s {
            if c.unloading != Some(Unloading::RegularisedPlug) {
                keys.push(ParamError::new(
                    "material.plug_m_s",
                    m,
                    "needs unloading = \"regularised-plug\"",
                ));
            }
        }
        let drop_ref = (c.c_w1_pa.is_some() || c.phi_rad.is_some() || c.theta_f_rad.is_some())
            && c.tau_f_pa.is_none()
            && c.sigma_n_pa.is_none();
        let p = |f: fn(&SeriesData) -> f64| preset.map(f);
        let (p_tau_f, p_sigma_n) = if drop_ref {
            (None, None)
        } else {
            (p(|d| d.tau_f_pa), p(|d| d.sigma_n_pa))
        };
        let mut req = |key: &'static str, v: Option<f64>, expected: &str| {
            keys.required(key, v, expected)
        };
        Vgm {
            gamma_dot_f_s: req(
                "gamma_dot_f_s",
                c.gamma_dot_f_s.or(p(|d| d.gamma_dot_f_s)),
                "a number > 0 (1/s), or a preset",
            ),
            eta_pa_s: req(
                "eta_pa_s",
                c.eta_pa_s.or(p(|d| d.eta_pa_s)),
                "a number > 0 (Pa*s), or a preset",
            ),
            c_w1_pa: req(
                "c_w1_pa",
                c.c_w1_pa.or(p(|d| d.c_w1_pa)),
                "a number >= 0 (Pa), or a preset",
            ),
            phi_rad: req(
                "phi_rad",
                c.phi_rad.or(p(|d| d.phi_rad)),
                "a number >= 0 (rad), or a preset",
            ),
            theta_f_rad: req(
                "theta_f_rad",
                c.theta_f_rad.or(p(|d| d.theta_f_rad)),
                "a number >= 0 (rad), or a preset",
            ),
            kappa: req(
                "kappa",
                c.kappa.or(p(|d| d.kappa)),
                "a number >= 0 (dimensionless), or a preset",
            ),
            tau_f_ref_pa: c.tau_f_pa.or(p_tau_f),
            sigma_n_ref_pa: c.sigma_n_pa.or(p_sigma_n),
            options: c.options(),
        }
    }

    fn validate(&self) -> Result<(), Vec<ParamError>> {
        Vgm::check(self)
    }

    #[inline]
    fn response(&self, gamma_dot: f64, sigma_n_pa: f64, state: &MaterialState) -> Response {
        Vgm::response(self, gamma_dot, sigma_n_pa, &VgmState::load(state))
    }

    #[inline]
    fn advance(&self, state: &mut MaterialState, gamma_dot: f64, sigma_n_pa: f64, dt_s: f64) {
        let mut s = VgmState::load(state);
        Vgm::advance(self, &mut s, gamma_dot, sigma_n_pa, dt_s);
        s.store(state);
    }

    fn max_viscosity(&self, sigma_n_max_pa: f64) -> f64 {
        Vgm::max_viscosity(self, sigma_n_max_pa)
    }

    /// theta = theta_f, never failed.
    fn initial_state(&self) -> MaterialState {
        let mut s = MaterialState::default();
        VgmState {
            theta_rad: self.theta_f_rad,
            failed: false,
            ever_failed: false,
        }
        .store(&mut s);
        s
    }

    #[inline]
    fn failed(&self, state: &MaterialState) -> Option<bool> {
        Some(state.flag(FAILED))
    }

    fn table2_sigma_n_pa(&self) -> Option<f64> {
        self.sigma_n_ref_pa
    }
}

#[inline]
fn clamp_sigma(sigma_n_pa: f64) -> f64 {
    // NaN passes through (so an engine bug shows), tension gives no frictional strength
    if sigma_n_pa < 0.0 {
        0.0
    } else {
        sigma_n_pa
    }
}

impl Vgm {
    /// Eq. 18: shear failure stress at normal stress sigma_n (Pa).
    #[inline]
    pub fn tau_f(&self, sigma_n_pa: f64) -> f64 {
        clamp_sigma(sigma_n_pa) * (self.theta_f_rad + self.phi_rad).tan() + self.c_w1_pa
    }

    /// Eq. 17: yield stress tau_f* = sigma_n tan(theta + phi) + C_w1 at contact angle theta.
    #[inline]
    pub fn yield_stress(&self, sigma_n_pa: f64, theta_rad: f64) -> f64 {
        clamp_sigma(sigma_n_pa) * (theta_rad + self.phi_rad).tan() + self.c_w1_pa
    }

    /// Eq. 17: plastic viscosity eta_t = eta / cos(theta) (Pa*s).
    #[inline]
    pub fn eta_t(&self, theta_rad: f64) -> f64 {
        self.eta_pa_s / theta_rad.cos()
    }

    /// The failure limit: Eq. 18 at the local sigma_n, or Table 2's tau_f under
    /// `failure_sigma_n = "table2"`.
    #[inline]
    pub fn failure_limit(&self, sigma_n_pa: f64) -> f64 {
        match (self.options.failure_sigma_n, self.tau_f_ref_pa) {
            (FailureSigmaN::Table2, Some(t)) => t,
            _ => self.tau_f(sigma_n_pa),
        }
    }

    /// Eq. 19: slope of the pre-failure line, failure limit / gamma_dot_f (Pa*s).
    #[inline]
    pub fn pre_failure_viscosity(&self, sigma_n_pa: f64) -> f64 {
        self.failure_limit(sigma_n_pa) / self.gamma_dot_f_s
    }

    /// Contact angle after an accumulated post-failure shear strain Gamma: theta_f exp(-kappa Gamma).
    pub fn theta_after_strain(&self, strain: f64) -> f64 {
        self.theta_f_rad * (-self.kappa * strain.abs()).exp()
    }

    /// Shear rate above which a particle on the pre-failure line is yielded: where the yielded
    /// line meets the pre-failure line, Y / (eta_pre - eta_t) (`"min"`), or where the Eq. 19
    /// stress reaches Y, Y / eta_pre (`"stress"`).
    pub fn switch_shear_rate(&self, sigma_n_pa: f64, state: &VgmState) -> f64 {
        let theta = self.current_theta(state);
        let y = if state.ever_failed {
            self.yield_stress(sigma_n_pa, theta)
        } else {
            self.failure_limit(sigma_n_pa)
        };
        match self.options.failure_switch {
            FailureSwitch::Min => y / (self.pre_failure_viscosity(sigma_n_pa) - self.eta_t(theta)),
            FailureSwitch::Stress => y / self.pre_failure_viscosity(sigma_n_pa),
        }
    }

    #[inline]
    fn current_theta(&self, state: &VgmState) -> f64 {
        if state.ever_failed {
            state.theta_rad
        } else {
            self.theta_f_rad
        }
    }

    /// Stress and apparent viscosity (module docs): `min` of the pre-failure line (Eq. 19) and the
    /// yielded line (Eq. 17). `yield_stress_pa` is tau_f before the first failure, tau_f* after;
    /// `eta_t_pa_s` is eta/cos(theta) on both branches.
    #[inline]
    pub fn response(&self, gamma_dot: f64, sigma_n_pa: f64, state: &VgmState) -> Response {
        let gd = gamma_dot.abs();
        let sigma = clamp_sigma(sigma_n_pa);
        let opt = &self.options;
        let tau_f = match (opt.failure_sigma_n, self.tau_f_ref_pa) {
            (FailureSigmaN::Table2, Some(t)) => t,
            _ => sigma * (self.theta_f_rad + self.phi_rad).tan() + self.c_w1_pa,
        };
        let eta_pre = tau_f / self.gamma_dot_f_s;
        let (theta, y) = if state.ever_failed {
            let th = state.theta_rad;
            (th, sigma * (th + self.phi_rad).tan() + self.c_w1_pa)
        } else {
            (self.theta_f_rad, tau_f)
        };
        let eta_t = self.eta_pa_s / theta.cos();
        let tau_pre = eta_pre * gd;
        let tau_yield = y + eta_t * gd;
        if state.ever_failed && opt.unloading == Unloading::RegularisedPlug {
            // Eq. 17 with a Papanastasiou plug: Y (1 - exp(-m gd)) + eta_t gd.
            let m = opt.plug_m_s;
            let plug = -(-m * gd).exp_m1();
            let tau = y * plug + eta_t * gd;
            let viscosity = if gd > 0.0 { tau / gd } else { y * m + eta_t };
            return Response {
                viscosity_pa_s: viscosity,
                tau_pa: tau,
                yield_stress_pa: y,
                eta_t_pa_s: eta_t,
                yielded: true,
            };
        }
        if state.ever_failed && opt.failure == Failure::Irreversible {
            // Eq. 17 for good, bounded at low shear by the switch's largest viscosity.
            let cap = match opt.failure_switch {
                FailureSwitch::Min => eta_pre,
                FailureSwitch::Stress => eta_pre + eta_t,
            };
            let on_line = gd > 0.0 && tau_yield < cap * gd;
            return Response {
                viscosity_pa_s: if on_line { tau_yield / gd } else { cap },
                tau_pa: if on_line { tau_yield } else { cap * gd },
                yield_stress_pa: y,
                eta_t_pa_s: eta_t,
                yielded: true,
            };
        }
        let yielded = match opt.failure_switch {
            // gd > 0 is implied when Y >= 0, tested anyway so that gd = 0 never divides
            FailureSwitch::Min => gd > 0.0 && tau_yield < tau_pre,
            FailureSwitch::Stress => gd > 0.0 && tau_pre >= y,
        };
        if yielded {
            Response {
                viscosity_pa_s: tau_yield / gd,
                tau_pa: tau_yield,
                yield_stress_pa: y,
                eta_t_pa_s: eta_t,
                yielded: true,
            }
        } else {
            Response {
                viscosity_pa_s: eta_pre,
                tau_pa: tau_pre,
                yield_stress_pa: y,
                eta_t_pa_s: eta_t,
                yielded: false,
            }
        }
    }

    /// Failure check and contact-angle decay over one accepted step (module docs, Eq. 26).
    #[inline]
    pub fn advance(&self, state: &mut VgmState, gamma_dot: f64, sigma_n_pa: f64, dt_s: f64) {
        let r = self.response(gamma_dot, sigma_n_pa, state);
        state.failed = r.yielded;
        if r.yielded && !state.ever_failed {
            state.ever_failed = true;
            state.theta_rad = self.theta_f_rad;
        }
        let clock_runs = match self.options.shear_clock {
            ShearClock::SinceFirstFailure => state.ever_failed,
            ShearClock::FailedTime => state.failed,
        };
        if clock_runs {
            state.theta_rad *= (-self.kappa * gamma_dot.abs() * dt_s).exp();
        }
    }

    /// Bound of the apparent viscosity for 0 <= sigma_n <= sigma_n_max: the pre-failure slope
    /// eta_pre (`"min"`), eta_pre + eta_t(theta_f) (`"stress"`), and with the plug at least its
    /// slope at rest m tau_f(sigma_n_max) + eta_t(theta_f).
    pub fn max_viscosity(&self, sigma_n_max_pa: f64) -> f64 {
        let eta_pre = self.pre_failure_viscosity(sigma_n_max_pa);
        let eta_t_f = self.eta_t(self.theta_f_rad);
        let base = match self.options.failure_switch {
            FailureSwitch::Min => eta_pre,
            FailureSwitch::Stress => eta_pre + eta_t_f,
        };
        match self.options.unloading {
            Unloading::PreFailureLine => base,
            Unloading::RegularisedPlug => {
                base.max(self.options.plug_m_s * self.tau_f(sigma_n_max_pa) + eta_t_f)
            }
        }
    }

    /// Relative mismatch |Eq. 18 at sigma_n_ref - tau_f_ref| / tau_f_ref, when both are given.
    pub fn reference_error(&self) -> Option<f64> {
        match (self.tau_f_ref_pa, self.sigma_n_ref_pa) {
            (Some(t), Some(s)) => Some((self.tau_f(s) - t).abs() / t),
            _ => None,
        }
    }

    /// Refuses: gamma_dot_f <= 0, eta <= 0, C_w1 < 0, phi < 0, theta_f < 0, kappa < 0,
    /// theta_f + phi >= pi/2 (tan blows up), a pre-failure slope at sigma_n = 0 (C_w1/gamma_dot_f)
    /// not larger than eta/cos(theta_f) (so C_w1 = 0 is refused too), non-finite values, and a
    /// reference (tau_f_pa, sigma_n_pa) that is incomplete or off Eq. 18 by more than 1 %.
    pub fn check(&self) -> Result<(), Vec<ParamError>> {
        let mut errs = Vec::new();
        let gd_ok = check_gt0(&mut errs, "material.gamma_dot_f_s", self.gamma_dot_f_s);
        let eta_ok = check_gt0(&mut errs, "material.eta_pa_s", self.eta_pa_s);
        let c_ok = check_ge0(&mut errs, "material.c_w1_pa", self.c_w1_pa);
        let phi_ok = check_ge0(&mut errs, "material.phi_rad", self.phi_rad);
        let th_ok = check_ge0(&mut errs, "material.theta_f_rad", self.theta_f_rad);
        check_ge0(&mut errs, "material.kappa", self.kappa);
        let angles_ok = phi_ok && th_ok && {
            let sum = self.theta_f_rad + self.phi_rad;
            let ok = sum < FRAC_PI_2;
            if !ok {
                errs.push(ParamError::new(
                    "material.theta_f_rad",
                    self.theta_f_rad,
                    format!(
                        "theta_f_rad + phi_rad = {sum} must be < pi/2 (tan in Eq. 18 blows up)"
                    ),
                ));
            }
            ok
        };
        let m = self.options.plug_m_s;
        if !(m > 0.0 && m.is_finite()) {
            errs.push(ParamError::new(
                "material.plug_m_s",
                m,
                "must be finite and > 0 (s)",
            ));
        }
        if self.options.failure_sigma_n == FailureSigmaN::Table2 && self.tau_f_ref_pa.is_none() {
            errs.push(ParamError::new(
                "material.failure_sigma_n",
                f64::NAN,
                "\"table2\" needs Table 2's tau_f_pa (a preset, or tau_f_pa with sigma_n_pa)",
            ));
        }
        if gd_ok && eta_ok && c_ok && angles_ok {
            let eta_pre0 = self.c_w1_pa / self.gamma_dot_f_s;
            let eta_t_f = self.eta_t(self.theta_f_rad);
            if eta_pre0 <= eta_t_f {
                errs.push(ParamError::new(
                    "material.eta_pa_s",
                    self.eta_pa_s,
                    format!(
                        "eta_pa_s / cos(theta_f_rad) = {eta_t_f} Pa*s must be < the pre-failure slope at \
                         sigma_n = 0, c_w1_pa / gamma_dot_f_s = {eta_pre0} Pa*s (Eq. 19 line above Eq. 17 line)"
                    ),
                ));
            }
        }
        match (self.tau_f_ref_pa, self.sigma_n_ref_pa) {
            (None, None) => {}
            (Some(t), None) => errs.push(ParamError::new(
                "material.sigma_n_pa",
                f64::NAN,
                format!("must be given with tau_f_pa = {t} (the reference pair of Table 2)"),
            )),
            (None, Some(s)) => errs.push(ParamError::new(
                "material.tau_f_pa",
                f64::NAN,
                format!("must be given with sigma_n_pa = {s} (the reference pair of Table 2)"),
            )),
            (Some(t), Some(s)) => {
                let t_ok = check_gt0(&mut errs, "material.tau_f_pa", t);
                let s_ok = check_ge0(&mut errs, "material.sigma_n_pa", s);
                if t_ok && s_ok && gd_ok && c_ok && angles_ok {
                    let eq18 = self.tau_f(s);
                    if (eq18 - t).abs() > REFERENCE_TOLERANCE * t {
                        errs.push(ParamError::new(
                            "material.tau_f_pa",
                            t,
                            format!(
                                "must match Eq. 18 at sigma_n_pa = {s} within 1 % (Eq. 18 gives {eq18:.1} Pa)"
                            ),
                        ));
                    }
                }
            }
        }
        result(errs)
    }
}

#[cfg(test)]
mod tests;
