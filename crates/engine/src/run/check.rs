//! What `rheosph check` reports of a case before it runs: particle counts, the first time
//! step and what sets it, the estimated number of steps to the end time, and a timed sample of
//! steps for the wall-time estimate.

use super::{build, build_quiet, pool, RunError};
use crate::case::Case;
use crate::setup::dimension_of;
use crate::solver::Simulation;
use std::path::Path;
use std::time::Instant;

/// What `rheosph check` prints.
#[derive(Clone, Debug)]
pub struct CheckReport {
    /// Dimension.
    pub dimension: usize,
    /// Fluid particles.
    pub fluid_particles: usize,
    /// Wall particles.
    pub wall_particles: usize,
    /// First time step (s).
    pub first_dt_s: f64,
    /// Which limit sets it.
    pub first_dt_limit: String,
    /// Estimated steps to the end time: the mean of `estimated_steps_range`.
    pub estimated_steps: f64,
    /// The steps to the end time at the first time step all along, and at the step the rule
    /// gives if the particles moved at `flow_speed_m_s` (the flow's speed shortens the Courant
    /// or velocity limit); each with the steps shortened to land on every output time, as the
    /// run loop does.
    pub estimated_steps_range: (f64, f64),
    /// The speed of the second bound (m/s): the largest of the free-fall speed over the
    /// fluid's height, `sqrt(2 |g| H)`, the initial particle speeds and the wall speeds.
    pub flow_speed_m_s: f64,
    /// The end time the estimate is for (s).
    pub end_time_s: f64,
    /// Sound speed (m/s).
    pub sound_speed_m_s: f64,
    /// Material model.
    pub model: String,
    /// Gravity (m/s^2), `dimension` components.
    pub gravity_m_s2: Vec<f64>,
    /// The material's reference density rho0 (kg/m^3).
    pub density_kg_m3: f64,
    /// The largest speed of a moving wall (m/s; 0 without moving walls).
    pub max_wall_speed_m_s: f64,
}

/// Validates a case file (engine keys only) and estimates its cost without running it.
pub fn check_file(path: &Path) -> Result<CheckReport, RunError> {
    let case = Case::load(path).map_err(RunError::Case)?;
    check_case(&case, path)
}

/// Steps of a run from 0 to `end_s` at a constant natural step `dt_s`, with outputs every
/// `interval_s`: the run loop's targets (every output time, then the end time) and the
/// landing rule of `Simulation::choose_step` (a step that would pass its target is cut to
/// it; one that would leave less than half a step before it is halved).
pub fn steps_with_outputs(end_s: f64, interval_s: f64, dt_s: f64) -> f64 {
    if !(dt_s > 0.0 && dt_s.is_finite() && end_s > 0.0) {
        return f64::INFINITY;
    }
    if interval_s.is_nan() || interval_s <= 0.0 || end_s / dt_s > 5.0e7 {
        return (end_s / dt_s).ceil();
    }
    let (mut t, mut next, mut n) = (0.0f64, interval_s, 0u64);
    while t < end_s - 1e-12 {
        let target = next.min(end_s);
        let dt = if t + dt_s > target {
            (target - t).max(0.0)
        } else if t + 1.5 * dt_s > target {
            0.5 * (target - t)
        } else {
            dt_s
        };
        t += dt;
        n += 1;
        while next <= t + 1e-12 {
            next += interval_s;
        }
    }
    n as f64
}

/// The speed the upper bound of `rheosph check`'s estimate assumes (m/s): the largest of the
/// free-fall speed over the fluid's height along gravity (its components along periodic axes
/// left out: a body force along a periodic channel drives a flow whose speed viscosity sets),
/// the initial particle speeds and the speeds of the moving walls.
fn flow_speed<const D: usize>(sim: &Simulation<D>) -> f64 {
    let s = &sim.setup;
    let mut gravity = s.gravity;
    for (k, periodic) in s.domain.periodic.iter().enumerate() {
        if *periodic {
            gravity[k] = 0.0;
        }
    }
    let g = gravity.norm();
    let fall = if g > 0.0 {
        let e = gravity / g;
        let (lo, hi) = s
            .fluid
            .x
            .iter()
            .map(|x| x.dot(&e))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
                (a.min(y), b.max(y))
            });
        if hi > lo {
            (2.0 * g * (hi - lo + s.dx)).sqrt()
        } else {
            0.0
        }
    } else {
        0.0
    };
    let fluid = s.fluid.v.iter().map(|v| v.norm()).fold(0.0, f64::max);
    let walls = s
        .wall_motion
        .iter()
        .flatten()
        .map(|m| m.max_speed())
        .fold(0.0, f64::max);
    fall.max(fluid).max(walls)
}

/// Validates a parsed case and estimates its cost without running it.
pub fn check_case(case: &Case, path: &Path) -> Result<CheckReport, RunError> {
    for d in case.deprecations() {
        eprintln!("warning: {}: {d}", path.display());
    }
    estimate_case(case, path)
}

/// [`check_case`] without the deprecation warnings: the estimate `rheosph run` makes before
/// it starts (the run prints them).
pub fn estimate_case(case: &Case, path: &Path) -> Result<CheckReport, RunError> {
    let dim = dimension_of(case, path).map_err(RunError::Case)?;
    fn go<const D: usize>(case: &Case, path: &Path) -> Result<CheckReport, RunError> {
        let sim = build_quiet::<D>(case, path)?;
        let (dt, lim) = sim.next_dt();
        let u = flow_speed(&sim);
        let (dt_moving, _) = sim.dt_at_speed(u);
        let (end, every) = (case.end_time_s, case.output_interval_s);
        let low = steps_with_outputs(end, every, dt);
        let high = steps_with_outputs(end, every, dt_moving.min(dt)).max(low);
        Ok(CheckReport {
            dimension: D,
            fluid_particles: sim.n_fluid(),
            wall_particles: sim.setup.walls.len(),
            first_dt_s: dt,
            first_dt_limit: lim.name().into(),
            estimated_steps: 0.5 * (low + high),
            estimated_steps_range: (low, high),
            flow_speed_m_s: u,
            end_time_s: end,
            sound_speed_m_s: sim.setup.eos.c0_m_s,
            model: sim.setup.rheology.name().into(),
            gravity_m_s2: sim.setup.gravity.iter().copied().collect(),
            density_kg_m3: sim.setup.eos.rho0_kg_m3,
            max_wall_speed_m_s: sim
                .setup
                .wall_motion
                .iter()
                .flatten()
                .map(|m| m.max_speed())
                .fold(0.0, f64::max),
        })
    }
    match dim {
        2 => go::<2>(case, path),
        _ => go::<3>(case, path),
    }
}

/// A short timed sample of a case's steps: what `rheosph check`'s wall-time estimate rests on.
#[derive(Clone, Copy, Debug)]
pub struct StepTiming {
    /// Steps timed (after one untimed step that builds the neighbour lists).
    pub steps: u64,
    /// Threads they ran on.
    pub threads: usize,
    /// Mean wall time of one step (s).
    pub seconds_per_step: f64,
}

impl StepTiming {
    /// The wall time of `steps` such steps (s).
    pub fn wall_s(&self, steps: f64) -> f64 {
        self.seconds_per_step * steps
    }
}

/// Builds a case as [`check_case`] does and times up to `steps` of its steps on `threads`
/// threads (all cores if None), stopping early once `max_wall_s` of timing has passed (at
/// least one step is timed). The sample starts at rest, where the implicit scheme needs the
/// fewest iterations, so a flowing run's steps may cost more.
pub fn time_steps(
    case: &Case,
    path: &Path,
    threads: Option<usize>,
    steps: u64,
    max_wall_s: f64,
) -> Result<StepTiming, RunError> {
    let dim = dimension_of(case, path).map_err(RunError::Case)?;
    fn go<const D: usize>(
        case: &Case,
        path: &Path,
        steps: u64,
        max_wall_s: f64,
    ) -> Result<StepTiming, RunError> {
        let mut sim = build::<D>(case, path)?;
        let end = case.end_time_s;
        sim.step(end).map_err(RunError::Diverged)?;
        let t0 = Instant::now();
        let mut n = 0u64;
        while n < steps.max(1) && sim.time_s < end - 1e-12 {
            sim.step(end).map_err(RunError::Diverged)?;
            n += 1;
            if t0.elapsed().as_secs_f64() > max_wall_s {
                break;
            }
        }
        Ok(StepTiming {
            steps: n,
            threads: rayon::current_num_threads(),
            seconds_per_step: t0.elapsed().as_secs_f64() / n.max(1) as f64,
        })
    }
    let pool = pool(threads)?;
    pool.install(|| match dim {
        2 => go::<2>(case, path, steps, max_wall_s),
        _ => go::<3>(case, path, steps, max_wall_s),
    })
}

#[cfg(test)]
mod tests {
    use super::steps_with_outputs;

    /// The landing rule by hand, outputs every 0.1 s. dt 0.03 s: 0.03, 0.06, then a step of
    /// 0.03 would leave 0.01 (under half a step), so the rest is split in two: 4 steps per
    /// interval. dt 0.07 s: 0.07 would leave 0.03, so 0.05 twice: 2. dt 0.15 s: cut to 0.1: 1.
    #[test]
    fn steps_land_on_every_output() {
        assert_eq!(steps_with_outputs(1.0, 0.1, 0.03), 40.0);
        assert_eq!(steps_with_outputs(1.0, 0.1, 0.07), 20.0);
        assert_eq!(steps_with_outputs(0.3, 0.1, 0.15), 3.0);
        assert_eq!(steps_with_outputs(1.0, 0.1, 0.0), f64::INFINITY);
    }
}
