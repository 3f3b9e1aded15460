//! A toy integrator that shows the seam of [`super::Integrator`]: symplectic (semi-implicit)
//! Euler, one force evaluation a step, `v^{n+1} = v^n + dt a^n`, `x^{n+1} = x^n + dt v^{n+1}`,
//! `rho^{n+1} = rho^n + dt (drho/dt)^n`. This file and its one line in the `integrators!`
//! list (with its `sph.scheme` value, `"forward-euler-toy"`, in `case::Scheme`) are all it
//! takes; it is compiled for the unit tests only.

use super::{Integrator, Treatments};
use crate::solver::{Divergence, Simulation, SolverParams};
use rayon::prelude::*;

/// Symplectic Euler: no state of its own.
#[derive(Clone, Copy, Debug, Default)]
pub struct ForwardEuler<const D: usize>;

impl<const D: usize> Integrator<D> for ForwardEuler<D> {
    fn from_params(_: &SolverParams) -> Self {
        ForwardEuler
    }

    fn treatments(&self) -> Treatments {
        Treatments::EXPLICIT
    }

    fn step(&mut self, sim: &mut Simulation<D>, t_max_s: f64) -> Result<(), Divergence> {
        let t0 = sim.time_s;
        // Walls, lists, sigma_n and the rates at n.
        sim.begin_step(t0);
        let dt = sim.choose_step(t0, t_max_s)?;
        sim.save_step_start();
        let s = &mut sim.setup;
        let (acc, der, xsph, dom) = (&sim.acc, &sim.derived, &sim.xsph, &s.domain);
        s.fluid
            .x
            .par_iter_mut()
            .zip(s.fluid.v.par_iter_mut())
            .zip(s.fluid.rho.par_iter_mut())
            .enumerate()
            .for_each(|(i, ((x, v), rho))| {
                *v += acc[i] * dt;
                *x += (*v + xsph[i]) * dt;
                dom.wrap(x);
                *rho += der[i].drho * dt;
            });
        sim.finish_step(t0, dt, None)
    }
}

#[cfg(test)]
mod tests {
    use crate::case::{Case, Scheme};
    use crate::setup::Setup;
    use crate::solver::Simulation;
    use std::path::Path;

    fn hydrostatic(scheme: &str) -> Simulation<2> {
        let file = Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../cases/hydrostatic_2d.toml"
        ));
        let text = std::fs::read_to_string(file).expect("the shipped hydrostatic case");
        let text = text.replace("[sph]\n", &format!("[sph]\nscheme = \"{scheme}\"\n"));
        let case = Case::from_toml(&text, file).expect("parses");
        let setup = Setup::<2>::new(&case, file).expect("a valid case");
        Simulation::new(setup).expect("a solver")
    }

    /// The toy integrator, chosen by its `sph.scheme` value in the case file, runs the shipped
    /// hydrostatic tank (validation.md 2.1) for 40 steps with one force evaluation a step (the
    /// predictor-corrector takes two), and the tank stays at rest as it does with the
    /// predictor-corrector: the fastest particle below 1 % of the tank's free-fall speed
    /// `sqrt(2 g H)` = 1.98 m/s (the scale of the default sound speed), and both schemes'
    /// positions within 1e-3 dx of each other after the same simulated time.
    #[test]
    fn a_toy_integrator_registered_in_one_line_keeps_the_tank_at_rest() {
        let mut toy = hydrostatic("forward-euler-toy");
        assert_eq!(toy.setup.params.scheme, Scheme::ForwardEulerToy);
        let mut pc = hydrostatic("explicit-wcsph");
        let steps = 40;
        for _ in 0..steps {
            toy.step(f64::INFINITY).expect("the toy step");
        }
        while pc.time_s < toy.time_s {
            pc.step(toy.time_s).expect("the predictor-corrector step");
        }
        assert_eq!(toy.step, steps);
        assert_eq!(toy.force_evals, 1 + steps);
        assert_eq!(pc.force_evals, 1 + 2 * pc.step);
        let free_fall = (2.0 * 9.81 * 0.2f64).sqrt();
        let vmax = |s: &Simulation<2>| {
            s.setup
                .fluid
                .v
                .iter()
                .map(|v| v.norm())
                .fold(0.0, f64::max)
        };
        assert!(vmax(&toy) < 0.01 * free_fall, "{}", vmax(&toy));
        assert!(vmax(&pc) < 0.01 * free_fall, "{}", vmax(&pc));
        let by_id = |s: &Simulation<2>| {
            let mut x = vec![crate::base::dim::Vector::<2>::zeros(); s.n_fluid()];
            for (i, &id) in s.setup.fluid.id.iter().enumerate() {
                x[id as usize] = s.setup.fluid.x[i];
            }
            x
        };
        let (xt, xp) = (by_id(&toy), by_id(&pc));
        let worst = xt
            .iter()
            .zip(&xp)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        assert!(worst < 1e-3 * toy.setup.dx, "{worst:e} m");
    }
}
