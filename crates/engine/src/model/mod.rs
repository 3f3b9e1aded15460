//! The physical models, each behind a small type: the equation of state, the rheology
//! laws and the wall models (conditions, slip laws, motion, repulsion).
pub mod eos;
pub mod material;
pub mod rheology;
pub mod walls;

pub use material::MaterialConfig;
