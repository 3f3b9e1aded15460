//! Validation of the engine against closed forms and published data, and the L-flow study
//! (one test binary, one module per subject; shared helpers in `common`).
mod check_estimate;
mod common;
mod doc_defaults;
#[path = "../../../engine/tests/engine/doc_table.rs"]
mod doc_table;
mod engine_validation;
mod flow_table;
mod implicit;
mod implicit_pressure;
mod lflow;
mod own_mix;
mod rheology_validation;
mod slump;
mod viscous_sheet;
