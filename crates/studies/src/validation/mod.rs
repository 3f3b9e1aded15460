//! Validation against closed forms and published data:
//! - [`closed_form`]: the reference solutions and the comparisons of runs with them;
//! - [`rheology_cases`]: the rheology and wall-law cases, run in memory (tests and `validate`);
//! - [`slump`]: a cylinder released on a plane (3D): the spread and slump closed forms, the
//!   deposit's measurements and its run;
//! - [`runner`]: `rheosph validate`, every validation case at full resolution with its report.
pub mod closed_form;
pub mod rheology_cases;
pub mod runner;
pub mod slump;
