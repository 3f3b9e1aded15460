//! The flow-table study: the `[flow_table]` section parsed and expanded (mould, fill, table,
//! lift and drops, the quarter's symmetry planes), bad keys refused by name, a very coarse run
//! writing the spread columns, the quarter against the whole cone.

use crate::common::{load_file, out_dir, run_file};
use rheosph_engine::model::walls::WallShape;
use rheosph_engine::setup::Setup;
use rheosph_studies::case_file::{CaseFile, Override};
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
/// where it crosses them), so the two are not identical. Measured (session 16, the table and
/// mould cut to the quarter, gaps closed in the footprint): spread 117.3 mm in both, height
/// 44.4 against 46.0 mm (session 15, before both: 113.5 against 110.0 mm, 43.8 against 46.0
/// mm); the quarter ran 3.3 times faster.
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
