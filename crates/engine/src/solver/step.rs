//! The building blocks of a time step that every integrator ([`crate::solver::integrators`])
//! composes: the start of a step (walls placed, stale lists rebuilt, sigma_n and the rates at
//! `n`), the step length (Eqs. 24-25 and the landing on output times), the saved step start,
//! and the end of a step (clock, shifting, health checks, rollback, outflow).

use crate::base::dim::Vector;
use crate::solver::timestep::DtLimit;
use crate::solver::{Divergence, Simulation};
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

/// Whether a rebuild of the neighbour lists first sorts the fluid particles by cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reorder {
    /// Sort by cell (a deterministic counting sort) for memory locality: at the start of a
    /// step, before any per-step array is filled.
    SortByCell,
    /// Keep the particle order (inside a step, whose arrays are aligned with it).
    KeepOrder,
}

impl<const D: usize> Simulation<D> {
    /// Saves `x^n`, `v^n`, `rho^n` as the step start (for the integrator and the rollback).
    pub(crate) fn save_step_start(&mut self) {
        let f = &self.setup.fluid;
        self.start.save(&f.x, &f.v, &f.rho);
    }

    /// Rebuilds the neighbour lists when the particles have moved by more than the skin
    /// since the last rebuild.
    pub(crate) fn rebuild_if_stale(&mut self, reorder: Reorder) {
        if self.lists_stale() {
            self.rebuild(reorder);
        }
    }

    /// Start of a step at `t0`: walls placed, lists rebuilt when stale, sigma_n and the rates
    /// at `n` (always re-evaluated: the last step may have moved walls or particles).
    pub(crate) fn begin_step(&mut self, t0: f64) {
        self.move_walls(t0);
        self.rebuild_if_stale(Reorder::SortByCell);
        self.update_sigma_n();
        self.evaluate();
    }

    /// The step from the limits of the last evaluation, never past `t_max_s` (and without a
    /// sliver before it); records it and its limit. Fails below the time-step floor.
    pub(crate) fn choose_step(&mut self, t0: f64, t_max_s: f64) -> Result<f64, Divergence> {
        // Steps also land on the changes of the wall motion laws (segment ends, table rows;
        // not the stop of a constant velocity): a velocity jump then falls between two steps.
        let t_max_s = self
            .setup
            .wall_motion
            .iter()
            .flatten()
            .filter_map(|m| m.next_change_after(t0))
            .fold(t_max_s, f64::min);
        let lim = self.current_limits();
        let (mut dt, mut which) = self.dt_from(&lim);
        self.last_limits = lim;
        self.natural_dt = (dt, which);
        if dt.is_nan() || dt < self.bounds.dt_floor_s {
            return Err(self.divergence(format!(
                "time step {dt:.3e} s fell below the floor {:.1e} s (limits: force {:.3e}, courant {:.3e}, viscous {:.3e} s)",
                self.bounds.dt_floor_s, lim.force_s, lim.courant_s, lim.viscous_s
            ), None));
        }
        if t0 + dt > t_max_s {
            dt = (t_max_s - t0).max(0.0);
            which = DtLimit::Output;
        } else if t0 + 1.5 * dt > t_max_s {
            // Avoid a sliver of a step before the target.
            dt = 0.5 * (t_max_s - t0);
            which = DtLimit::Output;
        }
        self.dt_s = dt;
        self.dt_limit = which;
        Ok(dt)
    }

    /// End of a step from `t0` of length `dt`: the clock advances, and on a failed solve
    /// (`failed`) or health check the state is rolled back to the start of the step (the last
    /// good state) and the divergence returned.
    pub(crate) fn finish_step(
        &mut self,
        t0: f64,
        dt: f64,
        failed: Option<Divergence>,
    ) -> Result<(), Divergence> {
        self.time_s = t0 + dt;
        self.step += 1;
        self.move_walls(self.time_s);
        if failed.is_none() && self.setup.params.shifting > 0.0 {
            self.shift_particles(dt);
        }
        let health = match failed {
            Some(e) => Err(e),
            None => self.check_health(),
        };
        if let Err(e) = health {
            let s = &mut self.setup;
            s.fluid.x.copy_from_slice(&self.start.x);
            s.fluid.v.copy_from_slice(&self.start.v);
            s.fluid.rho.copy_from_slice(&self.start.rho);
            self.time_s = t0;
            self.step -= 1;
            self.move_walls(t0);
            return Err(e);
        }
        if self.bounds.remove_leaving {
            self.remove_leaving();
        }
        Ok(())
    }

    /// Particle shifting at the end of a step of `dt` (`sph.shifting`, [`crate::forces::shifting`]):
    /// positions only, on the lists of the step (their skin covers the shift; the next step's
    /// staleness check sees it).
    fn shift_particles(&mut self, dt: f64) {
        let mut shift = std::mem::take(&mut self.shift);
        shift.resize(self.setup.fluid.len(), Vector::<D>::zeros());
        crate::forces::shifting::shifts(
            &self.moments(),
            self.setup.params.shifting,
            dt,
            &mut shift,
        );
        self.shift = shift;
        let s = &mut self.setup;
        let domain = &s.domain;
        s.fluid
            .x
            .par_iter_mut()
            .zip(self.shift.par_iter())
            .for_each(|(x, d)| {
                *x += d;
                domain.wrap(x);
            });
    }
}
