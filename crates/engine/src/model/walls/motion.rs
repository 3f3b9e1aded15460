//! Prescribed wall motion: constant velocity from a start time until it has moved a given
//! distance or for a given time (the L-flow gate of Cao & Li 2017, Section 4.2, rises at
//! 0.1 m/s and stops after 0.25 m).

use crate::base::dim::{from_slice, Vector};
use serde::Deserialize;

/// `motion = { velocity_m_s = [0, 0.1], start_s = 0, stop_after_m = 0.25 }`.
#[derive(Clone, Debug, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MotionConfig {
    /// Velocity while moving (m/s).
    pub velocity_m_s: Vec<f64>,
    /// Time the motion starts (s).
    #[serde(default)]
    pub start_s: f64,
    /// Stop after this distance (m).
    #[serde(default)]
    pub stop_after_m: Option<f64>,
    /// Stop after this duration of motion (s).
    #[serde(default)]
    pub stop_after_s: Option<f64>,
}

/// A resolved motion law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion<const D: usize> {
    /// Velocity while moving (m/s).
    pub velocity: Vector<D>,
    /// Start time (s).
    pub start_s: f64,
    /// Duration of the motion (s), may be infinite.
    pub duration_s: f64,
}

impl MotionConfig {
    /// Resolves the motion, or says which key is wrong.
    pub fn resolve<const D: usize>(&self, prefix: &str) -> Result<Motion<D>, (String, String)> {
        let v = from_slice::<D>(&self.velocity_m_s)
            .filter(|v| v.iter().all(|c| c.is_finite()))
            .ok_or_else(|| {
                (
                    format!("{prefix}.velocity_m_s"),
                    format!("{:?}: must be {D} finite numbers (m/s)", self.velocity_m_s),
                )
            })?;
        if !self.start_s.is_finite() || self.start_s < 0.0 {
            return Err((
                format!("{prefix}.start_s"),
                format!("{}: must be >= 0 s", self.start_s),
            ));
        }
        let mut duration = f64::INFINITY;
        if let Some(d) = self.stop_after_m {
            if !(d > 0.0 && d.is_finite()) {
                return Err((
                    format!("{prefix}.stop_after_m"),
                    format!("{d}: must be > 0 m"),
                ));
            }
            let speed = v.norm();
            if speed > 0.0 {
                duration = duration.min(d / speed);
            }
        }
        if let Some(t) = self.stop_after_s {
            if !(t > 0.0 && t.is_finite()) {
                return Err((
                    format!("{prefix}.stop_after_s"),
                    format!("{t}: must be > 0 s"),
                ));
            }
            duration = duration.min(t);
        }
        Ok(Motion {
            velocity: v,
            start_s: self.start_s,
            duration_s: duration,
        })
    }
}

impl<const D: usize> Motion<D> {
    /// Displacement from the initial position at time `t_s` (m).
    pub fn displacement(&self, t_s: f64) -> Vector<D> {
        self.velocity * (t_s - self.start_s).clamp(0.0, self.duration_s)
    }

    /// Velocity at time `t_s` (m/s).
    pub fn velocity_at(&self, t_s: f64) -> Vector<D> {
        if t_s >= self.start_s && t_s < self.start_s + self.duration_s {
            self.velocity
        } else {
            Vector::<D>::zeros()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's gate: 0.1 m/s up, stops after 0.25 m, i.e. at t = 2.5 s.
    #[test]
    fn gate_of_the_paper() {
        let m = MotionConfig {
            velocity_m_s: vec![0.0, 0.1],
            start_s: 0.0,
            stop_after_m: Some(0.25),
            stop_after_s: None,
        }
        .resolve::<2>("walls[1].motion")
        .expect("valid");
        assert!((m.duration_s - 2.5).abs() < 1e-12);
        assert!((m.displacement(1.0)[1] - 0.1).abs() < 1e-12);
        assert!((m.displacement(10.0)[1] - 0.25).abs() < 1e-12);
        assert_eq!(m.velocity_at(3.0)[1], 0.0);
        assert_eq!(m.velocity_at(1.0)[1], 0.1);
    }
}
