//! The plot kinds, one file each, behind one interface.
//!
//! A kind reads its inputs ([`Plot::load`]: tables, fit results, values from
//! their metadata) and lays them out as a figure ([`Plot::draw`]: panels,
//! axes, labels, overlays, colour scale); [`write()`] runs both and writes
//! `STEM.png`, `STEM.svg` and the sidecar `STEM.json`.
//!
//! | kind | file | reads | draws |
//! |---|---|---|---|
//! | `heatmap` | [`heatmap`] | ke-density tables | space–time heatmaps, log colour scale (Figs. 1, 2, 9) |
//! | `series` | [`series`] | vmax tables | \|v_max\|(t) curves (Fig. 3) |
//! | `kappa` | [`kappa`] | fluctuation tables | κ(t), log–log (Fig. 5a) |
//! | `spectrum` | [`spectrum`] | spectrum tables | DCT against f in Hz (Fig. 10) |
//! | `hist` | [`hist`] | velocities tables | histograms (Fig. 6a, c) |
//! | `scatter` | [`scatter`] | one value per input, or table columns | log–log points with error bars (Figs. 4, 5b–d, 8) |
//! | `means` | [`means`] | one value per input | means joined by lines against a parameter (Figs. 6b, 7) |
//!
//! The line kinds share [`lines`] (one curve per table) and the point kinds
//! [`points`] (one point per input); `fit:` and `slope:` overlays are
//! [`overlay`], axis labels [`labels`]. The drawing itself is
//! [`crate::draw`].
//!
//! ```
//! use chain_report::plot::{FigureOptions, Plot, lines::{LineOptions, Lines}, series::Series, write};
//!
//! let dir = tempfile::tempdir()?;
//! let table = dir.path().join("vmax.parquet");
//! let t: Vec<f64> = (0..100).map(|i| f64::from(i) * 10.0).collect();
//! let v: Vec<f64> = t.iter().map(|t| 1e-4 * (-t / 300.0).exp()).collect();
//! chain_testkit::synthetic::write_f64_table(&table, &[("t_us", t), ("vmax_mm_per_us", v)], vec![]);
//!
//! let plot = Lines { kind: Series, options: LineOptions::default() };
//! assert_eq!(plot.name(), "series");
//! let written = write(&plot, &[table.display().to_string()], &FigureOptions::new(dir.path().join("fig3")))?;
//! assert!(written.svg.is_file());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::path::{Path, PathBuf};

use crate::draw::limits;
use crate::draw::xy::{Panel, XyFigure};
use crate::error::{Error, Result};
use crate::figure::{Figure, Provenance, Written, write_figure};
use crate::items::PanelItems;
use crate::source::LabelFrom;
use crate::style;

mod decimate;
pub mod heatmap;
pub mod hist;
pub mod kappa;
pub mod labels;
pub mod lines;
pub mod means;
pub mod overlay;
pub mod points;
pub mod scatter;
pub mod series;
pub mod spectrum;

/// A kind of plot: what it reads from its inputs and how it draws them.
pub trait Plot {
    /// What the inputs hold once read (the panels' data).
    type Data;
    /// What is drawn.
    type Figure: Figure;
    /// The subcommand, recorded as `kind` in the sidecar.
    fn name(&self) -> &'static str;
    /// Reads every file the ITEMS name, listing each in `inputs`.
    fn load(
        &self,
        items: &[String],
        fig: &FigureOptions,
        inputs: &mut Provenance,
    ) -> Result<Self::Data>;
    /// Lays the data out as a figure: panels, axes, labels, overlays.
    fn draw(&self, data: Self::Data, fig: &FigureOptions) -> Result<Self::Figure>;
}

/// Draws `plot` of `items` and writes `STEM.png`, `STEM.svg`, `STEM.json`.
pub fn write<P: Plot>(plot: &P, items: &[String], fig: &FigureOptions) -> Result<Written> {
    let mut provenance = Provenance::new(plot.name(), fig.title.clone(), fig.caption.clone());
    let data = plot.load(items, fig, &mut provenance)?;
    let figure = plot.draw(data, fig)?;
    write_figure(&figure, &fig.output, &provenance)
}

/// Reads and lays out `plot` of `items` and draws it as SVG in memory,
/// writing nothing: [`write()`] without the files (what the fuzz tests run
/// every input through; the PNG pass draws the same ranges).
pub fn render_svg<P: Plot>(plot: &P, items: &[String], fig: &FigureOptions) -> Result<String> {
    crate::font::register();
    let mut provenance = Provenance::new(plot.name(), fig.title.clone(), fig.caption.clone());
    let data = plot.load(items, fig, &mut provenance)?;
    let figure = plot.draw(data, fig)?;
    crate::figure::render_svg(&figure, &fig.output, &provenance)
}

/// Options every figure has.
#[derive(Debug, Clone)]
pub struct FigureOptions {
    /// Output stem: STEM.png, STEM.svg and STEM.json.
    pub output: PathBuf,
    /// Title above the figure.
    pub title: Option<String>,
    /// Caption for the report page (kept in STEM.json).
    pub caption: Option<String>,
    /// Panels per row.
    pub cols: usize,
    /// Panel letters in order, e.g. `bd` (default a, b, c, …).
    pub letters: Option<String>,
    /// Size of one panel in pixels.
    pub panel_size: (u32, u32),
    /// Default legend or panel label of an input.
    pub label_from: LabelFrom,
}

impl FigureOptions {
    /// Options with the command line's defaults, writing to `output`.
    pub fn new(output: impl Into<PathBuf>) -> FigureOptions {
        FigureOptions {
            output: output.into(),
            title: None,
            caption: None,
            cols: 2,
            letters: None,
            panel_size: (640, 460),
            label_from: LabelFrom::Name,
        }
    }

    /// x–y panels laid out as these options say.
    pub fn xy_figure(&self, panels: Vec<Panel>) -> XyFigure {
        let mut fig = XyFigure::new(self.title.clone(), panels, self.cols);
        fig.letters = style::letters(self.letters.as_deref(), fig.panels.len());
        fig.panel_size = self.panel_size;
        fig
    }
}

/// Every value of `column` (rows `first_row`…) within what a figure
/// shows ([`limits::value`]: finite, within ±1e300), or an error naming
/// the file, the column and the first bad row (counted from 0).
pub fn check_column(
    path: &Path,
    column: &str,
    values: &[f64],
    first_row: usize,
) -> chain_io::Result<()> {
    for (i, &v) in values.iter().enumerate() {
        limits::value(v).map_err(|e| bad_cell(path, column, first_row + i, &e))?;
    }
    Ok(())
}

/// "FILE: column `C`: row R: PROBLEM".
pub fn bad_cell(path: &Path, column: &str, row: usize, problem: &str) -> chain_io::Error {
    chain_io::Error::Column {
        path: path.to_path_buf(),
        column: chain_io::clip(column),
        problem: format!("row {row}: {problem}"),
    }
}

/// Linear (`lin`) or logarithmic (`log`) axis.
// No doc comments on the values: clap would show them as their help in
// `--help`.
#[allow(missing_docs)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Scale {
    Lin,
    Log,
}

/// The axis options every line and point kind has; `None` takes the
/// kind's default (its scales, labels from the columns or value specs, the
/// data's range).
#[derive(Debug, Clone, Default)]
pub struct Axes {
    /// Linear or logarithmic x axis (`--x-scale`).
    pub x_scale: Option<Scale>,
    /// Linear or logarithmic y axis (`--y-scale`).
    pub y_scale: Option<Scale>,
    /// The x axis' label (`--x-label`).
    pub x_label: Option<String>,
    /// The y axis' label (`--y-label`).
    pub y_label: Option<String>,
    /// LO..HI of the x axis in its units (after the time unit).
    pub x_range: Option<(f64, f64)>,
    /// LO..HI of the y axis in its units.
    pub y_range: Option<(f64, f64)>,
}

impl Axes {
    /// An empty panel for `items`: labels from the items, else these
    /// options, else the given defaults; scales from these options, else
    /// the kind's. A given range must suit its axis' scale (a log axis:
    /// LO ≥ 1e-300, at most 300 decades; see [`crate::draw::limits`]).
    pub fn panel(
        &self,
        items: &PanelItems,
        default_scales: (Scale, Scale),
        default_labels: (String, String),
    ) -> Result<Panel> {
        let x_log = self.x_scale.unwrap_or(default_scales.0) == Scale::Log;
        let y_log = self.y_scale.unwrap_or(default_scales.1) == Scale::Log;
        for (opt, range, log) in [
            ("--x-range", self.x_range, x_log),
            ("--y-range", self.y_range, y_log),
        ] {
            if let Some((lo, hi)) = range {
                limits::given(lo, hi, log).map_err(|e| {
                    let scale = if log { "log" } else { "linear" };
                    Error::usage(format!("{opt} on a {scale} axis: {e}"))
                })?;
            }
        }
        Ok(Panel {
            title: items.title.clone().unwrap_or_default(),
            x_label: items
                .x_label
                .clone()
                .or_else(|| self.x_label.clone())
                .unwrap_or(default_labels.0),
            y_label: items
                .y_label
                .clone()
                .or_else(|| self.y_label.clone())
                .unwrap_or(default_labels.1),
            x_log,
            y_log,
            x_range: self.x_range,
            y_range: self.y_range,
            series: Vec::new(),
        })
    }
}

/// Parses an axis range `LO:HI` (LO < HI, finite, within ±1e300 and not
/// too narrow to draw: [`crate::draw::limits::given`]), for `--x-range`
/// and `--y-range`.
pub fn parse_range(text: &str) -> Result<(f64, f64), String> {
    let bad = || "expected LO:HI with LO < HI, e.g. 0:8000".to_owned();
    let (a, b) = text.split_once(':').ok_or_else(bad)?;
    let a: f64 = a.trim().parse().map_err(|_| bad())?;
    let b: f64 = b.trim().parse().map_err(|_| bad())?;
    if a.partial_cmp(&b) != Some(std::cmp::Ordering::Less) {
        return Err(bad());
    }
    limits::given(a, b, false)?;
    Ok((a, b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_parse() {
        assert_eq!(parse_range("0:8000"), Ok((0.0, 8000.0)));
        assert_eq!(parse_range(" -1e-3 : 2 "), Ok((-1e-3, 2.0)));
        assert!(parse_range("5:1").is_err());
        assert!(parse_range("5").is_err());
        assert!(parse_range("a:b").is_err());
        assert!(parse_range("NaN:1").is_err());
        assert!(parse_range("0:inf").is_err());
        assert!(parse_range("-1e308:0").is_err());
        assert!(parse_range("1:1.0000000000000002").is_err());
    }
}
