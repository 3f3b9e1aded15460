//! Material presets from Cao & Li (2017) Tables 1 and 2 (the three mortar series, with the VGM
//! parameters of Eqs. 17-19, the Bingham parameters of Eqs. 13/15 and the slip parameters of Eq. 20),
//! and the case-file `[material]` table ([`MaterialConfig`]) that selects a model, optionally starts
//! from a preset and overrides it key by key.
//!
//! Densities are the sums of Table 1's unit masses (validation.md: 2201.6, 2160.9, 2086.8 kg/m^3).
//! The slip viscosity eta_s of Eq. 20: Table 2 prints 100, 40 and 5 Pa*s. The presets carry these
//! numbers; `slip_law` says in which unit they are read: `"pa-s-per-m"` (default, the reading used
//! so far: Pa*s/m, stress per slip velocity, key `eta_s_pa_s_per_m`) or `"pa-s-over-delta"` (as
//! printed: Pa*s over the slip-layer thickness delta, key `eta_s_pa_s`; walls::slip).
//! Table 2 gives no beta for Eq. 15: a Bingham model still needs `beta_s`.
//!
//! # Resolution rules of [`MaterialConfig::build`]
//! 1. `model` is required; `preset` is optional and fills density, the VGM keys (including the
//!    reference pair `tau_f_pa`/`sigma_n_pa`), `tau0_pa`, `eta_b_pa_s` and the slip keys.
//! 2. Every key given in the table overrides the preset's value.
//! 3. If `c_w1_pa`, `phi_rad` or `theta_f_rad` is overridden and neither `tau_f_pa` nor
//!    `sigma_n_pa` is given, the preset's reference pair is dropped (it no longer describes the
//!    material) instead of failing the 1 % Eq. 18 consistency check.
//! 4. Each model reads only its own keys (newtonian: mu_pa_s; bingham: tau0_pa, eta_b_pa_s, beta_s;
//!    herschel-bulkley: tau0_pa, k_pa_sn, n, beta_s, gamma_dot_min_s (default 1e-3 1/s); vgm:
//!    gamma_dot_f_s, eta_pa_s, c_w1_pa, phi_rad, theta_f_rad, kappa, tau_f_pa, sigma_n_pa). A key
//!    written in the table that the chosen model does not read is an error (a preset's unused keys
//!    are not). With a preset, herschel-bulkley takes Table 2's Bingham tau0 as its tau0.
//! 5. `tau_sy_pa` and the eta_s key of `slip_law` (`eta_s_pa_s_per_m` for `"pa-s-per-m"`, the
//!    default; `eta_s_pa_s` for `"pa-s-over-delta"`) come together or not at all; both absent gives
//!    no slip. The other law's key is an error; a preset fills the key of the chosen law with
//!    Table 2's number. `slip_layer_m` (optional, > 0 m) only with `"pa-s-over-delta"`.
//! 6. Every missing required key and every bad value is reported, all at once.
//!
//! (About 940 lines, over the project's 700: the `[material]` schema and its one resolution
//! function, then 290 lines of unit tests against Tables 1-2.)

use super::herschel_bulkley::DEFAULT_GAMMA_DOT_MIN_S;
use super::vgm::{Failure, FailureSigmaN, FailureSwitch, ShearClock, Unloading, VgmOptions};
use super::{check_ge0, check_gt0, Bingham, HerschelBulkley, Newtonian, ParamError, Rheology, Vgm};
use crate::model::walls::slip::SlipLaw;
use serde::{Deserialize, Serialize};

/// Wall-slip parameters of Eq. 20 (Table 2's boundary model): tau_s = tau_sy + eta_s v_s
/// (`slip_law = "pa-s-per-m"`) or tau_sy + eta_s v_s / delta (`"pa-s-over-delta"`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlipPreset {
    /// Slip yield stress tau_sy (Pa).
    pub tau_sy_pa: f64,
    /// Slip viscosity eta_s (Pa*s/m or Pa*s, by `slip_law`).
    pub eta_s: f64,
    /// How eta_s is read.
    pub slip_law: SlipLaw,
    /// Slip-layer thickness delta (m) of `"pa-s-over-delta"`; None: the particle's wall distance.
    pub slip_layer_m: Option<f64>,
}

impl SlipPreset {
    /// The wall condition of these parameters.
    pub fn condition(&self) -> crate::model::walls::WallCondition {
        crate::model::walls::WallCondition::Murata {
            tau_sy_pa: self.tau_sy_pa,
            eta_s: self.eta_s,
            slip_law: self.slip_law,
            slip_layer_m: self.slip_layer_m,
        }
    }
}

/// One mortar series of Tables 1 and 2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeriesData {
    /// Table 1 unit masses of water, cement, sand and admixture (kg/m^3).
    pub unit_masses_kg_m3: [f64; 4],
    /// Sum of the unit masses (kg/m^3).
    pub density_kg_m3: f64,
    pub tau_f_pa: f64,
    pub gamma_dot_f_s: f64,
    pub eta_pa_s: f64,
    pub c_w1_pa: f64,
    pub phi_rad: f64,
    pub theta_f_rad: f64,
    pub kappa: f64,
    pub sigma_n_pa: f64,
    pub tau0_pa: f64,
    pub eta_b_pa_s: f64,
    pub tau_sy_pa: f64,
    /// Table 2's eta_s number (printed in Pa*s; read by `slip_law`).
    pub eta_s_pa_s_per_m: f64,
}

/// Tables 1 and 2 of Cao & Li (2017), series No. 1-3 (W/C 0.40, 0.45, 0.55).
pub const SERIES: [SeriesData; 3] = [
    SeriesData {
        unit_masses_kg_m3: [258.6, 646.6, 1293.2, 3.2],
        density_kg_m3: 2201.6,
        tau_f_pa: 1538.0,
        gamma_dot_f_s: 0.20,
        eta_pa_s: 772.0,
        c_w1_pa: 400.0,
        phi_rad: 0.157,
        theta_f_rad: 0.284,
        kappa: 2.2,
        sigma_n_pa: 2412.0,
        tau0_pa: 1254.0,
        eta_b_pa_s: 833.0,
        tau_sy_pa: 2.0,
        eta_s_pa_s_per_m: 100.0,
    },
    SeriesData {
        unit_masses_kg_m3: [281.5, 625.4, 1250.9, 3.1],
        density_kg_m3: 2160.9,
        tau_f_pa: 569.0,
        gamma_dot_f_s: 0.18,
        eta_pa_s: 558.0,
        c_w1_pa: 150.0,
        phi_rad: 0.054,
        theta_f_rad: 0.121,
        kappa: 1.5,
        sigma_n_pa: 2372.0,
        tau0_pa: 379.0,
        eta_b_pa_s: 560.0,
        tau_sy_pa: 1.0,
        eta_s_pa_s_per_m: 40.0,
    },
    SeriesData {
        unit_masses_kg_m3: [322.9, 587.0, 1174.0, 2.9],
        density_kg_m3: 2086.8,
        tau_f_pa: 302.0,
        gamma_dot_f_s: 0.16,
        eta_pa_s: 455.0,
        c_w1_pa: 90.0,
        phi_rad: 0.030,
        theta_f_rad: 0.062,
        kappa: 0.7,
        sigma_n_pa: 2300.0,
        tau0_pa: 111.0,
        eta_b_pa_s: 457.0,
        tau_sy_pa: 0.2,
        eta_s_pa_s_per_m: 5.0,
    },
];

/// A named preset of the case file (`preset = "series1"` ...).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Preset {
    #[serde(rename = "series1")]
    Series1,
    #[serde(rename = "series2")]
    Series2,
    #[serde(rename = "series3")]
    Series3,
}

impl Preset {
    /// The Table 1/2 row.
    pub fn data(self) -> &'static SeriesData {
        match self {
            Preset::Series1 => &SERIES[0],
            Preset::Series2 => &SERIES[1],
            Preset::Series3 => &SERIES[2],
        }
    }

    /// The VGM material of Table 2, with its reference pair (tau_f, sigma_n).
    pub fn vgm(self) -> Vgm {
        let d = self.data();
        Vgm {
            gamma_dot_f_s: d.gamma_dot_f_s,
            eta_pa_s: d.eta_pa_s,
            c_w1_pa: d.c_w1_pa,
            phi_rad: d.phi_rad,
            theta_f_rad: d.theta_f_rad,
            kappa: d.kappa,
            tau_f_ref_pa: Some(d.tau_f_pa),
            sigma_n_ref_pa: Some(d.sigma_n_pa),
            options: VgmOptions::default(),
        }
    }

    /// The Bingham material of Table 2 regularized with the given beta (s) (Table 2 has none).
    pub fn bingham(self, beta_s: f64) -> Bingham {
        let d = self.data();
        Bingham {
            tau0_pa: d.tau0_pa,
            eta_b_pa_s: d.eta_b_pa_s,
            beta_s,
        }
    }

    /// The slip parameters of Table 2 (Eq. 20) read with the default law (Pa*s/m).
    pub fn slip(self) -> SlipPreset {
        let d = self.data();
        SlipPreset {
            tau_sy_pa: d.tau_sy_pa,
            eta_s: d.eta_s_pa_s_per_m,
            slip_law: SlipLaw::PaSPerM,
            slip_layer_m: None,
        }
    }

    /// The keys this preset fills (model, preset and the keys Table 2 has no value for stay None).
    pub fn config(self) -> MaterialConfig {
        let d = self.data();
        MaterialConfig {
            density_kg_m3: Some(d.density_kg_m3),
            tau0_pa: Some(d.tau0_pa),
            eta_b_pa_s: Some(d.eta_b_pa_s),
            gamma_dot_f_s: Some(d.gamma_dot_f_s),
            eta_pa_s: Some(d.eta_pa_s),
            c_w1_pa: Some(d.c_w1_pa),
            phi_rad: Some(d.phi_rad),
            theta_f_rad: Some(d.theta_f_rad),
            kappa: Some(d.kappa),
            tau_f_pa: Some(d.tau_f_pa),
            sigma_n_pa: Some(d.sigma_n_pa),
            tau_sy_pa: Some(d.tau_sy_pa),
            eta_s_pa_s_per_m: Some(d.eta_s_pa_s_per_m),
            ..MaterialConfig::default()
        }
    }
}

/// The model named by the case file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelKind {
    Newtonian,
    Bingham,
    HerschelBulkley,
    Vgm,
}

impl ModelKind {
    /// The case-file spelling.
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Newtonian => "newtonian",
            ModelKind::Bingham => "bingham",
            ModelKind::HerschelBulkley => "herschel-bulkley",
            ModelKind::Vgm => "vgm",
        }
    }

    /// The model-specific keys this model reads.
    fn keys(self) -> &'static [&'static str] {
        match self {
            ModelKind::Newtonian => &["mu_pa_s"],
            ModelKind::Bingham => &["tau0_pa", "eta_b_pa_s", "beta_s"],
            ModelKind::HerschelBulkley => &["tau0_pa", "k_pa_sn", "n", "beta_s", "gamma_dot_min_s"],
            ModelKind::Vgm => &[
                "gamma_dot_f_s",
                "eta_pa_s",
                "c_w1_pa",
                "phi_rad",
                "theta_f_rad",
                "kappa",
                "tau_f_pa",
                "sigma_n_pa",
                "plug_m_s",
            ],
        }
    }
}

/// The case file's `[material]` table. Every field is optional here; [`MaterialConfig::build`]
/// says which ones the chosen model needs. Units are in the key names (SI).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialConfig {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density_kg_m3: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<ModelKind>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preset: Option<Preset>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu_pa_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tau0_pa: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eta_b_pa_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beta_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k_pa_sn: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub n: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma_dot_min_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma_dot_f_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eta_pa_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c_w1_pa: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phi_rad: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta_f_rad: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kappa: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tau_f_pa: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma_n_pa: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tau_sy_pa: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eta_s_pa_s_per_m: Option<f64>,
    /// Eq. 20's reading: "pa-s-per-m" (default) or "pa-s-over-delta".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slip_law: Option<SlipLaw>,
    /// eta_s in Pa*s, for `slip_law = "pa-s-over-delta"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eta_s_pa_s: Option<f64>,
    /// Slip-layer thickness delta (m) for `"pa-s-over-delta"` (default: the wall distance).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slip_layer_m: Option<f64>,
    /// VGM reading variants (rheology::vgm module docs); vgm only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure_switch: Option<FailureSwitch>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unloading: Option<Unloading>,
    /// Papanastasiou exponent m (s) of `unloading = "regularised-plug"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plug_m_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<Failure>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure_sigma_n: Option<FailureSigmaN>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shear_clock: Option<ShearClock>,
}

const MODEL_EXPECTED: &str = "one of \"newtonian\", \"bingham\", \"herschel-bulkley\", \"vgm\"";

/// What each numeric key should be, for "missing" messages.
fn expected(key: &str) -> &'static str {
    match key {
        "density_kg_m3" => "a number > 0 (kg/m^3), or a preset",
        "mu_pa_s" => "a number > 0 (Pa*s)",
        "tau0_pa" => "a number >= 0 (Pa), or a preset",
        "eta_b_pa_s" => "a number > 0 (Pa*s), or a preset",
        "beta_s" => "a number > 0 (s), the Eq. 15 regularization (no preset gives it)",
        "k_pa_sn" => "a number > 0 (Pa*s^n)",
        "n" => "a number in (0, 2]",
        "gamma_dot_f_s" => "a number > 0 (1/s), or a preset",
        "eta_pa_s" => "a number > 0 (Pa*s), or a preset",
        "c_w1_pa" => "a number >= 0 (Pa), or a preset",
        "phi_rad" => "a number >= 0 (rad), or a preset",
        "theta_f_rad" => "a number >= 0 (rad), or a preset",
        "kappa" => "a number >= 0 (dimensionless), or a preset",
        "tau_sy_pa" => "a number >= 0 (Pa), given together with eta_s_pa_s_per_m",
        "eta_s_pa_s_per_m" => "a number >= 0 (Pa*s/m), given together with tau_sy_pa",
        "eta_s_pa_s" => {
            "a number >= 0 (Pa*s), given together with tau_sy_pa (slip_law = \"pa-s-over-delta\")"
        }
        _ => "a number",
    }
}

impl MaterialConfig {
    /// The numeric keys with their values, in declaration order.
    fn numeric(&self) -> [(&'static str, Option<f64>); 21] {
        [
            ("density_kg_m3", self.density_kg_m3),
            ("mu_pa_s", self.mu_pa_s),
            ("tau0_pa", self.tau0_pa),
            ("eta_b_pa_s", self.eta_b_pa_s),
            ("beta_s", self.beta_s),
            ("k_pa_sn", self.k_pa_sn),
            ("n", self.n),
            ("gamma_dot_min_s", self.gamma_dot_min_s),
            ("gamma_dot_f_s", self.gamma_dot_f_s),
            ("eta_pa_s", self.eta_pa_s),
            ("c_w1_pa", self.c_w1_pa),
            ("phi_rad", self.phi_rad),
            ("theta_f_rad", self.theta_f_rad),
            ("kappa", self.kappa),
            ("tau_f_pa", self.tau_f_pa),
            ("sigma_n_pa", self.sigma_n_pa),
            ("tau_sy_pa", self.tau_sy_pa),
            ("eta_s_pa_s_per_m", self.eta_s_pa_s_per_m),
            ("eta_s_pa_s", self.eta_s_pa_s),
            ("slip_layer_m", self.slip_layer_m),
            ("plug_m_s", self.plug_m_s),
        ]
    }

    /// The VGM variant keys that are given (their names), for models that do not read them.
    fn vgm_option_keys(&self) -> Vec<&'static str> {
        [
            ("failure_switch", self.failure_switch.is_some()),
            ("unloading", self.unloading.is_some()),
            ("failure", self.failure.is_some()),
            ("failure_sigma_n", self.failure_sigma_n.is_some()),
            ("shear_clock", self.shear_clock.is_some()),
        ]
        .into_iter()
        .filter_map(|(k, given)| given.then_some(k))
        .collect()
    }

    /// The VGM variants of this table (defaults where not given).
    fn vgm_options(&self) -> VgmOptions {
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

    /// This table with its preset applied: the preset's values where the table has none
    /// (rules 1-3 of the module docs). `preset` and `model` are kept as given.
    pub fn resolved(&self) -> MaterialConfig {
        let Some(preset) = self.preset else {
            return self.clone();
        };
        let p = preset.config();
        let or = |a: Option<f64>, b: Option<f64>| a.or(b);
        let drop_ref =
            (self.c_w1_pa.is_some() || self.phi_rad.is_some() || self.theta_f_rad.is_some())
                && self.tau_f_pa.is_none()
                && self.sigma_n_pa.is_none();
        let (p_tau_f, p_sigma_n) = if drop_ref {
            (None, None)
        } else {
            (p.tau_f_pa, p.sigma_n_pa)
        };
        MaterialConfig {
            density_kg_m3: or(self.density_kg_m3, p.density_kg_m3),
            model: self.model,
            preset: self.preset,
            mu_pa_s: or(self.mu_pa_s, p.mu_pa_s),
            tau0_pa: or(self.tau0_pa, p.tau0_pa),
            eta_b_pa_s: or(self.eta_b_pa_s, p.eta_b_pa_s),
            beta_s: or(self.beta_s, p.beta_s),
            k_pa_sn: or(self.k_pa_sn, p.k_pa_sn),
            n: or(self.n, p.n),
            gamma_dot_min_s: or(self.gamma_dot_min_s, p.gamma_dot_min_s),
            gamma_dot_f_s: or(self.gamma_dot_f_s, p.gamma_dot_f_s),
            eta_pa_s: or(self.eta_pa_s, p.eta_pa_s),
            c_w1_pa: or(self.c_w1_pa, p.c_w1_pa),
            phi_rad: or(self.phi_rad, p.phi_rad),
            theta_f_rad: or(self.theta_f_rad, p.theta_f_rad),
            kappa: or(self.kappa, p.kappa),
            tau_f_pa: or(self.tau_f_pa, p_tau_f),
            sigma_n_pa: or(self.sigma_n_pa, p_sigma_n),
            tau_sy_pa: or(self.tau_sy_pa, p.tau_sy_pa),
            // Table 2's eta_s number goes to the key of the chosen law (rule 5).
            eta_s_pa_s_per_m: match self.slip_law.unwrap_or_default() {
                SlipLaw::PaSPerM => or(self.eta_s_pa_s_per_m, p.eta_s_pa_s_per_m),
                SlipLaw::PaSOverDelta => self.eta_s_pa_s_per_m,
            },
            slip_law: self.slip_law,
            eta_s_pa_s: match self.slip_law.unwrap_or_default() {
                SlipLaw::PaSPerM => self.eta_s_pa_s,
                SlipLaw::PaSOverDelta => or(self.eta_s_pa_s, p.eta_s_pa_s_per_m),
            },
            slip_layer_m: self.slip_layer_m,
            failure_switch: self.failure_switch,
            unloading: self.unloading,
            plug_m_s: self.plug_m_s,
            failure: self.failure,
            failure_sigma_n: self.failure_sigma_n,
            shear_clock: self.shear_clock,
        }
    }

    /// Resolves the preset, applies the overrides and builds the model, the density (kg/m^3) and the
    /// slip parameters (None when neither slip key is set). Reports every missing required key and
    /// every bad value at once, keyed `material.<key>`.
    // Long because it is one match over the material models, each with its key checks in the
    // order of docs/case-format.md.
    pub fn build(&self) -> Result<(Rheology, f64, Option<SlipPreset>), Vec<ParamError>> {
        let c = self.resolved();
        let mut errs = Vec::new();
        let mut missing: Vec<&'static str> = Vec::new();
        let mut req = |key: &'static str, v: Option<f64>, errs: &mut Vec<ParamError>| -> f64 {
            v.unwrap_or_else(|| {
                errs.push(ParamError::missing(
                    format!("material.{key}"),
                    expected(key),
                ));
                missing.push(key);
                f64::NAN
            })
        };

        let density = req("density_kg_m3", c.density_kg_m3, &mut errs);
        if c.density_kg_m3.is_some() {
            check_gt0(&mut errs, "material.density_kg_m3", density);
        }

        let model = match c.model {
            None => {
                errs.push(ParamError::missing("material.model", MODEL_EXPECTED));
                None
            }
            Some(kind) => {
                // keys written in the table that this model does not read
                for (key, v) in self.numeric() {
                    let common = matches!(
                        key,
                        "density_kg_m3"
                            | "tau_sy_pa"
                            | "eta_s_pa_s_per_m"
                            | "eta_s_pa_s"
                            | "slip_layer_m"
                    );
                    if let Some(v) = v {
                        if !common && !kind.keys().contains(&key) {
                            errs.push(ParamError::new(
                                format!("material.{key}"),
                                v,
                                format!(
                                    "is not a parameter of model \"{}\" (remove it)",
                                    kind.name()
                                ),
                            ));
                        }
                    }
                }
                if kind != ModelKind::Vgm {
                    for key in self.vgm_option_keys() {
                        errs.push(ParamError::new(
                            format!("material.{key}"),
                            f64::NAN,
                            format!(
                                "is a variant of model \"vgm\", not of \"{}\" (remove it)",
                                kind.name()
                            ),
                        ));
                    }
                } else if let Some(m) = c.plug_m_s {
                    if c.unloading != Some(Unloading::RegularisedPlug) {
                        errs.push(ParamError::new(
                            "material.plug_m_s",
                            m,
                            "needs unloading = \"regularised-plug\"",
                        ));
                    }
                }
                let rheology = match kind {
                    ModelKind::Newtonian => Rheology::Newtonian(Newtonian {
                        mu_pa_s: req("mu_pa_s", c.mu_pa_s, &mut errs),
                    }),
                    ModelKind::Bingham => Rheology::Bingham(Bingham {
                        tau0_pa: req("tau0_pa", c.tau0_pa, &mut errs),
                        eta_b_pa_s: req("eta_b_pa_s", c.eta_b_pa_s, &mut errs),
                        beta_s: req("beta_s", c.beta_s, &mut errs),
                    }),
                    ModelKind::HerschelBulkley => Rheology::HerschelBulkley(HerschelBulkley {
                        tau0_pa: req("tau0_pa", c.tau0_pa, &mut errs),
                        k_pa_sn: req("k_pa_sn", c.k_pa_sn, &mut errs),
                        n: req("n", c.n, &mut errs),
                        beta_s: req("beta_s", c.beta_s, &mut errs),
                        gamma_dot_min_s: c.gamma_dot_min_s.unwrap_or(DEFAULT_GAMMA_DOT_MIN_S),
                    }),
                    ModelKind::Vgm => Rheology::Vgm(Vgm {
                        gamma_dot_f_s: req("gamma_dot_f_s", c.gamma_dot_f_s, &mut errs),
                        eta_pa_s: req("eta_pa_s", c.eta_pa_s, &mut errs),
                        c_w1_pa: req("c_w1_pa", c.c_w1_pa, &mut errs),
                        phi_rad: req("phi_rad", c.phi_rad, &mut errs),
                        theta_f_rad: req("theta_f_rad", c.theta_f_rad, &mut errs),
                        kappa: req("kappa", c.kappa, &mut errs),
                        tau_f_ref_pa: c.tau_f_pa,
                        sigma_n_ref_pa: c.sigma_n_pa,
                        options: c.vgm_options(),
                    }),
                };
                Some(rheology)
            }
        };

        let slip_law = c.slip_law.unwrap_or_default();
        let (eta_key, eta_given, other_key, other) = match slip_law {
            SlipLaw::PaSPerM => (
                "eta_s_pa_s_per_m",
                c.eta_s_pa_s_per_m,
                "eta_s_pa_s",
                c.eta_s_pa_s,
            ),
            SlipLaw::PaSOverDelta => (
                "eta_s_pa_s",
                c.eta_s_pa_s,
                "eta_s_pa_s_per_m",
                c.eta_s_pa_s_per_m,
            ),
        };
        if let Some(v) = other {
            errs.push(ParamError::new(
                format!("material.{other_key}"),
                v,
                format!(
                    "is not the eta_s key of slip_law = \"{}\" (give {eta_key})",
                    slip_law.name()
                ),
            ));
        }
        if let Some(d) = c.slip_layer_m {
            if slip_law != SlipLaw::PaSOverDelta {
                errs.push(ParamError::new(
                    "material.slip_layer_m",
                    d,
                    "needs slip_law = \"pa-s-over-delta\"",
                ));
            } else {
                check_gt0(&mut errs, "material.slip_layer_m", d);
            }
        }
        let slip = match (c.tau_sy_pa, eta_given) {
            (None, None) => None,
            (tau_sy, eta_s) => {
                let tau_sy = req("tau_sy_pa", tau_sy, &mut errs);
                let eta_s = req(eta_key, eta_s, &mut errs);
                if c.tau_sy_pa.is_some() {
                    check_ge0(&mut errs, "material.tau_sy_pa", tau_sy);
                }
                if eta_given.is_some() {
                    check_ge0(&mut errs, &format!("material.{eta_key}"), eta_s);
                }
                Some(SlipPreset {
                    tau_sy_pa: tau_sy,
                    eta_s,
                    slip_law,
                    slip_layer_m: c.slip_layer_m,
                })
            }
        };

        if let Some(m) = &model {
            if let Err(model_errs) = m.validate() {
                // a missing key is already reported; drop its follow-up "must be finite" error
                errs.extend(model_errs.into_iter().filter(|e| {
                    !missing
                        .iter()
                        .any(|k| e.key.strip_prefix("material.") == Some(*k))
                }));
            }
        }

        match model {
            Some(m) if errs.is_empty() => Ok((m, density, slip)),
            _ => Err(errs),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::rheology::MaterialState;

    #[derive(Deserialize)]
    struct Case {
        material: MaterialConfig,
    }

    fn parse(s: &str) -> MaterialConfig {
        toml::from_str::<Case>(s).unwrap().material
    }

    fn err_strings(c: &MaterialConfig) -> Vec<String> {
        c.build()
            .unwrap_err()
            .iter()
            .map(|e| e.to_string())
            .collect()
    }

    /// validation.md: densities are the sums of Table 1's unit masses (1e-9 kg/m^3).
    #[test]
    fn densities_are_table1_sums() {
        for (d, expected) in SERIES.iter().zip([2201.6, 2160.9, 2086.8]) {
            let sum: f64 = d.unit_masses_kg_m3.iter().sum();
            assert!((sum - expected).abs() < 1e-9);
            assert_eq!(d.density_kg_m3, expected);
        }
    }

    /// The vgm preset reproduces Table 2's tau_f at Table 2's sigma_n (Eq. 18) within 0.1 %.
    #[test]
    fn vgm_preset_reproduces_table2_tau_f() {
        for p in [Preset::Series1, Preset::Series2, Preset::Series3] {
            let cfg = MaterialConfig {
                model: Some(ModelKind::Vgm),
                preset: Some(p),
                ..Default::default()
            };
            let (m, rho, slip) = cfg.build().unwrap();
            let Rheology::Vgm(v) = m else { panic!() };
            let d = p.data();
            assert!(
                (v.tau_f(d.sigma_n_pa) - d.tau_f_pa).abs() < 1e-3 * d.tau_f_pa,
                "{p:?}"
            );
            assert_eq!(v, p.vgm());
            assert_eq!(rho, d.density_kg_m3);
            assert_eq!(slip, Some(p.slip()));
        }
    }

    #[test]
    fn toml_preset_with_override() {
        let cfg = parse(
            r#"
            [material]
            density_kg_m3 = 2201.6
            model = "vgm"            # "newtonian" | "bingham" | "herschel-bulkley" | "vgm"
            preset = "series1"
            kappa = 2.0
            "#,
        );
        let (m, rho, slip) = cfg.build().unwrap();
        assert_eq!(
            m,
            Rheology::Vgm(Vgm {
                kappa: 2.0,
                ..Preset::Series1.vgm()
            })
        );
        assert_eq!(m.name(), "vgm");
        assert_eq!(rho, 2201.6);
        assert_eq!(
            slip,
            Some(SlipPreset {
                tau_sy_pa: 2.0,
                eta_s: 100.0,
                slip_law: SlipLaw::PaSPerM,
                slip_layer_m: None,
            })
        );
        // an override of a strength parameter drops the preset's reference pair
        let cfg = parse("[material]\nmodel = \"vgm\"\npreset = \"series2\"\nphi_rad = 0.2\n");
        let (m, _, _) = cfg.build().unwrap();
        let Rheology::Vgm(v) = m else { panic!() };
        assert_eq!(
            (v.phi_rad, v.tau_f_ref_pa, v.sigma_n_ref_pa),
            (0.2, None, None)
        );
        // ... unless the user gives a reference, which is then checked
        let cfg = parse("[material]\nmodel = \"vgm\"\npreset = \"series2\"\nphi_rad = 0.2\nsigma_n_pa = 2000.0\n");
        let e = cfg.build().unwrap_err();
        assert_eq!(e.len(), 1);
        assert_eq!(e[0].key, "material.tau_f_pa");
    }

    #[test]
    fn bingham_preset_needs_beta() {
        let cfg = parse("[material]\nmodel = \"bingham\"\npreset = \"series1\"\n");
        assert_eq!(
            err_strings(&cfg),
            ["material.beta_s: missing; expected a number > 0 (s), the Eq. 15 regularization (no preset gives it)"]
        );
        let cfg = parse("[material]\nmodel = \"bingham\"\npreset = \"series3\"\nbeta_s = 5.0\n");
        let (m, rho, slip) = cfg.build().unwrap();
        assert_eq!(m, Rheology::Bingham(Preset::Series3.bingham(5.0)));
        assert_eq!(rho, 2086.8);
        assert_eq!(slip, Some(Preset::Series3.slip()));
        let s = m.initial_state();
        assert_eq!(m.response(1.0, 0.0, &s).yield_stress_pa, 111.0);
    }

    #[test]
    fn every_missing_key_reported_at_once() {
        let cfg = parse("[material]\nmodel = \"vgm\"\n");
        let keys: Vec<String> = cfg
            .build()
            .unwrap_err()
            .into_iter()
            .map(|e| e.key)
            .collect();
        assert_eq!(
            keys,
            [
                "material.density_kg_m3",
                "material.gamma_dot_f_s",
                "material.eta_pa_s",
                "material.c_w1_pa",
                "material.phi_rad",
                "material.theta_f_rad",
                "material.kappa",
            ]
        );
        let e = parse("[material]\n").build().unwrap_err();
        assert_eq!(e.len(), 2);
        assert!(e.iter().all(ParamError::is_missing));
        assert_eq!(
            e[1].to_string(),
            "material.model: missing; expected one of \"newtonian\", \"bingham\", \"herschel-bulkley\", \"vgm\""
        );
    }

    #[test]
    fn missing_and_bad_values_together() {
        let cfg = parse(
            "[material]\nmodel = \"herschel-bulkley\"\ndensity_kg_m3 = -5.0\nn = 3.0\nbeta_s = -1.0\nkappa = 1.0\ntau_sy_pa = 1.0\n",
        );
        let msgs = err_strings(&cfg);
        assert_eq!(
            msgs,
            [
                "material.density_kg_m3 = -5: must be > 0",
                "material.kappa = 1: is not a parameter of model \"herschel-bulkley\" (remove it)",
                "material.tau0_pa: missing; expected a number >= 0 (Pa), or a preset",
                "material.k_pa_sn: missing; expected a number > 0 (Pa*s^n)",
                "material.eta_s_pa_s_per_m: missing; expected a number >= 0 (Pa*s/m), given together with tau_sy_pa",
                "material.n = 3: must be in (0, 2]",
                "material.beta_s = -1: must be > 0",
            ]
        );
    }

    #[test]
    fn herschel_bulkley_and_newtonian_from_toml() {
        let cfg = parse("[material]\nmodel = \"herschel-bulkley\"\ndensity_kg_m3 = 2000.0\ntau0_pa = 50.0\nk_pa_sn = 20.0\nn = 0.5\nbeta_s = 2.0\n");
        let (m, _, slip) = cfg.build().unwrap();
        assert_eq!(slip, None);
        let Rheology::HerschelBulkley(h) = m else {
            panic!()
        };
        assert_eq!(h.gamma_dot_min_s, DEFAULT_GAMMA_DOT_MIN_S);
        let cfg =
            parse("[material]\nmodel = \"newtonian\"\ndensity_kg_m3 = 1000.0\nmu_pa_s = 1e-3\n");
        assert_eq!(
            cfg.build().unwrap(),
            (
                Rheology::Newtonian(Newtonian { mu_pa_s: 1e-3 }),
                1000.0,
                None
            )
        );
        // preset with newtonian: density and slip from the preset, mu still required
        let cfg =
            parse("[material]\nmodel = \"newtonian\"\npreset = \"series2\"\nmu_pa_s = 100.0\n");
        let (_, rho, slip) = cfg.build().unwrap();
        assert_eq!((rho, slip), (2160.9, Some(Preset::Series2.slip())));
    }

    #[test]
    fn unknown_keys_and_names_are_refused_by_serde() {
        assert!(toml::from_str::<Case>("[material]\nmodel = \"vgm\"\nkapa = 1.0\n").is_err());
        assert!(toml::from_str::<Case>("[material]\nmodel = \"casson\"\n").is_err());
        assert!(
            toml::from_str::<Case>("[material]\nmodel = \"vgm\"\npreset = \"series4\"\n").is_err()
        );
        assert!(toml::from_str::<Case>("[material]\nmodel = \"vgm\"\nkappa = \"two\"\n").is_err());
    }

    #[test]
    fn serializes_back_to_the_same_table() {
        let cfg = parse(
            "[material]\nmodel = \"herschel-bulkley\"\npreset = \"series1\"\nk_pa_sn = 3.0\n",
        );
        let text = toml::to_string(&cfg).unwrap();
        assert_eq!(toml::from_str::<MaterialConfig>(&text).unwrap(), cfg);
        let resolved = cfg.resolved();
        assert_eq!(resolved.tau0_pa, Some(1254.0));
        assert_eq!(resolved.k_pa_sn, Some(3.0));
    }

    /// `slip_law = "pa-s-over-delta"`: the preset's Table 2 eta_s (100, 40, 5) is read in Pa*s
    /// under the key `eta_s_pa_s`; the other law's key and a slip layer without that law are
    /// refused.
    #[test]
    fn slip_law_reads_table2_eta_s_in_pa_s() {
        let cfg = parse("[material]\nmodel = \"vgm\"\npreset = \"series2\"\nslip_law = \"pa-s-over-delta\"\nslip_layer_m = 0.0032\n");
        let (_, _, slip) = cfg.build().unwrap();
        assert_eq!(
            slip,
            Some(SlipPreset {
                tau_sy_pa: 1.0,
                eta_s: 40.0,
                slip_law: SlipLaw::PaSOverDelta,
                slip_layer_m: Some(0.0032),
            })
        );
        let cfg = parse("[material]\nmodel = \"vgm\"\npreset = \"series1\"\nslip_law = \"pa-s-over-delta\"\neta_s_pa_s = 7.0\n");
        assert_eq!(cfg.build().unwrap().2.unwrap().eta_s, 7.0);
        let cfg = parse("[material]\nmodel = \"vgm\"\npreset = \"series1\"\nslip_law = \"pa-s-over-delta\"\neta_s_pa_s_per_m = 7.0\n");
        assert_eq!(cfg.build().unwrap_err()[0].key, "material.eta_s_pa_s_per_m");
        let cfg =
            parse("[material]\nmodel = \"vgm\"\npreset = \"series1\"\nslip_layer_m = 0.003\n");
        assert_eq!(cfg.build().unwrap_err()[0].key, "material.slip_layer_m");
        let cfg = parse("[material]\nmodel = \"newtonian\"\ndensity_kg_m3 = 1000.0\nmu_pa_s = 1.0\nslip_law = \"pa-s-over-delta\"\ntau_sy_pa = 1.0\n");
        assert_eq!(
            err_strings(&cfg),
            ["material.eta_s_pa_s: missing; expected a number >= 0 (Pa*s), given together with tau_sy_pa (slip_law = \"pa-s-over-delta\")"]
        );
    }

    /// The VGM variant keys: read into the model's options (defaults otherwise), refused for
    /// other models, `plug_m_s` only with the regularised plug.
    #[test]
    fn vgm_variant_keys() {
        use crate::model::rheology::vgm::*;
        let (m, _, _) = parse("[material]\nmodel = \"vgm\"\npreset = \"series1\"\n")
            .build()
            .unwrap();
        let Rheology::Vgm(v) = m else { panic!() };
        assert_eq!(v.options, VgmOptions::default());
        let cfg = parse(
            "[material]\nmodel = \"vgm\"\npreset = \"series1\"\nfailure_switch = \"stress\"\nunloading = \"regularised-plug\"\nplug_m_s = 20.0\nfailure = \"irreversible\"\nfailure_sigma_n = \"table2\"\nshear_clock = \"failed-time\"\n",
        );
        let (m, _, _) = cfg.build().unwrap();
        let Rheology::Vgm(v) = m else { panic!() };
        assert_eq!(
            v.options,
            VgmOptions {
                failure_switch: FailureSwitch::Stress,
                unloading: Unloading::RegularisedPlug,
                plug_m_s: 20.0,
                failure: Failure::Irreversible,
                failure_sigma_n: FailureSigmaN::Table2,
                shear_clock: ShearClock::FailedTime,
            }
        );
        let text = toml::to_string(&cfg).unwrap();
        assert_eq!(toml::from_str::<MaterialConfig>(&text).unwrap(), cfg);
        let cfg = parse("[material]\nmodel = \"bingham\"\npreset = \"series1\"\nbeta_s = 10.0\nunloading = \"regularised-plug\"\n");
        assert_eq!(cfg.build().unwrap_err()[0].key, "material.unloading");
        let cfg = parse("[material]\nmodel = \"vgm\"\npreset = \"series1\"\nplug_m_s = 20.0\n");
        assert_eq!(cfg.build().unwrap_err()[0].key, "material.plug_m_s");
        let cfg = parse("[material]\nmodel = \"vgm\"\npreset = \"series1\"\nunloading = \"regularised-plug\"\nplug_m_s = 0.0\n");
        assert_eq!(cfg.build().unwrap_err()[0].key, "material.plug_m_s");
        assert!(
            toml::from_str::<Case>("[material]\nmodel = \"vgm\"\nunloading = \"plug\"\n").is_err()
        );
    }

    /// End-to-end: a built vgm series1 particle at Table 2's sigma_n fails and softens.
    #[test]
    fn built_vgm_runs() {
        let (m, _, _) = parse("[material]\nmodel = \"vgm\"\npreset = \"series1\"\n")
            .build()
            .unwrap();
        let mut s: MaterialState = m.initial_state();
        m.advance(&mut s, 1.0, 2412.0, 0.01);
        assert!(s.failed && s.theta_rad < 0.284);
    }
}
