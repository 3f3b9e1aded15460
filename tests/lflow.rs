//! The L-flow test at coarse resolution (dx = 10 mm, 3 s, implicit scheme) for the default
//! suite: the gate opens, the
//! mortar flows into the channel, the flow distance grows after the gate clears, mass is
//! conserved, no particle leaves the box, and the three series are ordered as in the paper
//! (final distance No.1 < No.2 <= No.3 at equal time). The paper's resolution runs with
//! `rheosph lflow`.

mod common;

use common::{out_dir, run};
use rheosph::case::Case;
use rheosph::lflow_report::CASES;
use rheosph::validation::read_timeseries;
use std::path::Path;

fn coarse(name: &str, end_s: f64) -> Case {
    let text = CASES
        .iter()
        .find(|c| c.0 == name)
        .map(|c| c.1)
        .expect("case");
    let mut c = Case::from_toml(text, Path::new(name)).expect("parse");
    c.dx_m = 0.01;
    c.end_time_s = end_s;
    c.output_interval_s = 0.05;
    c.output.vtk = false;
    if let Some(l) = c.lflow.as_mut() {
        l.stop_when_arrested = false;
    }
    c
}

/// Runs one coarse case; returns (time, flow distance) rows and checks the invariants.
fn check_run(name: &str, end_s: f64) -> Vec<(f64, f64)> {
    let case = coarse(name, end_s);
    let dir = out_dir(&format!("lflow-{name}"));
    let s = run(&case, &dir, None);
    let ts = dir.join("timeseries.csv");
    let dist = read_timeseries(&ts, "flow_distance_m").expect("flow distance");
    let mass = read_timeseries(&ts, "mass_kg").expect("mass");
    assert!(
        mass.iter().all(|m| m.1 == mass[0].1),
        "{name}: mass conserved exactly"
    );
    // The gate starts at the floor: nothing is past it at t = 0.
    assert_eq!(dist[0].1, 0.0, "{name}: no flow before the gate opens");
    // Flow into the channel.
    let end = dist.last().expect("rows").1;
    assert!(end > 0.02, "{name}: flow distance at the end {end} m");
    // Monotonic once flowing: no retreat by more than dx/2 (the front moves a particle at a time).
    for w in dist.windows(2) {
        assert!(w[1].1 >= w[0].1 - 0.005, "{name}: flow distance fell {w:?}");
    }
    // No particle left the box: the run would have diverged (particle out of the domain); the
    // front stays inside the channel.
    let front = read_timeseries(&ts, "front_m").expect("front");
    let box_end = 0.1 + 0.03 + 0.9;
    assert!(
        front.iter().all(|f| f.1 <= box_end + 1e-9),
        "{name}: front beyond the end wall"
    );
    assert!(s.final_time_s >= end_s - 1e-9);
    dist
}

#[test]
fn lflow_coarse_series_ordering() {
    let t = 3.0;
    let d: Vec<f64> = ["series1_vgm", "series2_vgm", "series3_vgm"]
        .iter()
        .map(|n| check_run(n, t).last().expect("rows").1)
        .collect();
    eprintln!("coarse flow distances at {t} s: {d:?}");
    assert!(
        d[0] < d[1] && d[1] <= d[2] + 0.01,
        "ordering No.1 < No.2 <= No.3: {d:?}"
    );
}

/// The L-flow geometry in 3D (coarse case shipped in cases/lflow_3d/): the mortar block is
/// 10 x 25 x 10 particles, the gate moves, one step runs and conserves mass.
#[test]
fn lflow_3d_sets_up_and_steps() {
    let case = common::load("lflow_3d/series1_vgm_3d.toml");
    let mut sim = rheosph::run::build::<3>(&case, Path::new("series1_vgm_3d.toml")).expect("setup");
    assert_eq!(sim.n_fluid(), 2500);
    assert!(
        sim.setup.wall_motion.iter().any(|m| m.is_some()),
        "the gate moves"
    );
    let m0: f64 = sim.setup.fluid.mass.iter().sum();
    for _ in 0..3 {
        sim.step(case.end_time_s).expect("step");
    }
    let m1: f64 = sim.setup.fluid.mass.iter().sum();
    assert_eq!(m0, m1);
    assert!(sim.time_s > 0.0);
}
