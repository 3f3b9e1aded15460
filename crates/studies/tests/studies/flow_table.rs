//! The flow-table study: the `[flow_table]` section parsed and expanded (mould, fill, table,
//! lift and drops, the quarter's symmetry planes), bad keys refused by name, a very coarse run
//! writing the spread columns, the quarter against the whole cone.

use crate::common::{load_file, out_dir, run_file};
use rheosph_engine::model::walls::WallShape;
use rheosph_engine::setup::Setup;
use rheosph_studies::case_file::{CaseFile, Override};
use std::collections::BTreeMap;
use std::path::Path;

fn with(name: &str, sets: &[&str]) -> Result<CaseFile, String> {
    let text =
        std::fs::read_to_string(crate::common::case_path(name)).map_err(|e| e.to_string())?;
    let o: Vec<Override> = sets
        .iter()
        .map(|s| Override::parse(s))
        .collect::<Result<_, _>>()?;
    CaseFile::from_toml_with_overrides(&text, Path::new(name), &o).map_err(|e| e.to_string())
}

/// The shipped case (the quarter) expands into the filled JIS mould (344 ml within 2 % at dx
/// 5 mm, a quarter of it in the quarter), the 300 mm table, the two symmetry planes moving with
/// the table and the two motions: the lift (0.1 m at 0.05 m/s) and 15 drops of 12.5 mm.
#[test]
fn flow_table_section_expands_into_mould_fill_table_and_motions() {
    let full = with(
        "flow_table/series1_vgm.toml",
        &["flow_table.symmetry=\"full\""],
    )
    .expect("parses");
    let full = full.run_input(Path::new("t.toml")).expect("expands");
    assert_eq!(full.case.walls.len(), 2);
    let cf = load_file("flow_table/series1_vgm.toml");
    let ft = cf
        .studies
        .get::<rheosph_studies::flow_table::geometry::FlowTableConfig>()
        .cloned()
        .expect("[flow_table]");
    let input = cf.run_input(Path::new("t.toml")).expect("expands");
    let c = &input.case;
    assert_eq!(c.walls.len(), 4);
    for (w, normal) in [
        (&c.walls[2], [1.0, 0.0, 0.0]),
        (&c.walls[3], [0.0, 1.0, 0.0]),
    ] {
        assert_eq!(w.kind, WallShape::Panel);
        assert_eq!(
            w.condition,
            rheosph_engine::model::walls::WallCondition::FreeSlip
        );
        assert_eq!(
            w.motion, c.walls[0].motion,
            "the planes move with the table"
        );
        let e = w.edges_m.as_ref().expect("edges");
        let n = [
            e[0][1] * e[1][2] - e[0][2] * e[1][1],
            e[0][2] * e[1][0] - e[0][0] * e[1][2],
            e[0][0] * e[1][1] - e[0][1] * e[1][0],
        ];
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        for k in 0..3 {
            assert!((n[k] / len - normal[k]).abs() < 1e-12, "{n:?}");
        }
    }
    let whole = Setup::<3>::new(&full.case, Path::new("t.toml")).expect("sets up");
    let quarter = Setup::<3>::new(c, Path::new("t.toml")).expect("sets up");
    assert_eq!(4 * quarter.fluid.len(), whole.fluid.len());
    assert!(quarter.fluid.x.iter().all(|x| x[0] > 0.0 && x[1] > 0.0));
    // The quarter's table and mould (walls 0, 1) are the whole's cut 4 dx beyond the planes,
    // the same particles in the same order: more than the kernel support 2 h = 2.6 dx from
    // every fluid particle (x, y > 0), so the fluid sees the same wall.
    let margin = 4.0 * c.dx_m;
    let table_and_mould = |w: &rheosph_engine::particles::Walls<3>, cut: bool| {
        (0..w.x.len())
            .filter(|&i| w.wall[i] < 2)
            .map(|i| w.x[i])
            .filter(|x| !cut || (x[0] >= -margin && x[1] >= -margin))
            .collect::<Vec<_>>()
    };
    let kept = table_and_mould(&quarter.walls, false);
    assert_eq!(kept, table_and_mould(&whole.walls, true));
    assert!(2 * kept.len() < table_and_mould(&whole.walls, false).len());
    assert!(2.0 * c.h_over_dx * c.dx_m < margin);
    match &c.walls[0].kind {
        WallShape::Disc(k) => assert_eq!(k.radius_m, Some(0.15)),
        k => panic!("table: {k:?}"),
    }
    let dx = c.dx_m;
    match &c.walls[1].kind {
        WallShape::Frustum(k) => {
            assert_eq!(k.bottom_radius_m, Some(0.05 + 0.5 * dx));
            assert_eq!(k.top_radius_m, Some(0.035 + 0.5 * dx));
            assert_eq!(k.height_m, Some(0.06));
        }
        k => panic!("mould: {k:?}"),
    }
    let v = whole.fluid.len() as f64 * dx.powi(3);
    let exact =
        std::f64::consts::PI * 0.06 / 3.0 * (0.05f64.powi(2) + 0.05 * 0.035 + 0.035f64.powi(2));
    assert!((exact - 344e-6).abs() < 0.5e-6, "{exact}");
    assert!(
        (v - exact).abs() < 0.02 * exact,
        "fill {v} m^3 against {exact}"
    );
    // The lift: 0.1 m at 0.05 m/s from 0 s.
    let lift = c.walls[1]
        .motion
        .as_ref()
        .expect("lift")
        .resolve::<3>("m")
        .expect("law");
    assert!((lift.displacement(1.0)[2] - 0.05).abs() < 1e-12);
    assert!((lift.displacement(5.0)[2] - 0.1).abs() < 1e-12);
    // The drops: from the lift's end (2 s), 12.5 mm up at 2.2 s, landed at 2.2 + sqrt(2h/g),
    // 15 times, at rest on the frame afterwards.
    let table = c.walls[0]
        .motion
        .as_ref()
        .expect("drops")
        .resolve::<3>("t")
        .expect("law");
    let fall = (2.0 * 0.0125 / 9.81f64).sqrt();
    for k in 0..15 {
        let t0 = 2.0 + k as f64;
        assert!(
            (table.displacement(t0 + 0.2)[2] - 0.0125).abs() < 1e-9,
            "drop {k}"
        );
        assert!(
            table.displacement(t0 + 0.2 + fall + 1e-6)[2].abs() < 1e-8,
            "drop {k}"
        );
        assert!(
            (table.velocity_at(t0 + 0.2 + fall - 1e-9)[2] + (2.0 * 9.81 * 0.0125f64).sqrt()).abs()
                < 1e-6
        );
    }
    assert_eq!(table.displacement(16.5)[2], table.displacement(30.0)[2]);
    assert!((ft.last_landing_s(9.81) - (16.2 + fall)).abs() < 1e-12);
    assert_eq!(input.columns.as_ref().map(|c| c.names().len()), Some(6));
    // No drops: the table does not move (the slump-flow variant).
    let cf = with("flow_table/series1_vgm.toml", &["flow_table.drops=0"]).expect("parses");
    let input = cf.run_input(Path::new("t.toml")).expect("expands");
    assert!(input.case.walls[0].motion.is_none());
}

/// Bad keys and values are refused, naming the key, the value and what is allowed.
#[test]
fn flow_table_bad_keys_are_refused_by_name() {
    for (set, says) in [
        (
            "flow_table.lift_speed_m_s=-1",
            ["flow_table.lift_speed_m_s", "-1", "> 0 m/s"],
        ),
        (
            "flow_table.table_radius_m=0.04",
            ["flow_table.table_radius_m", "0.04", "bottom radius"],
        ),
        (
            "flow_table.drop_period_s=0.2",
            ["flow_table.drop_period_s", "0.2", "at least"],
        ),
        (
            "flow_table.lift_height_m=0.03",
            ["flow_table.lift_height_m", "0.03", "at least"],
        ),
        (
            "flow_table.drops=5000",
            ["flow_table.drops", "5000", "0 to 1000"],
        ),
        (
            "flow_table.mould_top_diameter_m=0.12",
            ["flow_table.mould_top_diameter_m", "0.12", "must not exceed"],
        ),
        ("dimension=2", ["dimension", "2", "must be 3"]),
    ] {
        let e = with("flow_table/series1_vgm.toml", &[set])
            .and_then(|cf| {
                cf.run_input(Path::new("t.toml"))
                    .map(|_| ())
                    .map_err(|e| e.to_string())
            })
            .expect_err(set);
        for s in says {
            assert!(e.contains(s), "{set}: {e}");
        }
    }
    let e =
        with("flow_table/series1_vgm.toml", &["flow_table.no_such_key=1"]).expect_err("unknown");
    assert!(e.contains("no_such_key"), "{e}");
}

/// A very coarse run (dx 10 mm, a fast lift to 0.2 s, one drop in a 0.3 s cycle) writes the
/// spread columns at every output and `final_spread_m` in `summary.json`, and ends when the
/// drop cycle is over (0.5 s), before its end time (0.6 s).
#[test]
fn coarse_flow_table_run_writes_the_spread() {
    let cf = with(
        "flow_table/series2_vgm.toml",
        &[
            "dx_m=0.01",
            "end_time_s=0.6",
            "flow_table.lift_speed_m_s=0.5",
            "flow_table.drops=1",
            "flow_table.drop_rise_s=0.1",
            "flow_table.drop_period_s=0.3",
        ],
    )
    .expect("parses");
    let dir = out_dir("flow-table-coarse");
    let s = run_file(&cf, &dir, Some(1));
    assert!((s.final_time_s - 0.5).abs() < 1e-9, "{}", s.final_time_s);
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).expect("csv");
    let header = csv.lines().next().unwrap_or("");
    for c in [
        "time_s",
        "spread_m",
        "spread_area_m",
        "centre_height_m",
        "table_z_m",
    ] {
        assert!(header.split(',').any(|h| h == c), "{c}: {header}");
    }
    let json = std::fs::read_to_string(dir.join("summary.json")).expect("summary");
    let v: serde_json::Value = serde_json::from_str(&json).expect("json");
    let spread = v["final_spread_m"].as_f64().expect("final_spread_m");
    assert_eq!(v["stop_reason"], "end_of_drops", "{json}");
    assert!(
        v["stop_message"]
            .as_str()
            .is_some_and(|m| m.starts_with("the drops are over at 0.5 s")),
        "{json}"
    );
    // The mould's bottom is 100 mm across: the mortar has spread at least that far.
    assert!((0.09..0.3).contains(&spread), "{spread}");
    assert!(
        v["final_centre_height_m"]
            .as_f64()
            .is_some_and(|h| h > 0.0 && h < 0.07),
        "{json}"
    );
    let f = s.study_finals.get("final_spread_m").copied().flatten();
    assert!(f.is_some_and(|f| (f - spread).abs() < 1e-12), "{f:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The quarter between free-slip symmetry planes against the whole cone (series 2 VGM, dx 7.5
/// mm, the slump-flow variant without drops, 2 s: 208 and 832 particles; about 25 s): the
/// spread (equivalent-area diameter) and the height at the axis agree within one particle
/// spacing. A free-slip wall is a mirror only approximately (its particles carry the
/// extrapolated pressure, not the mirrored fluid, and the mould's particles overlap the planes'
/// where it crosses them), so the two are not identical. Measured (the table and mould cut to
/// the quarter, gaps closed in the footprint): spread 117.3 mm in both, height 44.4 against
/// 46.0 mm; the quarter ran 3.3 times faster.
#[test]
fn flow_table_quarter_matches_the_whole_cone() {
    let dx = 0.0075;
    let run = |symmetry: &str| {
        let sets = [
            "dx_m=0.0075".to_string(),
            "end_time_s=2.0".to_string(),
            "flow_table.drops=0".to_string(),
            format!("flow_table.symmetry=\"{symmetry}\""),
        ];
        let sets: Vec<&str> = sets.iter().map(|s| s.as_str()).collect();
        let cf = with("flow_table/series2_vgm.toml", &sets).expect("parses");
        let dir = out_dir(&format!("flow-table-{symmetry}"));
        let s = run_file(&cf, &dir, Some(1));
        let _ = std::fs::remove_dir_all(&dir);
        let f = |k: &str| s.study_finals.get(k).copied().flatten().expect(k);
        (
            s.fluid_particles,
            f("final_spread_area_m"),
            f("final_centre_height_m"),
        )
    };
    let (nq, sq, hq) = run("quarter");
    let (nf, sf, hf) = run("full");
    eprintln!("quarter {nq}: spread {sq} m, height {hq} m; whole {nf}: {sf} m, {hf} m");
    assert_eq!(4 * nq, nf);
    assert!((sq - sf).abs() <= dx, "spread {sq} against {sf}");
    assert!((hq - hf).abs() <= dx, "height {hq} against {hf}");
    // The cone has collapsed: the spread is past the mould's 100 mm bottom.
    assert!(sf > 0.1 && sq > 0.1, "{sq} {sf}");
}

/// A shipped flow-table case (`flow_table/NAME.toml`) at `dx_m` with the extra `sets`, run to
/// its end (the drops over, or at rest); returns its summary's `final_spread_m` (m).
fn spread_of(name: &str, dx_m: f64, sets: &[&str], threads: Option<usize>) -> f64 {
    final_of(&finals_of(name, dx_m, sets, threads), "final_spread_m")
}

/// One of a run's `final_*` study values (m).
fn final_of(finals: &BTreeMap<String, Option<f64>>, key: &str) -> f64 {
    finals
        .get(key)
        .copied()
        .flatten()
        .unwrap_or_else(|| panic!("{key}"))
}

/// The study's `final_*` values of a shipped flow-table case run as [`spread_of`] runs it.
fn finals_of(
    name: &str,
    dx_m: f64,
    sets: &[&str],
    threads: Option<usize>,
) -> BTreeMap<String, Option<f64>> {
    let mut all = vec![format!("dx_m={dx_m}")];
    all.extend(sets.iter().map(|s| s.to_string()));
    let all: Vec<&str> = all.iter().map(|s| s.as_str()).collect();
    let cf = with(&format!("flow_table/{name}.toml"), &all).expect("parses");
    let dir = out_dir(&format!("flow-table-spread-{name}-{dx_m}"));
    let s = run_file(&cf, &dir, threads);
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!(
        "{name} at dx {dx_m} m: spread {:.2} mm at {} s ({} steps, {:.1} s)",
        1e3 * final_of(&s.study_finals, "final_spread_m"),
        s.final_time_s,
        s.steps,
        s.wall_time_s
    );
    s.study_finals
}

/// The relative band of a regression value: a change of the order of the neighbour sums alone
/// (two runs that differ only in wall particles no fluid particle sees, docs/validation.md "The
/// flow table in the quarter") moved the deposit's area diameter by 0.5 % at 7.5 mm; the band
/// is twice that. 1 and 2 threads give the same bits, so the thread count adds nothing.
const REGRESSION_BAND: f64 = 0.01;

/// `got` (m) within [`REGRESSION_BAND`] of `recorded_mm` (mm, printed to 0.1 mm) plus half its
/// last digit.
fn assert_spread(what: &str, got: f64, recorded_mm: f64) {
    let got_mm = 1e3 * got;
    assert!(
        (got_mm - recorded_mm).abs() < REGRESSION_BAND * recorded_mm + 0.05,
        "{what}: spread {got_mm:.2} mm against the recorded {recorded_mm} mm ({:+.2} %, band {:.0} %)",
        100.0 * (got_mm / recorded_mm - 1.0),
        100.0 * REGRESSION_BAND
    );
}

/// The coarse flow table for the default suite: series 2 VGM in the quarter at dx 10 mm, the
/// lift and the first 5 of the drops (the run ends when they are over, at 7 s; 2995 steps).
/// Regression values: the spread 160.33 mm (recorded at commit 2f4b1b5 with the release test
/// binary), the area-equivalent diameter 154.72 mm and the height at the axis 28.33 mm
/// (recorded at 5035974, where the spread was the same to 0.01 mm). Not a prediction: dx 10 mm
/// puts 2 particles through the final layer; the README's spreads at 3.75 and 2.5 mm are
/// guarded by `full_flow_table_spreads` and `full_flow_table_vgm_at_2_5_mm`. Each within
/// [`REGRESSION_BAND`]. The extent alone is coarse: doubling the drop height moved it by
/// -0.8 %, the area diameter by -4.4 % and the axis height by +3.6 %, so all three are held.
#[test]
fn flow_table_coarse_spread_regression() {
    let f = finals_of("series2_vgm", 0.01, &["flow_table.drops=5"], None);
    let what = "series2_vgm, dx 10 mm, 5 drops";
    assert_spread(what, final_of(&f, "final_spread_m"), 160.33);
    assert_spread(
        &format!("{what}, area diameter"),
        final_of(&f, "final_spread_area_m"),
        154.72,
    );
    assert_spread(
        &format!("{what}, height at the axis"),
        final_of(&f, "final_centre_height_m"),
        28.33,
    );
}

/// The README's spreads at the report's resolution (docs/validation.md "The flow table in the
/// quarter", recorded at 6077e7c): the six cases at dx 3.75 mm and at 5 mm, each run to the end of the
/// 15 drops (17 s), each spread within the regression band of the recorded value (1 % plus the
/// 0.05 mm rounding): VGM 162.2, 209.9, 262.2 mm, Bingham 131.8, 162.5, 220.3 mm at 3.75 mm;
/// 168.4, 217.2, 266.3, 135.1, 167.2, 226.4 mm at 5 mm. So the Table 1 comparison at 3.75 mm
/// (168, 205, 208 mm): No.3 VGM +26.1 %, Bingham -21.5, -20.8, +5.9 %, each within one band;
/// and between 5 and 3.75 mm the spread changes by under 3 % for No.3 VGM and the three Bingham
/// cases (-1.5, -2.4, -2.9, -2.7 %; No.1 and No.2 VGM: `full_flow_table_vgm_at_2_5_mm`). About
/// 55 minutes on 2 threads (425.7 s for series 1 VGM at 3.75 mm).
#[test]
#[ignore]
fn full_flow_table_spreads() {
    let measured = [168.0, 205.0, 208.0];
    for (name, at5, at375, quoted_error) in [
        ("series1_vgm", 168.4, 162.2, None),
        ("series2_vgm", 217.2, 209.9, None),
        ("series3_vgm", 266.3, 262.2, Some(0.261)),
        ("series1_bingham", 135.1, 131.8, Some(-0.215)),
        ("series2_bingham", 167.2, 162.5, Some(-0.208)),
        ("series3_bingham", 226.4, 220.3, Some(0.059)),
    ] {
        let s5 = spread_of(name, 0.005, &[], None);
        let s375 = spread_of(name, 0.00375, &[], None);
        assert_spread(&format!("{name} at 5 mm"), s5, at5);
        assert_spread(&format!("{name} at 3.75 mm"), s375, at375);
        if let Some(quoted) = quoted_error {
            let series = name.as_bytes()[6] - b'1';
            let e = 1e3 * s375 / measured[series as usize] - 1.0;
            assert!(
                (e - quoted).abs() < REGRESSION_BAND * (1.0 + quoted) + 0.0005,
                "{name}: {:+.1} % against Table 1, the README's {:+.1} %",
                100.0 * e,
                100.0 * quoted
            );
            let change = s375 / s5 - 1.0;
            assert!(
                change.abs() < 0.03,
                "{name}: the spread changes by {:+.1} % from 5 to 3.75 mm",
                100.0 * change
            );
        }
    }
}

/// The README's VGM spreads of No.1 and No.2 at dx 2.5 mm, their finest spacing: 161.3 and
/// 206.9 mm, each within the regression band; against Table 1 No.1 -4.0 % and No.2 +0.9 %, the
/// latter inside the measured range (201-208 mm); and between 3.75 mm (162.2 and 209.9 mm,
/// guarded by `full_flow_table_spreads`) and 2.5 mm under 3 % (-0.6 % and -1.4 %). About 90
/// minutes on 2 threads (2451 s for series 2 VGM).
#[test]
#[ignore]
fn full_flow_table_vgm_at_2_5_mm() {
    for (name, at375, at25, measured, quoted) in [
        ("series1_vgm", 162.2, 161.3, 168.0, -0.040),
        ("series2_vgm", 209.9, 206.9, 205.0, 0.009),
    ] {
        let s = spread_of(name, 0.0025, &[], None);
        assert_spread(&format!("{name} at 2.5 mm"), s, at25);
        let e = 1e3 * s / measured - 1.0;
        assert!(
            (e - quoted).abs() < REGRESSION_BAND * (1.0 + quoted) + 0.0005,
            "{name}: {:+.1} % against Table 1, the README's {:+.1} %",
            100.0 * e,
            100.0 * quoted
        );
        let change = 1e3 * s / at375 - 1.0;
        assert!(
            change.abs() < 0.03,
            "{name}: the spread changes by {:+.1} % from 3.75 to 2.5 mm",
            100.0 * change
        );
        if name == "series2_vgm" {
            assert!(
                (0.201..=0.208).contains(&s),
                "No.2 VGM {:.1} mm outside Table 1's range 201-208 mm",
                1e3 * s
            );
        }
    }
}
