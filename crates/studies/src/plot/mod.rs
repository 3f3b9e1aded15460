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

mod field;
mod line;
#[cfg(test)]
mod tests;

pub use field::FieldPlot;
pub use line::{save_panels_png, Legend, LinePlot, Series};

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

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
    /// Dotted line (short dashes) through the points.
    Dotted,
}

/// What an [`Overlay`] draws.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OverlayKind {
    /// A solid polyline through the points.
    Line,
    /// A dashed polyline through the points.
    Dashed,
    /// A filled axis-aligned rectangle with the first two points as opposite corners.
    Rect,
}

/// A guide drawn under the data of a [`LinePlot`] or [`FieldPlot`]: a wall outline, a
/// reference line, a moving part. Clipped to the axes; a note is text at a data position.
#[derive(Clone, Debug)]
pub struct Overlay {
    /// The polyline, or the two corners of a rectangle.
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub color: RGBColor,
    /// How it is drawn.
    pub kind: OverlayKind,
    /// Legend text of a [`LinePlot`]; empty: not in the legend.
    pub label: String,
    /// Text at a data position: its lower left corner there, or its lower right corner with
    /// `note_left`.
    pub note: Option<((f64, f64), String)>,
    /// Put the note's text left of its position.
    pub note_left: bool,
}

impl Overlay {
    /// A polyline (`dashed` or solid) without a label.
    pub fn line(points: Vec<(f64, f64)>, color: RGBColor, dashed: bool) -> Self {
        Self {
            points,
            color,
            kind: if dashed {
                OverlayKind::Dashed
            } else {
                OverlayKind::Line
            },
            label: String::new(),
            note: None,
            note_left: false,
        }
    }

    /// A filled rectangle between two corners, without a label.
    pub fn rect(a: (f64, f64), b: (f64, f64), color: RGBColor) -> Self {
        Self {
            points: vec![a, b],
            color,
            kind: OverlayKind::Rect,
            label: String::new(),
            note: None,
            note_left: false,
        }
    }

    /// The same with a legend label.
    pub fn with_label(mut self, label: &str) -> Self {
        self.label = label.to_string();
        self
    }

    /// The same with a note whose text starts at a data position.
    pub fn with_note(mut self, at: (f64, f64), text: &str) -> Self {
        self.note = Some((at, text.to_string()));
        self
    }

    /// The same with a note whose text ends at a data position.
    pub fn with_note_left(mut self, at: (f64, f64), text: &str) -> Self {
        self.note = Some((at, text.to_string()));
        self.note_left = true;
        self
    }
}

/// The chart type both plots draw on.
type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws overlays onto a chart with the given visible ranges, at pixel scale `s`.
fn draw_overlays(
    chart: &mut Chart<'_, '_>,
    overlays: &[Overlay],
    (xr, yr): ((f64, f64), (f64, f64)),
    s: f64,
) -> Result<(), PlotError> {
    let lw = ((2.0 * s).round() as u32).max(1);
    for o in overlays {
        match o.kind {
            OverlayKind::Rect => {
                if let [a, b] = o.points[..] {
                    if ok_pt(a) && ok_pt(b) {
                        let x0 = a.0.min(b.0).max(xr.0);
                        let x1 = a.0.max(b.0).min(xr.1);
                        let y0 = a.1.min(b.1).max(yr.0);
                        let y1 = a.1.max(b.1).min(yr.1);
                        if x0 < x1 && y0 < y1 {
                            chart
                                .draw_series(std::iter::once(Rectangle::new(
                                    [(x0, y0), (x1, y1)],
                                    o.color.filled(),
                                )))
                                .map_err(perr("draw overlay"))?;
                        }
                    }
                }
            }
            OverlayKind::Line | OverlayKind::Dashed => {
                let style = o.color.stroke_width(lw);
                for piece in visible_pieces(&o.points, xr, yr) {
                    if o.kind == OverlayKind::Dashed {
                        let (dash, gap) = (((8.0 * s) as u32).max(2), ((5.0 * s) as u32).max(2));
                        chart
                            .draw_series(DashedLineSeries::new(piece, dash, gap, style))
                            .map_err(perr("draw overlay"))?;
                    } else {
                        chart
                            .draw_series(LineSeries::new(piece, style))
                            .map_err(perr("draw overlay"))?;
                    }
                }
            }
        }
        if let Some((at, text)) = &o.note {
            if inside(*at, xr, yr) {
                let style = TextStyle::from((FONT, fpx(14.0, s)).into_font())
                    .color(&o.color)
                    .pos(Pos::new(
                        if o.note_left { HPos::Right } else { HPos::Left },
                        VPos::Bottom,
                    ));
                chart
                    .draw_series(std::iter::once(Text::new(text.clone(), *at, style)))
                    .map_err(perr("draw overlay note"))?;
            }
        }
    }
    Ok(())
}

/// Widens `(lo, hi)` about its centre to a span of at least `min_rel_span` times the larger
/// magnitude of its ends, so that a colour scale over nearly equal values does not turn their
/// last digits into structure (e.g. 558.0-558.6 with `min_rel_span` 0.05 becomes 544.3-572.3).
pub fn widen_range((lo, hi): (f64, f64), min_rel_span: f64) -> (f64, f64) {
    let (lo, hi) = sanitize_range(lo, hi);
    let want = min_rel_span.max(0.0) * lo.abs().max(hi.abs());
    if hi - lo >= want || !want.is_finite() {
        return (lo, hi);
    }
    let c = 0.5 * (lo + hi);
    (c - 0.5 * want, c + 0.5 * want)
}

/// Decimals that tick labels need on an axis of this span with about `n` ticks: one more
/// than the tick step's leading digit needs (steps of 2.5 and 0.25 exist), trailing zeros
/// are trimmed by [`fmt_tick`].
fn tick_decimals(span: f64, n: usize) -> usize {
    let step = span.abs() / n.max(1) as f64;
    if !(step > 0.0 && step.is_finite()) {
        return 2;
    }
    (1 - step.log10().floor() as i32).clamp(0, 12) as usize
}

/// A tick label with `decimals` decimals, trailing zeros trimmed ("2500", "0.25", "1.5", not
/// "2500.0"); magnitudes of 1e6 and more in exponent form.
fn fmt_tick(v: f64, decimals: usize) -> String {
    if v.abs() >= 1e6 {
        return fmt_num(v);
    }
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".to_string()
    } else {
        s
    }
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
