//! rheosph-engine: the SPH engine of rheosph (Cao & Li 2017), with no plotting, progress-bar
//! or signal dependency.
//!
//! The data flow of a run, in the order of the modules: case (TOML schema, [`case`]) ->
//! setup (particles, walls, resolved parameters, [`setup`]) -> neighbour search
//! ([`particles`]) -> physical models ([`model`]: equation of state, rheology, walls) ->
//! forces ([`forces`]) -> solver (time step, explicit and implicit schemes, [`solver`]) ->
//! measurements ([`measure`]) -> outputs (VTU/PVD, CSV, JSON, checkpoints, [`io`]); [`run`]
//! drives a case end to end. [`base`] holds the vector types and the kernel.
pub mod base;
pub mod case;
pub mod forces;
pub mod interrupt;
pub mod io;
pub mod measure;
pub mod model;
pub mod particles;
pub mod run;
pub mod setup;
pub mod solver;
