//! Output writers: atomic file replacement and VTK snapshot files.
pub mod atomic;
pub mod checkpoint;
pub mod nan_null;
pub mod run_output;
pub mod vtk;
