//! How loops over particles are split between rayon jobs, in one place.
//!
//! Rayon's adaptive splitting leaves a few large pieces per thread; where the work per
//! particle varies (a free surface, wall neighbours, a splash) one thread then waits for the
//! other's last piece. Capping the piece length keeps both threads busy to the end (the
//! measured effect is in docs/performance.md). Every reduction in the capped loops is a max,
//! a sum in a fixed order or a find-first, so the split changes no result.

/// Smallest run of particles one rayon job takes in a per-particle pass (below it the job's
/// overhead dominates).
pub const MIN_CHUNK: usize = 64;

/// Largest run of particles one job takes in the explicit force passes and the neighbour-list
/// build.
pub const FORCE_MAX_CHUNK: usize = 512;

/// Largest run in the implicit scheme's per-particle passes: smaller than
/// [`FORCE_MAX_CHUNK`], for the L-flow's 2418 particles.
pub const IMPLICIT_MAX_CHUNK: usize = 256;

/// Largest run in the cheap streaming passes (predictor, corrector, time-step limits,
/// health checks).
pub const STREAM_CHUNK: usize = 2048;
