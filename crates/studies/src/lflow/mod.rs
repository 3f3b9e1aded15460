//! The paper's L-flow study (Cao & Li 2017, Sections 3-4).
pub mod report;
