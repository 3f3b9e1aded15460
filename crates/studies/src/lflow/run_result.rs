//! What one L-flow run gave, as the reading study and the report score it ([`RunResult`]), and
//! the mean tau_f* of the failed particles low and high in the flow ([`tau_low_high`]).

use rheosph_engine::run::Snapshot;

/// What one run gave (kept as `result.json` in the run's folder, so that a study run again
/// into the same folder reuses it: the reading study's `run_study`).
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct RunResult {
    /// Case name.
    pub name: String,
    /// Final flow distance (m).
    #[serde(with = "nan_as_null")]
    pub distance_m: f64,
    /// Flow stop time (s), if it stopped.
    pub stop_s: Option<f64>,
    /// It flowed faster than the stop speed at some output.
    pub flowed: bool,
    /// Its front reached the channel's end wall (within 2 dx).
    pub reached_end: bool,
    /// Final simulated time (s).
    pub final_time_s: f64,
    /// Wall-clock time of the run (s).
    pub wall_s: f64,
    /// (t, mean tau_f*, mean eta_t) at each output.
    #[serde(with = "nan_as_null::rows")]
    pub means: Vec<[f64; 3]>,
    /// Mean tau_f* of the moving failed particles in the lower and upper half (split at
    /// their median height) at the first output at or after 1 s; NaN when fewer than 4.
    #[serde(with = "nan_as_null::pair")]
    pub tau_low_high_pa: (f64, f64),
    /// Peak flow velocity (m/s).
    pub vmax_m_s: f64,
    /// The error, if the run failed.
    pub error: Option<String>,
    /// The pressure criterion at the last output (the reading study's `pressure_noise_of`).
    pub pressure: Option<PressureNoise>,
}

/// Lower-half and upper-half means of tau_f* of the failed particles faster than `v_min`.
pub fn tau_low_high(s: &Snapshot, v_min: f64) -> (f64, f64) {
    let pick = |vmin: f64| -> Vec<(f64, f64)> {
        (0..s.x.len())
            .filter(|&i| s.failed[i] && s.speed_m_s[i] > vmin && s.tau_f_star_pa[i].is_finite())
            .map(|i| (s.x[i][1], s.tau_f_star_pa[i]))
            .collect()
    };
    let mut p = pick(v_min);
    if p.len() < 4 {
        p = pick(-1.0);
    }
    if p.len() < 4 {
        return (f64::NAN, f64::NAN);
    }
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    let half = p.len() / 2;
    let mean = |v: &[(f64, f64)]| v.iter().map(|q| q.1).sum::<f64>() / v.len() as f64;
    (mean(&p[..half]), mean(&p[half..]))
}

/// Floats that may be NaN in `result.json`: JSON has no NaN, so it is written as `null` and
/// read back as NaN.
pub(crate) mod nan_as_null {
    use serde::{Deserialize, Deserializer, Serializer};

    fn out(v: f64) -> Option<f64> {
        v.is_finite().then_some(v)
    }

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        serde::Serialize::serialize(&out(*v), s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }

    pub mod pair {
        use super::*;

        pub fn serialize<S: Serializer>(v: &(f64, f64), s: S) -> Result<S::Ok, S::Error> {
            serde::Serialize::serialize(&(out(v.0), out(v.1)), s)
        }

        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<(f64, f64), D::Error> {
            let (a, b) = <(Option<f64>, Option<f64>)>::deserialize(d)?;
            Ok((a.unwrap_or(f64::NAN), b.unwrap_or(f64::NAN)))
        }
    }

    pub mod rows {
        use super::*;

        pub fn serialize<S: Serializer>(v: &[[f64; 3]], s: S) -> Result<S::Ok, S::Error> {
            let rows: Vec<[Option<f64>; 3]> = v.iter().map(|r| r.map(out)).collect();
            serde::Serialize::serialize(&rows, s)
        }

        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<[f64; 3]>, D::Error> {
            let rows = Vec::<[Option<f64>; 3]>::deserialize(d)?;
            Ok(rows
                .into_iter()
                .map(|r| r.map(|x| x.unwrap_or(f64::NAN)))
                .collect())
        }
    }
}

/// The pressure-noise criterion on a simulation's current state.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PressureNoise {
    /// Fluid particles.
    pub n: usize,
    /// Share of fluid particles with p < 0.
    pub tension_share: f64,
    /// RMS over the fluid of `p_i - <p>_i`, `<p>_i` the Shepard-normalised kernel average of
    /// the pressure over i's fluid neighbourhood (i included) (Pa).
    pub rms_deviation_pa: f64,
    /// The hydrostatic scale `rho0 |g| H`, H the fluid's current height (highest particle
    /// above the lowest) (Pa).
    pub hydrostatic_pa: f64,
    /// `rms_deviation_pa / hydrostatic_pa`.
    #[serde(with = "nan_as_null")]
    pub relative: f64,
    /// Share of fluid particles with p < -0.01 rho0 |g| H (tension beyond 1 % of the
    /// hydrostatic scale).
    pub tension_beyond_1pc_share: f64,
    /// Share of fluid particles in tension among those with a full neighbourhood (at least
    /// 90 % of the largest neighbour count; the free-surface particles left out).
    pub interior_tension_share: f64,
    /// The lowest pressure (Pa).
    pub min_p_pa: f64,
    /// Share of fluid particles whose tension exceeds their own shear stress, `p < -tau`
    /// (`tau = eta_app gamma_dot`, the magnitude of the deviatoric stress). Down to `-tau` a
    /// negative pressure is mechanical, not noise: at a traction-free surface `p = tau_nn`,
    /// and `|tau_nn| <= tau` (docs/validation.md "Pressure noise"), so a creeping
    /// visco-plastic skin stretched along its surface is in tension down to about `-tau`.
    /// Zero tau (a fluid at rest, a Newtonian fluid barely moving) leaves the plain count.
    #[serde(default)]
    pub unbalanced_tension_share: f64,
}
