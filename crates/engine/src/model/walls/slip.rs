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
//!   (Eq. 20) `tau_s = eta_s v_s + tau_sy` on fluid particles next to the wall, opposing their
//!   slip velocity `v_s` relative to the wall, with `eta_s` in Pa s/m (validation.md: Eq. 20
//!   only balances in these units);
//! - `murata-material`: `murata` with the `[material]` table's `tau_sy_pa` and
//!   `eta_s_pa_s_per_m` (the presets carry Table 2's values).

use crate::base::dim::Vector;
use serde::Deserialize;

/// The tangential condition of one wall.
#[derive(Clone, Copy, Debug, Deserialize, serde::Serialize, PartialEq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum WallCondition {
    /// Fluid sticks to the wall.
    #[default]
    NoSlip,
    /// No tangential stress.
    FreeSlip,
    /// Murata's visco-plastic slip law, Eq. 20.
    Murata {
        /// Slip yield stress tau_sy (Pa).
        #[serde(rename = "tau_sy_Pa", alias = "tau_sy_pa")]
        tau_sy_pa: f64,
        /// Slip viscosity eta_s (Pa s/m).
        #[serde(rename = "eta_s_Pa_s_per_m", alias = "eta_s_pa_s_per_m")]
        eta_s_pa_s_per_m: f64,
    },
    /// Murata's law with the material's `tau_sy_pa` / `eta_s_pa_s_per_m` (a preset's Table 2
    /// values): resolved into [`WallCondition::Murata`] when the case is set up.
    MurataMaterial,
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
        match self {
            WallCondition::NoSlip => v_w - rel * ratio,
            WallCondition::FreeSlip
            | WallCondition::Murata { .. }
            | WallCondition::MurataMaterial => {
                let un = n * rel.dot(n);
                v_w + (rel - un) - un * ratio
            }
        }
    }

    /// The linear map `B` with `v_i - v_ghost = B (v_i - v_w)` for [`ghost_velocity`]
    /// (Self::ghost_velocity): `(1 + d_w/d_i) I` for no-slip, `(1 + d_w/d_i) n n^T` for
    /// free-slip and Murata (only the normal part couples). Symmetric and positive
    /// semi-definite, so the implicit viscous operator stays symmetric positive definite.
    #[inline]
    pub fn ghost_coupling<const D: usize>(
        &self,
        n: &Vector<D>,
        depth_w: f64,
        d_i: f64,
    ) -> crate::base::dim::Tensor<D> {
        let s = 1.0 + depth_w / d_i;
        match self {
            WallCondition::NoSlip => crate::base::dim::Tensor::<D>::identity() * s,
            WallCondition::FreeSlip
            | WallCondition::Murata { .. }
            | WallCondition::MurataMaterial => (n * n.transpose()) * s,
        }
    }

    /// Checks the parameters; (key suffix, message) on error.
    pub fn validate(&self) -> Result<(), (String, String)> {
        if let WallCondition::Murata {
            tau_sy_pa,
            eta_s_pa_s_per_m,
        } = *self
        {
            if !(tau_sy_pa >= 0.0 && tau_sy_pa.is_finite()) {
                return Err((
                    "condition.murata.tau_sy_Pa".into(),
                    format!("{tau_sy_pa}: must be >= 0 Pa"),
                ));
            }
            if !(eta_s_pa_s_per_m >= 0.0 && eta_s_pa_s_per_m.is_finite()) {
                return Err((
                    "condition.murata.eta_s_Pa_s_per_m".into(),
                    format!("{eta_s_pa_s_per_m}: must be >= 0 Pa s/m"),
                ));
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
        let (v_i, v_w) = (V::new(1.3, -0.7), V::new(0.2, 0.1));
        for c in [
            WallCondition::NoSlip,
            WallCondition::FreeSlip,
            WallCondition::Murata {
                tau_sy_pa: 1.0,
                eta_s_pa_s_per_m: 2.0,
            },
        ] {
            let g = c.ghost_velocity(&v_i, &v_w, &n, 0.7, 0.3);
            let b = c.ghost_coupling(&n, 0.7, 0.3);
            assert!(((v_i - g) - b * (v_i - v_w)).norm() < 1e-12, "{c:?}");
        }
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
