//! rheosph: SPH simulation of fresh concrete and mortar flow (Cao & Li 2017).
//!
//! The data flow of a run: case (TOML, [`case`]) -> setup (particles, walls, [`setup`]) ->
//! neighbour search ([`neighbours`]) -> physics ([`physics`]: [`eos`], [`kernel`], [`rheology`],
//! [`walls`]) -> integrator ([`integrators`]) -> measurements ([`measure`]) -> outputs
//! ([`output`], [`plot`]).
pub mod artificial_pressure;
pub mod bench;
pub mod case;
pub mod checkpoint;
pub mod dim;
pub mod eos;
pub mod implicit;
pub mod input_checks;
pub mod integrators;
pub mod interrupt;
pub mod kernel;
pub mod lflow;
pub mod lflow_report;
pub mod measure;
pub mod neighbours;
pub mod output;
pub mod particles;
pub mod physics;
pub mod plot;
pub mod rheology;
pub mod run;
pub mod setup;
pub mod shifting;
pub mod sim;
pub mod stress_state;
pub mod validate;
pub mod validation;
pub mod validation_rheology;
pub mod walls;
