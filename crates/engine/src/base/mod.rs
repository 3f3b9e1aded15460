//! Foundations every stage uses: the dimension-generic vector types and the SPH kernel.
pub mod dim;
pub mod kernel;
