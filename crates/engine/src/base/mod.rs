//! Foundations every stage uses: the dimension-generic vector types, the SPH kernel and the
//! parallel chunk policy.
pub mod dim;
pub mod kernel;
pub mod parallel;
