//! The point kinds (`scatter`, `means`): one point per input, its x, y and
//! error bar each a value spec ([`chain_io::pick::ValueSpec`]) on the
//! input's provenance (a table's `chain.run` and `chain.analyze.result`, or
//! a fit result), or one point per row of a table's columns (`table:`, a
//! chain-fit sweep). Points group into series by `series:` tokens; `fit:`
//! and `slope:` overlays as for the line kinds. What sets one kind apart is
//! a [`PointKind`]: its axes and its marks.

use std::path::Path;

use chain_io::NullPolicy;
use chain_io::pick::{Source, ValueSpec};

use crate::draw::limits;
use crate::draw::xy::{Mark, Series, XyFigure};
use crate::error::{Error, Result};
use crate::figure::{InputRecord, Provenance};
use crate::items::{Entry, PanelItems, parse_items};
use crate::plot::labels::spec_label;
use crate::plot::overlay::{self, Overlay};
use crate::plot::{Axes, FigureOptions, Plot, Scale, bad_cell};
use crate::source::{open_source, open_table};

/// What one point kind draws by default.
pub trait PointKind {
    /// The subcommand.
    const NAME: &'static str;
    /// Default x and y scales.
    const SCALES: (Scale, Scale);
    /// How the points are drawn.
    const MARK: Mark;
}

/// Options of the point kinds.
#[derive(Debug, Clone)]
pub struct PointOptions {
    /// x of each input's point (a value spec; `x:` items override it).
    pub x: String,
    /// y of each input's point (`y:` items override it).
    pub y: Option<String>,
    /// Error bar (±) of each point.
    pub err: Option<String>,
    /// The x column of `table:` items (`xcol:` overrides it).
    pub x_col: String,
    /// The y column of `table:` items (`ycol:` overrides it).
    pub y_col: String,
    /// The error column of `table:` items (`errcol:` overrides it);
    /// skipped where the table lacks it.
    pub err_col: String,
    /// Scales, labels and ranges of the axes, over the kind's defaults.
    pub axes: Axes,
}

impl Default for PointOptions {
    fn default() -> Self {
        PointOptions {
            x: "rho-dw".into(),
            y: None,
            err: None,
            x_col: "x".into(),
            y_col: "y".into(),
            err_col: "err".into(),
            axes: Axes::default(),
        }
    }
}

/// A point kind with its options: the [`Plot`].
#[derive(Debug, Clone)]
pub struct Points<K> {
    /// The kind: its axes and marks.
    pub kind: K,
    /// The command line's options.
    pub options: PointOptions,
}

/// One point.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// The series it belongs to (`series:TEXT`); `None`: the panel's unnamed one.
    pub series: Option<String>,
    /// Its x.
    pub x: f64,
    /// Its y.
    pub y: f64,
    /// Its error bar (± err), if it has one.
    pub err: Option<f64>,
}

/// One panel's points as read, and its overlays.
#[derive(Debug, Clone)]
pub struct PointPanel {
    /// The panel's items as given.
    pub items: PanelItems,
    /// Its points, in the order read.
    pub points: Vec<Point>,
    /// Its fits, slopes and predictions, read.
    pub overlays: Vec<Overlay>,
}

impl<K> Points<K> {
    /// The point of every file entry of a panel and the rows of its
    /// `table:` entries, each input listed in `inputs`.
    fn gather(&self, items: &PanelItems, inputs: &mut Provenance) -> Result<Vec<Point>> {
        let mut out = Vec::new();
        for entry in &items.entries {
            match entry {
                Entry::File {
                    path,
                    series,
                    x,
                    y,
                    err,
                    ..
                } => {
                    let specs = [x.as_deref(), y.as_deref(), err.as_deref()];
                    let (point, source) = self.file_point(path, series, specs)?;
                    out.push(point);
                    inputs.add_input(InputRecord::of(&source));
                }
                Entry::Table { path, series, cols } => {
                    let source = self.table_points(path, series, cols, &mut out)?;
                    inputs.add_input(InputRecord::of(&source));
                }
                Entry::Fit(_) | Entry::Slope(_) | Entry::Theory(_) => {}
            }
        }
        Ok(out)
    }

    /// The point of one file: its x, y and error specs (`specs`, the
    /// entry's own or else the options'), evaluated on its provenance;
    /// with the input it was read from.
    fn file_point(
        &self,
        path: &Path,
        series: &Option<String>,
        [x, y, err]: [Option<&str>; 3],
    ) -> Result<(Point, Source)> {
        let o = &self.options;
        let source = open_source(path)?;
        let xs = ValueSpec::parse(x.unwrap_or(&o.x))?;
        let ys = y.or(o.y.as_deref()).ok_or_else(|| {
            Error::usage("no y value: give --y SPEC or a y:SPEC item before the files")
        })?;
        let ys = ValueSpec::parse(ys)?;
        let es = err.or(o.err.as_deref()).map(ValueSpec::parse).transpose()?;
        // A value a figure cannot show names its file and spec.
        let eval = |spec: &ValueSpec| -> Result<f64> {
            let v = spec.eval(&source)?;
            limits::value(v).map_err(|e| {
                Error::input(path, format!("`{}` is {e}", chain_io::clip(&spec.text)))
            })?;
            Ok(v)
        };
        let point = Point {
            series: series.clone(),
            x: eval(&xs)?,
            y: eval(&ys)?,
            err: es.as_ref().map(eval).transpose()?,
        };
        Ok((point, source))
    }

    /// The points of a `table:` entry, one per row with finite x and y,
    /// appended to `out` (its columns `cols`, else the options'); returns
    /// the input they were read from.
    fn table_points(
        &self,
        path: &Path,
        series: &Option<String>,
        cols: &[Option<String>; 3],
        out: &mut Vec<Point>,
    ) -> Result<Source> {
        let o = &self.options;
        let xc = cols[0].as_deref().unwrap_or(&o.x_col);
        let yc = cols[1].as_deref().unwrap_or(&o.y_col);
        let ec = cols[2].as_deref().unwrap_or(&o.err_col);
        let reader = open_table(path)?;
        let source = Source::from_reader(&reader)?;
        let has_err = reader.schema().field_with_name(ec).is_ok();
        let names: Vec<&str> = if has_err {
            vec![xc, yc, ec]
        } else {
            vec![xc, yc]
        };
        // Null cells (a failed fit in a chain-fit sweep) drop the row.
        // Finite values beyond what a figure shows are errors.
        let c = reader.read_f64(&names, NullPolicy::AsNan)?;
        for (col, name) in c.iter().zip(&names) {
            for (r, &v) in col.iter().enumerate() {
                if v.is_finite() {
                    limits::value(v).map_err(|e| bad_cell(path, name, r, &e))?;
                }
            }
        }
        for (r, (&x, &y)) in c[0].iter().zip(&c[1]).enumerate() {
            if !(x.is_finite() && y.is_finite()) {
                continue;
            }
            out.push(Point {
                series: series.clone(),
                x,
                y,
                err: if has_err {
                    Some(c[2][r]).filter(|e| e.is_finite())
                } else {
                    None
                },
            });
        }
        Ok(source)
    }

    /// What names an axis by default: the first input's spec (file) or
    /// column (`table:`) of axis `k` (0 = x, 1 = y).
    fn first_name(&self, items: &PanelItems, k: usize) -> String {
        let o = &self.options;
        let (spec, col) = if k == 0 {
            (Some(&o.x), &o.x_col)
        } else {
            (o.y.as_ref(), &o.y_col)
        };
        items
            .entries
            .iter()
            .find_map(|e| match e {
                Entry::File { x, y, .. } => {
                    let own = if k == 0 { x } else { y };
                    own.clone().or(spec.cloned())
                }
                Entry::Table { cols, .. } => Some(cols[k].clone().unwrap_or(col.clone())),
                Entry::Fit(_) | Entry::Slope(_) | Entry::Theory(_) => None,
            })
            .unwrap_or_default()
    }
}

impl<K: PointKind> Plot for Points<K> {
    type Data = Vec<PointPanel>;
    type Figure = XyFigure;

    fn name(&self) -> &'static str {
        K::NAME
    }

    fn load(
        &self,
        items: &[String],
        _fig: &FigureOptions,
        inputs: &mut Provenance,
    ) -> Result<Vec<PointPanel>> {
        let mut panels = Vec::new();
        for items in parse_items(items)? {
            let points = self.gather(&items, inputs)?;
            let overlays = overlay::load(&items, inputs)?;
            panels.push(PointPanel {
                items,
                points,
                overlays,
            });
        }
        Ok(panels)
    }

    fn draw(&self, data: Vec<PointPanel>, fig: &FigureOptions) -> Result<XyFigure> {
        let mut panels = Vec::new();
        for p in data {
            let labels = (
                spec_label(&self.first_name(&p.items, 0)),
                spec_label(&self.first_name(&p.items, 1)),
            );
            let mut panel = self.options.axes.panel(&p.items, K::SCALES, labels)?;
            // One series per label, in order of first appearance.
            let mut order: Vec<Option<String>> = Vec::new();
            for pt in &p.points {
                if !order.contains(&pt.series) {
                    order.push(pt.series.clone());
                }
            }
            for (i, label) in order.iter().enumerate() {
                let mut sel: Vec<&Point> = p.points.iter().filter(|q| &q.series == label).collect();
                sel.sort_by(|a, b| a.x.total_cmp(&b.x));
                let mut s = Series::new(
                    label.clone(),
                    sel.iter().map(|q| q.x).collect(),
                    sel.iter().map(|q| q.y).collect(),
                    K::MARK,
                );
                if sel.iter().any(|q| q.err.is_some()) {
                    s.err = Some(sel.iter().map(|q| q.err.unwrap_or(0.0)).collect());
                }
                s.color = Some(i);
                panel.series.push(s);
            }
            overlay::draw(&mut panel, &p.overlays, 1.0, &[], fig.label_from)?;
            panels.push(panel);
        }
        Ok(fig.xy_figure(panels))
    }
}
