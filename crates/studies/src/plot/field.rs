//! [`FieldPlot`]: particles coloured by a scalar, with a colour bar.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontTransform;

use super::*;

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
    /// X axis label (default `"x (m)"`).
    pub x_label: String,
    /// Y axis label (default `"y (m)"`).
    pub y_label: String,
    /// Guides drawn under the particles (walls, a gate); clipped to the data box.
    pub overlays: Vec<Overlay>,
    /// Smallest span of an automatic colour range relative to its larger end's magnitude
    /// ([`widen_range`]); 0: the data min/max as they are.
    pub min_rel_span: f64,
    /// Fixed view `((x0, x1), (y0, y1))` (widened to equal aspect); `None`: the data's box.
    pub view: Option<((f64, f64), (f64, f64))>,
    /// Particle spacing in data units, which sets the marker size; `None`: estimated from the
    /// points' bounding box (too large for sparse, L-shaped sets).
    pub spacing: Option<f64>,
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
            x_label: "x (m)".to_string(),
            y_label: "y (m)".to_string(),
            overlays: Vec::new(),
            min_rel_span: 0.0,
            view: None,
            spacing: None,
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
                    Some(r) => widen_range(r, self.min_rel_span),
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

    /// The view: [`FieldPlot::view`] if given, else the data bounding box (all positions incl.
    /// extra points) plus 5 % margin.
    fn data_box(&self) -> ((f64, f64), (f64, f64)) {
        if let Some((x, y)) = self.view {
            return (sanitize_range(x.0, x.1), sanitize_range(y.0, y.1));
        }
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
        let (n_x, n_y) = (8, 6);
        let (tx, ty) = (
            tick_decimals(xr.1 - xr.0, n_x),
            tick_decimals(yr.1 - yr.0, n_y),
        );
        let fx = |v: &f64| fmt_tick(*v, tx);
        let fy = |v: &f64| fmt_tick(*v, ty);
        chart
            .configure_mesh()
            .x_labels(n_x)
            .y_labels(n_y)
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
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
            self.spacing.filter(|d| ok(*d) && *d > 0.0),
            extent(all_pts().map(|p| p.0)),
            extent(all_pts().map(|p| p.1)),
        ) {
            (Some(d), _, _) => d * px_per_unit,
            (None, Some(ex), Some(ey)) => {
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

        draw_overlays(&mut chart, &self.overlays, (xr, yr), s)?;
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
