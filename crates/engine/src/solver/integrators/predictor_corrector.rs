//! The predictor-corrector scheme of Eqs. 21-23 (Monaghan 1989), applied to density, velocity
//! and position (`sph.scheme = "explicit-wcsph"`, two force evaluations a step):
//! - predictor (Eq. 21): `rho^{n+1/2} = rho^n + dt/2 S^n`, `v^{n+1/2} = v^n + dt/2 F^n`,
//!   `x^{n+1/2} = x^n + dt/2 v^n`;
//! - corrector (Eq. 22): the half-step values again from `n` with the rates at `n+1/2`;
//! - final (Eq. 23): `q^{n+1} = 2 q^{n+1/2} - q^n`, i.e. `v^{n+1} = v^n + dt F^{n+1/2}`,
//!   `x^{n+1} = x^n + dt (v^n + v^{n+1}) / 2` (plus the XSPH correction when enabled);
//! - the rheology state (VGM failure and contact angle, Eq. 26) with the half-step rates.

use super::{Integrator, Treatments};
use crate::base::dim::Vector;
use crate::base::parallel::STREAM_CHUNK;
use crate::particles::neighbours::Domain;
use crate::solver::step::{Reorder, StepStart};
use crate::solver::{Divergence, Simulation, SolverParams};
use rayon::prelude::*;

/// The predictor-corrector integrator: no state of its own (the step start is the solver's,
/// for the rollback).
#[derive(Clone, Copy, Debug, Default)]
pub struct PredictorCorrector<const D: usize>;

impl<const D: usize> Integrator<D> for PredictorCorrector<D> {
    fn from_params(_: &SolverParams) -> Self {
        PredictorCorrector
    }

    fn treatments(&self) -> Treatments {
        Treatments::EXPLICIT
    }

    fn step(&mut self, sim: &mut Simulation<D>, t_max_s: f64) -> Result<(), Divergence> {
        let t0 = sim.time_s;
        sim.begin_step(t0);
        let dt = sim.choose_step(t0, t_max_s)?;
        predict_evaluate_correct(sim, t0, dt);
        advance_rheology_state(sim, dt);
        sim.finish_step(t0, dt, None)
    }
}

/// Eqs. 21-23 over the step `[t0, t0 + dt]` from the rates at `n` in `sim`: the step start
/// saved, the predictor, the walls at `t0 + dt/2`, the force evaluation at `n+1/2` and the
/// corrector. The walls stay at `t0 + dt/2`.
pub(crate) fn predict_evaluate_correct<const D: usize>(sim: &mut Simulation<D>, t0: f64, dt: f64) {
    sim.save_step_start();
    {
        let s = &mut sim.setup;
        let der = &sim.derived;
        predict(
            &sim.start,
            dt,
            &sim.acc,
            |i| der[i].drho,
            &sim.xsph,
            &s.domain,
            &mut s.fluid.x,
            &mut s.fluid.v,
            &mut s.fluid.rho,
        );
    }
    sim.move_walls(t0 + 0.5 * dt);
    sim.rebuild_if_stale(Reorder::KeepOrder);
    sim.evaluate();
    let s = &mut sim.setup;
    let der = &sim.derived;
    correct(
        &sim.start,
        dt,
        &sim.acc,
        |i| der[i].drho,
        &sim.xsph,
        &s.domain,
        &mut s.fluid.x,
        &mut s.fluid.v,
        &mut s.fluid.rho,
    );
}

/// Eq. 26 over `dt` with the rates of the last force evaluation (state-less models skip it).
fn advance_rheology_state<const D: usize>(sim: &mut Simulation<D>, dt: f64) {
    let s = &mut sim.setup;
    let rh = &s.rheology;
    if !rh.has_state() {
        return;
    }
    let (der, sig) = (&sim.derived, &sim.sigma_n);
    s.fluid
        .state
        .par_iter_mut()
        .enumerate()
        .for_each(|(i, st)| {
            rh.advance(st, der[i].gamma_dot, sig[i], dt);
        });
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
