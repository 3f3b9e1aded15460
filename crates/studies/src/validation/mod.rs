//! Validation against closed forms and published data:
//! - [`closed_form`]: the reference solutions and the comparisons of runs with them;
//! - [`rheology_cases`]: the rheology and wall-law cases, run in memory (tests and `validate`);
//! - [`runner`]: `rheosph validate`, every validation case at full resolution with its report.
pub mod closed_form;
pub mod rheology_cases;
pub mod runner;
