//! The predictor-corrector scheme of Eqs. 21-23 (Monaghan 1989), applied to density, velocity
//! and position:
//! - predictor (Eq. 21): `rho^{n+1/2} = rho^n + dt/2 S^n`, `v^{n+1/2} = v^n + dt/2 F^n`,
//!   `x^{n+1/2} = x^n + dt/2 v^n`;
//! - corrector (Eq. 22): the half-step values again from `n` with the rates at `n+1/2`;
//! - final (Eq. 23): `q^{n+1} = 2 q^{n+1/2} - q^n`, i.e. `v^{n+1} = v^n + dt F^{n+1/2}`,
//!   `x^{n+1} = x^n + dt (v^n + v^{n+1}) / 2` (plus the XSPH correction when enabled).

use crate::base::dim::Vector;
use crate::base::parallel::STREAM_CHUNK;
use crate::particles::neighbours::Domain;
use rayon::prelude::*;

/// Elements per parallel task when saving the step start.
const COPY_CHUNK: usize = 4096;

/// The state at the start of a step, kept to form Eqs. 22-23 (scratch, allocated once).
#[derive(Clone, Debug, Default)]
pub struct StepStart<const D: usize> {
    /// x^n.
    pub x: Vec<Vector<D>>,
    /// v^n.
    pub v: Vec<Vector<D>>,
    /// rho^n.
    pub rho: Vec<f64>,
}

impl<const D: usize> StepStart<D> {
    /// Saves the state at step start.
    pub fn save(&mut self, x: &[Vector<D>], v: &[Vector<D>], rho: &[f64]) {
        fn copy<T: Copy + Send + Sync>(dst: &mut Vec<T>, src: &[T]) {
            if dst.len() != src.len() {
                dst.clear();
                dst.extend_from_slice(src);
                return;
            }
            dst.par_chunks_mut(COPY_CHUNK)
                .zip(src.par_chunks(COPY_CHUNK))
                .for_each(|(d, s)| d.copy_from_slice(s));
        }
        copy(&mut self.x, x);
        copy(&mut self.v, v);
        copy(&mut self.rho, rho);
    }
}

/// Eq. 21: advances (x, v, rho) from the step start by dt/2 with the rates at n.
#[allow(clippy::too_many_arguments)]
pub fn predict<const D: usize>(
    start: &StepStart<D>,
    dt: f64,
    acc: &[Vector<D>],
    drho: impl Fn(usize) -> f64 + Sync,
    xsph: &[Vector<D>],
    domain: &Domain<D>,
    x: &mut [Vector<D>],
    v: &mut [Vector<D>],
    rho: &mut [f64],
) {
    let half = 0.5 * dt;
    x.par_iter_mut()
        .zip(v.par_iter_mut())
        .zip(rho.par_iter_mut())
        .with_max_len(STREAM_CHUNK)
        .enumerate()
        .for_each(|(i, ((xi, vi), ri))| {
            *xi = start.x[i] + (start.v[i] + xsph[i]) * half;
            domain.wrap(xi);
            *vi = start.v[i] + acc[i] * half;
            *ri = start.rho[i] + drho(i) * half;
        });
}

/// Eqs. 22-23: the final state at n+1 from the step start and the rates at n+1/2.
#[allow(clippy::too_many_arguments)]
pub fn correct<const D: usize>(
    start: &StepStart<D>,
    dt: f64,
    acc: &[Vector<D>],
    drho: impl Fn(usize) -> f64 + Sync,
    xsph: &[Vector<D>],
    domain: &Domain<D>,
    x: &mut [Vector<D>],
    v: &mut [Vector<D>],
    rho: &mut [f64],
) {
    let half = 0.5 * dt;
    x.par_iter_mut()
        .zip(v.par_iter_mut())
        .zip(rho.par_iter_mut())
        .with_max_len(STREAM_CHUNK)
        .enumerate()
        .for_each(|(i, ((xi, vi), ri))| {
            // Eq. 22 then Eq. 23.
            let v_half = start.v[i] + acc[i] * half;
            let rho_half = start.rho[i] + drho(i) * half;
            *vi = v_half * 2.0 - start.v[i];
            *ri = 2.0 * rho_half - start.rho[i];
            *xi = start.x[i] + (v_half + xsph[i]) * dt;
            domain.wrap(xi);
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Constant acceleration: the scheme is exact for x(t) = x0 + v0 t + a t^2 / 2.
    #[test]
    fn exact_for_constant_acceleration() {
        let dom = Domain::<2> {
            min: Vector::<2>::from_element(-100.0),
            max: Vector::<2>::from_element(100.0),
            periodic: [false, false],
        };
        let a = vec![Vector::<2>::new(0.0, -9.81)];
        let xs = vec![Vector::<2>::zeros()];
        let (mut x, mut v, mut rho) = (
            vec![Vector::<2>::zeros()],
            vec![Vector::<2>::new(1.0, 2.0)],
            vec![1000.0],
        );
        let mut s = StepStart::default();
        let dt = 0.01;
        for _ in 0..100 {
            s.save(&x, &v, &rho);
            predict(&s, dt, &a, |_| 1.0, &xs, &dom, &mut x, &mut v, &mut rho);
            correct(&s, dt, &a, |_| 1.0, &xs, &dom, &mut x, &mut v, &mut rho);
        }
        let t = 1.0;
        assert!((x[0][0] - 1.0 * t).abs() < 1e-12);
        assert!((x[0][1] - (2.0 * t - 0.5 * 9.81 * t * t)).abs() < 1e-10);
        assert!((v[0][1] - (2.0 - 9.81 * t)).abs() < 1e-10);
        assert!((rho[0] - 1001.0).abs() < 1e-9);
    }
}
