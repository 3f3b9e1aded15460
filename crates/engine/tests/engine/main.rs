//! Integration tests of the engine through its public API (one test binary, one module per
//! subject).
mod case_fuzz;
mod doc_defaults;
mod doc_table;
mod outflow;
mod sigma_n;
mod sph_corrections;
mod surface_tension;
mod vtk_reader;
mod wall_motion;
