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
