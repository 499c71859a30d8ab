//! One file per subcommand, each with its usage text and worked examples;
//! the options every figure has ([`FigArgs`]) and the axis options of the
//! line and point kinds ([`AxisArgs`]) are here. The commands only turn
//! their arguments into the library's plain options and call it.

use std::path::PathBuf;

use chain_report::LabelFrom;
use chain_report::Result;
use chain_report::TimeUnit;
use chain_report::figure::Written;
use chain_report::items::{Entry, parse_items};
use chain_report::plot::lines::{LineKind, LineOptions, Lines, Members};
use chain_report::plot::points::{PointKind, PointOptions, Points};
use chain_report::plot::{self, Axes, FigureOptions, Scale, parse_range};

pub mod heatmap;
pub mod hist;
pub mod kappa;
pub mod means;
pub mod page;
pub mod scatter;
pub mod series;
pub mod spectrum;

/// Refuses, before any drawing, a figure whose files (STEM.png, .svg,
/// .json) would overwrite one of the files among `items` or that cannot
/// be written.
pub fn guard(items: &[String], stem: &std::path::Path) -> Result<()> {
    if stem.is_dir() || stem.as_os_str().to_string_lossy().ends_with('/') {
        return Err(chain_io::Error::Invalid {
            path: stem.to_path_buf(),
            problem: "is a folder; expected an output stem such as out/fig1".into(),
        }
        .into());
    }
    let inputs: Vec<PathBuf> = parse_items(items)?
        .into_iter()
        .flat_map(|panel| panel.entries)
        .filter_map(|e| match e {
            Entry::File { path, .. } | Entry::Table { path, .. } | Entry::Fit(path) => Some(path),
            Entry::Slope(_) | Entry::Theory(_) => None,
        })
        .collect();
    chain_io::guard::check(&inputs, Written::for_stem(stem).files())?;
    Ok(())
}

/// Options every figure has.
#[derive(Debug, clap::Args)]
pub struct FigArgs {
    /// Output stem: writes STEM.png, STEM.svg and STEM.json (the folder must exist).
    #[arg(short, long, value_name = "STEM")]
    pub output: PathBuf,
    /// Title above the figure.
    #[arg(long)]
    pub title: Option<String>,
    /// Caption for the report page (kept in STEM.json).
    #[arg(long)]
    pub caption: Option<String>,
    /// Panels per row.
    #[arg(long, default_value_t = 2)]
    pub cols: usize,
    /// Panel letters in order, e.g. `bd` (default a, b, c, …).
    #[arg(long)]
    pub letters: Option<String>,
    /// Width of one panel in pixels.
    #[arg(long, default_value_t = 640)]
    pub panel_width: u32,
    /// Height of one panel in pixels.
    #[arg(long, default_value_t = 460)]
    pub panel_height: u32,
    /// Default legend/panel label of an input (a `label:` token overrides it).
    #[arg(long, value_enum, default_value_t = LabelFrom::Name)]
    pub label_from: LabelFrom,
}

impl FigArgs {
    pub fn options(self) -> FigureOptions {
        FigureOptions {
            output: self.output,
            title: self.title,
            caption: self.caption,
            cols: self.cols,
            letters: self.letters,
            panel_size: (self.panel_width, self.panel_height),
            label_from: self.label_from,
        }
    }
}

/// The axis options of the line and point kinds.
#[derive(Debug, clap::Args)]
pub struct AxisArgs {
    /// x axis scale [default: the kind's, see below].
    #[arg(long, value_enum)]
    pub x_scale: Option<Scale>,
    /// y axis scale [default: the kind's, see below].
    #[arg(long, value_enum)]
    pub y_scale: Option<Scale>,
    /// x axis label [default: from the column or value spec].
    #[arg(long)]
    pub x_label: Option<String>,
    /// y axis label [default: from the column or value spec].
    #[arg(long)]
    pub y_label: Option<String>,
    /// x axis range as LO:HI in the axis' units (a time axis in --time-unit).
    #[arg(long, value_name = "LO:HI", value_parser = parse_range, allow_hyphen_values = true)]
    pub x_range: Option<(f64, f64)>,
    /// y axis range as LO:HI (LO may be negative: --y-range -1:1).
    #[arg(long, value_name = "LO:HI", value_parser = parse_range, allow_hyphen_values = true)]
    pub y_range: Option<(f64, f64)>,
}

impl AxisArgs {
    pub fn options(self) -> Axes {
        Axes {
            x_scale: self.x_scale,
            y_scale: self.y_scale,
            x_label: self.x_label,
            y_label: self.y_label,
            x_range: self.x_range,
            y_range: self.y_range,
        }
    }
}

/// The arguments of the line kinds (series, kappa, spectrum, hist).
#[derive(Debug, clap::Args)]
pub struct LineArgs {
    #[command(flatten)]
    pub fig: FigArgs,
    /// Tables and tokens (panel:, label:, xlabel:, ylabel:, fit:, slope:).
    #[arg(required = true, value_name = "ITEMS")]
    pub items: Vec<String>,
    /// x column [default: the kind's, see below].
    #[arg(long)]
    pub x_col: Option<String>,
    /// y column [default: the kind's, see below].
    #[arg(long)]
    pub y_col: Option<String>,
    /// Unit of the time axis when the x column is in µs (`*_us`).
    #[arg(long, value_enum, default_value_t = TimeUnit::Ms)]
    pub time_unit: TimeUnit,
    /// Points kept per curve (min/max per bucket, so peaks stay).
    #[arg(long, default_value_t = 4000)]
    pub max_points: usize,
    /// A column drawn as a band of ± its value around each curve (an
    /// ensemble table's C_std: one standard deviation across members).
    #[arg(long, value_name = "COL")]
    pub band_col: Option<String>,
    /// Divide each table's x by its run's clock factor (ρD/ρD_steel)^{2/5}:
    /// times on the steel clock.
    #[arg(long)]
    pub x_over_clock: bool,
    /// Divide each table's y by its run's kick speed v0.
    #[arg(long)]
    pub y_over_kick: bool,
    /// Of a per-member table (`member` column), draw member M only.
    #[arg(long, value_name = "M", conflicts_with_all = ["mean", "members"])]
    pub member: Option<u32>,
    /// Of a per-member table, draw the members' mean with a band of ± 1
    /// standard deviation across them (series' default).
    #[arg(long, conflicts_with = "members")]
    pub mean: bool,
    /// Of a per-member table, draw one line per member. Without --member,
    /// --mean or --members a per-member table is refused (series: --mean).
    #[arg(long)]
    pub members: bool,
    /// Of a table with one row per grain at each x (ke-density), draw
    /// grain G (required there).
    #[arg(long, value_name = "G")]
    pub grain: Option<u32>,
    #[command(flatten)]
    pub axes: AxisArgs,
}

impl LineArgs {
    /// Draws the figure of line kind `kind`.
    pub fn run<K: LineKind>(self, kind: K) -> Result<()> {
        guard(&self.items, &self.fig.output)?;
        let plot = Lines {
            kind,
            options: LineOptions {
                x_col: self.x_col,
                y_col: self.y_col,
                time_unit: self.time_unit,
                axes: self.axes.options(),
                max_points: self.max_points,
                band_col: self.band_col,
                x_over_clock: self.x_over_clock,
                y_over_kick: self.y_over_kick,
                members: match (self.member, self.mean, self.members) {
                    (Some(m), _, _) => Some(Members::One(m)),
                    (None, true, _) => Some(Members::Mean),
                    (None, false, true) => Some(Members::Each),
                    (None, false, false) => None,
                },
                grain: self.grain,
            },
        };
        plot::write(&plot, &self.items, &self.fig.options()).map(|_| ())
    }
}

/// The arguments of the point kinds (scatter, means).
#[derive(Debug, clap::Args)]
pub struct PointArgs {
    #[command(flatten)]
    pub fig: FigArgs,
    /// Inputs (tables or fit JSON) and tokens (panel:, series:, x:, y:, err:, xlabel:, ylabel:, fit:, slope:, table:, xcol:, ycol:, errcol:).
    #[arg(required = true, value_name = "ITEMS")]
    pub items: Vec<String>,
    /// x of each input's point: n, dw, d, rho-dw, rho-d, clock, run:/PTR, result:/PTR or /PTR, optionally after abs: or neg:.
    #[arg(long, default_value = "rho-dw", value_name = "SPEC")]
    pub x: String,
    /// y of each input's point (same grammar as --x).
    #[arg(long, value_name = "SPEC")]
    pub y: Option<String>,
    /// Error bar (±) of each point (same grammar).
    #[arg(long, value_name = "SPEC")]
    pub err: Option<String>,
    /// x column of `table:FILE` items.
    #[arg(long, default_value = "x")]
    pub x_col: String,
    /// y column of `table:FILE` items.
    #[arg(long, default_value = "y")]
    pub y_col: String,
    /// Error column of `table:FILE` items (skipped when the table lacks it).
    #[arg(long, default_value = "err")]
    pub err_col: String,
    #[command(flatten)]
    pub axes: AxisArgs,
}

impl PointArgs {
    /// Draws the figure of point kind `kind`.
    pub fn run<K: PointKind>(self, kind: K) -> Result<()> {
        guard(&self.items, &self.fig.output)?;
        let plot = Points {
            kind,
            options: PointOptions {
                x: self.x,
                y: self.y,
                err: self.err,
                x_col: self.x_col,
                y_col: self.y_col,
                err_col: self.err_col,
                axes: self.axes.options(),
            },
        };
        plot::write(&plot, &self.items, &self.fig.options()).map(|_| ())
    }
}
