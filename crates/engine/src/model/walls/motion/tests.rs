//! Unit tests of the motion laws (closed forms; the flow table of issue 16).

use super::*;

const G: f64 = 9.81;
/// The JIS R 5201 drop (as issue 16 gives it): 12.5 mm.
const H: f64 = 0.0125;

fn seg(v: Option<[f64; 2]>, a: [f64; 2], d: f64) -> SegmentConfig {
    SegmentConfig {
        velocity_m_s: v.map(|v| v.to_vec()),
        acceleration_m_s2: Some(a.to_vec()),
        duration_s: d,
    }
}

fn segments(segs: Vec<SegmentConfig>, repeat: Option<u64>, period_s: Option<f64>) -> MotionConfig {
    MotionConfig {
        segments: segs,
        repeat,
        period_s,
        ..Default::default()
    }
}

/// The flow table of item 3 of issue 16: a cam raises it 12.5 mm in `rise` s (constant
/// acceleration up for half the time, the same deceleration for the other half:
/// `a = 4 H / rise^2`), it falls freely (`a = -g`) for `sqrt(2 H / g)`, i.e. 12.5 mm, and
/// stops abruptly on its frame (the end of the segments); 15 times, once a second.
fn flow_table(rise: f64) -> MotionConfig {
    let a = 4.0 * H / (rise * rise);
    segments(
        vec![
            seg(None, [0.0, a], 0.5 * rise),
            seg(None, [0.0, -a], 0.5 * rise),
            seg(None, [0.0, -G], (2.0 * H / G).sqrt()),
        ],
        Some(15),
        Some(1.0),
    )
}

/// The paper's gate: 0.1 m/s up, stops after 0.25 m, i.e. at t = 2.5 s.
#[test]
fn gate_of_the_paper() {
    let m = MotionConfig {
        velocity_m_s: vec![0.0, 0.1],
        start_s: 0.0,
        stop_after_m: Some(0.25),
        stop_after_s: None,
        ..Default::default()
    }
    .resolve::<2>("walls[1].motion")
    .expect("valid");
    let Motion::Constant(c) = m else {
        panic!("not the constant law: {m:?}")
    };
    assert!((c.duration_s - 2.5).abs() < 1e-12);
    assert!((m.displacement(1.0)[1] - 0.1).abs() < 1e-12);
    assert!((m.displacement(10.0)[1] - 0.25).abs() < 1e-12);
    assert_eq!(m.velocity_at(3.0)[1], 0.0);
    assert_eq!(m.velocity_at(1.0)[1], 0.1);
    assert_eq!(m.acceleration_at(1.0)[1], 0.0);
    assert_eq!(m.next_change_after(0.0), None);
}

/// Free fall from rest, closed form `y = -g t^2 / 2`, `v = -g t` (relative error < 1e-12,
/// i.e. round-off): alone from t = 0 inside the segment and at its ends, and as the third
/// segment of the flow table (fallen distance from the top of the cam, at the segment start,
/// inside, and at its end where it has fallen exactly H).
#[test]
fn free_fall_is_g_t2_over_2() {
    let tf = (2.0 * H / G).sqrt();
    let m = segments(vec![seg(None, [0.0, -G], tf)], None, None)
        .resolve::<2>("m")
        .expect("valid");
    for t in [1e-4, 0.1 * tf, 0.5 * tf, 0.999_999 * tf] {
        let y = m.displacement(t)[1];
        let exact = -0.5 * G * t * t;
        assert!(((y - exact) / exact).abs() < 1e-12, "t {t}: {y} vs {exact}");
        let v = m.velocity_at(t)[1];
        assert!(((v + G * t) / (G * t)).abs() < 1e-12, "t {t}: v {v}");
        assert_eq!(m.acceleration_at(t)[1], -G);
    }
    assert_eq!(m.displacement(0.0)[1], 0.0);
    assert_eq!(m.velocity_at(0.0)[1], 0.0);
    // At and after its end the wall has fallen H and is at rest.
    for t in [tf, 2.0 * tf, 100.0] {
        assert!((m.displacement(t)[1] + H).abs() < 1e-12 * H);
        assert_eq!(m.velocity_at(t)[1], 0.0);
        assert_eq!(m.acceleration_at(t)[1], 0.0);
    }
    // Inside the flow table's sequence (period 2, from 0.6 s after the start).
    let rise = 0.2;
    let mut cfg = flow_table(rise);
    cfg.start_s = 0.3;
    let m = cfg.resolve::<2>("m").expect("valid");
    let top = m.displacement(0.3 + 2.0 + rise)[1];
    assert!((top - H).abs() < 1e-15, "cam top {top}");
    for dt in [0.0, 1e-3, 0.25 * tf, 0.5 * tf, 0.9 * tf] {
        let t = 0.3 + 2.0 + rise + dt;
        let fallen = top - m.displacement(t)[1];
        let exact = 0.5 * G * dt * dt;
        assert!(
            (fallen - exact).abs() <= 1e-12 * exact,
            "dt {dt}: fell {fallen} vs {exact}"
        );
        let v = m.velocity_at(t)[1];
        assert!(
            (v + G * dt).abs() <= 1e-12 * G * dt.max(1e-3),
            "dt {dt}: v {v}"
        );
    }
}

/// Repeat and period: the displacement and velocity at t and t + period are equal (to
/// 1e-12 of the drop and 1e-9 m/s, round-off of `t - k period`; the velocity away from the
/// impact, where it jumps); the flow table drops 15 times in 15 s,
/// each impact at the frame height (|y| < 1e-12 H) from the free-fall speed `sqrt(2 g H)`
/// (0.495 m/s), and rests on its frame after the 15th.
#[test]
fn flow_table_drops_15_times_in_15_s() {
    let rise = 0.2;
    let m = flow_table(rise).resolve::<2>("m").expect("valid");
    let tf = (2.0 * H / G).sqrt();
    for t in [0.0, 0.05, 0.1, 0.2, 0.21, 0.2 + tf, 0.5, 0.99] {
        for k in 1..15 {
            let tk = t + k as f64;
            let (a, b) = (m.displacement(t)[1], m.displacement(tk)[1]);
            assert!((a - b).abs() < 1e-12 * H, "t {t} k {k}: {a} vs {b}");
            // The velocity jumps at the impact: compared away from it.
            if (t - (rise + tf)).abs() > 1e-9 {
                let (va, vb) = (m.velocity_at(t)[1], m.velocity_at(tk)[1]);
                assert!((va - vb).abs() < 1e-9, "t {t} k {k}: {va} vs {vb}");
            }
        }
    }
    let v_impact = (2.0 * G * H).sqrt();
    let mut impacts = Vec::new();
    let n = 200_000;
    let mut prev = m.velocity_at(0.0)[1];
    for i in 1..=n {
        let t = 20.0 * i as f64 / n as f64;
        let v = m.velocity_at(t)[1];
        if prev < -0.5 * v_impact && v == 0.0 {
            impacts.push(t);
        }
        prev = v;
    }
    assert_eq!(impacts.len(), 15, "{impacts:?}");
    assert!(impacts.iter().all(|&t| t < 15.0));
    for k in 0..15 {
        let t_hit = k as f64 + rise + tf;
        let y = m.displacement(t_hit)[1];
        assert!(y.abs() < 1e-12 * H, "impact {k}: y {y}");
        let before = m.velocity_at(t_hit - 1e-9)[1];
        assert!((before + v_impact).abs() < 1e-6, "impact {k}: v {before}");
        assert_eq!(m.velocity_at(t_hit)[1], 0.0);
    }
    for t in [15.0, 15.1, 15.3, 100.0] {
        assert!(m.displacement(t)[1].abs() < 1e-12 * H);
        assert_eq!(m.velocity_at(t)[1], 0.0);
    }
    // The step lands on every change: the cam's halves, the release and the impact.
    let c = m.next_change_after(3.1).expect("change");
    assert!((c - (3.0 + rise)).abs() < 1e-12, "{c}");
    let c = m.next_change_after(3.0 + rise).expect("change");
    assert!((c - (3.0 + rise + tf)).abs() < 1e-12, "{c}");
    let c = m.next_change_after(3.0 + rise + tf).expect("change");
    assert!((c - 4.0).abs() < 1e-12, "{c}");
    assert_eq!(m.next_change_after(14.5), None);
    let (lo, hi) = m.displacement_bounds();
    assert!(
        lo[1].abs() < 1e-15 && (hi[1] - H).abs() < 1e-15,
        "{lo:?} {hi:?}"
    );
}

/// A segment that gives its velocity jumps to it; one without continues.
#[test]
fn segment_velocity_continues_or_jumps() {
    let m = segments(
        vec![
            seg(None, [0.0, 2.0], 0.5),
            seg(None, [0.0, 0.0], 0.5),
            seg(Some([0.0, -1.0]), [0.0, 0.0], 0.5),
        ],
        None,
        None,
    )
    .resolve::<2>("m")
    .expect("valid");
    assert_eq!(m.velocity_at(0.75)[1], 1.0);
    assert!((m.displacement(0.75)[1] - (0.25 + 0.25)).abs() < 1e-15);
    assert_eq!(m.velocity_at(1.0)[1], -1.0);
    assert!((m.displacement(1.5)[1] - 0.25).abs() < 1e-15);
    assert!((m.max_speed() - 1.0).abs() < 1e-15);
}

fn write(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("rheosph-motion-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write");
    p
}

fn table(path: &std::path::Path) -> MotionConfig {
    MotionConfig {
        table: Some(path.file_name().unwrap().to_string_lossy().into_owned()),
        ..Default::default()
    }
}

/// Linear interpolation: exact at the nodes (bit for bit) and the midpoints (to 1e-15 m),
/// the slope as velocity, the end values held at rest outside.
#[test]
fn table_interpolates_and_holds() {
    let p = write(
        "ok.csv",
        "# a comment\ntime_s, x_m, y_m\n0.0,0.0,0.0\n1.0,0.1,0.0\n3.0,0.1,-0.4\n\n",
    );
    let dir = p.parent().unwrap();
    let m = table(&p).resolve_in::<2>("m", dir).expect("valid");
    let nodes = [(0.0, [0.0, 0.0]), (1.0, [0.1, 0.0]), (3.0, [0.1, -0.4])];
    for (t, x) in nodes {
        assert_eq!(m.displacement(t).as_slice(), &x);
    }
    let d = m.displacement(0.5);
    assert!((d[0] - 0.05).abs() < 1e-15 && d[1] == 0.0);
    let d = m.displacement(2.0);
    assert!((d[0] - 0.1).abs() < 1e-15 && (d[1] + 0.2).abs() < 1e-15);
    assert!((m.velocity_at(0.5)[0] - 0.1).abs() < 1e-15);
    assert!((m.velocity_at(2.0)[1] + 0.2).abs() < 1e-15);
    for t in [3.0, 4.0, 1e9] {
        assert_eq!(m.displacement(t).as_slice(), &[0.1, -0.4]);
        assert_eq!(m.velocity_at(t).norm(), 0.0);
    }
    let mut late = table(&p);
    late.start_s = 1.0;
    let m = late.resolve_in::<2>("m", dir).expect("valid");
    assert_eq!(m.displacement(0.5).as_slice(), &[0.0, 0.0]);
    assert_eq!(m.velocity_at(0.5).norm(), 0.0);
    assert_eq!(m.displacement(2.0).as_slice(), &[0.1, 0.0]);
    assert_eq!(m.next_change_after(2.0), Some(4.0));
    assert_eq!(m.next_change_after(4.0), None);
}

/// Bad files: the message names the file, the line and the problem.
#[test]
fn bad_tables_are_refused() {
    let cases = [
        (
            "cols.csv",
            "time_s,x_m,y_m\n0,0,0\n1,0,0\n",
            3,
            "line 1: missing column \"z_m\"",
        ),
        (
            "order.csv",
            "time_s,y_m,x_m,z_m\n0,0,0,0\n",
            3,
            "line 1: column 2 is \"y_m\"",
        ),
        (
            "mono.csv",
            "time_s,x_m,y_m\n0,0,0\n1,0,0\n1,0,1\n",
            2,
            "line 4: time_s = 1 does not increase",
        ),
        (
            "nan.csv",
            "time_s,x_m,y_m\n0,0,0\n1,abc,0\n",
            2,
            "line 3: x_m = \"abc\" is not a finite number",
        ),
        (
            "short.csv",
            "time_s,x_m,y_m\n0,0,0\n1,0\n",
            2,
            "line 3: 2 values, expected 3",
        ),
        (
            "one.csv",
            "time_s,x_m,y_m\n0,0,0\n",
            2,
            "1 data row(s), at least 2",
        ),
    ];
    for (name, text, dim, want) in cases {
        let p = write(name, text);
        let dir = p.parent().unwrap();
        let e = if dim == 2 {
            table(&p)
                .resolve_in::<2>("walls[0].motion", dir)
                .map(|_| ())
        } else {
            table(&p)
                .resolve_in::<3>("walls[0].motion", dir)
                .map(|_| ())
        }
        .unwrap_err();
        assert_eq!(e.0, "walls[0].motion.table");
        assert!(e.1.contains(name) && e.1.contains(want), "{name}: {}", e.1);
    }
    let e = MotionConfig {
        table: Some("no-such-file.csv".into()),
        ..Default::default()
    }
    .resolve::<2>("m")
    .unwrap_err();
    assert!(
        e.1.contains("no-such-file.csv") && e.1.contains("cannot read"),
        "{e:?}"
    );
}

/// Invalid keys give the key, the value and the allowed range.
#[test]
fn invalid_keys_name_key_value_and_range() {
    let fall = || seg(None, [0.0, -G], 0.05);
    let err = |c: MotionConfig| c.resolve::<2>("walls[2].motion").unwrap_err();
    let e = err(segments(vec![fall()], Some(0), Some(1.0)));
    assert_eq!(e.0, "walls[2].motion.repeat");
    assert!(e.1.contains("0: must be 1..="), "{e:?}");
    let e = err(segments(vec![fall()], Some(3), None));
    assert_eq!(e.0, "walls[2].motion.period_s");
    assert!(
        e.1.contains("missing") && e.1.contains("repeat = 3"),
        "{e:?}"
    );
    let e = err(segments(vec![fall()], Some(1), Some(0.01)));
    assert_eq!(e.0, "walls[2].motion.period_s");
    assert!(
        e.1.contains("0.01: must be") && e.1.contains("0.05 s"),
        "{e:?}"
    );
    let e = err(segments(vec![seg(None, [0.0, 1.0], -1.0)], None, None));
    assert_eq!(e.0, "walls[2].motion.segments[0].duration_s");
    assert!(e.1.contains("-1: must be > 0 s"), "{e:?}");
    let mut bad = fall();
    bad.acceleration_m_s2 = Some(vec![1.0]);
    let e = err(segments(vec![fall(), bad], None, None));
    assert_eq!(e.0, "walls[2].motion.segments[1].acceleration_m_s2");
    assert!(
        e.1.contains("[1.0]: must be 2 finite numbers (m/s^2)"),
        "{e:?}"
    );
    // A repeated fall that does not come back.
    let e = err(segments(vec![fall()], Some(2), Some(1.0)));
    assert_eq!(e.0, "walls[2].motion.segments");
    assert!(
        e.1.contains("must") && e.1.contains("back at its start"),
        "{e:?}"
    );
    // Two laws, none, and keys of another law.
    let mut two = segments(vec![fall()], None, None);
    two.velocity_m_s = vec![0.0, 1.0];
    let e = err(two);
    assert_eq!(e.0, "walls[2].motion");
    assert!(e.1.contains("exactly one of"), "{e:?}");
    let e = err(MotionConfig::default());
    assert!(e.1.contains("no motion law"), "{e:?}");
    let mut c = segments(vec![fall()], None, None);
    c.stop_after_m = Some(1.0);
    assert_eq!(err(c).0, "walls[2].motion.stop_after_m");
    let c = MotionConfig {
        velocity_m_s: vec![0.0, 1.0],
        repeat: Some(2),
        ..Default::default()
    };
    assert_eq!(err(c).0, "walls[2].motion.repeat");
    let c = MotionConfig {
        table: Some("x.csv".into()),
        period_s: Some(1.0),
        ..Default::default()
    };
    assert_eq!(err(c).0, "walls[2].motion.period_s");
    let mut c = segments(vec![fall()], None, None);
    c.start_s = -1.0;
    let e = err(c);
    assert_eq!(e.0, "walls[2].motion.start_s");
    assert!(e.1.contains("-1: must be >= 0 s"));
}

/// The flow-table example of docs/case-format.md parses and resolves (its free-fall duration
/// written with 17 digits closes the period well within the 1e-6 tolerance) and drops 12.5 mm.
#[test]
fn flow_table_example_of_the_docs() {
    let text = r#"
name = "flow table"
kind = "block"
min_m = [-0.15, -0.02, -0.15]
max_m = [0.15, 0.0, 0.15]
motion = { start_s = 0.0, repeat = 15, period_s = 1.0, segments = [
  { acceleration_m_s2 = [0.0, 1.25, 0.0], duration_s = 0.1 },
  { acceleration_m_s2 = [0.0, -1.25, 0.0], duration_s = 0.1 },
  { acceleration_m_s2 = [0.0, -9.81, 0.0], duration_s = 0.050481877734615224 },
] }
"#;
    let w: crate::model::walls::WallConfig = toml::from_str(text).expect("parses");
    let m = w.motion.expect("motion").resolve::<3>("m").expect("valid");
    assert!((m.displacement(7.2)[1] - H).abs() < 1e-15);
    assert!(m.displacement(7.3)[1].abs() < 1e-15);
    assert!((m.velocity_at(7.25)[1] + 9.81 * 0.05).abs() < 1e-12);
}
