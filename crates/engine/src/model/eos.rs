//! Equation of state: Tait's form, Eq. 11 of Cao & Li (2017) (after Monaghan & Kos 1999),
//! `p = B [(rho/rho0)^a - 1]`, `B = c0^2 rho0 / a`, `a = 7`.

/// The Tait equation of state (Eq. 11).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tait {
    /// Reference density rho0 (kg/m^3).
    pub rho0_kg_m3: f64,
    /// Reference sound speed c0 (m/s).
    pub c0_m_s: f64,
    /// Exponent a (7 for water-like liquids).
    pub gamma: f64,
    b_pa: f64,
    /// Smallest pressure Eq. 11 returns (Pa): minus infinity (no floor), or 0 with
    /// `sph.tension = "clip"` ([`Tait::without_tension`]).
    floor_pa: f64,
}

impl Tait {
    /// Tait EOS with `a = 7`.
    pub fn new(rho0_kg_m3: f64, c0_m_s: f64) -> Self {
        let gamma = 7.0;
        Self {
            rho0_kg_m3,
            c0_m_s,
            gamma,
            b_pa: c0_m_s * c0_m_s * rho0_kg_m3 / gamma,
            floor_pa: f64::NEG_INFINITY,
        }
    }

    /// The same with no tension: `p = max(B [(rho/rho0)^a - 1], 0)` (`sph.tension = "clip"`,
    /// docs/equations.md section 6). The sound speed and the inverse are those of Eq. 11.
    pub fn without_tension(mut self) -> Self {
        self.floor_pa = 0.0;
        self
    }

    /// Whether negative pressures are clipped to 0.
    pub fn clips_tension(&self) -> bool {
        self.floor_pa == 0.0
    }

    /// The stiffness B (Pa).
    pub fn b_pa(&self) -> f64 {
        self.b_pa
    }

    /// Pressure (Pa) at density `rho` (kg/m^3), Eq. 11.
    #[inline]
    pub fn pressure(&self, rho: f64) -> f64 {
        let p = self.b_pa * (powi7(rho / self.rho0_kg_m3) - 1.0);
        // `max` with minus infinity returns p itself (NaN aside: the health check stops a
        // run at a non-finite density before its pressure is read).
        p.max(self.floor_pa)
    }

    /// Local sound speed `c = sqrt(dp/drho) = c0 (rho/rho0)^((a-1)/2)` (m/s).
    #[inline]
    pub fn sound_speed(&self, rho: f64) -> f64 {
        let r = rho / self.rho0_kg_m3;
        self.c0_m_s * r * r * r // (a - 1)/2 = 3
    }

    /// Inverse of Eq. 11: the density (kg/m^3) at pressure `p` (Pa).
    pub fn density(&self, p_pa: f64) -> f64 {
        self.rho0_kg_m3 * (1.0 + p_pa / self.b_pa).max(0.0).powf(1.0 / self.gamma)
    }
}

#[inline]
fn powi7(x: f64) -> f64 {
    let x2 = x * x;
    let x3 = x2 * x;
    x3 * x3 * x
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Eq. 11 at tabulated points, computed with powf independently; 1e-12 relative.
    #[test]
    fn tait_matches_equation_11() {
        let eos = Tait::new(1000.0, 20.0);
        let b = 20.0f64.powi(2) * 1000.0 / 7.0;
        assert!((eos.b_pa() - b).abs() < 1e-9);
        for r in [0.98f64, 1.0, 1.001, 1.01, 1.05] {
            let p = b * (r.powf(7.0) - 1.0);
            assert!((eos.pressure(1000.0 * r) - p).abs() <= 1e-12 * b);
            assert!((eos.density(p) - 1000.0 * r).abs() < 1e-9);
        }
        assert_eq!(eos.pressure(1000.0), 0.0);
        // c^2 = dp/drho by central difference
        let rho = 1010.0;
        let e = 1e-4;
        let dpdrho = (eos.pressure(rho + e) - eos.pressure(rho - e)) / (2.0 * e);
        assert!((eos.sound_speed(rho).powi(2) - dpdrho).abs() < 1e-6 * dpdrho);
    }

    /// `without_tension`: Eq. 11 above rho0, 0 below it, bit for bit.
    #[test]
    fn without_tension_clips_below_rho0() {
        let eos = Tait::new(1000.0, 20.0);
        let clip = eos.without_tension();
        assert!(clip.clips_tension() && !eos.clips_tension());
        for r in [0.9f64, 0.99, 0.999999] {
            assert!(eos.pressure(1000.0 * r) < 0.0);
            assert_eq!(clip.pressure(1000.0 * r), 0.0);
        }
        for r in [1.0f64, 1.001, 1.05] {
            assert_eq!(
                clip.pressure(1000.0 * r).to_bits(),
                eos.pressure(1000.0 * r).to_bits()
            );
        }
    }
}
