//! Tangential wall conditions.
//!
//! Every wall couples to the fluid's viscous stress through its particles: the fluid particle's
//! strain rate (Eq. 14) includes the wall particles with a *ghost velocity* extrapolated across
//! the wall surface (Morris, Fox & Zhu 1997), and the momentum equation (Eq. 10) includes them
//! with the fluid particle's own stress mirrored onto them, so that the kernel truncation at the
//! wall cancels. The condition decides the ghost velocity:
//! - `no-slip`: the fluid velocity relative to the wall is reversed and scaled by the ratio of
//!   distances to the surface, `v_g = v_w - (d_w / d_i)(v_i - v_w)`, exact for a linear profile
//!   that vanishes on the surface;
//! - `free-slip`: only the normal part is reversed, the tangential part is copied (no shear);
//! - `murata`: free-slip for the viscous coupling plus Murata's visco-plastic slip traction
//!   (Eq. 20) on fluid particles next to the wall, opposing their slip velocity `v_s` relative
//!   to the wall. Two readings of Eq. 20's eta_s ([`SlipLaw`]):
//!   - `slip_law = "pa-s-per-m"` (default, the reading used so far): `tau_s = tau_sy + eta_s v_s`
//!     with eta_s in Pa s/m (stress per slip velocity), key `eta_s_Pa_s_per_m`;
//!   - `slip_law = "pa-s-over-delta"` (Eq. 20 as printed, eta_s in Pa s, "the plastic viscosity
//!     of slippage"): `tau_s = tau_sy + eta_s v_s / delta`, key `eta_s_Pa_s`, with `delta` the
//!     slip-layer thickness: `slip_layer_m` if given, else the SPH reading, the particle's
//!     distance to the wall surface `d_i = max(r_iw . n_w - depth_w, dx/2)` measured from its
//!     nearest wall particle `w` of that wall (the particle the traction is applied through;
//!     the same `d_i` and dx/2 floor as the ghost velocity), so `dx/2 <= delta < dx` for the
//!     particles the law acts on (about dx/2 for the first row).
//! - `murata-material`: `murata` with the `[material]` table's `tau_sy_pa`, `slip_law`,
//!   `eta_s_pa_s_per_m` or `eta_s_pa_s`, and `slip_layer_m` (the presets carry Table 2's eta_s
//!   numbers, 100, 40 and 5, read in the unit of the law).

use crate::base::dim::Vector;
use crate::model::rheology::{check_ge0, check_gt0, KeyReader, ParamError, SeriesData};
use serde::Deserialize;

/// How Eq. 20's eta_s turns a slip velocity into a stress (module docs).
#[derive(Clone, Copy, Debug, Deserialize, serde::Serialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SlipLaw {
    /// `tau_s = tau_sy + eta_s v_s`, eta_s in Pa s/m (stress per slip velocity).
    #[default]
    PaSPerM,
    /// `tau_s = tau_sy + eta_s v_s / delta`, eta_s in Pa s, delta the slip-layer thickness.
    PaSOverDelta,
}

impl SlipLaw {
    /// The case-file spelling.
    pub fn name(self) -> &'static str {
        match self {
            SlipLaw::PaSPerM => "pa-s-per-m",
            SlipLaw::PaSOverDelta => "pa-s-over-delta",
        }
    }

    /// The key that gives eta_s under this law (wall table spelling).
    pub fn eta_key(self) -> &'static str {
        match self {
            SlipLaw::PaSPerM => "eta_s_Pa_s_per_m",
            SlipLaw::PaSOverDelta => "eta_s_Pa_s",
        }
    }

    fn is_default(&self) -> bool {
        *self == SlipLaw::PaSPerM
    }
}

/// The tangential condition of one wall.
#[derive(Clone, Copy, Debug, Deserialize, serde::Serialize, PartialEq, Default)]
#[serde(try_from = "WallConditionSpec", into = "WallConditionSpec")]
pub enum WallCondition {
    /// Fluid sticks to the wall.
    #[default]
    NoSlip,
    /// No tangential stress.
    FreeSlip,
    /// Murata's visco-plastic slip law, Eq. 20.
    Murata {
        /// Slip yield stress tau_sy (Pa).
        tau_sy_pa: f64,
        /// Slip viscosity eta_s: Pa s/m under [`SlipLaw::PaSPerM`], Pa s under
        /// [`SlipLaw::PaSOverDelta`].
        eta_s: f64,
        /// How eta_s is read.
        slip_law: SlipLaw,
        /// Slip-layer thickness delta (m) of [`SlipLaw::PaSOverDelta`]; None: the particle's
        /// wall distance (module docs).
        slip_layer_m: Option<f64>,
    },
    /// Murata's law with the material's slip keys (a preset's Table 2 values): resolved into
    /// [`WallCondition::Murata`] when the case is set up.
    MurataMaterial,
}

/// The `[material]` table's slip keys (Eq. 20), which give the material's own Murata law: the
/// condition of the walls that say `murata-material`. Mapping onto [`WallCondition::Murata`]:
/// `tau_sy_pa` -> `tau_sy_pa`; `eta_s_pa_s_per_m` (law `"pa-s-per-m"`, the default) or
/// `eta_s_pa_s` (law `"pa-s-over-delta"`) -> `eta_s`; `slip_law` -> `slip_law`; `slip_layer_m` ->
/// `slip_layer_m`. `tau_sy_pa` and the eta_s key of the law come together or not at all (both
/// absent: no slip law); the other law's key is an error; a preset fills the key of the chosen law
/// with Table 2's number; `slip_layer_m` (> 0 m) only with `"pa-s-over-delta"`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize, serde::Serialize)]
pub struct MaterialSlipKeys {
    /// Slip yield stress tau_sy (Pa).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tau_sy_pa: Option<f64>,
    /// eta_s in Pa*s/m, for `slip_law = "pa-s-per-m"`.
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
}

impl MaterialSlipKeys {
    /// The slip keys of `[material]`.
    pub const KEYS: [&'static str; 5] = [
        "tau_sy_pa",
        "eta_s_pa_s_per_m",
        "slip_law",
        "eta_s_pa_s",
        "slip_layer_m",
    ];

    /// Reads the value of the slip key `key` (one of [`Self::KEYS`]) from a `[material]` table
    /// being read key by key.
    pub(crate) fn read_value<'de, A: serde::de::MapAccess<'de>>(
        &mut self,
        key: &str,
        map: &mut A,
    ) -> Result<(), A::Error> {
        match key {
            "tau_sy_pa" => self.tau_sy_pa = Some(map.next_value()?),
            "eta_s_pa_s_per_m" => self.eta_s_pa_s_per_m = Some(map.next_value()?),
            "slip_law" => self.slip_law = Some(map.next_value()?),
            "eta_s_pa_s" => self.eta_s_pa_s = Some(map.next_value()?),
            "slip_layer_m" => self.slip_layer_m = Some(map.next_value()?),
            other => {
                return Err(serde::de::Error::custom(format!(
                    "`{other}` is not a slip key of [material]"
                )))
            }
        }
        Ok(())
    }

    /// The Murata condition these keys give (None: no slip keys and no preset), with Table 2's
    /// tau_sy and eta_s from the preset where a key is not given; problems go to `keys`.
    pub fn condition(
        &self,
        preset: Option<&SeriesData>,
        keys: &mut KeyReader,
    ) -> Option<WallCondition> {
        let law = self.slip_law.unwrap_or_default();
        let table2_eta = preset.map(|p| p.eta_s_pa_s_per_m);
        let (eta_key, eta_given, other_key, other) = match law {
            SlipLaw::PaSPerM => (
                "eta_s_pa_s_per_m",
                self.eta_s_pa_s_per_m.or(table2_eta),
                "eta_s_pa_s",
                self.eta_s_pa_s,
            ),
            SlipLaw::PaSOverDelta => (
                "eta_s_pa_s",
                self.eta_s_pa_s.or(table2_eta),
                "eta_s_pa_s_per_m",
                self.eta_s_pa_s_per_m,
            ),
        };
        let tau_sy_given = self.tau_sy_pa.or(preset.map(|p| p.tau_sy_pa));
        if let Some(v) = other {
            keys.push(ParamError::new(
                format!("material.{other_key}"),
                v,
                format!(
                    "is not the eta_s key of slip_law = \"{}\" (give {eta_key})",
                    law.name()
                ),
            ));
        }
        if let Some(d) = self.slip_layer_m {
            if law != SlipLaw::PaSOverDelta {
                keys.push(ParamError::new(
                    "material.slip_layer_m",
                    d,
                    "needs slip_law = \"pa-s-over-delta\"",
                ));
            } else {
                check_gt0(keys.errors(), "material.slip_layer_m", d);
            }
        }
        if tau_sy_given.is_none() && eta_given.is_none() {
            return None;
        }
        let tau_sy = keys.required(
            "tau_sy_pa",
            tau_sy_given,
            "a number >= 0 (Pa), given together with eta_s_pa_s_per_m",
        );
        let eta_s = keys.required(
            eta_key,
            eta_given,
            match law {
                SlipLaw::PaSPerM => "a number >= 0 (Pa*s/m), given together with tau_sy_pa",
                SlipLaw::PaSOverDelta => {
                    "a number >= 0 (Pa*s), given together with tau_sy_pa (slip_law = \"pa-s-over-delta\")"
                }
            },
        );
        if tau_sy_given.is_some() {
            check_ge0(keys.errors(), "material.tau_sy_pa", tau_sy);
        }
        if eta_given.is_some() {
            check_ge0(keys.errors(), &format!("material.{eta_key}"), eta_s);
        }
        Some(WallCondition::Murata {
            tau_sy_pa: tau_sy,
            eta_s,
            slip_law: law,
            slip_layer_m: self.slip_layer_m,
        })
    }
}

/// The case-file form of a Murata wall: `eta_s` under the key of its law.
#[derive(Clone, Copy, Debug, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MurataSpec {
    #[serde(rename = "tau_sy_Pa", alias = "tau_sy_pa")]
    tau_sy_pa: f64,
    #[serde(
        rename = "eta_s_Pa_s_per_m",
        alias = "eta_s_pa_s_per_m",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    eta_s_pa_s_per_m: Option<f64>,
    #[serde(
        rename = "eta_s_Pa_s",
        alias = "eta_s_pa_s",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    eta_s_pa_s: Option<f64>,
    #[serde(default, skip_serializing_if = "SlipLaw::is_default")]
    slip_law: SlipLaw,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    slip_layer_m: Option<f64>,
}

/// The case-file form of [`WallCondition`].
#[derive(Clone, Copy, Debug, Deserialize, serde::Serialize, PartialEq)]
#[serde(rename_all = "kebab-case")]
pub enum WallConditionSpec {
    NoSlip,
    FreeSlip,
    Murata(MurataSpec),
    MurataMaterial,
}

impl TryFrom<WallConditionSpec> for WallCondition {
    type Error = String;
    fn try_from(s: WallConditionSpec) -> Result<Self, String> {
        Ok(match s {
            WallConditionSpec::NoSlip => WallCondition::NoSlip,
            WallConditionSpec::FreeSlip => WallCondition::FreeSlip,
            WallConditionSpec::MurataMaterial => WallCondition::MurataMaterial,
            WallConditionSpec::Murata(m) => {
                let (given, other) = match m.slip_law {
                    SlipLaw::PaSPerM => (m.eta_s_pa_s_per_m, m.eta_s_pa_s),
                    SlipLaw::PaSOverDelta => (m.eta_s_pa_s, m.eta_s_pa_s_per_m),
                };
                let law = m.slip_law;
                if other.is_some() {
                    let wrong = match law {
                        SlipLaw::PaSPerM => SlipLaw::PaSOverDelta,
                        SlipLaw::PaSOverDelta => SlipLaw::PaSPerM,
                    };
                    return Err(format!(
                        "murata: `{}` is the eta_s of slip_law = \"{}\"; with slip_law = \"{}\" give `{}`",
                        wrong.eta_key(),
                        wrong.name(),
                        law.name(),
                        law.eta_key()
                    ));
                }
                let Some(eta_s) = given else {
                    return Err(format!(
                        "murata: missing `{}` (eta_s of slip_law = \"{}\")",
                        law.eta_key(),
                        law.name()
                    ));
                };
                if m.slip_layer_m.is_some() && law != SlipLaw::PaSOverDelta {
                    return Err(
                        "murata: `slip_layer_m` needs slip_law = \"pa-s-over-delta\"".into(),
                    );
                }
                WallCondition::Murata {
                    tau_sy_pa: m.tau_sy_pa,
                    eta_s,
                    slip_law: law,
                    slip_layer_m: m.slip_layer_m,
                }
            }
        })
    }
}

impl From<WallCondition> for WallConditionSpec {
    fn from(c: WallCondition) -> Self {
        match c {
            WallCondition::NoSlip => WallConditionSpec::NoSlip,
            WallCondition::FreeSlip => WallConditionSpec::FreeSlip,
            WallCondition::MurataMaterial => WallConditionSpec::MurataMaterial,
            WallCondition::Murata {
                tau_sy_pa,
                eta_s,
                slip_law,
                slip_layer_m,
            } => {
                let per_m = slip_law == SlipLaw::PaSPerM;
                WallConditionSpec::Murata(MurataSpec {
                    tau_sy_pa,
                    eta_s_pa_s_per_m: per_m.then_some(eta_s),
                    eta_s_pa_s: (!per_m).then_some(eta_s),
                    slip_law,
                    slip_layer_m,
                })
            }
        }
    }
}

/// Eq. 20's resistance per slip velocity, `tau_s = tau_sy + k v_s` (Pa s/m): `eta_s` under
/// [`SlipLaw::PaSPerM`]; `eta_s / delta` under [`SlipLaw::PaSOverDelta`] with `delta` the
/// given slip layer or the particle's wall distance `d_i` floored at `dx/2` (module docs).
#[inline]
pub fn slip_drag(
    eta_s: f64,
    slip_law: SlipLaw,
    slip_layer_m: Option<f64>,
    d_i: f64,
    half_dx: f64,
) -> f64 {
    match slip_law {
        SlipLaw::PaSPerM => eta_s,
        SlipLaw::PaSOverDelta => eta_s / slip_layer_m.unwrap_or(d_i.max(half_dx)),
    }
}

/// Whether a wall face with velocity `v_w` and unit normal `n` (into the fluid) moves away
/// from the fluid along its normal (`v_w . n < 0`: the lower end of a rising gate). Such a face
/// does not couple the fluid's normal velocity in the viscous term ([`WallCondition::ghost_velocity`],
/// [`WallCondition::ghost_coupling`]): a receding face cannot drag the mortar after it by
/// viscosity (docs/equations.md "Walls and boundary conditions"). A fixed wall, or one moving
/// along its own surface, never recedes.
#[inline]
pub fn recedes<const D: usize>(v_w: &Vector<D>, n: &Vector<D>) -> bool {
    v_w.dot(n) < 0.0
}

impl WallCondition {
    /// The ghost velocity of a wall particle (velocity `v_w`, unit normal `n` into the fluid,
    /// depth `depth_w` behind the surface) seen from a fluid particle at distance `d_i` from the
    /// surface with velocity `v_i`.
    #[inline]
    pub fn ghost_velocity<const D: usize>(
        &self,
        v_i: &Vector<D>,
        v_w: &Vector<D>,
        n: &Vector<D>,
        depth_w: f64,
        d_i: f64,
    ) -> Vector<D> {
        let ratio = depth_w / d_i;
        let rel = v_i - v_w;
        let un = n * rel.dot(n);
        match (self, recedes(v_w, n)) {
            (WallCondition::NoSlip, false) => v_w - rel * ratio,
            (WallCondition::NoSlip, true) => v_w + un - (rel - un) * ratio,
            (_, false) => v_w + (rel - un) - un * ratio,
            (_, true) => *v_i,
        }
    }

    /// The linear map `B` with `v_i - v_ghost = B (v_i - v_w)` for [`ghost_velocity`]
    /// (Self::ghost_velocity): `(1 + d_w/d_i) I` for no-slip, `(1 + d_w/d_i) n n^T` for
    /// free-slip and Murata (only the normal part couples); the normal part `n n^T` left out
    /// where the face [`recedes`]. Symmetric and positive semi-definite, so the implicit
    /// viscous operator stays symmetric positive definite.
    #[inline]
    pub fn ghost_coupling<const D: usize>(
        &self,
        v_w: &Vector<D>,
        n: &Vector<D>,
        depth_w: f64,
        d_i: f64,
    ) -> crate::base::dim::Tensor<D> {
        use crate::base::dim::Tensor;
        let s = 1.0 + depth_w / d_i;
        let nn = n * n.transpose();
        match (self, recedes(v_w, n)) {
            (WallCondition::NoSlip, false) => Tensor::<D>::identity() * s,
            (WallCondition::NoSlip, true) => (Tensor::<D>::identity() - nn) * s,
            (_, false) => nn * s,
            (_, true) => Tensor::<D>::zeros(),
        }
    }

    /// Eq. 20's (tau_sy (Pa), resistance per slip velocity (Pa s/m)) for a fluid particle at
    /// distance `d_i` from the surface of this wall ([`slip_drag`]); None for the other
    /// conditions.
    #[inline]
    pub fn murata_law(&self, d_i: f64, half_dx: f64) -> Option<(f64, f64)> {
        match *self {
            WallCondition::Murata {
                tau_sy_pa,
                eta_s,
                slip_law,
                slip_layer_m,
            } => Some((
                tau_sy_pa,
                slip_drag(eta_s, slip_law, slip_layer_m, d_i, half_dx),
            )),
            _ => None,
        }
    }

    /// Checks the parameters; the error's key is relative to the wall (`condition.murata.*`).
    pub fn validate(&self) -> Result<(), ParamError> {
        if let WallCondition::Murata {
            tau_sy_pa,
            eta_s,
            slip_law,
            slip_layer_m,
        } = *self
        {
            if !(tau_sy_pa >= 0.0 && tau_sy_pa.is_finite()) {
                return Err(ParamError::new(
                    "condition.murata.tau_sy_Pa",
                    tau_sy_pa,
                    "must be >= 0 Pa",
                ));
            }
            if !(eta_s >= 0.0 && eta_s.is_finite()) {
                let unit = match slip_law {
                    SlipLaw::PaSPerM => "Pa s/m",
                    SlipLaw::PaSOverDelta => "Pa s",
                };
                return Err(ParamError::new(
                    format!("condition.murata.{}", slip_law.eta_key()),
                    eta_s,
                    format!("must be >= 0 {unit}"),
                ));
            }
            if let Some(d) = slip_layer_m {
                if !(d > 0.0 && d.is_finite()) {
                    return Err(ParamError::new(
                        "condition.murata.slip_layer_m",
                        d,
                        "must be > 0 m",
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Murata's slip traction (Eq. 20) as a tangential acceleration with stick handled as a
/// constraint, so it never chatters:
/// - `u_t`: the particle's tangential velocity relative to the wall (m/s);
/// - `a_t`: its tangential acceleration from all other forces (m/s^2);
/// - `area_over_mass`: contact area per unit mass (m^2/kg; per unit depth in 2D);
/// - `dt`: the time step (s).
///
/// If stopping the particle relative to the wall within the step needs a traction no larger than
/// the slip resistance `tau_sy + eta_s |u_t|`, the particle sticks (returned acceleration cancels
/// `a_t` and `u_t / dt`). Otherwise it slips and the full resistance opposes the motion.
#[inline]
pub fn murata_acceleration<const D: usize>(
    tau_sy_pa: f64,
    eta_s_pa_s_per_m: f64,
    u_t: &Vector<D>,
    a_t: &Vector<D>,
    area_over_mass: f64,
    dt: f64,
) -> Vector<D> {
    let resist = (tau_sy_pa + eta_s_pa_s_per_m * u_t.norm()) * area_over_mass;
    let stop = -(a_t + u_t / dt);
    let need = stop.norm();
    if need <= resist {
        stop
    } else {
        // Slip: oppose the velocity the particle would have at the end of the step.
        let trial = u_t + a_t * dt;
        let tn = trial.norm();
        if tn > 0.0 {
            -trial * (resist / tn)
        } else {
            Vector::<D>::zeros()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    type V = Vector<2>;

    /// No-slip ghost velocity is the linear extrapolation of u = G y through u(0) = 0:
    /// fluid at y = d_i, wall particle at y = -depth.
    #[test]
    fn no_slip_extrapolates_linear_profile() {
        let g = 2.0;
        let (d_i, depth) = (0.3, 0.7);
        let v_i = V::new(g * d_i, 0.0);
        let ghost =
            WallCondition::NoSlip.ghost_velocity(&v_i, &V::zeros(), &V::new(0.0, 1.0), depth, d_i);
        assert!((ghost[0] - (-g * depth)).abs() < 1e-12);
    }

    /// Free slip copies the tangential velocity and reverses the normal one.
    #[test]
    fn free_slip_keeps_tangential() {
        let v_i = V::new(1.5, -0.2);
        let g =
            WallCondition::FreeSlip.ghost_velocity(&v_i, &V::zeros(), &V::new(0.0, 1.0), 0.5, 0.5);
        assert!((g - V::new(1.5, 0.2)).norm() < 1e-12);
    }

    /// `ghost_coupling` is the linear map of `ghost_velocity`: v_i - ghost = B (v_i - v_w) for
    /// arbitrary vectors (exact up to rounding, 1e-12).
    #[test]
    fn ghost_coupling_matches_ghost_velocity() {
        let n = V::new(0.6, 0.8);
        let v_i = V::new(1.3, -0.7);
        // An advancing face (v_w . n = 0.2) and a receding one (-0.2).
        for v_w in [V::new(0.2, 0.1), V::new(-0.2, -0.1)] {
            for c in [
                WallCondition::NoSlip,
                WallCondition::FreeSlip,
                WallCondition::Murata {
                    tau_sy_pa: 1.0,
                    eta_s: 2.0,
                    slip_law: SlipLaw::PaSPerM,
                    slip_layer_m: None,
                },
            ] {
                let g = c.ghost_velocity(&v_i, &v_w, &n, 0.7, 0.3);
                let b = c.ghost_coupling(&v_w, &n, 0.7, 0.3);
                assert!(
                    ((v_i - g) - b * (v_i - v_w)).norm() < 1e-12,
                    "{c:?} {v_w:?}"
                );
            }
        }
    }

    /// A face moving away from the fluid along its normal (the lower end of a rising gate)
    /// couples no normal velocity: the fluid's normal velocity relative to it gives no viscous
    /// pull (free-slip: no coupling at all; no-slip: the tangential part only, with the same
    /// weight `1 + d_w/d_i` as on a fixed wall). A face moving along itself (the gate's sides)
    /// couples as a fixed one.
    #[test]
    fn a_receding_face_does_not_pull_the_fluid_after_it() {
        let n = V::new(0.0, -1.0); // the lower end of a gate, the fluid below it
        let up = V::new(0.0, 0.1); // the gate rises at 0.1 m/s
        assert!(recedes(&up, &n));
        assert!(!recedes(&up, &V::new(1.0, 0.0))); // its side faces
        assert!(!recedes(&V::zeros(), &n)); // a fixed wall
        let v_i = V::new(0.03, 0.0); // mortar flowing out under the gate, not rising
        let b = WallCondition::FreeSlip.ghost_coupling(&up, &n, 0.7, 0.35);
        assert_eq!(b * (v_i - up), V::zeros());
        let b = WallCondition::NoSlip.ghost_coupling(&up, &n, 0.7, 0.35);
        let pull = b * (v_i - up);
        assert!((pull - V::new(3.0 * 0.03, 0.0)).norm() < 1e-15, "{pull:?}");
        // The same face at rest: free-slip couples the normal part, 3 (v_i - v_w) . n n.
        let b = WallCondition::FreeSlip.ghost_coupling(&V::zeros(), &n, 0.7, 0.35);
        assert_eq!(b * V::new(0.03, 0.02), V::new(0.0, 3.0 * 0.02));
    }

    /// Eq. 20 terminal slip: with drive a_t balanced by (tau_sy + eta_s v) A/m the particle
    /// neither accelerates nor sticks; below tau_sy it sticks exactly.
    #[test]
    fn murata_stick_and_slip() {
        let (tau_sy, eta_s, am) = (2.0, 100.0, 0.01);
        // Stick: drive 1 m/s^2 < tau_sy * A/m = 0.02? no: 1 > 0.02 -> use small drive.
        let a = murata_acceleration(tau_sy, eta_s, &V::zeros(), &V::new(0.01, 0.0), am, 1e-3);
        assert!(
            (a + V::new(0.01, 0.0)).norm() < 1e-15,
            "sticks: cancels the drive"
        );
        // Terminal: drive = (tau_sy + eta_s v) A/m at v = 0.5: 0.02 + 0.5 = 0.52
        let v = V::new(0.5, 0.0);
        let a = murata_acceleration(tau_sy, eta_s, &v, &V::new(0.52, 0.0), am, 1e-3);
        assert!((a[0] + 0.52).abs() < 1e-9, "{a:?}");
    }

    /// Eq. 20 as printed, `tau_s = tau_sy + eta_s v_s / delta` (slip_law = "pa-s-over-delta"):
    /// the resistance per slip velocity is eta_s / delta with delta the given slip layer, or
    /// the wall distance d_i floored at dx/2; the default law is eta_s itself (Pa s/m). The
    /// slipping particle's traction (per unit mass) is (tau_sy + eta_s v_s / delta) A / m
    /// (exact up to rounding, 1e-12 relative).
    #[test]
    fn murata_pa_s_over_delta_law() {
        let (tau_sy, eta_s, half_dx) = (2.0, 5.0, 0.005);
        let law = |slip_law, slip_layer_m| WallCondition::Murata {
            tau_sy_pa: tau_sy,
            eta_s,
            slip_law,
            slip_layer_m,
        };
        let per_m = law(SlipLaw::PaSPerM, None);
        let sph = law(SlipLaw::PaSOverDelta, None);
        let layer = law(SlipLaw::PaSOverDelta, Some(0.002));
        assert_eq!(per_m.murata_law(0.004, half_dx), Some((tau_sy, eta_s)));
        // SPH delta: d_i = 7 mm, and 4 mm floored at dx/2 = 5 mm
        assert_eq!(
            sph.murata_law(0.007, half_dx),
            Some((tau_sy, eta_s / 0.007))
        );
        assert_eq!(
            sph.murata_law(0.004, half_dx),
            Some((tau_sy, eta_s / 0.005))
        );
        // physical delta: independent of d_i
        assert_eq!(
            layer.murata_law(0.007, half_dx),
            Some((tau_sy, eta_s / 0.002))
        );
        assert_eq!(WallCondition::FreeSlip.murata_law(0.004, half_dx), None);
        // the traction of a particle slipping at v_s under a strong drive
        let (am, v_s) = (0.01, 0.3);
        for (c, d_i, delta) in [
            (sph, 0.007, 0.007),
            (sph, 0.004, 0.005),
            (layer, 0.007, 0.002),
        ] {
            let (ty, k) = c.murata_law(d_i, half_dx).unwrap();
            let a = murata_acceleration(ty, k, &V::new(v_s, 0.0), &V::new(1e3, 0.0), am, 1e-3);
            let expected = (tau_sy + eta_s * v_s / delta) * am;
            assert!(
                (a[0] + expected).abs() < 1e-12 * expected,
                "{a:?} vs {expected}"
            );
            assert_eq!(a[1], 0.0);
        }
    }

    /// The case-file forms: the default law keeps today's table (and its serialised form,
    /// so case hashes do not change); the Pa s law reads `eta_s_Pa_s`; a key of the other law,
    /// a missing eta_s or a slip layer without the Pa s law is refused.
    #[test]
    fn murata_case_file_forms() {
        #[derive(Deserialize, serde::Serialize)]
        struct W {
            condition: WallCondition,
        }
        let parse = |t: &str| toml::from_str::<W>(t).map(|w| w.condition);
        let old = parse("condition = { murata = { tau_sy_Pa = 2.0, eta_s_Pa_s_per_m = 100.0 } }")
            .unwrap();
        assert_eq!(
            old,
            WallCondition::Murata {
                tau_sy_pa: 2.0,
                eta_s: 100.0,
                slip_law: SlipLaw::PaSPerM,
                slip_layer_m: None
            }
        );
        assert_eq!(
            serde_json::to_string(&W { condition: old }).unwrap(),
            r#"{"condition":{"murata":{"tau_sy_Pa":2.0,"eta_s_Pa_s_per_m":100.0}}}"#
        );
        let new = parse(
            "condition = { murata = { tau_sy_Pa = 2.0, eta_s_Pa_s = 100.0, slip_law = \"pa-s-over-delta\", slip_layer_m = 0.003 } }",
        )
        .unwrap();
        assert_eq!(
            new,
            WallCondition::Murata {
                tau_sy_pa: 2.0,
                eta_s: 100.0,
                slip_law: SlipLaw::PaSOverDelta,
                slip_layer_m: Some(0.003)
            }
        );
        let back = toml::to_string(&W { condition: new }).unwrap();
        assert_eq!(parse(&back).unwrap(), new);
        for bad in [
            "condition = { murata = { tau_sy_Pa = 2.0, eta_s_Pa_s = 100.0 } }",
            "condition = { murata = { tau_sy_Pa = 2.0, eta_s_Pa_s_per_m = 1.0, slip_law = \"pa-s-over-delta\" } }",
            "condition = { murata = { tau_sy_Pa = 2.0, slip_law = \"pa-s-over-delta\" } }",
            "condition = { murata = { tau_sy_Pa = 2.0, eta_s_Pa_s_per_m = 1.0, slip_layer_m = 0.1 } }",
        ] {
            assert!(parse(bad).is_err(), "{bad}");
        }
        assert_eq!(
            parse("condition = \"murata-material\"").unwrap(),
            WallCondition::MurataMaterial
        );
        assert_eq!(
            parse("condition = \"free-slip\"").unwrap(),
            WallCondition::FreeSlip
        );
    }
}

/// The wall particle Murata's law acts from, for one fluid particle: of the Murata wall
/// particles it sees whose wall surface is less than 1.5 dx away (`d_i = r . n - depth`), the
/// nearest one (by the distance between the particles); the law applies when that particle's
/// wall surface is less than dx away (the fluid particle is in the first row). One rule for the
/// explicit momentum pass and the implicit stick/slip impulse.
#[derive(Clone, Copy, Debug, Default)]
pub struct NearestSlipWall {
    best: Option<(f64, usize, f64)>,
}

impl NearestSlipWall {
    /// Offers wall particle `w`, a Murata wall particle, at squared distance `r2` whose wall
    /// surface is `d_i` away from the fluid particle (m).
    #[inline]
    pub fn offer(&mut self, w: usize, r2: f64, d_i: f64, dx: f64) {
        if d_i < dx + 0.5 * dx && self.best.is_none_or(|(b, _, _)| r2 < b) {
            self.best = Some((r2, w, d_i));
        }
    }

    /// The wall particle and the wall distance `d_i` (m) if the law applies.
    #[inline]
    pub fn contact(&self, dx: f64) -> Option<(usize, f64)> {
        self.best
            .and_then(|(_, w, d_i)| (d_i < dx).then_some((w, d_i)))
    }
}

#[cfg(test)]
mod nearest_tests {
    use super::NearestSlipWall;

    #[test]
    fn nearest_within_one_and_a_half_dx_applies_within_dx() {
        let dx = 0.01;
        let mut n = NearestSlipWall::default();
        n.offer(1, 4e-4, 0.012, dx); // within 1.5 dx, not within dx
        assert_eq!(n.contact(dx), None);
        n.offer(2, 1e-4, 0.005, dx); // nearer and within dx
        n.offer(3, 2e-4, 0.001, dx); // farther: not taken
        n.offer(4, 1e-5, 0.02, dx); // beyond 1.5 dx: not taken
        assert_eq!(n.contact(dx), Some((2, 0.005)));
    }
}
