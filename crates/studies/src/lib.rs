//! rheosph-studies: what is built on the engine ([`rheosph_engine`]): the paper's L-flow study
//! and its report ([`lflow`]), the validation runners and closed forms ([`validation`]), the
//! benchmark ([`bench`]) and the PNG plots ([`plot`]).
pub mod bench;
pub mod lflow;
pub mod plot;
pub mod validation;
