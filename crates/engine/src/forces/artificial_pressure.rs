//! Artificial pressure against the compressive lattice instability (`sph.artificial_pressure`;
//! docs/equations.md "Artificial pressure").
//!
//! The pressure force of Eq. 10, `-sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2) grad_i W_ij`, is for a
//! uniform pressure `p > 0` the gradient of `(p/rho^2) sum_i sum_j m W_ij`: the particles seek
//! the arrangement that minimises their summed kernel values. For the cubic spline of Eq. 8
//! the square lattice is not a minimum of that sum but a saddle, for `h/dx` from 1.25 to 2 in
//! 2D and for every `h/dx` in 3D, with modes that hardly change the density (so the equation
//! of state does not resist them). A tank at rest then rearranges after a fraction of a second
//! and sloshes (docs/validation.md, the hydrostatic tank). Particle shifting cannot see these
//! modes: they leave the concentration as uniform as the density.
//!
//! Monaghan (2000, J. Comput. Phys. 159:290) removed the tensile side of the same mechanism
//! with an extra pair pressure `(R_i + R_j) f_ij^n`, `f_ij = W(r_ij)/W(dx)`, `n = 4`,
//! `R_i = eps |p_i|/rho_i^2`. Here it acts on the compressive side (`R_i = eps max(p_i, 0) /
//! rho_i^2`) and with its lattice moment removed:
//!
//! `a_i -= sum_j m_j (R_i + R_j) (f_ij^4 - a_D) grad_i W_ij`,
//!
//! `a_D = sum_j f_j^4 r_j . grad W_j / sum_j r_j . grad W_j` over the regular lattice (0.411 in
//! 2D and 0.231 in 3D at `h/dx = 1.3`). Without `a_D` the extra term would scale the pressure
//! gradient of a linear field by `1 + eps a_D` (hydrostatics 2 % off at `eps = 0.05`); with it
//! a linear pressure on the lattice feels nothing, and the term adds stiffness to the pairs
//! near `dx` only. It makes the lattice a minimum for `eps` from about 0.05 to 0.15 at
//! `h/dx = 1.3` in 2D and 3D (the unit tests below compute the lattice's stiffness).
//! Symmetric in `i, j`: momentum is conserved.

use crate::base::kernel::Kernel;

/// The pair weight `f^n` with Monaghan's exponent `n = 4` (his choice).
#[inline]
fn weight(f: f64) -> f64 {
    let f2 = f * f;
    f2 * f2
}

/// The artificial pressure of a case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArtificialPressure {
    /// Coefficient `eps` (dimensionless; 0: off).
    pub epsilon: f64,
    /// `1 / W(dx)` (m^D).
    pub inv_w_dx: f64,
    /// The lattice moment `a_D` (dimensionless).
    pub moment: f64,
}

impl ArtificialPressure {
    /// `eps` for `kernel` on particles `dx` (m) apart.
    pub fn new<const D: usize, K: Kernel>(epsilon: f64, kernel: &K, dx: f64) -> Self {
        let inv_w_dx = 1.0 / kernel.w(dx);
        let (mut num, mut den) = (0.0, 0.0);
        for r in lattice_offsets::<D>(kernel.support_radius() / dx) {
            let rr = r.iter().map(|x| x * x).sum::<f64>().sqrt() * dx;
            // r . grad W = r^2 (dW/dr)/r.
            let x = rr * rr * kernel.grad_factor(rr);
            num += weight(kernel.w(rr) * inv_w_dx) * x;
            den += x;
        }
        Self {
            epsilon,
            inv_w_dx,
            moment: num / den,
        }
    }

    /// Whether the term is on.
    #[inline]
    pub fn is_on(&self) -> bool {
        self.epsilon > 0.0
    }

    /// The extra pair scalar (Pa m^6/kg^2) that multiplies `-m_j grad_i W_ij` like
    /// `p_i/rho_i^2 + p_j/rho_j^2`, for a pair with kernel value `w` (1/m^D) and the two
    /// particles' `p/rho^2`.
    #[inline]
    pub fn pair(&self, w: f64, p_over_rho2_i: f64, p_over_rho2_j: f64) -> f64 {
        self.epsilon
            * (weight(w * self.inv_w_dx) - self.moment)
            * (p_over_rho2_i.max(0.0) + p_over_rho2_j.max(0.0))
    }
}

/// The offsets (in spacings) of a regular lattice's nodes within `radius` spacings of a node,
/// the node itself excluded.
pub fn lattice_offsets<const D: usize>(radius: f64) -> Vec<[f64; D]> {
    let m = radius as i64 + 1;
    let side = (2 * m + 1) as usize;
    let mut out = Vec::new();
    for k in 0..side.pow(D as u32) {
        let c: [f64; D] =
            std::array::from_fn(|a| ((k / side.pow(a as u32)) % side) as f64 - m as f64);
        let r2: f64 = c.iter().map(|x| x * x).sum();
        if r2 > 0.0 && r2.sqrt() < radius {
            out.push(c);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::base::kernel::CubicSpline;
    use nalgebra::{DMatrix, DVector};

    /// The moment `a_D` from `scripts/lattice_stability.py` (docs/equations.md "Artificial pressure"):
    /// 0.4110 in 2D and 0.2313 in 3D at `h/dx = 1.3`; 0.5039 in 2D at 1.2. Tolerance 1e-4.
    #[test]
    fn lattice_moment_matches_the_script() {
        let dx = 0.01;
        let m2 = ArtificialPressure::new::<2, _>(0.05, &CubicSpline::<2>::new(1.3 * dx), dx);
        let m3 = ArtificialPressure::new::<3, _>(0.05, &CubicSpline::<3>::new(1.3 * dx), dx);
        let m12 = ArtificialPressure::new::<2, _>(0.05, &CubicSpline::<2>::new(1.2 * dx), dx);
        assert!((m2.moment - 0.4110).abs() < 1e-4, "{}", m2.moment);
        assert!((m3.moment - 0.2313).abs() < 1e-4, "{}", m3.moment);
        assert!((m12.moment - 0.5039).abs() < 1e-4, "{}", m12.moment);
    }

    #[test]
    fn pair_scalar_matches_its_formula() {
        let dx = 1e-2;
        let k = CubicSpline::<2>::new(1.3 * dx);
        let ap = ArtificialPressure::new::<2, _>(0.1, &k, dx);
        // At r = dx, f = 1: eps (1 - a) (R_i + R_j).
        let want = 0.1 * (1.0 - ap.moment) * 5e-3;
        assert!((ap.pair(k.w(dx), 3e-3, 2e-3) - want).abs() < 1e-15);
        // At r = 1.5 dx: f^4 = (W(1.5 dx)/W(dx))^4.
        let f = k.w(1.5 * dx) / k.w(dx);
        let want = 0.1 * (f.powi(4) - ap.moment) * 5e-3;
        assert!((ap.pair(k.w(1.5 * dx), 1e-3, 4e-3) - want).abs() < 1e-15);
        // No tension: a negative pressure counts as zero.
        let want = 0.1 * (1.0 - ap.moment) * 4e-3;
        assert!((ap.pair(k.w(dx), -1e-3, 4e-3) - want).abs() < 1e-15);
        let off = ArtificialPressure::new::<2, _>(0.0, &k, dx);
        assert_eq!(off.pair(k.w(dx), 1.0, 1.0), 0.0);
    }

    /// The smallest stiffness of the regular lattice (dx = 1, uniform `p/rho^2`) over Bloch
    /// modes `e exp(i k.x)` on a grid of wave vectors in `[0, pi]^D`: the pressure part
    /// `sum_j (1 - cos k.r_j) e.H_j.e`, `H_j` the Jacobian of the pair force
    /// `(2 + pair) grad W` per unit `p/rho^2` (central differences of the code's kernel and
    /// `pair`), plus the equation of state's part `s |sum_j sin(k.r_j) e.grad W_j|^2`, with
    /// `s = c^2 rho / (2 p)` = 98 for the tank's floor (c0 = 19.8 m/s, p = 2 kPa). In units
    /// of `W(0)`; negative: the lattice is unstable.
    fn min_lattice_stiffness<const D: usize>(h_over_dx: f64, eps: f64) -> f64 {
        let k = CubicSpline::<D>::new(h_over_dx);
        let ap = ArtificialPressure::new::<D, _>(eps, &k, 1.0);
        let s = 98.0;
        let norm = |r: &[f64; D]| r.iter().map(|x| x * x).sum::<f64>().sqrt();
        let force = |r: &[f64; D]| -> [f64; D] {
            let rr = norm(r);
            let g = k.grad_factor(rr) * (2.0 + ap.pair(k.w(rr), 1.0, 1.0));
            std::array::from_fn(|a| r[a] * g)
        };
        let offs = lattice_offsets::<D>(2.0 * h_over_dx);
        let n = if D == 2 { 17usize } else { 9 };
        let sigma = k.w(0.0);
        let mut worst = f64::INFINITY;
        for m in 1..n.pow(D as u32) {
            let kv: [f64; D] = std::array::from_fn(|a| {
                ((m / n.pow(a as u32)) % n) as f64 * std::f64::consts::PI / (n - 1) as f64
            });
            let mut stiff = DMatrix::<f64>::zeros(D, D);
            let mut grad = DVector::<f64>::zeros(D);
            for r in &offs {
                let phase: f64 = (0..D).map(|a| kv[a] * r[a]).sum();
                let gf = k.grad_factor(norm(r));
                grad += DVector::<f64>::from_fn(D, |a, _| r[a] * gf) * phase.sin();
                let d = 1e-6;
                for b in 0..D {
                    let (mut rp, mut rm) = (*r, *r);
                    rp[b] += d;
                    rm[b] -= d;
                    let (fp, fm) = (force(&rp), force(&rm));
                    for a in 0..D {
                        stiff[(a, b)] += (1.0 - phase.cos()) * (fp[a] - fm[a]) / (2.0 * d);
                    }
                }
            }
            let total = stiff * (0.5 / sigma) + &grad * grad.transpose() * (s / sigma);
            let sym = (&total + total.transpose()) * 0.5;
            worst = worst.min(sym.symmetric_eigenvalues().min());
        }
        worst
    }

    /// The square (cubic) lattice of the cubic spline at `h/dx = 1.3` under a positive
    /// pressure: unstable without the term (the tank of `cases/hydrostatic_2d.toml`
    /// rearranges), stable with `eps = 0.05`. Source: `scripts/lattice_stability.py`, an independent numpy script of the same
    /// linearisation (analytic Hessians, the same wave-vector grids: 17^2 in 2D, 9^3 in 3D;
    /// docs/equations.md "Artificial pressure"): 2D -0.0949 -> +0.0038, 3D -0.0164 -> +0.0255.
    /// Tolerance 2 % (the finite differences of the Jacobian). 2D at `h/dx = 1.2` is stable
    /// without it (the narrow window of the docs' table).
    #[test]
    fn artificial_pressure_makes_the_square_lattice_stable_2d_and_3d() {
        let close = |got: f64, want: f64| (got - want).abs() < 0.02 * want.abs();
        let without_2d = min_lattice_stiffness::<2>(1.3, 0.0);
        let with_2d = min_lattice_stiffness::<2>(1.3, 0.05);
        let without_3d = min_lattice_stiffness::<3>(1.3, 0.0);
        let with_3d = min_lattice_stiffness::<3>(1.3, 0.05);
        assert!(close(without_2d, -0.0949), "{without_2d:e}");
        assert!(close(with_2d, 0.0038), "{with_2d:e}");
        assert!(close(without_3d, -0.0164), "{without_3d:e}");
        assert!(close(with_3d, 0.0255), "{with_3d:e}");
        assert!(min_lattice_stiffness::<2>(1.2, 0.0) > 0.0);
    }

    /// A linear pressure field on a regular lattice: with the moment removed the extra force
    /// sums to zero (to round-off), so hydrostatics is untouched; without it, it would be
    /// `eps a_D` of the pressure gradient's force.
    #[test]
    fn linear_pressure_gives_no_extra_force_on_a_lattice() {
        let dx = 0.01;
        let k = CubicSpline::<2>::new(1.3 * dx);
        let ap = ArtificialPressure::new::<2, _>(0.05, &k, dx);
        let p = |y: f64| 1e-3 * (2.0 + 30.0 * y); // p/rho^2, rising along y
        let (mut extra, mut main) = ([0.0f64; 2], [0.0f64; 2]);
        for c in lattice_offsets::<2>(2.6) {
            let r = [c[0] * dx, c[1] * dx]; // x_i - x_j, x_i at the origin
            let rr = (r[0] * r[0] + r[1] * r[1]).sqrt();
            let (pi, pj) = (p(0.0), p(-r[1]));
            for ax in 0..2 {
                extra[ax] -= r[ax] * k.grad_factor(rr) * ap.pair(k.w(rr), pi, pj);
                main[ax] -= r[ax] * k.grad_factor(rr) * (pi + pj);
            }
        }
        assert!(main[1].abs() > 0.0);
        assert!(extra[0].abs() < 1e-12 * main[1].abs(), "{extra:?}");
        assert!(
            extra[1].abs() < 1e-12 * main[1].abs(),
            "{extra:?} vs {main:?}"
        );
    }
}
