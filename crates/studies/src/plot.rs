//! PNG plotting for rheosph: line plots of time series / profiles (several
//! runs per figure, with a legend) and particle snapshots coloured by a scalar
//! field (e.g. yield stress) with a viridis-like colour bar.
//!
//! Everything is rendered with `plotters`' bitmap backend and an embedded
//! DejaVu Sans font (`crates/studies/assets/DejaVuSans.ttf`, licence in
//! `crates/studies/assets/DejaVuSans-LICENSE.txt`), so no system font library is needed.
//! Axis ranges are chosen automatically (5 % margin) unless fixed, non-finite
//! data are skipped, and empty or degenerate data (a single point, all-equal
//! values) never panic: the range is widened instead. Files are written to a
//! temporary file in the target directory and renamed over the target, so a
//! reader never sees a half-written PNG.

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::element::ComposedElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontTransform;

/// Embedded font registered as `"sans-serif"` for all text.
static FONT_BYTES: &[u8] = include_bytes!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/DejaVuSans.ttf"
));

/// Font family name used for every text element.
const FONT: &str = "sans-serif";

/// Smallest accepted image side in pixels (smaller images cannot hold axes).
pub const MIN_SIDE_PX: u32 = 120;
/// Largest accepted image side in pixels.
pub const MAX_SIDE_PX: u32 = 16_384;

/// Largest magnitude treated as plottable; larger values count as non-finite.
const MAX_ABS: f64 = 1e300;

/// Series colours (matplotlib "tab10"): ten well-separated hues.
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Anchor colours of the viridis colour map, evenly spaced on [0, 1].
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// How a [`Series`] is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Style {
    /// Solid line through the points.
    Line,
    /// Small circles at the points, no line.
    Markers,
    /// Solid line plus small circles.
    LineMarkers,
    /// Dashed line through the points.
    Dashed,
}

/// One named data series of a [`LinePlot`].
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text; an empty label keeps the series out of the legend.
    pub label: String,
    /// Data points `(x, y)`; non-finite points are skipped (and break lines).
    pub points: Vec<(f64, f64)>,
    /// Drawing style.
    pub style: Style,
}

impl Series {
    /// Creates a series from a label, points and style.
    pub fn new(label: &str, points: Vec<(f64, f64)>, style: Style) -> Self {
        Self {
            label: label.to_string(),
            points,
            style,
        }
    }
}

/// An x–y plot of one or more [`Series`] with a legend in the upper right.
#[derive(Clone, Debug)]
pub struct LinePlot {
    /// Title above the plot (omitted when empty).
    pub title: String,
    /// X axis label.
    pub x_label: String,
    /// Y axis label.
    pub y_label: String,
    /// Series in drawing order; series `i` gets colour `PALETTE[i % 10]`.
    pub series: Vec<Series>,
    /// Fixed x range; `None` = data range plus a 5 % margin.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; `None` = range of the data (inside the x range) plus
    /// 5 %, with the top raised if needed to keep data clear of the legend.
    pub y_range: Option<(f64, f64)>,
}

/// Particles coloured by a scalar (for snapshots of fields like yield
/// stress): 2D positions (x, y), equal axis aspect, a colour bar with min/max
/// labels, title, optional fixed colour range.
#[derive(Clone, Debug)]
pub struct FieldPlot {
    /// Title above the plot (omitted when empty).
    pub title: String,
    /// Particle positions `(x, y)`; must have the same length as `values`.
    pub points: Vec<(f64, f64)>,
    /// Scalar per particle; particles with a non-finite value or position are
    /// skipped.
    pub values: Vec<f64>,
    /// Label of the colour bar (name and unit of the scalar).
    pub value_label: String,
    /// Fixed colour range `(min, max)`; `None` = data min/max. Values outside
    /// are clamped to the end colours.
    pub range: Option<(f64, f64)>,
    /// Additional positions drawn in grey underneath (e.g. wall particles).
    pub extra_points: Vec<(f64, f64)>,
}

/// Error while rendering or writing a plot.
#[derive(Debug)]
pub struct PlotError(pub String);

impl fmt::Display for PlotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "plot error: {}", self.0)
    }
}

impl std::error::Error for PlotError {}

/// Maps any displayable error into a [`PlotError`] with context.
fn perr<E: fmt::Display>(context: &'static str) -> impl Fn(E) -> PlotError {
    move |e| PlotError(format!("{context}: {e}"))
}

/// Registers the embedded font once; later calls return the cached outcome.
fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES)
                .map_err(|_| "embedded DejaVuSans.ttf could not be parsed".to_string())
        })
        .clone()
        .map_err(PlotError)
}

/// Colour of the viridis-like map at `t` in [0, 1] (clamped; NaN gives the low end).
pub fn viridis(t: f64) -> RGBColor {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let pos = t * (VIRIDIS.len() - 1) as f64;
    let i = (pos.floor() as usize).min(VIRIDIS.len() - 2);
    let f = pos - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let lerp = |p: u8, q: u8| (p as f64 + (q as f64 - p as f64) * f).round() as u8;
    RGBColor(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

/// True when `v` is finite and not absurdly large.
fn ok(v: f64) -> bool {
    v.is_finite() && v.abs() <= MAX_ABS
}

/// True when both coordinates are plottable.
fn ok_pt(p: (f64, f64)) -> bool {
    ok(p.0) && ok(p.1)
}

/// Returns a proper increasing range: sorts, replaces non-finite bounds and
/// widens empty or vanishingly small spans around their centre.
fn sanitize_range(lo: f64, hi: f64) -> (f64, f64) {
    let (lo, hi) = match (ok(lo), ok(hi)) {
        (true, true) => (lo.min(hi), lo.max(hi)),
        (true, false) => (lo, lo),
        (false, true) => (hi, hi),
        (false, false) => (0.0, 1.0),
    };
    let mag = lo.abs().max(hi.abs());
    if hi - lo > mag * 1e-9 && hi - lo > 1e-280 {
        return (lo, hi);
    }
    let c = 0.5 * (lo + hi);
    let half = if c.abs() > 1e-280 {
        c.abs() * 0.05
    } else {
        1.0
    };
    (c - half, c + half)
}

/// Min/max of an iterator of values (only plottable ones), or `None`.
fn extent(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values.filter(|v| ok(*v)).fold(None, |acc, v| match acc {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

/// Data extent plus a 5 % margin on each side, widened when degenerate.
fn auto_range(ext: Option<(f64, f64)>) -> (f64, f64) {
    match ext {
        None => (0.0, 1.0),
        Some((lo, hi)) => {
            let (lo, hi) = sanitize_range(lo, hi);
            let m = 0.05 * (hi - lo);
            (lo - m, hi + m)
        }
    }
}

/// Clips segment `p`–`q` to the box (Liang–Barsky); `None` when outside.
fn clip_segment(
    p: (f64, f64),
    q: (f64, f64),
    xr: (f64, f64),
    yr: (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (q.0 - p.0, q.1 - p.1);
    let mut t0: f64 = 0.0;
    let mut t1: f64 = 1.0;
    for (pk, qk) in [
        (-dx, p.0 - xr.0),
        (dx, xr.1 - p.0),
        (-dy, p.1 - yr.0),
        (dy, yr.1 - p.1),
    ] {
        if pk == 0.0 {
            if qk < 0.0 {
                return None;
            }
        } else {
            let r = qk / pk;
            if pk < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| (p.0 + t * dx, p.1 + t * dy);
    let a = if t0 == 0.0 { p } else { at(t0) };
    let b = if t1 == 1.0 { q } else { at(t1) };
    Some((a, b))
}

/// Splits a polyline into visible pieces: breaks at non-finite points and
/// clips to the plotting box so nothing is drawn outside the axes.
fn visible_pieces(points: &[(f64, f64)], xr: (f64, f64), yr: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut pieces = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for w in points.windows(2) {
        let (p, q) = (w[0], w[1]);
        let clipped = if ok_pt(p) && ok_pt(q) {
            clip_segment(p, q, xr, yr)
        } else {
            None
        };
        match clipped {
            Some((a, b)) => {
                if cur.last() != Some(&a) {
                    if cur.len() > 1 {
                        pieces.push(std::mem::take(&mut cur));
                    }
                    cur.clear();
                    cur.push(a);
                }
                cur.push(b);
            }
            None => {
                if cur.len() > 1 {
                    pieces.push(std::mem::take(&mut cur));
                }
                cur.clear();
            }
        }
    }
    if cur.len() > 1 {
        pieces.push(cur);
    }
    pieces
}

/// True when `p` lies inside the closed box.
fn inside(p: (f64, f64), xr: (f64, f64), yr: (f64, f64)) -> bool {
    ok_pt(p) && p.0 >= xr.0 && p.0 <= xr.1 && p.1 >= yr.0 && p.1 <= yr.1
}

/// Font size in whole pixels (fractional sizes misplace glyphs), at least 12 (smaller text renders poorly).
fn fpx(base: f64, s: f64) -> f64 {
    (base * s).round().max(12.0)
}

/// Formats a number compactly for colour-bar labels.
fn fmt_num(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".to_string()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.3e}")
    } else {
        let digits = (4 - 1 - a.log10().floor() as i32).clamp(0, 6) as usize;
        let s = format!("{v:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    }
}

/// Checks image dimensions against [`MIN_SIDE_PX`]/[`MAX_SIDE_PX`].
fn check_size(w: u32, h: u32) -> Result<(), PlotError> {
    let good = |v: u32| (MIN_SIDE_PX..=MAX_SIDE_PX).contains(&v);
    if good(w) && good(h) {
        Ok(())
    } else {
        Err(PlotError(format!(
            "image size {w}x{h} px outside the supported {MIN_SIDE_PX}..={MAX_SIDE_PX} px per side"
        )))
    }
}

/// Renders with `draw` into a scratch PNG next to `path` (the encoder writes only to a file),
/// then writes its bytes to `path` with the engine's atomic write (temp file, fsync, rename)
/// and removes the scratch file. Panics inside the renderer are turned into errors.
fn render_png<F>(path: &Path, size: (u32, u32), draw: F) -> Result<(), PlotError>
where
    F: FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), PlotError>,
{
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    ensure_font()?;
    check_size(size.0, size.1)?;
    let name = path
        .file_name()
        .ok_or_else(|| PlotError(format!("{} has no file name", path.display())))?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    // The `.png` extension tells the encoder which format to write.
    let scratch = dir.join(format!(
        ".{}.{}-{n}.render.png",
        name.to_string_lossy(),
        std::process::id()
    ));
    let rendered = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let root = BitMapBackend::new(&scratch, size).into_drawing_area();
        root.fill(&WHITE).map_err(perr("fill background"))?;
        draw(&root)?;
        root.present().map_err(perr("encode PNG"))
    }))
    .unwrap_or_else(|_| Err(PlotError("renderer panicked".to_string())));
    let result = rendered
        .and_then(|()| std::fs::read(&scratch).map_err(perr("read the rendered PNG")))
        .and_then(|bytes| {
            rheosph_engine::io::atomic::write_atomic(path, &bytes).map_err(perr("write PNG"))
        })
        .map_err(|e| PlotError(format!("{} ({})", e.0, path.display())));
    let _ = std::fs::remove_file(&scratch);
    result
}

/// Pixel coordinate of the drawing backend.
type Px = (i32, i32);

/// Concrete element type of a legend glyph: anchor + two strokes + a marker.
type Glyph<DB> = ComposedElement<
    Px,
    DB,
    PathElement<Px>,
    ComposedElement<Px, DB, PathElement<Px>, Circle<Px, i32>>,
>;

/// Legend glyph for a series style, relative to the legend anchor.
fn legend_glyph<DB: DrawingBackend>(
    style: Style,
    color: RGBColor,
    s: f64,
    (x, y): Px,
) -> Glyph<DB> {
    let len = (22.0 * s).round() as i32;
    let lw = (2.0 * s).round().max(1.0) as u32;
    let r = (3.5 * s).round().max(2.0) as i32;
    let line = color.stroke_width(lw);
    let none = color.mix(0.0).filled();
    let d = len * 3 / 10;
    let (first, second): (Vec<Px>, Vec<Px>) = match style {
        Style::Line | Style::LineMarkers => (vec![(0, 0), (len, 0)], vec![]),
        Style::Markers => (vec![], vec![]),
        Style::Dashed => (vec![(0, 0), (d, 0)], vec![(len - d, 0), (len, 0)]),
    };
    let marker = match style {
        Style::Markers | Style::LineMarkers => color.filled(),
        Style::Line | Style::Dashed => none,
    };
    EmptyElement::at((x, y))
        + PathElement::new(first, line)
        + PathElement::new(second, line)
        + Circle::new((len / 2, 0), r, marker)
}

impl LinePlot {
    /// Creates an empty plot with automatic axis ranges.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Self {
            title: title.to_string(),
            x_label: x_label.to_string(),
            y_label: y_label.to_string(),
            series: Vec::new(),
            x_range: None,
            y_range: None,
        }
    }

    /// Appends a series (drawn after, i.e. above, the earlier ones).
    pub fn add(&mut self, series: Series) -> &mut Self {
        self.series.push(series);
        self
    }

    /// Axis ranges before legend headroom: fixed ones sanitised (sorted,
    /// widened when empty), automatic ones from the finite data (y only over
    /// points inside the x range) plus 5 %. When `y_range` is `None`,
    /// [`LinePlot::save_png`] may raise the top further so that the legend
    /// does not cover data.
    pub fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let all = || self.series.iter().flat_map(|s| s.points.iter().copied());
        let xr = match self.x_range {
            Some((a, b)) => sanitize_range(a, b),
            None => auto_range(extent(all().filter(|p| ok_pt(*p)).map(|p| p.0))),
        };
        let yr = match self.y_range {
            Some((a, b)) => sanitize_range(a, b),
            None => auto_range(extent(
                all()
                    .filter(|p| ok_pt(*p) && p.0 >= xr.0 && p.0 <= xr.1)
                    .map(|p| p.1),
            )),
        };
        (xr, yr)
    }

    /// Renders the plot as a `width_px` × `height_px` PNG at `path`
    /// (written atomically via a temporary file in the same directory).
    pub fn save_png(&self, path: &Path, width_px: u32, height_px: u32) -> Result<(), PlotError> {
        render_png(path, (width_px, height_px), |root| self.draw(root))
    }

    /// Raises the top of an automatic y range so that the data in the
    /// legend's columns stays below the legend box (upper right). Gives up
    /// (keeps `yr`) when the legend would need more than half the height.
    fn legend_headroom(
        &self,
        s: f64,
        (plot_w, plot_h): (f64, f64),
        xr: (f64, f64),
        yr: (f64, f64),
    ) -> Result<(f64, f64), PlotError> {
        let labels: Vec<&str> = self
            .series
            .iter()
            .map(|x| x.label.as_str())
            .filter(|l| !l.is_empty())
            .collect();
        if labels.is_empty() {
            return Ok(yr);
        }
        // Same layout rules as plotters' series-label box.
        let font = TextStyle::from((FONT, fpx(14.0, s)).into_font());
        let mut text = MultiLineText::<Px, &str>::new((0, 0), &font);
        for l in &labels {
            text.push_line(*l);
        }
        let (tw, th) = text.estimate_dimension().map_err(perr("measure legend"))?;
        let m = 2.0 * (8.0 * s).round();
        let box_w = tw as f64 + (30.0 * s).round() + m + 5.0;
        let box_h = th as f64 + m + 5.0 + (6.0 * s).round();
        let frac_h = box_h / plot_h;
        if frac_h >= 0.5 || box_w >= plot_w {
            return Ok(yr);
        }
        let x_left = xr.1 - (xr.1 - xr.0) * box_w / plot_w;
        let covered = self
            .series
            .iter()
            .flat_map(|x| x.points.iter().copied())
            .filter(|p| inside(*p, (x_left, xr.1), yr))
            .map(|p| p.1);
        let Some((_, top)) = extent(covered) else {
            return Ok(yr);
        };
        // Need (T - top) / (T - B) >= frac_h for the new top T.
        let new_top = (top - frac_h * yr.0) / (1.0 - frac_h);
        Ok((yr.0, yr.1.max(new_top)))
    }

    /// Draws the plot onto a drawing area.
    fn draw(&self, root: &DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), PlotError> {
        let (w, h) = root.dim_in_pixel();
        let s = (w.min(h) as f64 / 600.0).clamp(0.8, 3.0);
        let px = |v: f64| (v * s).round() as u32;
        let (xr, mut yr) = self.ranges();

        let area = if self.title.is_empty() {
            root.margin(px(8.0), 0, 0, 0)
        } else {
            root.titled(&self.title, (FONT, fpx(22.0, s)))
                .map_err(perr("draw title"))?
        };
        let (margin, margin_right) = (px(12.0), px(22.0));
        let (x_area, y_area) = (px(48.0), px(78.0));
        let (aw, ah) = area.dim_in_pixel();
        let plot_w = aw as f64 - (margin + margin_right + y_area) as f64;
        let plot_h = ah as f64 - (2 * margin + x_area) as f64;
        if self.y_range.is_none() && plot_w > 1.0 && plot_h > 1.0 {
            yr = self.legend_headroom(s, (plot_w, plot_h), xr, yr)?;
        }

        let mut chart = ChartBuilder::on(&area)
            .margin(margin)
            .margin_right(margin_right)
            .x_label_area_size(x_area)
            .y_label_area_size(y_area)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .map_err(perr("build chart"))?;
        debug_assert!(
            {
                let (pw, ph) = chart.plotting_area().dim_in_pixel();
                (pw as f64 - plot_w).abs() <= 1.0 && (ph as f64 - plot_h).abs() <= 1.0
            },
            "plot area layout mismatch"
        );
        chart
            .configure_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .x_labels(8)
            .y_labels(8)
            .label_style((FONT, fpx(14.0, s)))
            .axis_desc_style((FONT, fpx(16.0, s)))
            .bold_line_style(RGBColor(215, 215, 215))
            .light_line_style(RGBColor(240, 240, 240))
            .draw()
            .map_err(perr("draw axes"))?;

        let lw = px(2.0).max(1);
        let r = (3.0 * s).round().max(2.0) as i32;
        let mut any_label = false;
        for (i, series) in self.series.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            let line = color.stroke_width(lw);
            let style = series.style;

            if !series.label.is_empty() {
                any_label = true;
                chart
                    .draw_series(Vec::<PathElement<(f64, f64)>>::new())
                    .map_err(perr("draw legend entry"))?
                    .label(series.label.as_str())
                    .legend(move |c| legend_glyph(style, color, s, c));
            }

            let pieces = visible_pieces(&series.points, xr, yr);
            match style {
                Style::Line | Style::LineMarkers => {
                    for piece in &pieces {
                        chart
                            .draw_series(LineSeries::new(piece.iter().copied(), line))
                            .map_err(perr("draw line"))?;
                    }
                }
                Style::Dashed => {
                    let (dash, gap) = (px(10.0).max(2), px(6.0).max(2));
                    for piece in &pieces {
                        chart
                            .draw_series(DashedLineSeries::new(
                                piece.iter().copied(),
                                dash,
                                gap,
                                line,
                            ))
                            .map_err(perr("draw dashed line"))?;
                    }
                }
                Style::Markers => {}
            }
            let visible = series.points.iter().copied().filter(|p| inside(*p, xr, yr));
            let markers = matches!(style, Style::Markers | Style::LineMarkers);
            // A lone point has no segment: show it as a marker in any style.
            if markers || pieces.is_empty() {
                chart
                    .draw_series(visible.map(|p| Circle::new(p, r, color.filled())))
                    .map_err(perr("draw markers"))?;
            }
        }

        if any_label {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .margin(px(8.0))
                .legend_area_size(px(30.0))
                .background_style(WHITE.mix(0.92))
                .border_style(RGBColor(120, 120, 120))
                .label_font((FONT, fpx(14.0, s)))
                .draw()
                .map_err(perr("draw legend"))?;
        }
        Ok(())
    }
}

/// Particle marker of a [`FieldPlot`].
#[derive(Clone, Copy)]
enum Marker {
    /// Filled circle of this pixel radius.
    Circle(i32),
    /// Filled square of this half side in data units.
    Square(f64),
}

/// Pixel layout of a [`FieldPlot`] for a given width.
struct FieldLayout {
    s: f64,
    title_h: u32,
    bar_panel_w: u32,
    margin: u32,
    x_area: u32,
    y_area: u32,
}

impl FieldLayout {
    fn new(width: u32, has_title: bool) -> Self {
        let s = (width as f64 / 800.0).clamp(0.8, 3.0);
        let px = |v: f64| (v * s).round() as u32;
        Self {
            s,
            title_h: if has_title { px(40.0) } else { px(8.0) },
            bar_panel_w: px(130.0),
            margin: px(12.0),
            x_area: px(42.0),
            y_area: px(70.0),
        }
    }

    /// Plot-area width in pixels.
    fn plot_w(&self, width: u32) -> i64 {
        width as i64 - (self.bar_panel_w + 2 * self.margin + self.y_area) as i64
    }

    /// Height of everything except the plot area.
    fn fixed_h(&self) -> u32 {
        self.title_h + 2 * self.margin + self.x_area
    }
}

impl FieldPlot {
    /// Creates an empty field plot with an automatic colour range.
    pub fn new(title: &str, value_label: &str) -> Self {
        Self {
            title: title.to_string(),
            points: Vec::new(),
            values: Vec::new(),
            value_label: value_label.to_string(),
            range: None,
            extra_points: Vec::new(),
        }
    }

    /// Colour range actually used: the fixed one sanitised, or the min/max
    /// of the plottable values, widened when degenerate.
    pub fn color_range(&self) -> (f64, f64) {
        match self.range {
            Some((a, b)) => sanitize_range(a, b),
            None => {
                let vals = self
                    .points
                    .iter()
                    .zip(&self.values)
                    .filter(|(p, _)| ok_pt(**p))
                    .map(|(_, v)| *v);
                match extent(vals) {
                    Some((lo, hi)) => sanitize_range(lo, hi),
                    None => (0.0, 1.0),
                }
            }
        }
    }

    /// Image height in pixels that [`FieldPlot::save_png`] uses for
    /// `width_px`: keeps the data aspect ratio, clamped to 0.3–2 × width.
    pub fn height_for_width(&self, width_px: u32) -> u32 {
        let (xr, yr) = self.data_box();
        let lay = FieldLayout::new(width_px, !self.title.is_empty());
        let plot_w = lay.plot_w(width_px).max(1) as f64;
        let plot_h = plot_w * (yr.1 - yr.0) / (xr.1 - xr.0);
        let lo = (0.3 * width_px as f64).max(MIN_SIDE_PX as f64);
        let hi = (2.0 * width_px as f64).max(lo);
        let h = (plot_h + lay.fixed_h() as f64).clamp(lo, hi);
        (h.round() as u32).min(MAX_SIDE_PX)
    }

    /// Plottable particle/value pairs.
    fn valid(&self) -> impl Iterator<Item = ((f64, f64), f64)> + '_ {
        self.points
            .iter()
            .copied()
            .zip(self.values.iter().copied())
            .filter(|(p, v)| ok_pt(*p) && ok(*v))
    }

    /// Data bounding box (all positions incl. extra points) plus 5 % margin.
    fn data_box(&self) -> ((f64, f64), (f64, f64)) {
        let pts = || {
            self.valid()
                .map(|(p, _)| p)
                .chain(self.extra_points.iter().copied().filter(|p| ok_pt(*p)))
        };
        let (xr, yr) = (
            auto_range(extent(pts().map(|p| p.0))),
            auto_range(extent(pts().map(|p| p.1))),
        );
        // Make degenerate (line-like) data sets at least 5 % as tall as wide.
        let (dx, dy) = (xr.1 - xr.0, yr.1 - yr.0);
        let grow = |r: (f64, f64), span: f64| {
            let c = 0.5 * (r.0 + r.1);
            (c - 0.5 * span, c + 0.5 * span)
        };
        if dy < 0.05 * dx {
            (xr, grow(yr, 0.05 * dx))
        } else if dx < 0.05 * dy {
            (grow(xr, 0.05 * dy), yr)
        } else {
            (xr, yr)
        }
    }

    /// Renders the snapshot as a PNG `width_px` wide at `path`; the height
    /// follows the data aspect ratio (see [`FieldPlot::height_for_width`]).
    /// Fails if `points` and `values` differ in length or the width leaves no
    /// room for the plot (below about 200 px).
    pub fn save_png(&self, path: &Path, width_px: u32) -> Result<(), PlotError> {
        if self.points.len() != self.values.len() {
            return Err(PlotError(format!(
                "FieldPlot has {} points but {} values",
                self.points.len(),
                self.values.len()
            )));
        }
        check_size(width_px, MIN_SIDE_PX)?;
        let lay = FieldLayout::new(width_px, !self.title.is_empty());
        if lay.plot_w(width_px) < 20 {
            return Err(PlotError(format!("width {width_px} px too small")));
        }
        let height = self.height_for_width(width_px);
        render_png(path, (width_px, height), |root| self.draw(root, &lay))
    }

    /// Draws the snapshot onto a drawing area.
    fn draw(
        &self,
        root: &DrawingArea<BitMapBackend<'_>, Shift>,
        lay: &FieldLayout,
    ) -> Result<(), PlotError> {
        let (w, h) = root.dim_in_pixel();
        let s = lay.s;
        let px = |v: f64| (v * s).round() as i32;

        if !self.title.is_empty() {
            let style = TextStyle::from((FONT, fpx(22.0, s)).into_font())
                .pos(Pos::new(HPos::Center, VPos::Center));
            root.draw_text(
                &self.title,
                &style,
                ((w / 2) as i32, (lay.title_h / 2) as i32),
            )
            .map_err(perr("draw title"))?;
        }
        let body = root.margin(lay.title_h, 0, 0, 0);
        let (plot_area, bar_area) = body.split_horizontally(w - lay.bar_panel_w);

        // Equal aspect: widen the data box to the plot area's pixel ratio.
        let (mut xr, mut yr) = self.data_box();
        let plot_w = lay.plot_w(w).max(1) as f64;
        let plot_h = (h as i64 - lay.fixed_h() as i64).max(1) as f64;
        let (dx, dy) = (xr.1 - xr.0, yr.1 - yr.0);
        if plot_h / plot_w > dy / dx {
            let c = 0.5 * (yr.0 + yr.1);
            let half = 0.5 * dx * plot_h / plot_w;
            yr = (c - half, c + half);
        } else {
            let c = 0.5 * (xr.0 + xr.1);
            let half = 0.5 * dy * plot_w / plot_h;
            xr = (c - half, c + half);
        }

        let mut chart = ChartBuilder::on(&plot_area)
            .margin(lay.margin)
            .x_label_area_size(lay.x_area)
            .y_label_area_size(lay.y_area)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .map_err(perr("build chart"))?;
        debug_assert!(
            {
                let (pw, ph) = chart.plotting_area().dim_in_pixel();
                (pw as f64 - plot_w).abs() <= 1.0 && (ph as f64 - plot_h).abs() <= 1.0
            },
            "plot area layout mismatch"
        );
        chart
            .configure_mesh()
            .x_desc("x")
            .y_desc("y")
            .disable_mesh()
            .label_style((FONT, fpx(14.0, s)))
            .axis_desc_style((FONT, fpx(16.0, s)))
            .draw()
            .map_err(perr("draw axes"))?;

        // Marker size from the mean particle spacing (uniform SPH lattice):
        // circles when particles are a few pixels apart, pixel squares that
        // tile without gaps when they are denser.
        let all_pts = || {
            self.valid()
                .map(|(p, _)| p)
                .chain(self.extra_points.iter().copied().filter(|p| ok_pt(*p)))
        };
        let n = all_pts().count().max(1) as f64;
        let px_per_unit = plot_w / (xr.1 - xr.0);
        let spacing_px = match (
            extent(all_pts().map(|p| p.0)),
            extent(all_pts().map(|p| p.1)),
        ) {
            (Some(ex), Some(ey)) => {
                let (sx, sy) = (ex.1 - ex.0, ey.1 - ey.0);
                let spacing = if sx > 0.0 && sy > 0.0 {
                    (sx * sy / n).sqrt()
                } else {
                    sx.max(sy) / n
                };
                spacing * px_per_unit
            }
            _ => 6.0 * s,
        };
        let marker = if spacing_px.is_finite() && spacing_px >= 5.0 {
            Marker::Circle((0.5 * spacing_px).clamp(2.0, 8.0 * s).round() as i32)
        } else {
            // Half side in data units, slightly enlarged to close rounding gaps.
            let side_px = spacing_px.clamp(1.0, 5.0) * 1.1;
            Marker::Square(0.5 * side_px / px_per_unit)
        };

        let grey = RGBColor(170, 170, 170);
        let extra = self.extra_points.iter().copied().filter(|p| ok_pt(*p));
        let (vmin, vmax) = self.color_range();
        let colored = self
            .valid()
            .map(|(p, v)| (p, viridis((v - vmin) / (vmax - vmin))));
        for (what, items) in [
            (
                "draw extra points",
                extra.map(|p| (p, grey)).collect::<Vec<_>>(),
            ),
            ("draw particles", colored.collect()),
        ] {
            match marker {
                Marker::Circle(r) => chart
                    .draw_series(items.iter().map(|&(p, c)| Circle::new(p, r, c.filled())))
                    .map(|_| ()),
                Marker::Square(hd) => chart
                    .draw_series(items.iter().map(|&((x, y), c)| {
                        Rectangle::new([(x - hd, y - hd), (x + hd, y + hd)], c.filled())
                    }))
                    .map(|_| ()),
            }
            .map_err(perr(what))?;
        }

        // Colour bar aligned with the plot area.
        let top = lay.margin as i32;
        let bottom = (h - lay.title_h - lay.margin - lay.x_area) as i32;
        let bar_x0 = px(14.0);
        let bar_x1 = bar_x0 + px(22.0);
        let span = (bottom - top).max(1);
        for row in top..bottom {
            let t = (bottom - row) as f64 / span as f64;
            bar_area
                .draw(&Rectangle::new(
                    [(bar_x0, row), (bar_x1, row + 1)],
                    viridis(t).filled(),
                ))
                .map_err(perr("draw colour bar"))?;
        }
        bar_area
            .draw(&Rectangle::new(
                [(bar_x0, top), (bar_x1, bottom)],
                BLACK.stroke_width(1),
            ))
            .map_err(perr("draw colour bar"))?;
        let font = (FONT, fpx(14.0, s)).into_font();
        let tick_x = bar_x1 + px(8.0);
        let labels = [
            (vmax, top, VPos::Top),
            (0.5 * (vmin + vmax), (top + bottom) / 2, VPos::Center),
            (vmin, bottom, VPos::Bottom),
        ];
        for (v, y, vpos) in labels {
            let style = TextStyle::from(font.clone()).pos(Pos::new(HPos::Left, vpos));
            bar_area
                .draw_text(&fmt_num(v), &style, (tick_x, y))
                .map_err(perr("draw colour bar label"))?;
            bar_area
                .draw(&PathElement::new(
                    vec![(bar_x1, y), (bar_x1 + px(4.0), y)],
                    BLACK.stroke_width(1),
                ))
                .map_err(perr("draw colour bar tick"))?;
        }
        if !self.value_label.is_empty() {
            let style = TextStyle::from((FONT, fpx(16.0, s)).into_font())
                .transform(FontTransform::Rotate270)
                .pos(Pos::new(HPos::Center, VPos::Center));
            bar_area
                .draw_text(
                    &self.value_label,
                    &style,
                    (lay.bar_panel_w as i32 - px(14.0), (top + bottom) / 2),
                )
                .map_err(perr("draw colour bar label"))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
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
}
