//! rheosph-studies: what is built on the engine ([`rheosph_engine`]): the study seam and its
//! registry ([`study`]), case files with study sections ([`case_file`]) and running them
//! ([`runs`]), the paper's L-flow study and its report ([`lflow`]), the flow-table test
//! ([`flow_table`]), the validation runners and closed forms ([`validation`]), the benchmark
//! ([`bench`]) and the PNG plots ([`plot`]).
//!
//! A study is a folder here and a line in [`SHIPPED_STUDIES`].
pub mod bench;
pub mod case_file;
pub mod flow_table;
pub mod format;
pub mod lflow;
pub mod plot;
pub mod run_plot;
pub mod runs;
pub mod study;
pub mod validation;

/// The shipped studies, one line each (their folders are the modules above): what
/// [`study::Registry::shipped`] holds.
pub const SHIPPED_STUDIES: &[&dyn study::AnyStudy] = &[&lflow::Lflow, &flow_table::FlowTable];

/// Help of `--set`, shared by the commands that take it (a literal, so that a command can
/// `concat!` what its own `--set` applies to).
#[macro_export]
macro_rules! set_help {
    () => {
        "Override a key of the case file (repeatable): a dotted key path and a \
TOML value, applied to the file before it is read, so a bad key or value is refused as in the \
file. E.g. --set sph.density_diffusion=0.1 --set lflow.channel_length_m=0.65 \
--set material.unloading='\"regularised-plug\"' (a string value keeps its quotes); \
walls.0.condition picks the first [[walls]] entry"
    };
}
