//! Rheology models of fresh concrete and mortar, after Cao & Li (2017), Cem. Concr. Res. 100:263-274,
//! Sections 2.5 and 4.2: the Bingham law (Eq. 13) in its Papanastasiou-regularized form (Eq. 15), a
//! regularized Herschel-Bulkley law (the paper's refs. 14-15, no equation number), the simplified VGM
//! model (Eqs. 17, 18, 19 with the per-particle contact-angle update of Eq. 26), and a Newtonian fluid.
//!
//! # Contract with the SPH engine
//! Per particle and step the engine computes the strain-rate invariant `gamma_dot` of Eq. 14 (1/s,
//! `>= 0`), a normal stress `sigma_n_pa` (Pa, `>= 0`; only models with
//! [`RheologyModel::USES_SIGMA_N`] read it, negative values are treated as 0, i.e. no frictional
//! strength in tension) and the step `dt_s`. It then calls [`Rheology::response`] (pure, no
//! allocation) and uses the apparent viscosity `eta_app = tau / gamma_dot`
//! ([`Response::viscosity_pa_s`]) in the deviatoric stress `tau_ij = 2 eta_app D_ij`. Once a step is
//! accepted it calls [`Rheology::advance`] on the particle's [`MaterialState`], whose named fields
//! the model declares ([`RheologyModel::STATE`]; the VGM: its contact angle and failure flags).
//! [`Rheology::max_viscosity`] bounds `eta_app` from above for the explicit viscous time-step limit
//! (`dt <= 0.125 h^2 rho / eta_max`, validation.md section 1).
//!
//! # One file and one line per model
//! A model is a type implementing [`RheologyModel`] in its own file of this folder, registered by
//! one line of the [`register_models!`] list below; the list generates the [`Rheology`] enum (static
//! dispatch, one `match` per call), the [`ModelKind`] of `model = "..."` and the routing of the
//! `[material]` keys to the model's own typed config ([`RheologyModel::Config`]).
//!
//! Case files give a `[material]` table, read into `crate::model::material::MaterialConfig` and turned into a model by
//! its `build`, which resolves the Table 1/Table 2 presets ([`Preset`]) and reports
//! every missing or bad parameter at once as [`ParamError`]s.

pub mod config;
pub mod presets;
pub mod state;

pub use config::{KeyReader, ParamValue};
pub use presets::{Preset, SeriesData};
pub use state::{MaterialState, StateField, StateSlot};

use serde::de::DeserializeOwned;
use serde::Serialize;
use std::fmt;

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

/// A rheology model: its case-file name, its own `[material]` keys and their typed config, its
/// stress response, its per-particle state and how that state advances over an accepted step.
///
/// The engine calls it through [`Rheology`] (an enum over the registered models, so the per-particle
/// calls are a `match`, never a virtual call). Errors are keyed as in the case file
/// (`material.<key>`).
pub trait RheologyModel: Clone + fmt::Debug + PartialEq + Sized {
    /// The case-file name, `model = "<NAME>"`.
    const NAME: &'static str;
    /// The model's own `[material]` keys (besides `density_kg_m3`, `preset` and the slip keys), in
    /// the order of docs/case-format.md. Each is a field of [`RheologyModel::Config`].
    const KEYS: &'static [&'static str];
    /// The named per-particle state fields (empty: no state). Checkpoints store them by name,
    /// snapshots write those with a [`StateField::vtu_name`].
    const STATE: &'static [StateField] = &[];
    /// Whether [`RheologyModel::response`] reads sigma_n (the engine computes it only then).
    const USES_SIGMA_N: bool = false;
    /// Whether the model has a yield stress (snapshots then write `tau_f_star`).
    const HAS_YIELD_STRESS: bool = true;
    /// The model's keys as the case file gives them (every field optional, unknown keys refused).
    type Config: Serialize + DeserializeOwned + Default + fmt::Debug;

    /// The model from its keys and an optional Table 1/2 row (`preset`): a missing required key is
    /// read through `keys.required` (reported, NaN in its place); other problems go to `keys.push`.
    fn from_config(c: &Self::Config, preset: Option<&SeriesData>, keys: &mut KeyReader) -> Self;
    /// Checks the parameters; every problem is reported.
    fn validate(&self) -> Result<(), Vec<ParamError>>;
    /// The stress and apparent viscosity at one particle. Pure; no allocation.
    fn response(&self, gamma_dot: f64, sigma_n_pa: f64, state: &MaterialState) -> Response;
    /// Upper bound of the apparent viscosity over all gamma_dot >= 0 and 0 <= sigma_n <=
    /// sigma_n_max; `f64::INFINITY` where none exists.
    fn max_viscosity(&self, sigma_n_max_pa: f64) -> f64;
    /// Advances the state over one accepted step; models without state keep the default no-op.
    #[inline]
    fn advance(&self, _state: &mut MaterialState, _gamma_dot: f64, _sigma_n_pa: f64, _dt_s: f64) {}
    /// The state of a particle at rest that has never yielded.
    fn initial_state(&self) -> MaterialState {
        MaterialState::default()
    }
    /// Whether the particle is failed (on the yielded branch in the last accepted step), for models
    /// whose state says so; None: the model has no failure state.
    #[inline]
    fn failed(&self, _state: &MaterialState) -> Option<bool> {
        None
    }
    /// Table 2's reference sigma_n (Pa) of the material, if the model carries one.
    fn table2_sigma_n_pa(&self) -> Option<f64> {
        None
    }
}

/// The registration list: one line `module::Type` per model (attributes such as `#[cfg(test)]`
/// apply to that model only). Generates the module declarations, [`Rheology`] and [`ModelKind`].
macro_rules! register_models {
    ($( $(#[$attr:meta])* $module:ident :: $Model:ident ),+ $(,)?) => {
        $( $(#[$attr])* pub mod $module; $(#[$attr])* pub use $module::$Model; )+

        /// A rheological model, as chosen by the case file: one variant per registered model.
        #[derive(Clone, Debug, PartialEq)]
        pub enum Rheology {
            $( $(#[$attr])* $Model($Model), )+
        }

        /// The model named by the case file (`model = "..."`).
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum ModelKind {
            $( $(#[$attr])* $Model, )+
        }

        impl ModelKind {
            /// Every registered model, in registration order (pushed one by one: a model's
            /// attributes, such as `#[cfg(test)]`, apply to its push).
            #[allow(clippy::vec_init_then_push)]
            pub fn all() -> Vec<ModelKind> {
                let mut v = Vec::new();
                $( $(#[$attr])* v.push(ModelKind::$Model); )+
                v
            }

            /// The case-file spelling.
            pub fn name(self) -> &'static str {
                match self {
                    $( $(#[$attr])* ModelKind::$Model => <$Model as RheologyModel>::NAME, )+
                }
            }

            /// The model's own `[material]` keys.
            pub fn keys(self) -> &'static [&'static str] {
                match self {
                    $( $(#[$attr])* ModelKind::$Model => <$Model as RheologyModel>::KEYS, )+
                }
            }

            /// Whether `value` is a valid value of the model's key `key` (its config's type).
            pub(crate) fn check_key(self, key: &str, value: &ParamValue) -> Result<(), String> {
                match self {
                    $( $(#[$attr])* ModelKind::$Model => config::check_key::<$Model>(key, value), )+
                }
            }

            /// Builds the model from the keys given and the preset row.
            pub(crate) fn build(
                self,
                params: &config::Params,
                preset: Option<&SeriesData>,
                keys: &mut KeyReader,
            ) -> Rheology {
                match self {
                    $( $(#[$attr])* ModelKind::$Model => {
                        Rheology::$Model(config::build_model::<$Model>(params, preset, keys))
                    } )+
                }
            }
        }

        impl Rheology {
            /// The model's kind.
            pub fn kind(&self) -> ModelKind {
                match self {
                    $( $(#[$attr])* Rheology::$Model(_) => ModelKind::$Model, )+
                }
            }

            /// State of a particle at rest that has never failed.
            pub fn initial_state(&self) -> MaterialState {
                match self {
                    $( $(#[$attr])* Rheology::$Model(m) => <$Model as RheologyModel>::initial_state(m), )+
                }
            }

            /// The model's stress and apparent viscosity at one particle. Pure; no allocation.
            #[inline]
            pub fn response(&self, gamma_dot: f64, sigma_n_pa: f64, state: &MaterialState) -> Response {
                match self {
                    $( $(#[$attr])* Rheology::$Model(m) => {
                        <$Model as RheologyModel>::response(m, gamma_dot, sigma_n_pa, state)
                    } )+
                }
            }

            /// Advances the state over one step after the engine accepted it; a no-op for the
            /// state-less models.
            #[inline]
            pub fn advance(&self, state: &mut MaterialState, gamma_dot: f64, sigma_n_pa: f64, dt_s: f64) {
                match self {
                    $( $(#[$attr])* Rheology::$Model(m) => {
                        <$Model as RheologyModel>::advance(m, state, gamma_dot, sigma_n_pa, dt_s)
                    } )+
                }
            }

            /// Upper bound of the apparent viscosity over all gamma_dot >= 0 and 0 <= sigma_n <=
            /// sigma_n_max (for the explicit viscous time-step limit). `f64::INFINITY` for a
            /// shear-thickening Herschel-Bulkley fluid (n > 1), whose viscosity grows without bound
            /// with gamma_dot: the engine must then bound it by the largest viscosity actually
            /// returned in the step.
            pub fn max_viscosity(&self, sigma_n_max_pa: f64) -> f64 {
                match self {
                    $( $(#[$attr])* Rheology::$Model(m) => {
                        <$Model as RheologyModel>::max_viscosity(m, sigma_n_max_pa)
                    } )+
                }
            }

            /// The named per-particle state fields of the model.
            pub fn state_fields(&self) -> &'static [StateField] {
                match self {
                    $( $(#[$attr])* Rheology::$Model(_) => <$Model as RheologyModel>::STATE, )+
                }
            }

            /// Whether [`Rheology::response`] depends on sigma_n: the engine may skip computing it.
            pub fn uses_sigma_n(&self) -> bool {
                match self {
                    $( $(#[$attr])* Rheology::$Model(_) => <$Model as RheologyModel>::USES_SIGMA_N, )+
                }
            }

            /// Whether the model has a yield stress.
            pub fn has_yield_stress(&self) -> bool {
                match self {
                    $( $(#[$attr])* Rheology::$Model(_) => <$Model as RheologyModel>::HAS_YIELD_STRESS, )+
                }
            }

            /// Whether the particle is failed, for models with a failure state (None otherwise).
            #[inline]
            pub fn failed(&self, state: &MaterialState) -> Option<bool> {
                match self {
                    $( $(#[$attr])* Rheology::$Model(m) => <$Model as RheologyModel>::failed(m, state), )+
                }
            }

            /// Table 2's reference sigma_n (Pa) of the material, if any.
            pub fn table2_sigma_n_pa(&self) -> Option<f64> {
                match self {
                    $( $(#[$attr])* Rheology::$Model(m) => <$Model as RheologyModel>::table2_sigma_n_pa(m), )+
                }
            }

            /// Checks the parameters; every problem is reported, keyed as in the case file
            /// (`material.*`).
            pub fn validate(&self) -> Result<(), Vec<ParamError>> {
                match self {
                    $( $(#[$attr])* Rheology::$Model(m) => <$Model as RheologyModel>::validate(m), )+
                }
            }
        }
    };
}

register_models! {
    newtonian::Newtonian,
    bingham::Bingham,
    herschel_bulkley::HerschelBulkley,
    vgm::Vgm,
    #[cfg(test)] toy_thixotropic::ToyThixotropic,
}

impl Rheology {
    /// Whether [`Rheology::advance`] does anything (the model declares a state): the engine may
    /// skip the per-step pass over the particles.
    pub fn has_state(&self) -> bool {
        !self.state_fields().is_empty()
    }

    /// The case-file name of the model ("newtonian", "bingham", "herschel-bulkley", "vgm").
    pub fn name(&self) -> &'static str {
        self.kind().name()
    }
}

impl Serialize for ModelKind {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> serde::Deserialize<'de> for ModelKind {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        ModelKind::all()
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                serde::de::Error::custom(format!(
                    "unknown variant `{s}`, expected {}",
                    model_names()
                ))
            })
    }
}

/// `one of "newtonian", "bingham", ...`: the registered names, for messages.
pub fn model_names() -> String {
    let names: Vec<String> = ModelKind::all()
        .iter()
        .map(|k| format!("\"{}\"", k.name()))
        .collect();
    format!("one of {}", names.join(", "))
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
mod tests;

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
        rheology.table2_sigma_n_pa()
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
