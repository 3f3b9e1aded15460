//! `rheosph check`'s estimate of the steps against real short runs: the L-flow on the implicit
//! scheme (acoustic and velocity limits, the case of issue 17) and the dam break on the
//! explicit one (Courant limit). Stated tolerance: on the dam break, whose flow runs at the
//! free-fall speed the estimate assumes, the estimate within 5 % of the steps the run took and
//! those steps within the estimate's range (the first step's rate all along, and the rule's
//! step at the flow speed it assumes); on the shipped L-flow, slowed by its slip resistance,
//! the estimate is an upper guide: the run takes no more steps than the range's upper end, and
//! the estimate is within 10 % of the steps taken.

use crate::common::{case_path, out_dir, run_file};
use rheosph_studies::case_file::{CaseFile, Override};
use std::path::Path;

/// Checks `name` with `sets`, runs it, compares: the estimate within `tolerance` of the steps
/// taken; with `in_range`, those steps within the estimate's range, else at most its upper end.
fn compare(tag: &str, name: &str, sets: &[&str], tolerance: f64, in_range: bool) {
    let sets: Vec<Override> = sets
        .iter()
        .map(|s| Override::parse(s).unwrap_or_else(|e| panic!("{e}")))
        .collect();
    let path = case_path(name);
    let cf = CaseFile::load_with_overrides(&path, &sets).unwrap_or_else(|e| panic!("{e}"));
    let input = cf
        .run_input(Path::new("t.toml"))
        .unwrap_or_else(|e| panic!("{e}"));
    let r = rheosph_engine::run::check_case(&input.case, Path::new("t.toml"))
        .unwrap_or_else(|e| panic!("{e}"));
    let dir = out_dir(tag);
    let s = run_file(&cf, &dir, Some(2));
    assert_eq!(s.stop_reason, "end_time", "{name}: {}", s.stop_message);
    let steps = s.steps as f64;
    let (low, high) = r.estimated_steps_range;
    let err = (r.estimated_steps - steps) / steps;
    eprintln!(
        "{name}: estimated {} steps ({low}-{high}), the run took {steps} ({:+.1} %)",
        r.estimated_steps,
        100.0 * err
    );
    assert!(
        err.abs() < tolerance,
        "{name}: estimated {} steps, the run took {steps} ({:+.1} %)",
        r.estimated_steps,
        100.0 * err
    );
    assert!(
        steps <= high && (!in_range || low <= steps),
        "{name}: {steps} steps outside the estimate's range {low}-{high}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Series 2 VGM as shipped at dx 10 mm to 1.5 s (the gate rising, the mortar flowing out):
/// the slip resistance (Eq. 20 as printed over the 1.6 mm slip layer) and density diffusion
/// slow the flow below the free-fall speed the estimate assumes, so the run takes fewer steps
/// than estimated: measured 1313 against 1395 (+6.2 %; 1439 steps with the reading the estimate
/// was built on, Eq. 20 in Pa s/m without diffusion).
#[test]
fn estimate_follows_the_implicit_step_rule_on_the_lflow() {
    compare(
        "est-lflow",
        "lflow/series2_vgm.toml",
        &["dx_m=0.01", "end_time_s=1.5"],
        0.10,
        false,
    );
}

/// The dam break at dx 10 mm to 0.1 s: the run took 428 steps, the estimate 420 (400-440).
#[test]
fn estimate_follows_the_explicit_step_rule_on_the_dam_break() {
    compare(
        "est-dam",
        "dam_break_2d.toml",
        &["dx_m=0.01", "end_time_s=0.1"],
        0.05,
        true,
    );
}
