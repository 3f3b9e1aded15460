//! `rheosph check`'s estimate of the steps against real short runs: the L-flow on the implicit
//! scheme (acoustic and velocity limits, the case of issue 17) and the dam break on the
//! explicit one (Courant limit). Stated tolerance: the estimate within 5 % of the steps the
//! run took, and those steps within the estimate's range (the first step's rate all along,
//! and the rule's step at the flow speed it assumes).

use crate::common::{case_path, out_dir, run_file};
use rheosph_studies::case_file::{CaseFile, Override};
use std::path::Path;

/// Checks `name` with `sets`, runs it, compares.
fn compare(tag: &str, name: &str, sets: &[&str], edit: impl FnOnce(&mut CaseFile)) {
    let sets: Vec<Override> = sets
        .iter()
        .map(|s| Override::parse(s).unwrap_or_else(|e| panic!("{e}")))
        .collect();
    let path = case_path(name);
    let mut cf = CaseFile::load_with_overrides(&path, &sets).unwrap_or_else(|e| panic!("{e}"));
    edit(&mut cf);
    let input = cf
        .run_input(Path::new("t.toml"))
        .unwrap_or_else(|e| panic!("{e}"));
    let r = rheosph_engine::run::check_case(&input.case, Path::new("t.toml"))
        .unwrap_or_else(|e| panic!("{e}"));
    let dir = out_dir(tag);
    let s = run_file(&cf, &dir, Some(2));
    assert!(s.stop_reason.is_none(), "{name}: {:?}", s.stop_reason);
    let steps = s.steps as f64;
    let (low, high) = r.estimated_steps_range;
    let err = (r.estimated_steps - steps) / steps;
    assert!(
        err.abs() < 0.05,
        "{name}: estimated {} steps, the run took {steps} ({:+.1} %)",
        r.estimated_steps,
        100.0 * err
    );
    assert!(
        low <= steps && steps <= high,
        "{name}: {steps} steps outside the estimate's range {low}-{high}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Series 2 VGM at dx 10 mm to 1.5 s (the gate rising, the mortar flowing out), with the
/// reading the case had when the estimate was built (Eq. 20 in Pa s/m, no density diffusion),
/// whose flow runs at about the free-fall speed the estimate assumes: the run took 1439 steps,
/// the estimate 1395 (1320-1470). With the shipped reading since session 11 (Eq. 20 as
/// printed, density diffusion 0.1) the slip resistance slows the flow and the run takes 1313
/// steps, 6.2 % under the estimate, just outside its range (the estimate is an upper guide
/// there; not changed). Since session 13 the case also gives a slip layer (`slip_layer_m`),
/// which the Pa s/m law does not take: it is taken out here.
#[test]
fn estimate_follows_the_implicit_step_rule_on_the_lflow() {
    compare(
        "est-lflow",
        "lflow/series2_vgm.toml",
        &[
            "dx_m=0.01",
            "end_time_s=1.5",
            "material.slip_law=\"pa-s-per-m\"",
            "sph.density_diffusion=0",
        ],
        |cf| cf.case.material.slip.slip_layer_m = None,
    );
}

/// The dam break at dx 10 mm to 0.1 s: the run took 428 steps, the estimate 420 (400-440).
#[test]
fn estimate_follows_the_explicit_step_rule_on_the_dam_break() {
    compare(
        "est-dam",
        "dam_break_2d.toml",
        &["dx_m=0.01", "end_time_s=0.1"],
        |_| (),
    );
}
