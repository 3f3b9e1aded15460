//! rheosph: SPH simulation of fresh concrete and mortar flow (Cao & Li 2017).
pub mod case;
pub mod dim;
pub mod eos;
pub mod kernel;
pub mod neighbours;
pub mod output;
pub mod particles;
pub mod rheology;
pub mod walls;
