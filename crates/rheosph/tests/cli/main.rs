//! Tests of the `rheosph` program: the command line, exit codes, interruption and resume.
mod cli;
mod docs_links;
mod outputs;
mod robustness;
