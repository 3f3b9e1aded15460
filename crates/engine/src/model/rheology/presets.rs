//! Material presets from Cao & Li (2017) Tables 1 and 2: the three mortar series, with the VGM
//! parameters of Eqs. 17-19, the Bingham parameters of Eqs. 13/15 and the slip parameters of Eq. 20
//! ([`SeriesData`], [`SERIES`]), selected in a case file by `preset = "series1"` ([`Preset`]). Each
//! model reads the row's values it needs ([`super::RheologyModel::from_config`]).
//!
//! Densities are the sums of Table 1's unit masses (validation.md: 2201.6, 2160.9, 2086.8 kg/m^3).
//! The slip viscosity eta_s of Eq. 20: Table 2 prints 100, 40 and 5 Pa*s. The presets carry these
//! numbers; `slip_law` says in which unit they are read: `"pa-s-per-m"` (default: Pa*s/m, stress per
//! slip velocity, key `eta_s_pa_s_per_m`) or `"pa-s-over-delta"` (as printed: Pa*s over the
//! slip-layer thickness delta, key `eta_s_pa_s`; walls::slip).
//! Table 2 gives no beta for Eq. 15: a Bingham model still needs `beta_s`.

use super::vgm::VgmOptions;
use super::{Bingham, Vgm};
use serde::{Deserialize, Serialize};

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
}
