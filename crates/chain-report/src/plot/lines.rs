//! The line kinds (`series`, `kappa`, `spectrum`, `hist`): one curve per
//! table, from two of its columns, with `fit:` and `slope:` overlays. What
//! sets one kind apart from another is a [`LineKind`]: its default
//! columns (the table contract's), its axes and how a curve is drawn.

use std::path::Path;

use chain_io::NullPolicy;
use chain_io::pick::Source;

use crate::draw::xy::{Mark, Series, XyFigure};
use crate::error::{Error, Result, show_path};
use crate::figure::{InputRecord, Provenance};
use crate::items::{Entry, PanelItems, parse_items};
use crate::plot::labels::column_label;
use crate::plot::overlay::{self, Overlay};
use crate::plot::{Axes, FigureOptions, Plot, Scale, check_column};
use crate::source::{LabelFrom, label, open_table};
use crate::style::TimeUnit;

/// What one line kind draws by default.
pub trait LineKind {
    /// The subcommand.
    const NAME: &'static str;
    /// Default x and y columns.
    const COLUMNS: (&'static str, &'static str);
    /// Default x and y scales.
    const SCALES: (Scale, Scale);
    /// How a curve is drawn.
    const MARK: Mark;
    /// Whether long curves are thinned to `max_points` (a histogram keeps
    /// every bar).
    const THIN: bool;
}

/// Options of the line kinds.
#[derive(Debug, Clone)]
pub struct LineOptions {
    /// x column (default: the kind's).
    pub x_col: Option<String>,
    /// y column (default: the kind's).
    pub y_col: Option<String>,
    /// Unit of the time axis when the x column is in µs (`*_us`).
    pub time_unit: TimeUnit,
    pub axes: Axes,
    /// Points kept per curve (min/max per bucket, so peaks stay).
    pub max_points: usize,
    /// A column of each table drawn as a band of ± its value around the
    /// curve (an ensemble table's `C_std`: one standard deviation across
    /// members).
    pub band_col: Option<String>,
    /// x of each table divided by its run's clock factor (ρD/ρD_steel)^{2/5}
    /// (`chain.run.clock`): times on the steel clock.
    pub x_over_clock: bool,
    /// y of each table divided by its run's kick speed v0 (the largest
    /// |v| of `chain.run.kicks`).
    pub y_over_kick: bool,
}

impl Default for LineOptions {
    fn default() -> Self {
        LineOptions {
            x_col: None,
            y_col: None,
            time_unit: TimeUnit::Ms,
            axes: Axes::default(),
            max_points: 4000,
            band_col: None,
            x_over_clock: false,
            y_over_kick: false,
        }
    }
}

/// A line kind with its options: the [`Plot`].
#[derive(Debug, Clone)]
pub struct Lines<K> {
    pub kind: K,
    pub options: LineOptions,
}

/// One panel's curves as read (x already in the axis' unit, thinned), and
/// its overlays.
#[derive(Debug, Clone)]
pub struct LinePanel {
    pub items: PanelItems,
    pub curves: Vec<Curve>,
    pub overlays: Vec<Overlay>,
}

/// One table's curve.
#[derive(Debug, Clone)]
pub struct Curve {
    pub label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// ± half-width of a band around the curve, per point.
    pub band: Option<Vec<f64>>,
}

impl<K: LineKind> Lines<K> {
    fn columns(&self) -> (String, String) {
        let (x, y) = K::COLUMNS;
        (
            self.options.x_col.clone().unwrap_or_else(|| x.to_owned()),
            self.options.y_col.clone().unwrap_or_else(|| y.to_owned()),
        )
    }

    /// Factor from the x column's unit to the axis': a time unit for `*_us`.
    fn x_factor(&self) -> f64 {
        if self.columns().0.ends_with("_us") {
            self.options.time_unit.per_us()
        } else {
            1.0
        }
    }

    /// One table's curve, labelled as `label_from` says.
    fn read_curve(&self, path: &Path, label_from: LabelFrom) -> Result<(Source, Curve)> {
        let (x_col, y_col) = self.columns();
        let reader = open_table(path)?;
        let source = Source::from_reader(&reader)?;
        let mut names: Vec<&str> = vec![&x_col, &y_col];
        if let Some(b) = &self.options.band_col {
            names.push(b);
        }
        let mut cols = reader.read_f64(&names, NullPolicy::Refuse)?;
        if cols[0].is_empty() {
            return Err(Error::input(path, "the table has no rows"));
        }
        for (i, name) in names.iter().enumerate() {
            check_column(path, name, &cols[i], 0)?;
        }
        let band = (cols.len() == 3).then(|| cols.pop().expect("three columns"));
        let mut y = cols.pop().expect("two columns");
        let mut factor = self.x_factor();
        if self.options.x_over_clock {
            let clock = source.run.as_ref().and_then(|r| r.clock.as_ref()).ok_or_else(|| {
                Error::input(
                    path,
                    "--x-over-clock: chain.run has no clock factor (no run record, or grains of mixed materials or radii)",
                )
            })?;
            factor /= clock.factor;
        }
        let mut y_factor = 1.0;
        if self.options.y_over_kick {
            let v0 = source
                .run
                .as_ref()
                .map(|r| {
                    r.kicks
                        .iter()
                        .fold(0.0f64, |m, k| m.max(k.v_mm_per_us.abs()))
                })
                .filter(|v| v.is_finite() && *v > 0.0)
                .ok_or_else(|| {
                    Error::input(path, "--y-over-kick: chain.run records no kick (v0)")
                })?;
            y_factor = 1.0 / v0;
        }
        let x: Vec<f64> = cols[0].iter().map(|v| v * factor).collect();
        if y_factor != 1.0 {
            y.iter_mut().for_each(|v| *v *= y_factor);
        }
        let mut band = band;
        if let Some(b) = band.as_mut() {
            b.iter_mut().for_each(|v| *v = v.abs() * y_factor);
        }
        let keep = if K::THIN {
            decimate_indices(&y, self.options.max_points)
        } else {
            (0..x.len().min(y.len())).collect()
        };
        let pick = |v: &[f64]| keep.iter().map(|&i| v[i]).collect::<Vec<f64>>();
        let curve = Curve {
            label: label(&source, label_from),
            x: pick(&x),
            y: pick(&y),
            band: band.as_deref().map(pick),
        };
        Ok((source, curve))
    }
}

impl<K: LineKind> Plot for Lines<K> {
    type Data = Vec<LinePanel>;
    type Figure = XyFigure;

    fn name(&self) -> &'static str {
        K::NAME
    }

    fn load(
        &self,
        items: &[String],
        fig: &FigureOptions,
        inputs: &mut Provenance,
    ) -> Result<Vec<LinePanel>> {
        let mut panels = Vec::new();
        for items in parse_items(items)? {
            let mut curves = Vec::new();
            for entry in &items.entries {
                match entry {
                    Entry::File { path, label, .. } => {
                        let (source, mut curve) = self.read_curve(path, fig.label_from)?;
                        if let Some(l) = label {
                            curve.label = l.clone();
                        }
                        inputs.add_input(InputRecord::of(&source));
                        curves.push(curve);
                    }
                    Entry::Table { path, .. } => {
                        return Err(Error::usage(format!(
                            "table:{}: only scatter and means take table: items",
                            show_path(path)
                        )));
                    }
                    Entry::Fit(_) | Entry::Slope(_) | Entry::Theory(_) => {}
                }
            }
            let overlays = overlay::load(&items, inputs)?;
            panels.push(LinePanel {
                items,
                curves,
                overlays,
            });
        }
        Ok(panels)
    }

    fn draw(&self, data: Vec<LinePanel>, fig: &FigureOptions) -> Result<XyFigure> {
        let (x_col, y_col) = self.columns();
        let unit = self.options.time_unit;
        let mut panels = Vec::new();
        for p in data {
            let mut panel = self.options.axes.panel(
                &p.items,
                K::SCALES,
                (column_label(&x_col, unit), column_label(&y_col, unit)),
            )?;
            for (i, c) in p.curves.into_iter().enumerate() {
                let mut s = Series::new(Some(c.label), c.x, c.y, K::MARK);
                s.color = Some(i);
                s.err = c.band;
                panel.series.push(s);
            }
            overlay::draw(&mut panel, &p.overlays, self.x_factor())?;
            panels.push(panel);
        }
        Ok(fig.xy_figure(panels))
    }
}

/// Reduces a long series to at most about `max_points` points, keeping the
/// minimum and the maximum of each bucket (in x order) so that peaks stay.
pub fn decimate(x: &[f64], y: &[f64], max_points: usize) -> (Vec<f64>, Vec<f64>) {
    let n = x.len().min(y.len());
    let keep = decimate_indices(&y[..n], max_points);
    (
        keep.iter().map(|&i| x[i]).collect(),
        keep.iter().map(|&i| y[i]).collect(),
    )
}

/// The indices [`decimate`] keeps (in order), so that other columns (a
/// band) follow the same points.
pub fn decimate_indices(y: &[f64], max_points: usize) -> Vec<usize> {
    let n = y.len();
    if n <= max_points || max_points < 4 {
        return (0..n).collect();
    }
    let buckets = max_points / 2;
    let mut out = Vec::with_capacity(buckets * 2);
    for b in 0..buckets {
        let lo = b * n / buckets;
        let hi = ((b + 1) * n / buckets).max(lo + 1);
        let (mut imin, mut imax) = (lo, lo);
        for i in lo..hi {
            if y[i] < y[imin] {
                imin = i;
            }
            if y[i] > y[imax] {
                imax = i;
            }
        }
        out.extend(if imin <= imax {
            [imin, imax]
        } else {
            [imax, imin]
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_extremes() {
        let x: Vec<f64> = (0..10_000).map(f64::from).collect();
        let mut y = vec![0.0; 10_000];
        y[4321] = 5.0;
        y[777] = -3.0;
        let (dx, dy) = decimate(&x, &y, 100);
        assert!(dx.len() <= 100);
        assert!(dy.contains(&5.0) && dy.contains(&-3.0));
        assert!(dx.windows(2).all(|w| w[0] <= w[1]));
        let (sx, _) = decimate(&x[..50], &y[..50], 100);
        assert_eq!(sx.len(), 50, "short series stay whole");
    }
}
