//! Output writers: atomic file replacement and VTK snapshot files.
pub mod atomic;
pub mod vtk;
pub mod run_output;
