//! Helpers shared by the integration tests.
#![allow(dead_code)]

use rheosph::case::Case;
use rheosph::run::{run_case, RunOptions, RunSummary};
use std::path::{Path, PathBuf};

/// The path of a shipped case file.
pub fn case_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("cases")
        .join(name)
}

/// Loads a shipped case.
pub fn load(name: &str) -> Case {
    Case::load(&case_path(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// A fresh output folder under the system temp dir.
pub fn out_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rheosph-test-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Runs a case quietly into `dir`.
pub fn run(case: &Case, dir: &Path, threads: Option<usize>) -> RunSummary {
    let opts = RunOptions {
        out_dir: dir.to_path_buf(),
        threads,
        quiet: true,
        end_time_s: None,
        overwrite: true,
        checkpoint_every_s: None,
    };
    run_case(case, Path::new("test.toml"), &opts).unwrap_or_else(|e| panic!("{e}"))
}
