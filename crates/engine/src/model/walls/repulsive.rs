//! Monaghan's repulsive boundary force (Monaghan 1994, J. Comput. Phys. 110:399, ref. [28] of
//! Cao & Li 2017, Section 2.6): a Lennard-Jones-like central force per unit mass that a wall
//! particle exerts on a fluid particle closer than `r0`,
//! `f = D [(r0/r)^p1 - (r0/r)^p2] r_vec / r^2` for `r < r0`, zero beyond.

use serde::Deserialize;

/// Parameters of the repulsive force; `d_m2_s2 = None` means the documented default
/// `D = max(5 g H, U^2)` (H: initial fluid height along gravity, U: expected speed).
#[derive(Clone, Copy, Debug, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RepulsiveConfig {
    /// Strength D (m^2/s^2).
    pub d_m2_s2: Option<f64>,
    /// Cut-off r0 as a multiple of dx.
    #[serde(default = "one")]
    pub r0_over_dx: f64,
    /// Repulsive exponent p1.
    #[serde(default = "p1")]
    pub p1: i32,
    /// Attractive exponent p2 (< p1).
    #[serde(default = "p2")]
    pub p2: i32,
}

fn one() -> f64 {
    1.0
}
fn p1() -> i32 {
    12
}
fn p2() -> i32 {
    4
}

impl Default for RepulsiveConfig {
    fn default() -> Self {
        Self {
            d_m2_s2: None,
            r0_over_dx: 1.0,
            p1: 12,
            p2: 4,
        }
    }
}

/// The repulsive force law with resolved parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Repulsive {
    /// D (m^2/s^2).
    pub d: f64,
    /// r0 (m).
    pub r0: f64,
    /// p1.
    pub p1: i32,
    /// p2.
    pub p2: i32,
}

impl Repulsive {
    /// The factor `D [(r0/r)^p1 - (r0/r)^p2] / r^2` (1/s^2): the force per unit mass is this
    /// factor times the displacement from the wall particle to the fluid particle.
    #[inline]
    pub fn factor(&self, r: f64) -> f64 {
        if r >= self.r0 || r <= 0.0 {
            return 0.0;
        }
        let s = self.r0 / r;
        self.d * (s.powi(self.p1) - s.powi(self.p2)) / (r * r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The force law at tabulated points, computed independently: zero at and beyond r0,
    /// repulsive inside, exact value at r = r0/2 for p1 = 12, p2 = 4: D (4096 - 16) / r.
    #[test]
    fn force_law() {
        let f = Repulsive {
            d: 2.0,
            r0: 0.01,
            p1: 12,
            p2: 4,
        };
        assert_eq!(f.factor(0.01), 0.0);
        assert_eq!(f.factor(0.02), 0.0);
        let r = 0.005;
        let magnitude = f.factor(r) * r;
        assert!((magnitude - 2.0 * (4096.0 - 16.0) / r).abs() < 1e-9 * magnitude);
        assert!(f.factor(0.009) > 0.0);
    }
}
