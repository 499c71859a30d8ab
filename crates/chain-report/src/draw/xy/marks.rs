//! How each [`Mark`] is drawn on a panel's chart: lines and fitted curves
//! (over a band where the series carries one), markers with error bars,
//! histogram steps; each labels itself in the legend.

use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::prelude::*;

use super::{Mark, Series};
use crate::draw::limits::on_axis;

/// Labels a drawn series in the legend (with the legend mark `$legend`)
/// when it has a label.
macro_rules! with_label {
    ($anno:expr, $label:expr, $legend:expr) => {{
        let anno = $anno;
        if let Some(l) = $label {
            anno.label(l).legend($legend);
        }
    }};
}
/// A line or a fitted curve (`pts`, the points on the axes), over its
/// band when `s.err` holds one.
pub(super) fn draw_line<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    s: &Series,
    pts: &[(f64, f64)],
    axes: (bool, bool),
    color: RGBColor,
    label: Option<&str>,
) -> Result<(), String>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    if let Some(band) = &s.err {
        draw_band(chart, s, band, axes, color)?;
    }
    let (width, legend_width) = if s.mark == Mark::Fit { (2, 2) } else { (1, 3) };
    let legend_style = ShapeStyle::from(&color).stroke_width(legend_width);
    with_label!(
        chart
            .draw_series(std::iter::once(PathElement::new(
                pts.to_vec(),
                color.stroke_width(width),
            )))
            .map_err(|e| e.to_string())?,
        label,
        move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], legend_style)
    );
    Ok(())
}

/// Markers (circles, squares, triangles by the series' position `i`),
/// with error bars where `s.err` gives them, joined by a thin line for
/// [`Mark::PointsLine`].
pub(super) fn draw_points<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    s: &Series,
    pts: &[(f64, f64)],
    i: usize,
    axes: (bool, bool),
    color: RGBColor,
    label: Option<&str>,
) -> Result<(), String>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    if let Some(errs) = &s.err {
        draw_error_bars(chart, s, errs, axes, color)?;
    }
    if s.mark == Mark::PointsLine {
        chart
            .draw_series(std::iter::once(PathElement::new(
                pts.to_vec(),
                color.mix(0.6).stroke_width(1),
            )))
            .map_err(err)?;
    }
    match i % 3 {
        0 => with_label!(
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))
                .map_err(err)?,
            label,
            move |(x, y)| Circle::new((x + 10, y), 4, color.filled())
        ),
        1 => with_label!(
            chart
                .draw_series(pts.iter().map(|&p| {
                    EmptyElement::at(p) + Rectangle::new([(-4, -4), (4, 4)], color.filled())
                }))
                .map_err(err)?,
            label,
            move |(x, y)| Rectangle::new([(x + 6, y - 4), (x + 14, y + 4)], color.filled())
        ),
        _ => with_label!(
            chart
                .draw_series(
                    pts.iter()
                        .map(|&p| TriangleMarker::new(p, 5, color.filled()))
                )
                .map_err(err)?,
            label,
            move |(x, y)| TriangleMarker::new((x + 10, y), 5, color.filled())
        ),
    }
    Ok(())
}

/// Error bars of ± `errs` with end caps at the points on the axes (none
/// where the error is not positive; on a log y axis a bar reaching zero
/// stops at a thousandth of the value).
fn draw_error_bars<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    s: &Series,
    errs: &[f64],
    (xl, yl): (bool, bool),
    color: RGBColor,
) -> Result<(), String>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let n = s.x.len().min(s.y.len());
    let mut bars = Vec::new();
    for k in 0..n {
        let (x, y, e) = (s.x[k], s.y[k], errs.get(k).copied().unwrap_or(0.0));
        if !(on_axis(x, xl) && on_axis(y, yl)) || e.is_nan() || e <= 0.0 {
            continue;
        }
        let lo = if yl && y - e <= 0.0 { y * 1e-3 } else { y - e };
        bars.push(((x, lo), (x, y + e)));
    }
    chart
        .draw_series(
            bars.iter()
                .map(|&(a, b)| PathElement::new(vec![a, b], color.stroke_width(1))),
        )
        .map_err(|e| e.to_string())?;
    chart
        .draw_series(bars.iter().flat_map(|&(a, b)| [a, b]).map(|end| {
            EmptyElement::at(end) + PathElement::new(vec![(-4, 0), (4, 0)], color.stroke_width(1))
        }))
        .map_err(|e| e.to_string())?;
    Ok(())
}

/// A histogram: light bars between the midpoints of neighbouring x, from
/// zero (the bottom of a log axis), and their outline.
pub(super) fn draw_steps<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    s: &Series,
    yl: bool,
    color: RGBColor,
    label: Option<&str>,
) -> Result<(), String>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let n = s.x.len().min(s.y.len());
    let edges = bin_edges(&s.x[..n]);
    let base = if yl { chart.y_range().start } else { 0.0 };
    chart
        .draw_series((0..n).filter(|&k| on_axis(s.y[k], yl)).map(|k| {
            Rectangle::new(
                [(edges[k], base), (edges[k + 1], s.y[k])],
                color.mix(0.35).filled(),
            )
        }))
        .map_err(|e| e.to_string())?;
    let mut path = Vec::with_capacity(2 * n + 2);
    for k in 0..n {
        let y = if on_axis(s.y[k], yl) { s.y[k] } else { base };
        path.push((edges[k], y));
        path.push((edges[k + 1], y));
    }
    with_label!(
        chart
            .draw_series(std::iter::once(PathElement::new(
                path,
                color.stroke_width(1)
            )))
            .map_err(|e| e.to_string())?,
        label,
        move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], color.mix(0.5).filled())
    );
    Ok(())
}

/// A band of ± `band` around a line (an ensemble's spread), one light
/// filled polygon; on a log y axis its lower edge stops at the axis.
fn draw_band<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    s: &Series,
    band: &[f64],
    (xl, yl): (bool, bool),
    color: RGBColor,
) -> Result<(), String>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let floor = chart.y_range().start;
    let n = s.x.len().min(s.y.len()).min(band.len());
    let edges: Vec<(f64, f64, f64)> = (0..n)
        .filter(|&k| on_axis(s.x[k], xl) && on_axis(s.y[k], yl) && band[k].is_finite())
        .map(|k| {
            let (y, e) = (s.y[k], band[k].abs());
            let lo = if yl && y - e <= 0.0 { floor } else { y - e };
            (s.x[k], lo, y + e)
        })
        .collect();
    if edges.len() < 2 {
        return Ok(());
    }
    // One polygon: the upper edge forwards, the lower one back.
    let outline: Vec<(f64, f64)> = edges
        .iter()
        .map(|&(x, _, hi)| (x, hi))
        .chain(edges.iter().rev().map(|&(x, lo, _)| (x, lo)))
        .collect();
    chart
        .draw_series(std::iter::once(Polygon::new(
            outline,
            color.mix(0.18).filled(),
        )))
        .map_err(|e| e.to_string())?;
    Ok(())
}
/// Bar edges around centres: halfway between neighbours, the outer ones
/// mirrored.
pub fn bin_edges(x: &[f64]) -> Vec<f64> {
    let n = x.len();
    if n == 0 {
        return vec![0.0];
    }
    if n == 1 {
        return vec![x[0] - 0.5, x[0] + 0.5];
    }
    let mut e = Vec::with_capacity(n + 1);
    e.push(x[0] - (x[1] - x[0]) / 2.0);
    for k in 0..n - 1 {
        e.push((x[k] + x[k + 1]) / 2.0);
    }
    e.push(x[n - 1] + (x[n - 1] - x[n - 2]) / 2.0);
    e
}
