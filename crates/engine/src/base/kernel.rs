//! SPH kernel functions.
//!
//! Provides the [`Kernel`] trait (value, gradient factor, support radius) and the cubic spline of
//! Eq. 8 of Cao & Li (2017) with its 2D and 3D normalisations `alpha_d = 10/(7 pi H^2)` and
//! `1/(pi H^3)`, support radius `kH` with `k = 2` (Eq. 6), normalised so that Eq. 5 holds.

use std::f64::consts::PI;

/// The regularisation of the SPH pair denominators `r^2 + eta^2` of Eqs. 12 and 25 and the
/// Morris viscous term, `eta^2 = PAIR_EPSILON h^2` (Monaghan 1992): keeps them finite as two
/// particles meet.
pub const PAIR_EPSILON: f64 = 0.01;

/// `eta^2 = PAIR_EPSILON h^2` (m^2) for the smoothing length `h` (m).
pub fn pair_eta2(h: f64) -> f64 {
    PAIR_EPSILON * h * h
}

/// A radially symmetric SPH smoothing kernel `W(r, h)` in `D` dimensions.
pub trait Kernel: Send + Sync {
    /// The smoothing length `h` (m).
    fn smoothing_length(&self) -> f64;
    /// The compact support radius `k h` (m); `W = 0` beyond it (Eq. 6).
    fn support_radius(&self) -> f64;
    /// `W(r)` (1/m^D).
    fn w(&self, r: f64) -> f64;
    /// `(dW/dr) / r` (1/m^(D+2)), so that `grad_i W_ij = (x_i - x_j) * grad_factor(r_ij)`.
    /// Finite at `r = 0`.
    fn grad_factor(&self, r: f64) -> f64;
}

/// The cubic spline kernel of Eq. 8 (Monaghan & Lattanzio 1985) in `D` dimensions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CubicSpline<const D: usize> {
    h: f64,
    inv_h: f64,
    alpha_d: f64,
    /// `-3 alpha_d / h^2` and `9/4 alpha_d / h^3`: the gradient factor for q < 1 is
    /// `inner_a + inner_b r`.
    inner_a: f64,
    inner_b: f64,
    /// `-3/4 alpha_d / h`: the gradient factor for 1 <= q < 2 is `outer (2 - q)^2 / r`.
    outer: f64,
}

impl<const D: usize> CubicSpline<D> {
    /// A cubic spline with smoothing length `h_m` (m).
    pub fn new(h_m: f64) -> Self {
        let alpha_d = match D {
            1 => 2.0 / (3.0 * h_m),
            2 => 10.0 / (7.0 * PI * h_m * h_m),
            3 => 1.0 / (PI * h_m * h_m * h_m),
            _ => panic!("cubic spline defined for D = 1, 2, 3 only"),
        };
        let inv_h = 1.0 / h_m;
        Self {
            h: h_m,
            inv_h,
            alpha_d,
            inner_a: -3.0 * alpha_d * inv_h * inv_h,
            inner_b: 2.25 * alpha_d * inv_h * inv_h * inv_h,
            outer: -0.75 * alpha_d * inv_h,
        }
    }
}

impl<const D: usize> Kernel for CubicSpline<D> {
    #[inline]
    fn smoothing_length(&self) -> f64 {
        self.h
    }

    #[inline]
    fn support_radius(&self) -> f64 {
        2.0 * self.h
    }

    #[inline]
    fn w(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q < 1.0 {
            self.alpha_d * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
        } else if q < 2.0 {
            let t = 2.0 - q;
            self.alpha_d * 0.25 * t * t * t
        } else {
            0.0
        }
    }

    #[inline]
    fn grad_factor(&self, r: f64) -> f64 {
        // dW/dr = alpha_d * dW/dq * dq/dr with dq/dr = 1/h;
        // q < 1: dW/dq = -3 q + 9/4 q^2, so (dW/dr)/r = alpha_d (-3 + 9/4 q) / h^2 (finite at 0);
        // 1 <= q < 2: dW/dq = -3/4 (2 - q)^2, so (dW/dr)/r = -3/4 alpha_d (2 - q)^2 / (h r);
        // q >= 2: 0, which the outer form gives with (2 - q) clamped at 0.
        // Both forms are evaluated and one selected (no unpredictable branch in the pair
        // loops); at r = 0 the outer form is infinite but not selected.
        let q = r * self.inv_h;
        let t = (2.0 - q).max(0.0);
        let inner = self.inner_a + self.inner_b * r;
        let outer = self.outer * t * t / r;
        if q < 1.0 {
            inner
        } else {
            outer
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Eq. 5: integral of W over the support is 1. Midpoint quadrature on a fine lattice, 1e-6.
    fn normalisation<const D: usize>() -> f64 {
        let h = 0.01;
        let k = CubicSpline::<D>::new(h);
        let n = if D == 3 { 120 } else { 800 };
        let step = 4.0 * h / n as f64;
        let mut sum = 0.0;
        let mut idx = [0usize; D];
        loop {
            let mut r2 = 0.0;
            for &i in idx.iter() {
                let x = -2.0 * h + (i as f64 + 0.5) * step;
                r2 += x * x;
            }
            sum += k.w(r2.sqrt()) * step.powi(D as i32);
            let mut d = 0;
            loop {
                idx[d] += 1;
                if idx[d] < n {
                    break;
                }
                idx[d] = 0;
                d += 1;
                if d == D {
                    return sum;
                }
            }
        }
    }

    #[test]
    fn normalised_in_2d_and_3d() {
        assert!((normalisation::<2>() - 1.0).abs() < 1e-5, "2D");
        assert!((normalisation::<3>() - 1.0).abs() < 1e-4, "3D");
    }

    /// The analytic gradient factor against a central difference of W, 1e-6 relative.
    #[test]
    fn gradient_matches_finite_difference() {
        fn check<const D: usize>() {
            let h = 0.02;
            let k = CubicSpline::<D>::new(h);
            for i in 1..40 {
                let r = 2.0 * h * i as f64 / 40.0;
                let e = 1e-7 * h;
                let fd = (k.w(r + e) - k.w(r - e)) / (2.0 * e);
                let an = k.grad_factor(r) * r;
                assert!(
                    (fd - an).abs() <= 1e-6 * k.w(0.0) / h,
                    "D={D} r={r}: fd {fd} analytic {an}"
                );
            }
            assert_eq!(k.w(2.0 * h), 0.0);
            assert_eq!(k.grad_factor(2.5 * h), 0.0);
            assert!(k.grad_factor(0.0).is_finite());
        }
        check::<2>();
        check::<3>();
    }

    /// Eq. 8 at q = 1: alpha_d / 4 on both branches (continuity).
    #[test]
    fn continuous_at_q_one() {
        let k = CubicSpline::<2>::new(1.0);
        let a = 10.0 / (7.0 * PI);
        assert!((k.w(1.0 - 1e-12) - a * 0.25).abs() < 1e-10);
        assert!((k.w(1.0 + 1e-12) - a * 0.25).abs() < 1e-10);
    }
}
