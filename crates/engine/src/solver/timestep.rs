//! Adaptive time step, Eqs. 24-25 of Cao & Li (2017) (after Monaghan 1989), plus the explicit
//! viscous-diffusion limit the paper leaves out:
//! `dt = min(cfl * min(dt_f, dt_cv), k_v h^2 min_i(rho_i / eta_i))` with
//! `dt_f = min_i sqrt(h / |f_i|)` and `dt_cv = min_i h / (c_i + max_j |h v_ij . r_ij / r_ij^2|)`.

use crate::base::dim::Vector;
use crate::particles::Derived;
use rayon::prelude::*;
use std::fmt;

/// Which limit set the time step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DtLimit {
    /// Force limit dt_f of Eq. 25.
    Force,
    /// Courant limit dt_cv of Eq. 25.
    Courant,
    /// Viscous diffusion dt <= k h^2 rho / eta.
    Viscous,
    /// Shortened to land on an output or probe time, or a change of a wall's motion law.
    Output,
    /// Capped by the case's `sph.max_dt_s`.
    Max,
    /// Velocity limit `cfl h / max(|v| + sqrt(|p| / rho))` of the implicit pressure.
    Velocity,
    /// Acoustic Courant number cap `acoustic_courant h / c` of the implicit pressure.
    Acoustic,
}

impl DtLimit {
    /// Name used in outputs.
    pub fn name(&self) -> &'static str {
        match self {
            DtLimit::Force => "force",
            DtLimit::Courant => "courant",
            DtLimit::Viscous => "viscous",
            DtLimit::Output => "output",
            DtLimit::Max => "max_dt",
            DtLimit::Velocity => "velocity",
            DtLimit::Acoustic => "acoustic",
        }
    }
}

impl fmt::Display for DtLimit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The three limits (s) before the CFL factor is applied to the first two.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// dt_f (s).
    pub force_s: f64,
    /// dt_cv (s).
    pub courant_s: f64,
    /// k_v h^2 min(rho/eta) (s).
    pub viscous_s: f64,
    /// Implicit pressure only: `acoustic_courant h / c_max` (s; infinite otherwise).
    pub acoustic_s: f64,
}

/// Computes the limits from the last force evaluation.
pub fn limits<const D: usize>(
    h: f64,
    viscous_factor: f64,
    acc: &[Vector<D>],
    derived: &[Derived<D>],
    rho: &[f64],
) -> Limits {
    let (amax, cv, visc) = acc
        .par_iter()
        .zip(derived.par_iter())
        .zip(rho.par_iter())
        .with_max_len(crate::base::parallel::STREAM_CHUNK)
        .map(|((a, d), &r)| {
            let ratio = if d.viscosity > 0.0 {
                d.viscosity / r
            } else {
                0.0
            };
            (a.norm(), d.c + d.mu_max, ratio)
        })
        .reduce(
            || (0.0f64, 0.0f64, 0.0f64),
            |x, y| (x.0.max(y.0), x.1.max(y.1), x.2.max(y.2)),
        );
    Limits {
        force_s: if amax > 0.0 {
            (h / amax).sqrt()
        } else {
            f64::INFINITY
        },
        courant_s: if cv > 0.0 { h / cv } else { f64::INFINITY },
        viscous_s: if visc > 0.0 {
            viscous_factor * h * h / visc
        } else {
            f64::INFINITY
        },
        acoustic_s: f64::INFINITY,
    }
}

/// Eq. 24 plus the viscous limit: the step and the limit that set it.
pub fn choose(l: &Limits, cfl: f64) -> (f64, DtLimit) {
    let mut best = (cfl * l.force_s, DtLimit::Force);
    if cfl * l.courant_s < best.0 {
        best = (cfl * l.courant_s, DtLimit::Courant);
    }
    if l.viscous_s < best.0 {
        best = (l.viscous_s, DtLimit::Viscous);
    }
    if l.acoustic_s < best.0 {
        best = (l.acoustic_s, DtLimit::Acoustic);
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Eq. 24-25 by hand: h = 0.01, |f| = 9.81 -> dt_f = sqrt(0.01/9.81) = 0.031928;
    /// c = 20, mu_max = 0 -> dt_cv = 5e-4; eta/rho = 1e-6 -> dt_v = 0.125e-4/1e-6 = 12.5 s.
    #[test]
    fn limits_by_hand() {
        let acc = vec![Vector::<2>::new(0.0, -9.81)];
        let d = vec![Derived::<2> {
            c: 20.0,
            viscosity: 1e-3,
            ..Default::default()
        }];
        let l = limits(0.01, 0.125, &acc, &d, &[1000.0]);
        assert!((l.force_s - (0.01f64 / 9.81).sqrt()).abs() < 1e-12);
        assert!((l.courant_s - 5e-4).abs() < 1e-15);
        assert!((l.viscous_s - 12.5).abs() < 1e-9);
        let (dt, lim) = choose(&l, 0.3);
        assert_eq!(lim, DtLimit::Courant);
        assert!((dt - 1.5e-4).abs() < 1e-15);
        // A very viscous material: eta = 1000 Pa s -> dt_v = 0.125 * 1e-4 * 1000 / 1000 = 1.25e-5 s.
        let d = vec![Derived::<2> {
            c: 20.0,
            viscosity: 1000.0,
            ..Default::default()
        }];
        let (dt, lim) = choose(&limits(0.01, 0.125, &acc, &d, &[1000.0]), 0.3);
        assert_eq!(lim, DtLimit::Viscous);
        assert!((dt - 1.25e-5).abs() < 1e-15);
    }
}
