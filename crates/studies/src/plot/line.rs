//! [`LinePlot`]: x-y plots of several [`Series`] with a legend and [`Overlay`] guides, and
//! [`save_panels_png`] for several of them stacked in one image.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::*;

/// One named data series of a [`LinePlot`].
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text; an empty label keeps the series out of the legend.
    pub label: String,
    /// Data points `(x, y)`; non-finite points are skipped (and break lines).
    pub points: Vec<(f64, f64)>,
    /// Drawing style.
    pub style: Style,
    /// Colour; `None`: `PALETTE[i % 10]` for the `i`-th series.
    pub color: Option<RGBColor>,
}

impl Series {
    /// Creates a series from a label, points and style (palette colour).
    pub fn new(label: &str, points: Vec<(f64, f64)>, style: Style) -> Self {
        Self {
            label: label.to_string(),
            points,
            style,
            color: None,
        }
    }

    /// The same series in a given colour.
    pub fn with_color(mut self, color: RGBColor) -> Self {
        self.color = Some(color);
        self
    }
}

/// Where a [`LinePlot`] puts its legend.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Legend {
    /// Inside the axes, upper right; an automatic y range is raised to keep data clear of it.
    #[default]
    UpperRight,
    /// Inside the axes, upper left; an automatic y range is raised likewise.
    UpperLeft,
    /// In a column right of the axes (never covers data).
    Right,
}

/// An x–y plot of one or more [`Series`] with a legend and optional guides.
#[derive(Clone, Debug)]
pub struct LinePlot {
    /// Title above the plot (omitted when empty).
    pub title: String,
    /// X axis label.
    pub x_label: String,
    /// Y axis label.
    pub y_label: String,
    /// Series in drawing order (later ones on top).
    pub series: Vec<Series>,
    /// Fixed x range; `None` = data range plus a 5 % margin.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; `None` = range of the data (inside the x range) plus
    /// 5 %, with the top raised if needed to keep data clear of an inside legend.
    pub y_range: Option<(f64, f64)>,
    /// Guides drawn under the series (walls, reference lines); they do not set the ranges.
    pub overlays: Vec<Overlay>,
    /// Legend position.
    pub legend: Legend,
}

/// Pixel coordinate of the drawing backend.
type Px = (i32, i32);

/// What a legend entry shows.
#[derive(Clone, Copy)]
enum Glyph {
    Series(Style),
    Overlay(OverlayKind),
}

/// Legend entries (label, glyph, colour) and the box layout at scale `s`.
struct LegendBox {
    entries: Vec<(String, Glyph, RGBColor)>,
    font: f64,
    pad: i32,
    glyph_w: i32,
    row_h: i32,
    w: i32,
    h: i32,
}

impl LegendBox {
    fn new(plot: &LinePlot, s: f64) -> Result<Option<Self>, PlotError> {
        let mut entries = Vec::new();
        for o in plot.overlays.iter().filter(|o| !o.label.is_empty()) {
            entries.push((o.label.clone(), Glyph::Overlay(o.kind), o.color));
        }
        for (i, x) in plot.series.iter().enumerate() {
            if !x.label.is_empty() {
                let c = x.color.unwrap_or(PALETTE[i % PALETTE.len()]);
                entries.push((x.label.clone(), Glyph::Series(x.style), c));
            }
        }
        if entries.is_empty() {
            return Ok(None);
        }
        let font = fpx(14.0, s);
        let fd = (FONT, font).into_font();
        let mut tw = 0;
        for (l, _, _) in &entries {
            tw = tw.max(fd.box_size(l).map_err(perr("measure legend"))?.0 as i32);
        }
        let pad = (8.0 * s).round() as i32;
        let glyph_w = (32.0 * s).round() as i32;
        let row_h = (font * 1.4).round() as i32;
        let (w, h) = (
            2 * pad + glyph_w + tw,
            2 * pad + row_h * entries.len() as i32,
        );
        Ok(Some(Self {
            entries,
            font,
            pad,
            glyph_w,
            row_h,
            w,
            h,
        }))
    }

    /// Draws the box with its upper left corner at `(x0, y0)` of a pixel area.
    fn draw(
        &self,
        area: &DrawingArea<BitMapBackend<'_>, Shift>,
        (x0, y0): Px,
        s: f64,
    ) -> Result<(), PlotError> {
        let e = perr("draw legend");
        let corners = [(x0, y0), (x0 + self.w, y0 + self.h)];
        area.draw(&Rectangle::new(corners, WHITE.mix(0.92).filled()))
            .map_err(&e)?;
        area.draw(&Rectangle::new(corners, RGBColor(120, 120, 120)))
            .map_err(&e)?;
        let lw = ((2.0 * s).round() as u32).max(1);
        let len = self.glyph_w - (8.0 * s).round() as i32;
        for (k, (label, glyph, color)) in self.entries.iter().enumerate() {
            let y = y0 + self.pad + self.row_h * k as i32 + self.row_h / 2;
            let x = x0 + self.pad;
            let line = color.stroke_width(lw);
            let segs = |dash: f64, gap: f64| -> Vec<(i32, i32)> {
                let (d, g) = ((dash * s).max(2.0) as i32, (gap * s).max(2.0) as i32);
                (0..)
                    .map(|i| i * (d + g))
                    .take_while(|a| *a < len)
                    .map(|a| (a, (a + d).min(len)))
                    .collect()
            };
            let pieces = match glyph {
                Glyph::Series(Style::Line | Style::LineMarkers)
                | Glyph::Overlay(OverlayKind::Line) => vec![(0, len)],
                Glyph::Series(Style::Dashed) | Glyph::Overlay(OverlayKind::Dashed) => {
                    segs(8.0, 4.0)
                }
                Glyph::Series(Style::Dotted) => segs(2.5, 3.5),
                Glyph::Series(Style::Markers) | Glyph::Overlay(OverlayKind::Rect) => vec![],
            };
            for (a, b) in pieces {
                area.draw(&PathElement::new(vec![(x + a, y), (x + b, y)], line))
                    .map_err(&e)?;
            }
            match glyph {
                Glyph::Series(Style::Markers | Style::LineMarkers) => {
                    let r = (3.5 * s).round().max(2.0) as i32;
                    area.draw(&Circle::new((x + len / 2, y), r, color.filled()))
                        .map_err(&e)?;
                }
                Glyph::Overlay(OverlayKind::Rect) => {
                    let hh = (5.0 * s).round() as i32;
                    area.draw(&Rectangle::new(
                        [(x, y - hh), (x + len, y + hh)],
                        color.filled(),
                    ))
                    .map_err(&e)?;
                }
                _ => {}
            }
            let style = TextStyle::from((FONT, self.font).into_font())
                .pos(Pos::new(HPos::Left, VPos::Center));
            area.draw_text(label, &style, (x + self.glyph_w, y))
                .map_err(&e)?;
        }
        Ok(())
    }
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
            overlays: Vec::new(),
            legend: Legend::default(),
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
        render_png(path, (width_px, height_px), |root| {
            let (w, h) = root.dim_in_pixel();
            let s = (w.min(h) as f64 / 600.0).clamp(0.8, 3.0);
            self.draw(root, s, 22.0)
        })
    }

    /// Raises the top of an automatic y range so that the data in the
    /// legend's columns stays below an inside legend box. Gives up
    /// (keeps `yr`) when the legend would need more than half the height.
    fn legend_headroom(
        &self,
        lb: &LegendBox,
        margin_px: f64,
        (plot_w, plot_h): (f64, f64),
        xr: (f64, f64),
        yr: (f64, f64),
    ) -> (f64, f64) {
        let (box_w, box_h) = (lb.w as f64 + margin_px, lb.h as f64 + margin_px);
        let frac_h = box_h / plot_h;
        if frac_h >= 0.5 || box_w >= plot_w {
            return yr;
        }
        let cover = (xr.1 - xr.0) * box_w / plot_w;
        let cols = match self.legend {
            Legend::UpperLeft => (xr.0, xr.0 + cover),
            _ => (xr.1 - cover, xr.1),
        };
        let covered = self
            .series
            .iter()
            .flat_map(|x| x.points.iter().copied())
            .filter(|p| inside(*p, cols, yr))
            .map(|p| p.1);
        let Some((_, top)) = extent(covered) else {
            return yr;
        };
        // Need (T - top) / (T - B) >= frac_h for the new top T.
        let new_top = (top - frac_h * yr.0) / (1.0 - frac_h);
        (yr.0, yr.1.max(new_top))
    }

    /// Draws the plot onto a drawing area at pixel scale `s`, the title at `title_px` (x s).
    fn draw(
        &self,
        root: &DrawingArea<BitMapBackend<'_>, Shift>,
        s: f64,
        title_px: f64,
    ) -> Result<(), PlotError> {
        let px = |v: f64| (v * s).round() as u32;
        let (xr, mut yr) = self.ranges();
        let lb = LegendBox::new(self, s)?;

        let titled = if self.title.is_empty() {
            root.margin(px(8.0), 0, 0, 0)
        } else {
            root.titled(&self.title, (FONT, fpx(title_px, s)))
                .map_err(perr("draw title"))?
        };
        let (margin, margin_right) = (px(12.0), px(22.0));
        let (area, column) = match (&lb, self.legend) {
            (Some(b), Legend::Right) => {
                let (tw, _) = titled.dim_in_pixel();
                let cw = (b.w as u32 + margin).min(tw / 2);
                let (a, c) = titled.split_horizontally(tw - cw);
                (a, Some(c))
            }
            _ => (titled, None),
        };
        let (x_area, y_area) = (px(48.0), px(78.0));
        let (aw, ah) = area.dim_in_pixel();
        let plot_w = aw as f64 - (margin + margin_right + y_area) as f64;
        let plot_h = ah as f64 - (2 * margin + x_area) as f64;
        if let (Some(b), None, true) = (&lb, &column, self.y_range.is_none()) {
            if plot_w > 1.0 && plot_h > 1.0 {
                yr = self.legend_headroom(b, px(8.0) as f64, (plot_w, plot_h), xr, yr);
            }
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
        let (n_x, n_y) = (8, 8);
        let (dx, dy) = (
            tick_decimals(xr.1 - xr.0, n_x),
            tick_decimals(yr.1 - yr.0, n_y),
        );
        let fx = |v: &f64| fmt_tick(*v, dx);
        let fy = |v: &f64| fmt_tick(*v, dy);
        chart
            .configure_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .x_labels(n_x)
            .y_labels(n_y)
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .label_style((FONT, fpx(14.0, s)))
            .axis_desc_style((FONT, fpx(16.0, s)))
            .bold_line_style(RGBColor(215, 215, 215))
            .light_line_style(RGBColor(240, 240, 240))
            .draw()
            .map_err(perr("draw axes"))?;

        draw_overlays(&mut chart, &self.overlays, (xr, yr), s)?;

        let lw = px(2.0).max(1);
        let r = (3.0 * s).round().max(2.0) as i32;
        for (i, series) in self.series.iter().enumerate() {
            let color = series.color.unwrap_or(PALETTE[i % PALETTE.len()]);
            let style = series.style;
            // Dots need more weight than a line to read as one.
            let line = color.stroke_width(if style == Style::Dotted {
                (lw as f64 * 1.6).round() as u32
            } else {
                lw
            });
            let pieces = visible_pieces(&series.points, xr, yr);
            let dashes = match style {
                Style::Dashed => Some((px(10.0).max(2), px(6.0).max(2))),
                Style::Dotted => Some((px(2.5).max(2), px(4.0).max(2))),
                _ => None,
            };
            for piece in &pieces {
                match (style, dashes) {
                    (Style::Line | Style::LineMarkers, _) => chart
                        .draw_series(LineSeries::new(piece.iter().copied(), line))
                        .map(|_| ()),
                    (_, Some((dash, gap))) => chart
                        .draw_series(DashedLineSeries::new(
                            piece.iter().copied(),
                            dash,
                            gap,
                            line,
                        ))
                        .map(|_| ()),
                    _ => Ok(()),
                }
                .map_err(perr("draw line"))?;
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

        if let Some(b) = &lb {
            let m = px(8.0) as i32;
            match &column {
                Some(c) => b.draw(c, (0, margin as i32), s)?,
                None => {
                    let pa = chart.plotting_area().strip_coord_spec();
                    let (pw, _) = pa.dim_in_pixel();
                    let x0 = match self.legend {
                        Legend::UpperLeft => m,
                        _ => pw as i32 - m - b.w,
                    };
                    b.draw(&pa, (x0, m), s)?;
                }
            }
        }
        Ok(())
    }
}

/// Renders several plots stacked top to bottom under one `title` into a PNG `width_px` wide,
/// each `panel_height_px` high (their own titles smaller). The panels share nothing but the
/// image: give them the same `x_range` to compare them.
pub fn save_panels_png(
    path: &Path,
    title: &str,
    panels: &[LinePlot],
    width_px: u32,
    panel_height_px: u32,
) -> Result<(), PlotError> {
    let s = (width_px as f64 / 1000.0).clamp(0.8, 3.0);
    let title_h = if title.is_empty() {
        0
    } else {
        (44.0 * s).round() as u32
    };
    let n = panels.len().max(1) as u32;
    let height = title_h.saturating_add(n.saturating_mul(panel_height_px));
    render_png(path, (width_px, height), |root| {
        let body = if title.is_empty() {
            root.clone()
        } else {
            let style = TextStyle::from((FONT, fpx(22.0, s)).into_font())
                .pos(Pos::new(HPos::Center, VPos::Center));
            root.draw_text(title, &style, ((width_px / 2) as i32, (title_h / 2) as i32))
                .map_err(perr("draw title"))?;
            root.margin(title_h, 0, 0, 0)
        };
        for (p, a) in panels
            .iter()
            .zip(body.split_evenly((panels.len().max(1), 1)))
        {
            p.draw(&a, s, 17.0)?;
        }
        Ok(())
    })
}
