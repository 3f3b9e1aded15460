//! The mortar flow-table test (JIS R 5201 / EN 1015-3; Cao & Li 2017, Table 1): the
//! `[flow_table]` geometry and drop law ([`geometry`]), the spread measured at every output and
//! the stop at rest ([`measure`]), and `rheosph flowtable`, the six runs of Table 1's mortars
//! with the report ([`report`]); the [`crate::study::Study`] that ties them together
//! ([`study`]).
pub mod geometry;
pub mod measure;
pub mod report;
pub mod study;

pub use study::FlowTable;
