pub mod dim;
pub mod eos;
pub mod kernel;
pub mod neighbours;
