//! Drawing x–y panels: lines, markers with error bars, histogram steps, on
//! linear or logarithmic axes, in an (a)–(d) grid. Every plot kind except
//! the heatmap draws with this.

use plotters::coord::Shift;
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::draw::limits::{self, on_axis};
use crate::figure::{Figure, Raster};
use crate::font::FAMILY;
use crate::style;

mod marks;

pub use marks::bin_edges;
use marks::{draw_line, draw_points, draw_steps};

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// A polyline in x order.
    Line,
    /// Markers, with error bars where `err` is given.
    Points,
    /// Markers joined by a thin line.
    PointsLine,
    /// A histogram: bars between the midpoints of neighbouring x.
    Steps,
    /// A fitted or predicted curve: a thin black (or coloured) line.
    Fit,
}

/// One series of a panel: its points, how they are drawn, its legend label.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label; `None` leaves the series out of the legend.
    pub label: Option<String>,
    /// x of each point (in the axis' units).
    pub x: Vec<f64>,
    /// y of each point, paired with `x` by position.
    pub y: Vec<f64>,
    /// Symmetric error (± err) on y.
    pub err: Option<Vec<f64>>,
    /// How the points are drawn.
    pub mark: Mark,
    /// Palette index; `None` picks the series' position.
    pub color: Option<usize>,
}

impl Series {
    /// A series without error bars, coloured by its position in the panel.
    pub fn new(label: Option<String>, x: Vec<f64>, y: Vec<f64>, mark: Mark) -> Self {
        Series {
            label,
            x,
            y,
            err: None,
            mark,
            color: None,
        }
    }
}

/// One panel of an x–y figure: its axes and the series on them.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    /// Shown as "(a) title".
    pub title: String,
    /// The x axis' label.
    pub x_label: String,
    /// The y axis' label.
    pub y_label: String,
    /// A logarithmic x axis (points with x ≤ 0 are left out).
    pub x_log: bool,
    /// A logarithmic y axis (points with y ≤ 0 are left out).
    pub y_log: bool,
    /// The x range shown; `None` takes the data's (padded, or whole decades on a log axis).
    pub x_range: Option<(f64, f64)>,
    /// The y range shown; `None` takes the data's, error bars included.
    pub y_range: Option<(f64, f64)>,
    /// The series, drawn in order (later ones on top).
    pub series: Vec<Series>,
}

/// An x–y figure: panels in a grid, with an optional title; a [`Figure`].
#[derive(Debug, Clone)]
pub struct XyFigure {
    /// The figure title above all panels, if any.
    pub title: Option<String>,
    /// The panels, in reading order.
    pub panels: Vec<Panel>,
    /// Panel letters in order (`abcd…` by default).
    pub letters: Vec<String>,
    /// Panels per row of the grid.
    pub cols: usize,
    /// Size of one panel in pixels (width, height).
    pub panel_size: (u32, u32),
}

impl XyFigure {
    /// A figure of `panels`, `cols` to a row (at least one), lettered a, b, …, each 640 × 460
    /// pixels.
    pub fn new(title: Option<String>, panels: Vec<Panel>, cols: usize) -> Self {
        let letters = style::letters(None, panels.len());
        XyFigure {
            title,
            panels,
            letters,
            cols: cols.max(1),
            panel_size: (640, 460),
        }
    }

    fn rows(&self) -> usize {
        self.panels.len().div_ceil(self.cols).max(1)
    }
}

impl Figure for XyFigure {
    fn size(&self) -> (u32, u32) {
        let cols = self.cols.min(self.panels.len().max(1)) as u32;
        let title = if self.title.is_some() {
            style::TITLE_H
        } else {
            0
        };
        let rows = u32::try_from(self.rows()).unwrap_or(u32::MAX);
        (
            cols.saturating_mul(self.panel_size.0),
            rows.saturating_mul(self.panel_size.1).saturating_add(title),
        )
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        _raster: &mut Raster,
    ) -> Result<(), String> {
        let area = match &self.title {
            Some(t) => root
                .titled(&style::printable(t), (FAMILY, style::TITLE_FONT))
                .map_err(|e| e.to_string())?,
            None => root.clone(),
        };
        let cols = self.cols.min(self.panels.len().max(1));
        let cells = area.split_evenly((self.rows(), cols));
        for (i, (panel, cell)) in self.panels.iter().zip(cells.iter()).enumerate() {
            let letter = if self.panels.len() > 1 {
                self.letters.get(i).map(String::as_str)
            } else {
                None
            };
            draw_panel(cell, panel, letter)?;
        }
        Ok(())
    }
}

/// Data range of the panel on one axis (with error bars for y).
fn extent(panel: &Panel, y_axis: bool, log: bool) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for s in &panel.series {
        let vals = if y_axis { &s.y } else { &s.x };
        for (i, &v) in vals.iter().enumerate() {
            let e = if y_axis {
                s.err
                    .as_ref()
                    .and_then(|e| e.get(i))
                    .copied()
                    .unwrap_or(0.0)
            } else {
                0.0
            };
            for w in [v - e, v + e] {
                if on_axis(w, log) {
                    lo = lo.min(w);
                    hi = hi.max(w);
                }
            }
            if log && on_axis(v, log) {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        if s.mark == Mark::Steps && y_axis && !log {
            lo = lo.min(0.0);
        }
    }
    (lo <= hi).then_some((lo, hi))
}

/// Range shown on an axis: log axes span whole decades; linear axes get 4 %
/// padding (none on x for lines: time axes start at the data); a linear
/// range too narrow to draw ([`limits::too_narrow`]) is widened.
fn axis_range(panel: &Panel, y_axis: bool) -> (f64, f64) {
    let log = if y_axis { panel.y_log } else { panel.x_log };
    let given = if y_axis { panel.y_range } else { panel.x_range };
    if let Some(r) = given {
        return r;
    }
    let (lo, hi) = extent(panel, y_axis, log).unwrap_or(if log { (1.0, 10.0) } else { (0.0, 1.0) });
    if log {
        let (a, b) = (lo.log10().floor(), hi.log10().ceil());
        let b = if b <= a { a + 1.0 } else { b };
        // A hair wider, so that rounding keeps both end decades as ticks.
        return (10f64.powf(a) * 0.9999, 10f64.powf(b) * 1.0001);
    }
    if limits::too_narrow(lo, hi) {
        let d = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        return (lo - d, hi + d);
    }
    let lines_only = panel
        .series
        .iter()
        .all(|s| matches!(s.mark, Mark::Line | Mark::Fit));
    let pad = 0.04 * (hi - lo);
    if !y_axis && lines_only {
        (lo, hi)
    } else {
        (lo - pad, hi + pad)
    }
}

/// Draws one panel in `area`.
pub fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    letter: Option<&str>,
) -> Result<(), String> {
    let (x0, x1) = axis_range(panel, false);
    let (y0, y1) = axis_range(panel, true);
    // The last check before plotters: a range it cannot draw would hang it.
    let place = letter.map(|l| format!("panel ({l}), ")).unwrap_or_default();
    limits::drawable(x0, x1, panel.x_log)
        .map_err(|e| format!("{place}x axis: {e} (give --x-range)"))?;
    limits::drawable(y0, y1, panel.y_log)
        .map_err(|e| format!("{place}y axis: {e} (give --y-range)"))?;
    let caption = style::caption(letter, &panel.title);
    match (panel.x_log, panel.y_log) {
        (false, false) => draw_in(
            area,
            panel,
            &caption,
            RangedCoordf64::from(x0..x1),
            RangedCoordf64::from(y0..y1),
        ),
        (true, false) => draw_in(
            area,
            panel,
            &caption,
            LogCoord::from((x0..x1).log_scale().base(10.0)),
            RangedCoordf64::from(y0..y1),
        ),
        (false, true) => draw_in(
            area,
            panel,
            &caption,
            RangedCoordf64::from(x0..x1),
            LogCoord::from((y0..y1).log_scale().base(10.0)),
        ),
        (true, true) => draw_in(
            area,
            panel,
            &caption,
            LogCoord::from((x0..x1).log_scale().base(10.0)),
            LogCoord::from((y0..y1).log_scale().base(10.0)),
        ),
    }
}
/// One panel on its axes: the frame, every series, the legend.
fn draw_in<DB, X, Y>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    caption: &str,
    xr: X,
    yr: Y,
) -> Result<(), String>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let (x0, x1) = (xr.range().start, xr.range().end);
    let (y0, y1) = (yr.range().start, yr.range().end);
    let mut chart = frame(area, panel, caption, xr, yr)?;
    let axes = (panel.x_log, panel.y_log);
    let mut labelled = false;
    for (i, s) in panel.series.iter().enumerate() {
        let color = style::color(s.color.unwrap_or(i));
        let n = s.x.len().min(s.y.len());
        let pts: Vec<(f64, f64)> = (0..n)
            .map(|k| (s.x[k], s.y[k]))
            .filter(|&(x, y)| on_axis(x, axes.0) && on_axis(y, axes.1))
            .collect();
        let label = s.label.as_deref().map(style::printable);
        labelled |= label.is_some();
        let label = label.as_deref();
        match s.mark {
            Mark::Line | Mark::Fit => draw_line(&mut chart, s, &pts, axes, color, label)?,
            Mark::Points | Mark::PointsLine => {
                draw_points(&mut chart, s, &pts, i, axes, color, label)?
            }
            Mark::Steps => draw_steps(&mut chart, s, axes.1, color, label)?,
        }
    }
    if labelled {
        let corner = legend_corner(panel, (x0, x1), (y0, y1));
        chart
            .configure_series_labels()
            .position(corner)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(150, 150, 150))
            .label_font((FAMILY, style::LEGEND_FONT))
            .draw()
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// The panel's chart: caption, axes, ticks, labels and grid.
fn frame<'a, DB, X, Y>(
    area: &'a DrawingArea<DB, Shift>,
    panel: &Panel,
    caption: &str,
    xr: X,
    yr: Y,
) -> Result<ChartContext<'a, DB, Cartesian2d<X, Y>>, String>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let (xl, yl) = (panel.x_log, panel.y_log);
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(12)
        .margin_right(22)
        .x_label_area_size(48)
        .y_label_area_size(74);
    if !caption.is_empty() {
        builder.caption(caption, (FAMILY, style::CAPTION_FONT));
    }
    let mut chart = builder
        .build_cartesian_2d(xr, yr)
        .map_err(|e| e.to_string())?;
    let xfmt = move |v: &f64| style::tick(*v, xl);
    let yfmt = move |v: &f64| style::tick(*v, yl);
    chart
        .configure_mesh()
        .x_desc(style::printable(&panel.x_label))
        .y_desc(style::printable(&panel.y_label))
        .x_labels(if xl { 12 } else { 8 })
        .y_labels(if yl { 12 } else { 8 })
        .x_label_formatter(&xfmt)
        .y_label_formatter(&yfmt)
        .label_style((FAMILY, style::TICK_FONT))
        .axis_desc_style((FAMILY, style::AXIS_FONT))
        .max_light_lines(if xl || yl { 9 } else { 4 })
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(|e| e.to_string())?;
    Ok(chart)
}
/// The corner of the plot with the fewest data points (upper right first).
fn legend_corner(panel: &Panel, (x0, x1): (f64, f64), (y0, y1): (f64, f64)) -> SeriesLabelPosition {
    let norm = |v: f64, lo: f64, hi: f64, log: bool| -> f64 {
        if log {
            (v.log10() - lo.log10()) / (hi.log10() - lo.log10())
        } else {
            (v - lo) / (hi - lo)
        }
    };
    let mut counts = [0usize; 4];
    for s in &panel.series {
        for (&x, &y) in s.x.iter().zip(&s.y) {
            if (panel.x_log && x <= 0.0) || (panel.y_log && y <= 0.0) {
                continue;
            }
            let (u, v) = (norm(x, x0, x1, panel.x_log), norm(y, y0, y1, panel.y_log));
            let right = u > 0.5;
            let left = u < 0.5;
            let top = v > 0.62;
            let bottom = v < 0.38;
            counts[0] += usize::from(right && top);
            counts[1] += usize::from(left && top);
            counts[2] += usize::from(right && bottom);
            counts[3] += usize::from(left && bottom);
        }
    }
    let best = (0..4).min_by_key(|&i| (counts[i], i)).unwrap_or(0);
    [
        SeriesLabelPosition::UpperRight,
        SeriesLabelPosition::UpperLeft,
        SeriesLabelPosition::LowerRight,
        SeriesLabelPosition::LowerLeft,
    ][best]
        .clone()
}
