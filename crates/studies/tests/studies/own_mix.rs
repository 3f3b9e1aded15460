//! The worked own-mortar cases of docs/your-own-mix.md (`cases/mixes/`): a Bingham mortar from
//! a rheometer's fit (tau0 = 100 Pa, eta_b = 10 Pa s, 2100 kg/m3) in the flow table without
//! drops (the mini-slump) and in the L-flow, run at a coarse spacing (7.5 mm). They check the
//! guide's rule for Papanastasiou's `beta_s` (Eq. 15): the result changes by under 2 % when
//! `beta_s` is doubled from the shipped 40 s, and the shipped value stops the deposit.
//! The recorded values are regression values (recorded with the build of commit fde3227, one
//! thread; the band 1 % is ten times the largest change a summation-order change has made to
//! a flow-table spread in the regression net, and under a fifth of dx/spread).

use crate::common::{case_path, out_dir};
use rheosph_engine::run::{NoObserver, RunOptions};
use rheosph_studies::case_file::{CaseFile, Override};
use std::path::Path;

/// Runs a `cases/mixes/` file with `--set` overrides into a fresh folder, one thread, and
/// returns its summary.json.
fn run_mix(name: &str, tag: &str, sets: &[&str]) -> serde_json::Value {
    let path = case_path(name);
    let text = std::fs::read_to_string(&path).expect("reads the case");
    let o: Vec<Override> = sets
        .iter()
        .map(|s| Override::parse(s).expect("override"))
        .collect();
    let cf = CaseFile::from_toml_with_overrides(&text, &path, &o).unwrap_or_else(|e| panic!("{e}"));
    let dir = out_dir(tag);
    let opts = RunOptions {
        out_dir: dir.clone(),
        threads: Some(1),
        end_time_s: None,
        overwrite: true,
        checkpoint_every_s: None,
    };
    rheosph_studies::runs::run_case_file(&cf, Path::new(name), &opts, &mut NoObserver)
        .unwrap_or_else(|e| panic!("{e}"));
    let s = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json");
    serde_json::from_str(&s).expect("summary.json parses")
}

fn num(s: &serde_json::Value, key: &str) -> f64 {
    s[key].as_f64().unwrap_or_else(|| panic!("{key} in {s}"))
}

/// The mini-slump (the flow table without drops) of the own mortar at dx 7.5 mm: with the
/// shipped `beta_s = 40 s` and with 80 s the deposit is at rest (the study's rest rule:
/// spread and axis height change by under 2 mm/s over 0.2 s) before 6 s, and the two spreads
/// agree within 2 % (the guide's criterion; measured 146.2 and 144.8 mm, -1.0 %; with
/// `beta_s = 10 s` the deposit creeps on to 170 mm at 9 s). The spread: 146.2 mm (regression
/// value, 1 %). Roussel & Coussot's thin-layer form gives 169 mm; this deposit (34 mm high at
/// the axis for a 73 mm radius) is outside the thin-layer regime, and 208 particles in the
/// quarter resolve its height with four: the comparison belongs to the released cylinder of
/// docs/validation.md, at its resolution.
#[test]
fn own_mortar_mini_slump_comes_to_rest_and_beta_is_converged() {
    let sets = ["dx_m=0.0075", "flow_table.drops=0", "end_time_s=6.0"];
    let a = run_mix("mixes/own_mortar_flow_table.toml", "own-mix-ft40", &sets);
    let mut sets80 = sets.to_vec();
    sets80.push("material.beta_s=80.0");
    let b = run_mix("mixes/own_mortar_flow_table.toml", "own-mix-ft80", &sets80);
    for s in [&a, &b] {
        let t = num(s, "final_time_s");
        assert!(t < 6.0 - 1e-9, "not at rest by 6 s: {}", s["stop_message"]);
        assert_eq!(s["stop_reason"], "at_rest", "{}", s["stop_message"]);
    }
    let (sa, sb) = (num(&a, "final_spread_m"), num(&b, "final_spread_m"));
    assert!(
        (sb / sa - 1.0).abs() < 0.02,
        "beta 40: {sa} m, beta 80: {sb} m"
    );
    assert!(
        (sa / 0.1462 - 1.0).abs() < 0.01,
        "spread {sa} m, recorded 0.1462 m"
    );
}

/// The own mortar in the L-flow at dx 7.5 mm: the flow stops (the paper's 0.015 m/s) at 2.5 s,
/// 0.304 m past the gate (regression value, 1 %; with `beta_s = 80 s` 0.301 m, -1.0 %, with
/// 10 s 0.318 m), well beyond the paper's stiffer series-2 mortar (tau0 = 379 Pa), which flows
/// 0.239 m in 10 s with Murata slip at dx 3.2 mm.
#[test]
fn own_mortar_lflow_stops_at_its_recorded_distance() {
    let s = run_mix(
        "mixes/own_mortar_lflow.toml",
        "own-mix-lflow",
        &["dx_m=0.0075", "end_time_s=4.0"],
    );
    let t = num(&s, "final_time_s");
    assert!(
        (t - 2.5).abs() < 0.051,
        "stopped at {t} s: {}",
        s["stop_message"]
    );
    assert_eq!(s["stop_reason"], "flow_stop", "{}", s["stop_message"]);
    assert_eq!((&s["flowed"], &s["moved"]), (&true.into(), &true.into()));
    let d = num(&s, "final_flow_distance_m");
    assert!(
        (d / 0.304 - 1.0).abs() < 0.01,
        "flow distance {d} m, recorded 0.304 m"
    );
}
