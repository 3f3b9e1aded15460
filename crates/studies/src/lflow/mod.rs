//! The paper's L-flow study (Cao & Li 2017, Sections 3-4): the `[lflow]` geometry, its
//! measurement places and stop rule ([`geometry`]), and the nine-run study with its report
//! ([`report`]); the [`crate::study::Study`] that ties them together ([`study`]).
pub mod cases;
pub mod geometry;
pub mod reading_study;
pub mod report;
pub mod run_result;
pub mod statements;
pub mod study;

pub use study::Lflow;
