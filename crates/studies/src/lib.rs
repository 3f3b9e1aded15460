//! rheosph-studies: what is built on the engine ([`rheosph_engine`]): case files with study
//! sections ([`case_file`]) and running them ([`runs`]), the paper's L-flow study and its
//! report ([`lflow`]), the validation runners and closed forms ([`validation`]), the
//! benchmark ([`bench`]) and the PNG plots ([`plot`]).
pub mod bench;
pub mod case_file;
pub mod flow_table;
pub mod format;
pub mod lflow;
pub mod plot;
pub mod runs;
pub mod validation;
