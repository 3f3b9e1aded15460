//! Time integrators: how the solver goes from `t^n` to `t^{n+1}`, one per `sph.scheme`.
//!
//! An integrator is a type that implements [`Integrator`] in a file (or folder) of its own and
//! is registered by one line in the [`integrators!`] list below, which declares its module and
//! binds its `sph.scheme` value (a variant of [`crate::case::Scheme`]) to it. It owns its
//! scratch (sized at its first step, reused) and composes a step from the solver's building
//! blocks ([`crate::solver::step`]): place the walls, rebuild stale lists, evaluate the forces
//! ([`Simulation::evaluate`]), choose the step ([`Simulation::choose_step`]), move the
//! particles, and end the step with the health checks and the rollback
//! ([`Simulation::finish_step`]).
//!
//! - [`predictor_corrector`]: the paper's predictor-corrector (Eqs. 21-23), two force
//!   evaluations a step (`scheme = "explicit-wcsph"`);
//! - [`implicit`]: the implicit viscosity and slip (and, with `sph.implicit.pressure =
//!   "implicit"`, the implicit pressure) of docs/equations.md sections 12-13 (`scheme =
//!   "implicit"`).
//!
//! docs/architecture.md "How to add an integrator" walks through a new one.

use crate::solver::implicit::SolveStats;
use crate::solver::Simulation;
use crate::solver::{Divergence, SolverParams};

/// How a force is integrated over a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Treatment {
    /// From the rates of a force evaluation ([`Simulation::evaluate`] includes it in the
    /// accelerations, and its time-step limit applies).
    Explicit,
    /// By the integrator's own solve: the force evaluation leaves it out (the pressure keeps
    /// its rate of density change) and its explicit time-step limit is lifted.
    Implicit,
}

/// How an integrator treats the viscous force (with the wall slip law) and the pressure force.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Treatments {
    /// The viscous force of the rheology, the wall coupling and Murata's slip law.
    pub viscosity: Treatment,
    /// The pressure force of Eq. 10.
    pub pressure: Treatment,
}

impl Treatments {
    /// Every force from the force evaluation.
    pub const EXPLICIT: Treatments = Treatments {
        viscosity: Treatment::Explicit,
        pressure: Treatment::Explicit,
    };
}

/// One time integrator (a `sph.scheme`).
///
/// [`Simulation::step`] hands the simulation to [`Integrator::step`] once a step; the
/// integrator's own state (scratch, solver statistics, stored rates) lives in `self`.
pub trait Integrator<const D: usize>: Send + Sync {
    /// The integrator for the solver's parameters (called once, when the solver is built).
    fn from_params(params: &SolverParams) -> Self
    where
        Self: Sized;

    /// Which forces this integrator solves for itself. Read once, when the solver is built:
    /// every force evaluation and time-step limit of the run follows it.
    fn treatments(&self) -> Treatments;

    /// Advances `sim` by one step, never past `t_max_s`. On a failed solve or health check
    /// the state is rolled back to the start of the step and the divergence returned
    /// ([`Simulation::finish_step`] does both).
    fn step(&mut self, sim: &mut Simulation<D>, t_max_s: f64) -> Result<(), Divergence>;

    /// Iterations and residuals of the last step's solves (zeros for an integrator without
    /// solves).
    fn solve_stats(&self) -> SolveStats {
        SolveStats::default()
    }

    /// The pressure (Pa) of the last implicit pressure solve, per fluid particle in the
    /// current order (`None` for an integrator without one, or before its first step).
    fn pressure_solution(&self) -> Option<&[f64]> {
        None
    }
}

/// Declares each integrator's module and binds its `sph.scheme` value to its type: one line
/// per integrator, `Variant => module::Type` (the module a file or folder of this one, the
/// type generic over the dimension `D`). Attributes (`#[cfg(test)]`) apply to the module and
/// the binding.
macro_rules! integrators {
    ($($(#[$attr:meta])* $scheme:ident => $module:ident :: $ty:ident,)*) => {
        $($(#[$attr])* pub mod $module;)*

        /// The integrator of the case's `sph.scheme`.
        pub fn build<const D: usize>(params: &SolverParams) -> Box<dyn Integrator<D>> {
            match params.scheme {
                $($(#[$attr])* crate::case::Scheme::$scheme => {
                    Box::new(<$module::$ty<D> as Integrator<D>>::from_params(params))
                })*
            }
        }
    };
}

integrators! {
    ExplicitWcsph => predictor_corrector::PredictorCorrector,
    Implicit => implicit::ImplicitSolver,
    #[cfg(test)]
    ForwardEulerToy => forward_euler_toy::ForwardEuler,
}

/// Holds the place of the integrator while it steps the simulation (it is moved out of the
/// simulation for the call); never stepped.
pub(crate) struct Detached;

impl<const D: usize> Integrator<D> for Detached {
    fn from_params(_: &SolverParams) -> Self {
        Detached
    }

    fn treatments(&self) -> Treatments {
        Treatments::EXPLICIT
    }

    fn step(&mut self, sim: &mut Simulation<D>, _t_max_s: f64) -> Result<(), Divergence> {
        Err(sim.divergence("no integrator is attached".into(), None))
    }
}
