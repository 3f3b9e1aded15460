//! Dimension-generic vector and tensor types.
//!
//! The whole solver is written once over a const generic `D` (2 or 3): positions and velocities are
//! `Vector<D>`, stress and strain-rate tensors are `Tensor<D>` (nalgebra's stack-allocated
//! `SVector`/`SMatrix`, so no allocation and full inlining in the hot loops). The dimension is a
//! type-level choice made once when a case is loaded; nothing branches on it at run time.

use nalgebra::{SMatrix, SVector};

/// A spatial vector in `D` dimensions (SI units of whatever it holds: m, m/s, m/s^2).
pub type Vector<const D: usize> = SVector<f64, D>;
/// A second-order tensor in `D` dimensions (strain rate in 1/s, stress in Pa).
pub type Tensor<const D: usize> = SMatrix<f64, D, D>;

/// Embeds a `D`-vector into 3D for output (missing components are zero).
#[inline]
pub fn to_3d<const D: usize>(v: &Vector<D>) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (k, o) in out.iter_mut().enumerate().take(D) {
        *o = v[k];
    }
    out
}

/// Builds a `Vector<D>` from a slice; `None` when the length is not `D`.
pub fn from_slice<const D: usize>(s: &[f64]) -> Option<Vector<D>> {
    if s.len() != D {
        return None;
    }
    Some(Vector::<D>::from_iterator(s.iter().copied()))
}

/// Symmetric part of a tensor, `(A + A^T) / 2`.
#[inline]
pub fn sym<const D: usize>(a: &Tensor<D>) -> Tensor<D> {
    (a + a.transpose()) * 0.5
}

/// Deviatoric part of a tensor, `A - tr(A)/D I`.
#[inline]
pub fn deviator<const D: usize>(a: &Tensor<D>) -> Tensor<D> {
    let mean = a.trace() / D as f64;
    let mut out = *a;
    for k in 0..D {
        out[(k, k)] -= mean;
    }
    out
}

/// The strain-rate invariant of Eq. 14, `gamma_dot = sqrt(1/2 gamma_ij gamma_ij)` with the
/// rate-of-strain tensor `gamma_ij = 2 D_ij` (so simple shear `u = G y` gives `gamma_dot = G`).
#[inline]
pub fn shear_rate_invariant<const D: usize>(d: &Tensor<D>) -> f64 {
    (2.0 * d.dot(d)).sqrt()
}

/// The stress invariant of Eq. 14, `tau = sqrt(1/2 tau_ij tau_ij)`.
#[inline]
pub fn stress_invariant<const D: usize>(t: &Tensor<D>) -> f64 {
    (0.5 * t.dot(t)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Eq. 14 for simple shear u = G y: D_xy = G/2, gamma_dot = G; tau = 2 mu D gives tau = mu G.
    #[test]
    fn invariants_of_simple_shear() {
        let g = 3.0;
        let mut l = Tensor::<2>::zeros();
        l[(0, 1)] = g; // du/dy
        let d = sym(&l);
        assert!((shear_rate_invariant(&d) - g).abs() < 1e-14);
        let mu = 2.0;
        let tau = d * (2.0 * mu);
        assert!((stress_invariant(&tau) - mu * g).abs() < 1e-14);
        let d3 = {
            let mut l3 = Tensor::<3>::zeros();
            l3[(0, 2)] = g;
            sym(&l3)
        };
        assert!((shear_rate_invariant(&d3) - g).abs() < 1e-14);
    }

    #[test]
    fn deviator_is_traceless() {
        let a = Tensor::<3>::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0);
        assert!(deviator(&a).trace().abs() < 1e-14);
        assert_eq!(to_3d(&Vector::<2>::new(1.0, 2.0)), [1.0, 2.0, 0.0]);
    }
}
