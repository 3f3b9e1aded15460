//! Tests of the plot module.

use super::*;

/// Reads a PNG: checks the signature and returns the IHDR width/height.
fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).expect("PNG written");
    assert!(bytes.len() > 33, "PNG too short");
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR", "first chunk is IHDR");
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    (be(&bytes[16..20]), be(&bytes[20..24]))
}

fn tmp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("rheosph_plot_test_{}_{name}", std::process::id()))
}

/// No temporary files are left next to the target.
fn assert_no_temp_left(target: &Path) {
    let prefix = format!(".{}.", target.file_name().unwrap().to_string_lossy());
    let dir = target.parent().unwrap();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let n = e.file_name().to_string_lossy().to_string();
        assert!(!n.starts_with(&prefix), "temporary file left: {n}");
    }
}

#[test]
fn line_plot_png() {
    let mut plot = LinePlot::new("Slump flow", "time [s]", "spread diameter [mm]");
    let styles = [
        Style::Line,
        Style::Dashed,
        Style::LineMarkers,
        Style::Markers,
    ];
    for k in 0..9 {
        let pts = (0..=40)
            .map(|i| {
                let t = i as f64 * 0.05;
                (
                    t,
                    200.0 + (100.0 + 15.0 * k as f64) * (1.0 - (-3.0 * t).exp()),
                )
            })
            .collect();
        plot.add(Series::new(&format!("run {k}"), pts, styles[k % 4]));
    }
    plot.series[0].points.push((f64::NAN, 1.0));
    let path = tmp("line.png");
    plot.save_png(&path, 900, 600).unwrap();
    assert_eq!(png_size(&path), (900, 600));
    assert_no_temp_left(&path);
    // Overwriting an existing file works (rename over target).
    plot.x_range = Some((0.5, 1.5));
    plot.save_png(&path, 640, 480).unwrap();
    assert_eq!(png_size(&path), (640, 480));
    let _ = std::fs::remove_file(&path);
}

#[test]
fn field_plot_png() {
    let mut plot = FieldPlot::new("Yield stress, t = 0.50 s", "yield stress [Pa]");
    for i in 0..60 {
        for j in 0..20 {
            let (x, y) = (i as f64 * 0.005, j as f64 * 0.005);
            plot.points.push((x, y));
            plot.values.push(50.0 + 400.0 * x + 100.0 * y);
        }
    }
    for i in -2..62 {
        plot.extra_points.push((i as f64 * 0.005, -0.005));
        plot.extra_points.push((i as f64 * 0.005, -0.010));
    }
    let path = tmp("field.png");
    plot.save_png(&path, 800).unwrap();
    let (w, h) = png_size(&path);
    assert_eq!(w, 800);
    assert_eq!(h, plot.height_for_width(800));
    assert!((240..=1600).contains(&h), "height {h}");
    assert_no_temp_left(&path);
    let _ = std::fs::remove_file(&path);
}

#[test]
fn field_plot_tall_data_is_clamped() {
    let mut plot = FieldPlot::new("column", "p [Pa]");
    for j in 0..200 {
        plot.points.push((0.0, j as f64));
        plot.values.push(j as f64);
    }
    let path = tmp("tall.png");
    plot.save_png(&path, 400).unwrap();
    assert_eq!(png_size(&path), (400, 800));
    let _ = std::fs::remove_file(&path);
}

#[test]
fn degenerate_inputs_do_not_panic() {
    let cases: Vec<Vec<(f64, f64)>> = vec![
        vec![],
        vec![(1.0, 2.0)],
        vec![(0.0, 0.0), (0.0, 0.0)],
        vec![(1.0, 5.0), (2.0, 5.0), (3.0, 5.0)],
        vec![(f64::NAN, 1.0), (f64::INFINITY, f64::NEG_INFINITY)],
        vec![(0.0, 1e-300), (1.0, 1e300)],
        vec![(1e9, 1e9), (1e9 + 1e-6, 1e9)],
    ];
    for (i, pts) in cases.into_iter().enumerate() {
        for style in [
            Style::Line,
            Style::Markers,
            Style::LineMarkers,
            Style::Dashed,
        ] {
            let mut plot = LinePlot::new("", "", "");
            plot.add(Series::new("", pts.clone(), style));
            let path = tmp(&format!("degenerate_{i}.png"));
            plot.save_png(&path, 300, 200).unwrap();
            assert_eq!(png_size(&path), (300, 200));
            plot.x_range = Some((f64::NAN, 3.0));
            plot.y_range = Some((2.0, 2.0));
            plot.save_png(&path, 300, 200).unwrap();
            let _ = std::fs::remove_file(&path);
        }
        let field = FieldPlot {
            title: String::new(),
            values: pts.iter().map(|p| p.1).collect(),
            points: pts.clone(),
            value_label: String::new(),
            range: if i % 2 == 0 { None } else { Some((3.0, 3.0)) },
            extra_points: pts.clone(),
            overlays: vec![
                Overlay::line(pts.clone(), BLACK, i % 2 == 0),
                Overlay::rect((0.0, 0.0), (f64::NAN, 1.0), BLACK),
            ],
            min_rel_span: if i % 2 == 0 { 0.0 } else { 0.1 },
            ..FieldPlot::new("", "")
        };
        let path = tmp(&format!("degenerate_field_{i}.png"));
        field.save_png(&path, 300).unwrap();
        assert_eq!(png_size(&path).0, 300);
        let _ = std::fs::remove_file(&path);
    }
    // The smallest accepted image still renders.
    let mut small = LinePlot::new("a rather long title for a tiny image", "x", "y");
    small.add(Series::new(
        "a long legend label",
        vec![(0.0, 1.0), (1.0, 2.0)],
        Style::Line,
    ));
    let path = tmp("small.png");
    small.save_png(&path, MIN_SIDE_PX, MIN_SIDE_PX).unwrap();
    assert_eq!(png_size(&path), (MIN_SIDE_PX, MIN_SIDE_PX));
    let _ = std::fs::remove_file(&path);
    // An empty plot with no series at all.
    let path = tmp("empty.png");
    LinePlot::new("empty", "x", "y")
        .save_png(&path, 400, 300)
        .unwrap();
    FieldPlot::new("empty", "v").save_png(&path, 400).unwrap();
    let _ = std::fs::remove_file(&path);
}

#[test]
fn invalid_requests_are_errors() {
    let path = tmp("invalid.png");
    let plot = LinePlot::new("t", "x", "y");
    assert!(plot.save_png(&path, 0, 100).is_err());
    let mut field = FieldPlot::new("t", "v");
    field.points.push((0.0, 0.0));
    assert!(field.save_png(&path, 400).is_err());
    let missing = std::env::temp_dir().join("rheosph_no_such_dir_x/y/plot.png");
    assert!(plot.save_png(&missing, 400, 300).is_err());
    assert!(!path.exists());
}

#[test]
fn helpers() {
    assert_eq!(sanitize_range(2.0, 1.0), (1.0, 2.0));
    let (lo, hi) = sanitize_range(0.0, 0.0);
    assert!(lo < 0.0 && hi > 0.0);
    let (lo, hi) = sanitize_range(10.0, 10.0);
    assert!(lo < 10.0 && hi > 10.0);
    assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
    assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
    assert_eq!(viridis(f64::NAN), viridis(-3.0));
    let seg = clip_segment((-1.0, 0.5), (2.0, 0.5), (0.0, 1.0), (0.0, 1.0)).unwrap();
    assert_eq!(seg, ((0.0, 0.5), (1.0, 0.5)));
    assert!(clip_segment((-1.0, 2.0), (2.0, 2.0), (0.0, 1.0), (0.0, 1.0)).is_none());
    let pieces = visible_pieces(
        &[
            (0.1, 0.1),
            (0.2, 0.2),
            (f64::NAN, 0.0),
            (0.3, 0.3),
            (0.4, 0.4),
        ],
        (0.0, 1.0),
        (0.0, 1.0),
    );
    assert_eq!(pieces.len(), 2);
    assert_eq!(fmt_num(123.456), "123.5");
    assert_eq!(fmt_num(0.5), "0.5");
    assert_eq!(fmt_num(2.5e6), "2.500e6");
}

/// Tick labels carry the decimals the step needs and no more: "2500", not "2500.0".
#[test]
fn tick_labels() {
    let d = tick_decimals(3000.0, 8);
    assert_eq!(fmt_tick(2500.0, d), "2500");
    assert_eq!(fmt_tick(1000.0, tick_decimals(900.0, 8)), "1000");
    let d = tick_decimals(1.0, 8);
    assert_eq!(fmt_tick(0.25, d), "0.25");
    assert_eq!(fmt_tick(0.5, d), "0.5");
    assert_eq!(fmt_tick(0.30000000000000004, d), "0.3");
    assert_eq!(fmt_tick(-0.0001, d), "0");
    assert_eq!(fmt_tick(0.05, tick_decimals(0.35, 8)), "0.05");
    assert_eq!(fmt_tick(0.0032, tick_decimals(0.01, 6)), "0.0032");
    assert_eq!(fmt_tick(2.5e6, 0), "2.500e6");
}

/// A nearly constant field gets a colour range of the requested relative span; a range wider
/// than that, a zero span around 0, and a fixed range are left as they are.
#[test]
fn colour_range_min_relative_span() {
    let (lo, hi) = widen_range((558.0, 558.6), 0.05);
    assert!((hi - lo - 0.05 * 558.6).abs() < 1e-9, "{lo} {hi}");
    assert!((0.5 * (lo + hi) - 558.3).abs() < 1e-9);
    assert_eq!(widen_range((100.0, 900.0), 0.05), (100.0, 900.0));
    let (lo, hi) = widen_range((0.0, 0.0), 0.05);
    assert!(lo < 0.0 && hi > 0.0);
    let mut f = FieldPlot::new("", "eta_t (Pa s)");
    f.points = vec![(0.0, 0.0), (1.0, 0.0)];
    f.values = vec![558.0, 558.6];
    assert_eq!(f.color_range(), (558.0, 558.6));
    f.min_rel_span = 0.05;
    let (lo, hi) = f.color_range();
    assert!((hi - lo - 0.05 * 558.6).abs() < 1e-9, "{lo} {hi}");
    f.range = Some((455.0, 456.0));
    assert_eq!(f.color_range(), (455.0, 456.0));
}

/// Guides, series colours, the new styles, the three legend positions and stacked panels
/// render; guides do not set the ranges.
#[test]
fn overlays_legends_and_panels() {
    let mut panels = Vec::new();
    for legend in [Legend::UpperRight, Legend::UpperLeft, Legend::Right] {
        let mut p = LinePlot::new("panel", "x (m)", "y (m)");
        p.legend = legend;
        p.add(
            Series::new("dotted", vec![(0.0, 0.0), (1.0, 0.5)], Style::Dotted)
                .with_color(RGBColor(1, 2, 3)),
        );
        p.add(Series::new("markers", vec![(0.5, 0.2)], Style::Markers));
        p.overlays.push(
            Overlay::line(vec![(0.0, 0.9), (9.0, 0.9)], BLACK, true)
                .with_label("end")
                .with_note((0.1, 0.9), "channel end"),
        );
        p.overlays.push(
            Overlay::rect((0.2, 0.3), (0.3, 5.0), RGBColor(150, 150, 150)).with_label("gate"),
        );
        assert_eq!(p.ranges().0, (-0.05, 1.05));
        let path = tmp(&format!("legend_{legend:?}.png"));
        p.save_png(&path, 700, 400).unwrap();
        assert_eq!(png_size(&path), (700, 400));
        let _ = std::fs::remove_file(&path);
        panels.push(p);
    }
    let path = tmp("panels.png");
    save_panels_png(&path, "three panels", &panels, 800, 250).unwrap();
    assert_eq!(png_size(&path), (800, 44 * 800 / 1000 + 3 * 250));
    assert_no_temp_left(&path);
    let _ = std::fs::remove_file(&path);
    let mut field = FieldPlot::new("with a box", "v (Pa)");
    field.points = vec![(0.0, 0.0), (0.1, 0.05)];
    field.values = vec![1.0, 2.0];
    field.overlays.push(Overlay::line(
        vec![(0.0, 0.3), (0.0, 0.0), (1.0, 0.0)],
        BLACK,
        false,
    ));
    let path = tmp("field_box.png");
    field.save_png(&path, 600).unwrap();
    let _ = std::fs::remove_file(&path);
}
