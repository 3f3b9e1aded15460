//! [`LinePlot`]: x-y plots of several [`Series`] with a legend.

use std::path::Path;

use plotters::coord::Shift;
use plotters::element::ComposedElement;
use plotters::prelude::*;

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
