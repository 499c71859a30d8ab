//! The command line of `chain-report`: one subcommand per plot kind, plus
//! `collect` (points across runs → a table `chain-fit` can fit) and `page`.
//!
//! Inputs of the x–y kinds are a list of ITEMS: file names, and tokens
//! that structure them (see `docs/report.md`):
//!
//! | token | meaning |
//! |---|---|
//! | `panel:TITLE` | starts a new panel (a), (b), … |
//! | `label:TEXT` | legend label of the next file (line kinds) |
//! | `series:TEXT` | starts a new series of points (point kinds) |
//! | `x:SPEC` `y:SPEC` `err:SPEC` | value specs for the next files (point kinds) |
//! | `xlabel:TEXT` `ylabel:TEXT` | axis labels of the current panel |
//! | `fit:FILE.json` | draws a `chain-fit` result over the current panel |
//! | `slope:B` | a guide line ∝ x^B through the panel's points |
//! | `table:FILE` | points from columns of a table (point kinds) |

use std::path::{Path, PathBuf};

use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::data::{LabelFrom, Source, ValueSpec, decimate, read_columns};
use crate::error::{Error, Result};
use crate::fits::Fit;
use crate::heatmap::{Agg, ColorMapName, HeatColumns, Heatmap, TimeUnit, load_panel};
use crate::render::{Provenance, Written, write_figure};
use crate::style;
use crate::xy::{Mark, Panel, Series, XyFigure};

#[derive(Debug, Parser)]
#[command(
    name = "chain-report",
    version,
    about = "Figures (PNG + SVG + provenance JSON) and the report page of the chain toolkit",
    long_about = "Draws the paper's figures from chain-analyze tables and chain-fit results.\n\
        Each figure subcommand writes STEM.png, STEM.svg and STEM.json (provenance) atomically.\n\
        Errors: one line on stderr naming the file and what was expected; exit code 1 (2 for usage)."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Space–time heatmap of kinetic-energy density, log colour scale
    /// (Figs. 1, 2, 9). One panel per input (a ke-density table).
    Heatmap(HeatmapArgs),
    /// Time series, one curve per input (Fig. 3: |v_max|(t) of vmax tables).
    Series(LineArgs),
    /// κ(t) curves of several systems in one panel (Fig. 5a: fluctuation tables).
    Kappa(LineArgs),
    /// Spectra in Hz (Fig. 10: spectrum tables).
    Spectrum(LineArgs),
    /// Histograms with fitted Maxwell–Boltzmann curves (Fig. 6a, c:
    /// velocities tables, `fit:` maxwell results).
    Hist(LineArgs),
    /// Log–log scatter with error bars and fitted lines, one point per input
    /// (Figs. 4, 5b, d, 8).
    Scatter(PointArgs),
    /// Means with error bars against a parameter, one point per input
    /// (Figs. 6b, d, 7).
    Means(PointArgs),
    /// Collects one point per input into a Parquet table (x, y, err,
    /// series, input), e.g. σ against ρD for `chain-fit powerlaw`.
    Collect(CollectArgs),
    /// The report page: every figure and a table of fitted values beside
    /// what the paper states.
    Page(PageArgs),
}

/// Options every figure has.
#[derive(Debug, Args)]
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

#[derive(Debug, Args)]
pub struct HeatmapArgs {
    #[command(flatten)]
    pub fig: FigArgs,
    /// ke-density tables, one panel each; `label:TEXT` before a file titles its panel.
    #[arg(required = true, value_name = "ITEMS")]
    pub items: Vec<String>,
    #[arg(long, default_value = "t_us")]
    pub t_col: String,
    #[arg(long, default_value = "grain")]
    pub grain_col: String,
    #[arg(long, default_value = "ke_norm")]
    pub value_col: String,
    /// Time bins per panel (at most one per sample).
    #[arg(long, default_value_t = 600)]
    pub bins: usize,
    /// What a bin holding several samples shows.
    #[arg(long, value_enum, default_value_t = Agg::Max)]
    pub agg: Agg,
    #[arg(long, value_enum, default_value_t = TimeUnit::Ms)]
    pub time_unit: TimeUnit,
    /// Start of the time axis in µs: one value, or one per panel (comma separated).
    #[arg(long, value_delimiter = ',')]
    pub t_min_us: Vec<f64>,
    /// End of the time axis in µs: one value, or one per panel.
    #[arg(long, value_delimiter = ',')]
    pub t_max_us: Vec<f64>,
    /// Value at the bottom of the colour scale (default: --decades below the top).
    #[arg(long)]
    pub vmin: Option<f64>,
    /// Value at the top of the colour scale (default: the largest value, rounded up to a power of ten).
    #[arg(long)]
    pub vmax: Option<f64>,
    /// Decades shown when --vmin is not given.
    #[arg(long, default_value_t = 6.0)]
    pub decades: f64,
    #[arg(long, value_enum, default_value_t = ColorMapName::Viridis)]
    pub colormap: ColorMapName,
    /// Label of the colour bar.
    #[arg(long, default_value = "kinetic energy / E")]
    pub colorbar_label: String,
    #[arg(long, default_value = "grain")]
    pub grain_label: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Scale {
    Lin,
    Log,
}

/// Options of the line kinds (series, kappa, spectrum, hist).
#[derive(Debug, Args)]
pub struct LineArgs {
    #[command(flatten)]
    pub fig: FigArgs,
    /// Tables and tokens (panel:, label:, xlabel:, ylabel:, fit:, slope:).
    #[arg(required = true, value_name = "ITEMS")]
    pub items: Vec<String>,
    /// x column [series: t_us; kappa: t_end_us; spectrum: frequency_hz; hist: v_mid_mm_per_us].
    #[arg(long)]
    pub x_col: Option<String>,
    /// y column [series: vmax_mm_per_us; kappa: kappa; spectrum: dct_mm2_per_us2; hist: density_per_mm_per_us].
    #[arg(long)]
    pub y_col: Option<String>,
    /// Unit of the time axis when the x column is in µs (`*_us`).
    #[arg(long, value_enum, default_value_t = TimeUnit::Ms)]
    pub time_unit: TimeUnit,
    /// x axis scale [kappa: log; others: lin].
    #[arg(long, value_enum)]
    pub x_scale: Option<Scale>,
    /// y axis scale [kappa: log; others: lin].
    #[arg(long, value_enum)]
    pub y_scale: Option<Scale>,
    #[arg(long)]
    pub x_label: Option<String>,
    #[arg(long)]
    pub y_label: Option<String>,
    /// Axis range as LO:HI in the axis' units (after --time-unit).
    #[arg(long)]
    pub x_range: Option<String>,
    #[arg(long)]
    pub y_range: Option<String>,
    /// Points kept per curve (min/max per bucket, so peaks stay).
    #[arg(long, default_value_t = 4000)]
    pub max_points: usize,
}

/// Options of the point kinds (scatter, means).
#[derive(Debug, Args)]
pub struct PointArgs {
    #[command(flatten)]
    pub fig: FigArgs,
    /// Inputs (tables or fit JSON) and tokens (panel:, series:, x:, y:, err:, xlabel:, ylabel:, fit:, slope:, table:).
    #[arg(required = true, value_name = "ITEMS")]
    pub items: Vec<String>,
    /// x of each input's point (n, dw, d, rho-dw, rho-d, run:/PTR, result:/PTR, /PTR; abs:/neg: prefixes).
    #[arg(long, default_value = "rho-dw")]
    pub x: String,
    /// y of each input's point (same grammar as --x).
    #[arg(long)]
    pub y: Option<String>,
    /// Error bar (±) of each point (same grammar).
    #[arg(long)]
    pub err: Option<String>,
    /// Columns of `table:FILE` items.
    #[arg(long, default_value = "x")]
    pub x_col: String,
    #[arg(long, default_value = "y")]
    pub y_col: String,
    /// Error column of `table:FILE` items (skipped when the table lacks it).
    #[arg(long, default_value = "err")]
    pub err_col: String,
    /// [scatter: log; means: log].
    #[arg(long, value_enum)]
    pub x_scale: Option<Scale>,
    /// [scatter: log; means: lin].
    #[arg(long, value_enum)]
    pub y_scale: Option<Scale>,
    #[arg(long)]
    pub x_label: Option<String>,
    #[arg(long)]
    pub y_label: Option<String>,
    #[arg(long)]
    pub x_range: Option<String>,
    #[arg(long)]
    pub y_range: Option<String>,
}

#[derive(Debug, Args)]
pub struct CollectArgs {
    /// Output Parquet table (`-` for stdout).
    #[arg(short, long)]
    pub output: String,
    /// Inputs and tokens (series:, x:, y:, err:).
    #[arg(required = true, value_name = "ITEMS")]
    pub items: Vec<String>,
    #[arg(long, default_value = "rho-dw")]
    pub x: String,
    #[arg(long)]
    pub y: Option<String>,
    #[arg(long)]
    pub err: Option<String>,
}

#[derive(Debug, Args)]
pub struct PageArgs {
    /// Folder searched (recursively) for figures: STEM.png with its STEM.json.
    #[arg(long)]
    pub figures: PathBuf,
    /// The paper's values (data/paper-values.json).
    #[arg(long)]
    pub values: PathBuf,
    /// Folder searched (recursively) for chain-fit results, and the base of
    /// the `measured.file` paths in the values file.
    #[arg(long)]
    pub fits: PathBuf,
    /// Output page; the images are copied beside it.
    #[arg(short, long)]
    pub output: PathBuf,
    #[arg(
        long,
        default_value = "Granular chains with soft boundaries: reproduction report"
    )]
    pub title: String,
    /// Figure stems that must be present (comma separated, e.g. fig1,fig2): an error otherwise.
    #[arg(long, value_delimiter = ',')]
    pub expect: Vec<String>,
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    crate::font::register();
    match cli.command {
        Command::Heatmap(a) => heatmap(a).map(|_| ()),
        Command::Series(a) => lines(LineKind::Series, a).map(|_| ()),
        Command::Kappa(a) => lines(LineKind::Kappa, a).map(|_| ()),
        Command::Spectrum(a) => lines(LineKind::Spectrum, a).map(|_| ()),
        Command::Hist(a) => lines(LineKind::Hist, a).map(|_| ()),
        Command::Scatter(a) => points(PointKind::Scatter, a).map(|_| ()),
        Command::Means(a) => points(PointKind::Means, a).map(|_| ()),
        Command::Collect(a) => collect(a),
        Command::Page(a) => crate::page::write_page(&a),
    }
}

// ---------------------------------------------------------------- items

/// One panel's worth of items, as given.
#[derive(Debug, Default, Clone)]
struct PanelItems {
    title: Option<String>,
    x_label: Option<String>,
    y_label: Option<String>,
    entries: Vec<Entry>,
}

#[derive(Debug, Clone)]
enum Entry {
    File {
        path: PathBuf,
        label: Option<String>,
        series: Option<String>,
        x: Option<String>,
        y: Option<String>,
        err: Option<String>,
    },
    Table {
        path: PathBuf,
        series: Option<String>,
        /// Column overrides (`xcol:`, `ycol:`, `errcol:`).
        cols: [Option<String>; 3],
    },
    Fit(PathBuf),
    Slope(f64),
}

const TOKENS: [&str; 14] = [
    "panel:", "label:", "series:", "x:", "y:", "err:", "xlabel:", "ylabel:", "fit:", "slope:",
    "table:", "xcol:", "ycol:", "errcol:",
];

/// Splits ITEMS into panels. An item starting with `./` is always a file.
fn parse_items(items: &[String]) -> Result<Vec<PanelItems>> {
    let mut panels: Vec<PanelItems> = Vec::new();
    let mut cur = PanelItems::default();
    let mut started = false;
    let (mut label, mut series) = (None::<String>, None::<String>);
    let (mut x, mut y, mut err) = (None::<String>, None::<String>, None::<String>);
    let mut cols: [Option<String>; 3] = [None, None, None];
    for item in items {
        let (key, rest) = match item.split_once(':') {
            Some((k, r)) if TOKENS.contains(&format!("{k}:").as_str()) => (k, r),
            _ => ("", item.as_str()),
        };
        match key {
            "panel" => {
                if started {
                    panels.push(std::mem::take(&mut cur));
                }
                started = true;
                cur.title = Some(rest.to_owned());
                // A new panel starts from the command-line defaults.
                (label, series, x, y, err) = (None, None, None, None, None);
                cols = [None, None, None];
            }
            "label" => label = Some(rest.to_owned()),
            "series" => series = Some(rest.to_owned()),
            "x" => x = Some(rest.to_owned()),
            "y" => y = Some(rest.to_owned()),
            "err" => err = Some(rest.to_owned()),
            "xlabel" => cur.x_label = Some(rest.to_owned()),
            "ylabel" => cur.y_label = Some(rest.to_owned()),
            "fit" => cur.entries.push(Entry::Fit(PathBuf::from(rest))),
            "slope" => {
                let b: f64 = rest.parse().map_err(|_| {
                    Error::usage(format!("`{item}`: expected slope:NUMBER, e.g. slope:-0.5"))
                })?;
                cur.entries.push(Entry::Slope(b));
            }
            "xcol" => cols[0] = Some(rest.to_owned()),
            "ycol" => cols[1] = Some(rest.to_owned()),
            "errcol" => cols[2] = Some(rest.to_owned()),
            "table" => cur.entries.push(Entry::Table {
                path: PathBuf::from(rest),
                series: series.clone(),
                cols: cols.clone(),
            }),
            _ => {
                started = true;
                cur.entries.push(Entry::File {
                    path: PathBuf::from(rest),
                    label: label.take(),
                    series: series.clone(),
                    x: x.clone(),
                    y: y.clone(),
                    err: err.clone(),
                });
            }
        }
    }
    if started || !cur.entries.is_empty() {
        panels.push(cur);
    }
    if panels.iter().all(|p| p.entries.is_empty()) {
        return Err(Error::usage("no input files among the ITEMS"));
    }
    Ok(panels)
}

fn parse_range(s: &Option<String>, what: &str) -> Result<Option<(f64, f64)>> {
    let Some(s) = s else { return Ok(None) };
    let bad = || Error::usage(format!("--{what} `{s}`: expected LO:HI with LO < HI"));
    let (a, b) = s.split_once(':').ok_or_else(bad)?;
    let a: f64 = a.trim().parse().map_err(|_| bad())?;
    let b: f64 = b.trim().parse().map_err(|_| bad())?;
    if a.partial_cmp(&b) != Some(std::cmp::Ordering::Less) {
        return Err(bad());
    }
    Ok(Some((a, b)))
}

fn new_provenance(kind: &str, fig: &FigArgs) -> Provenance {
    Provenance::new(kind, fig.title.clone(), fig.caption.clone())
}

fn finish(
    fig_args: &FigArgs,
    mut prov: Provenance,
    fig: &impl crate::render::Figure,
) -> Result<Written> {
    prov.title = fig_args.title.clone();
    write_figure(fig, &fig_args.output, &prov)
}

// ---------------------------------------------------------------- heatmap

pub fn heatmap(a: HeatmapArgs) -> Result<Written> {
    let mut prov = new_provenance("heatmap", &a.fig);
    let cols = HeatColumns {
        t: &a.t_col,
        grain: &a.grain_col,
        value: &a.value_col,
    };
    let mut files = Vec::new();
    let mut label = None;
    for item in &a.items {
        if let Some(l) = item
            .strip_prefix("label:")
            .or_else(|| item.strip_prefix("panel:"))
        {
            label = Some(l.to_owned());
        } else {
            files.push((PathBuf::from(item), label.take()));
        }
    }
    if files.is_empty() {
        return Err(Error::usage("heatmap: no input files"));
    }
    let pick = |v: &[f64], i: usize, what: &str| -> Result<Option<f64>> {
        match v.len() {
            0 => Ok(None),
            1 => Ok(Some(v[0])),
            n if n == files.len() => Ok(Some(v[i])),
            n => Err(Error::usage(format!(
                "--{what}: {n} values for {} panels (give one, or one per panel)",
                files.len()
            ))),
        }
    };
    let mut panels = Vec::new();
    for (i, (path, label)) in files.iter().enumerate() {
        let (src, mut panel) = load_panel(
            path,
            &cols,
            a.bins.max(1),
            pick(&a.t_min_us, i, "t-min-us")?,
            pick(&a.t_max_us, i, "t-max-us")?,
            a.agg,
        )?;
        panel.title = label.clone().unwrap_or_else(|| src.label(a.fig.label_from));
        prov.add_input(src.record());
        panels.push(panel);
    }
    let (auto_lo, auto_hi) = Heatmap::auto_range(&panels, a.decades);
    let log_hi = match a.vmax {
        Some(v) if v > 0.0 => v.log10(),
        Some(v) => return Err(Error::usage(format!("--vmax {v}: must be > 0"))),
        None => auto_hi,
    };
    let log_lo = match a.vmin {
        Some(v) if v > 0.0 => v.log10(),
        Some(v) => return Err(Error::usage(format!("--vmin {v}: must be > 0"))),
        None => log_hi - (auto_hi - auto_lo),
    };
    if log_lo >= log_hi {
        return Err(Error::usage("--vmin must be below --vmax"));
    }
    let n = panels.len();
    let fig = Heatmap {
        title: a.fig.title.clone(),
        panels,
        letters: style::letters(a.fig.letters.as_deref(), n),
        cols: a.fig.cols,
        panel_size: (a.fig.panel_width, a.fig.panel_height),
        time_unit: a.time_unit,
        log_lo,
        log_hi,
        colormap: a.colormap,
        value_label: a.colorbar_label.clone(),
        grain_label: a.grain_label.clone(),
    };
    finish(&a.fig, prov, &fig)
}

// ---------------------------------------------------------------- lines

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineKind {
    Series,
    Kappa,
    Spectrum,
    Hist,
}

impl LineKind {
    fn name(self) -> &'static str {
        match self {
            LineKind::Series => "series",
            LineKind::Kappa => "kappa",
            LineKind::Spectrum => "spectrum",
            LineKind::Hist => "hist",
        }
    }
    fn columns(self) -> (&'static str, &'static str) {
        match self {
            LineKind::Series => ("t_us", "vmax_mm_per_us"),
            LineKind::Kappa => ("t_end_us", "kappa"),
            LineKind::Spectrum => ("frequency_hz", "dct_mm2_per_us2"),
            LineKind::Hist => ("v_mid_mm_per_us", "density_per_mm_per_us"),
        }
    }
    fn scales(self) -> (Scale, Scale) {
        match self {
            LineKind::Kappa => (Scale::Log, Scale::Log),
            _ => (Scale::Lin, Scale::Lin),
        }
    }
}

/// An axis label for a column, with its unit.
fn column_label(col: &str, time_unit: TimeUnit) -> String {
    match col {
        c if c.ends_with("_us") && c.starts_with('t') => time_unit.label().to_owned(),
        "vmax_mm_per_us" => "|v_max| (mm/µs)".into(),
        "kappa" => "κ(t)".into(),
        "sigma_k" => "σ_K".into(),
        "frequency_hz" => "f (Hz)".into(),
        "dct_mm2_per_us2" => "DCT of v² (mm²/µs²)".into(),
        "power" => "DCT² (mm⁴/µs⁴)".into(),
        "v_mid_mm_per_us" => "v (mm/µs)".into(),
        "density_per_mm_per_us" => "probability density (µs/mm)".into(),
        "count" => "count".into(),
        other => other.to_owned(),
    }
}

pub fn lines(kind: LineKind, a: LineArgs) -> Result<Written> {
    let mut prov = new_provenance(kind.name(), &a.fig);
    let (dx, dy) = kind.columns();
    let x_col = a.x_col.clone().unwrap_or_else(|| dx.to_owned());
    let y_col = a.y_col.clone().unwrap_or_else(|| dy.to_owned());
    let (sx, sy) = kind.scales();
    let x_log = a.x_scale.unwrap_or(sx) == Scale::Log;
    let y_log = a.y_scale.unwrap_or(sy) == Scale::Log;
    let x_factor = if x_col.ends_with("_us") {
        a.time_unit.per_us()
    } else {
        1.0
    };
    let mark = if kind == LineKind::Hist {
        Mark::Steps
    } else {
        Mark::Line
    };
    let mut panels = Vec::new();
    for items in parse_items(&a.items)? {
        let mut panel = Panel {
            title: items.title.clone().unwrap_or_default(),
            x_label: items
                .x_label
                .clone()
                .or(a.x_label.clone())
                .unwrap_or_else(|| column_label(&x_col, a.time_unit)),
            y_label: items
                .y_label
                .clone()
                .or(a.y_label.clone())
                .unwrap_or_else(|| column_label(&y_col, a.time_unit)),
            x_log,
            y_log,
            x_range: parse_range(&a.x_range, "x-range")?,
            y_range: parse_range(&a.y_range, "y-range")?,
            series: Vec::new(),
        };
        let mut n_curves = 0;
        for e in &items.entries {
            match e {
                Entry::File { path, label, .. } => {
                    let (src, cols) = read_columns(path, &[&x_col, &y_col])?;
                    if cols[0].is_empty() {
                        return Err(Error::input(path, "the table has no rows"));
                    }
                    let x: Vec<f64> = cols[0].iter().map(|v| v * x_factor).collect();
                    let (x, y) = if kind == LineKind::Hist {
                        (x, cols[1].clone())
                    } else {
                        decimate(&x, &cols[1], a.max_points)
                    };
                    let label = label.clone().unwrap_or_else(|| src.label(a.fig.label_from));
                    let mut s = Series::new(Some(label), x, y, mark);
                    s.color = Some(n_curves);
                    n_curves += 1;
                    prov.add_input(src.record());
                    panel.series.push(s);
                }
                Entry::Table { path, .. } => {
                    return Err(Error::usage(format!(
                        "table:{}: only scatter and means take table: items",
                        path.display()
                    )));
                }
                Entry::Fit(_) | Entry::Slope(_) => {}
            }
        }
        add_overlays(&mut panel, &items, x_factor, &mut prov)?;
        panels.push(panel);
    }
    let mut fig = XyFigure::new(a.fig.title.clone(), panels, a.fig.cols);
    fig.letters = style::letters(a.fig.letters.as_deref(), fig.panels.len());
    fig.panel_size = (a.fig.panel_width, a.fig.panel_height);
    finish(&a.fig, prov, &fig)
}

/// Adds `fit:` curves and `slope:` guides to a panel whose data is loaded.
fn add_overlays(
    panel: &mut Panel,
    items: &PanelItems,
    x_factor: f64,
    prov: &mut Provenance,
) -> Result<()> {
    // Data extent (x in plotted units) of the non-overlay series.
    let data: Vec<(f64, f64)> = panel
        .series
        .iter()
        .flat_map(|s| s.x.iter().copied().zip(s.y.iter().copied()))
        .filter(|&(x, y)| {
            x.is_finite() && y.is_finite() && (!panel.x_log || x > 0.0) && (!panel.y_log || y > 0.0)
        })
        .collect();
    let (xlo, xhi) = data
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &(x, _)| {
            (a.min(x), b.max(x))
        });
    let mut k = 0;
    for e in &items.entries {
        match e {
            Entry::Fit(path) => {
                let fit = Fit::open(path)?;
                let (lo, hi) = match fit.x_range() {
                    Some((a, b)) if b > a => (a * x_factor, b * x_factor),
                    _ if xhi > xlo => (xlo, xhi),
                    _ => {
                        return Err(Error::input(
                            path,
                            "no x range to draw the fit over (no `range` and no data in the panel)",
                        ));
                    }
                };
                // Evaluate in the fit's own x units.
                let (xs, ys) = fit.curve(lo / x_factor, hi / x_factor, 300, panel.x_log)?;
                let xs = xs.iter().map(|v| v * x_factor).collect();
                let mut s = Series::new(Some(fit.legend()), xs, ys, Mark::Fit);
                s.color = Some(7 - (k % 2));
                k += 1;
                prov.add_input(crate::render::InputRecord {
                    path: path.display().to_string(),
                    run_name: fit
                        .doc
                        .pointer("/provenance/run/name")
                        .and_then(|v| v.as_str())
                        .map(str::to_owned),
                    stages: None,
                });
                panel.series.push(s);
            }
            Entry::Slope(b) => {
                if data.is_empty() || xhi.partial_cmp(&xlo) != Some(std::cmp::Ordering::Greater) {
                    return Err(Error::usage(format!(
                        "slope:{b}: the panel has no points to draw the guide through"
                    )));
                }
                if !(panel.x_log && panel.y_log) {
                    return Err(Error::usage(format!(
                        "slope:{b}: guide lines are for log–log panels"
                    )));
                }
                let n = data.len() as f64;
                let lx = data.iter().map(|p| p.0.log10()).sum::<f64>() / n;
                let ly = data.iter().map(|p| p.1.log10()).sum::<f64>() / n;
                let xs = vec![xlo, xhi];
                let ys = xs
                    .iter()
                    .map(|x: &f64| 10f64.powf(ly + b * (x.log10() - lx)))
                    .collect();
                let mut s = Series::new(
                    Some(format!("slope {}", crate::data::fmt_num(*b))),
                    xs,
                    ys,
                    Mark::Fit,
                );
                s.color = Some(6);
                panel.series.push(s);
            }
            _ => {}
        }
    }
    Ok(())
}

// ---------------------------------------------------------------- points

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PointKind {
    Scatter,
    Means,
}

/// An axis label for a value spec.
fn spec_label(spec: &str) -> String {
    let base = spec.trim_start_matches("abs:").trim_start_matches("neg:");
    let l = match base {
        "n" => "N".to_owned(),
        "dw" => "D_w (mm µs²/mg)".to_owned(),
        "d" => "D (mm µs²/mg)".to_owned(),
        "rho-dw" => "ρD_w ((mm/µs)⁻²)".to_owned(),
        "rho-d" => "ρD ((mm/µs)⁻²)".to_owned(),
        other => {
            let name = other
                .rsplit('/')
                .find(|s| !s.is_empty() && *s != "value")
                .unwrap_or(other);
            quantity_label(name).unwrap_or(name).to_owned()
        }
    };
    // Bars and signs go around the name, not the unit: |dI/dt| (mg mm/µs²).
    let (name, unit) = match l.split_once(" (") {
        Some((n, u)) => (n.to_owned(), format!(" ({u}")),
        None => (l.clone(), String::new()),
    };
    if spec.starts_with("abs:") {
        format!("|{name}|{unit}")
    } else if spec.starts_with("neg:") {
        format!("−{name}{unit}")
    } else {
        l
    }
}

/// Axis labels of the quantities chain-analyze and chain-fit report.
fn quantity_label(name: &str) -> Option<&'static str> {
    Some(match name {
        "sigma_us" => "σ (µs)",
        "tau_star_us" => "τ* (µs)",
        "r_squared" => "R²",
        "kappa_final" => "κ(t → ∞)",
        "b" => "exponent b",
        "grain_grain_mean" => "grain–grain contacts",
        "grain_wall_mean" => "grain–wall contacts",
        "delta32_left_mm3_2" | "delta32_right_mm3_2" => "⟨δ^3/2⟩ (mm^3/2)",
        "impulse_slope_left_mg_mm_per_us2" | "impulse_slope_right_mg_mm_per_us2" => {
            "dI/dt (mg mm/µs²)"
        }
        "mean_force_left_mg_mm_per_us2" | "mean_force_right_mg_mm_per_us2" => {
            "mean wall force (mg mm/µs²)"
        }
        "kbt_mg_mm2_per_us2" => "k_BT (mg mm²/µs²)",
        "kinetic_from_t_mg_mm2_per_us2" => "N k_BT/2 (mg mm²/µs²)",
        "mean_kinetic_mg_mm2_per_us2" => "⟨Σ m v²/2⟩ (mg mm²/µs²)",
        "kinetic_ratio" => "N k_BT/2 ÷ ⟨Σ m v²/2⟩",
        "peak_frequency_hz" => "peak frequency (Hz)",
        "mean_kinetic_fraction" => "⟨K⟩/E",
        _ => return None,
    })
}

/// One collected point.
#[derive(Debug, Clone)]
struct Point {
    series: Option<String>,
    x: f64,
    y: f64,
    err: Option<f64>,
    input: String,
}

/// Evaluates the point of every file entry of a panel (and the rows of its
/// `table:` entries).
fn gather(
    items: &PanelItems,
    default_x: &str,
    default_y: Option<&str>,
    default_err: Option<&str>,
    table_cols: Option<(&str, &str, &str)>,
    prov: &mut Provenance,
) -> Result<Vec<Point>> {
    let mut out = Vec::new();
    for e in &items.entries {
        match e {
            Entry::File {
                path,
                series,
                x,
                y,
                err,
                ..
            } => {
                let src = Source::open(path)?;
                let xs = ValueSpec::parse(x.as_deref().unwrap_or(default_x))?;
                let ys = y.as_deref().or(default_y).ok_or_else(|| {
                    Error::usage("no y value: give --y SPEC or a y:SPEC item before the files")
                })?;
                let ys = ValueSpec::parse(ys)?;
                let es = err
                    .as_deref()
                    .or(default_err)
                    .map(ValueSpec::parse)
                    .transpose()?;
                out.push(Point {
                    series: series.clone(),
                    x: xs.eval(&src)?,
                    y: ys.eval(&src)?,
                    err: es.map(|s| s.eval(&src)).transpose()?,
                    input: path.display().to_string(),
                });
                prov.add_input(src.record());
            }
            Entry::Table { path, series, cols } => {
                let Some(defaults) = table_cols else {
                    return Err(Error::usage("table: items are not allowed here"));
                };
                let xc = cols[0].as_deref().unwrap_or(defaults.0);
                let yc = cols[1].as_deref().unwrap_or(defaults.1);
                let ec = cols[2].as_deref().unwrap_or(defaults.2);
                let reader = crate::data::open_table(path)?;
                let has_err = reader.schema().field_with_name(ec).is_ok();
                drop(reader);
                let names: Vec<&str> = if has_err {
                    vec![xc, yc, ec]
                } else {
                    vec![xc, yc]
                };
                // Null cells (a failed fit in a chain-fit sweep) drop the row.
                let (src, c) = crate::data::read_columns_nulls(path, &names, true)?;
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
                        input: path.display().to_string(),
                    });
                }
                prov.add_input(src.record());
            }
            _ => {}
        }
    }
    Ok(out)
}

pub fn points(kind: PointKind, a: PointArgs) -> Result<Written> {
    let name = match kind {
        PointKind::Scatter => "scatter",
        PointKind::Means => "means",
    };
    let mut prov = new_provenance(name, &a.fig);
    let x_log = a.x_scale.unwrap_or(Scale::Log) == Scale::Log;
    let y_log = a.y_scale.unwrap_or(match kind {
        PointKind::Scatter => Scale::Log,
        PointKind::Means => Scale::Lin,
    }) == Scale::Log;
    let mark = match kind {
        PointKind::Scatter => Mark::Points,
        PointKind::Means => Mark::PointsLine,
    };
    let mut panels = Vec::new();
    for items in parse_items(&a.items)? {
        let pts = gather(
            &items,
            &a.x,
            a.y.as_deref(),
            a.err.as_deref(),
            Some((&a.x_col, &a.y_col, &a.err_col)),
            &mut prov,
        )?;
        // The first input's y (x) spec or column names the axis by default.
        let first = |k: usize, spec: &Option<String>, col: &String| -> String {
            items
                .entries
                .iter()
                .find_map(|e| match e {
                    Entry::File { x, y, .. } => {
                        let own = if k == 0 { x } else { y };
                        own.clone().or(spec.clone())
                    }
                    Entry::Table { cols, .. } => Some(cols[k].clone().unwrap_or(col.clone())),
                    _ => None,
                })
                .unwrap_or_default()
        };
        let first_x = first(0, &Some(a.x.clone()), &a.x_col);
        let first_y = first(1, &a.y, &a.y_col);
        let mut panel = Panel {
            title: items.title.clone().unwrap_or_default(),
            x_label: items
                .x_label
                .clone()
                .or(a.x_label.clone())
                .unwrap_or_else(|| spec_label(&first_x)),
            y_label: items
                .y_label
                .clone()
                .or(a.y_label.clone())
                .unwrap_or_else(|| spec_label(&first_y)),
            x_log,
            y_log,
            x_range: parse_range(&a.x_range, "x-range")?,
            y_range: parse_range(&a.y_range, "y-range")?,
            series: Vec::new(),
        };
        // Group by series label, in order of first appearance.
        let mut order: Vec<Option<String>> = Vec::new();
        for p in &pts {
            if !order.contains(&p.series) {
                order.push(p.series.clone());
            }
        }
        for (i, label) in order.iter().enumerate() {
            let mut sel: Vec<&Point> = pts.iter().filter(|p| &p.series == label).collect();
            sel.sort_by(|a, b| a.x.total_cmp(&b.x));
            let mut s = Series::new(
                label.clone(),
                sel.iter().map(|p| p.x).collect(),
                sel.iter().map(|p| p.y).collect(),
                mark,
            );
            if sel.iter().any(|p| p.err.is_some()) {
                s.err = Some(sel.iter().map(|p| p.err.unwrap_or(0.0)).collect());
            }
            s.color = Some(i);
            panel.series.push(s);
        }
        add_overlays(&mut panel, &items, 1.0, &mut prov)?;
        panels.push(panel);
    }
    let mut fig = XyFigure::new(a.fig.title.clone(), panels, a.fig.cols);
    fig.letters = style::letters(a.fig.letters.as_deref(), fig.panels.len());
    fig.panel_size = (a.fig.panel_width, a.fig.panel_height);
    finish(&a.fig, prov, &fig)
}

// ---------------------------------------------------------------- collect

/// Key of the provenance a `collect` table carries.
pub const COLLECT_KEY: &str = "chain.report.collect";

pub fn collect(a: CollectArgs) -> Result<()> {
    use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray};
    use arrow_schema::{DataType, Field, Schema};
    use std::sync::Arc;

    let mut prov = Provenance::new("collect", None, None);
    let mut pts = Vec::new();
    for items in parse_items(&a.items)? {
        pts.extend(gather(
            &items,
            &a.x,
            a.y.as_deref(),
            a.err.as_deref(),
            None,
            &mut prov,
        )?);
    }
    pts.sort_by(|p, q| p.x.total_cmp(&q.x));
    let schema = Arc::new(Schema::new(vec![
        Field::new("x", DataType::Float64, false),
        Field::new("y", DataType::Float64, false),
        Field::new("err", DataType::Float64, false),
        Field::new("series", DataType::Utf8, false),
        Field::new("input", DataType::Utf8, false),
    ]));
    let cols: Vec<ArrayRef> = vec![
        Arc::new(Float64Array::from(
            pts.iter().map(|p| p.x).collect::<Vec<_>>(),
        )),
        Arc::new(Float64Array::from(
            pts.iter().map(|p| p.y).collect::<Vec<_>>(),
        )),
        Arc::new(Float64Array::from(
            pts.iter().map(|p| p.err.unwrap_or(0.0)).collect::<Vec<_>>(),
        )),
        Arc::new(StringArray::from(
            pts.iter()
                .map(|p| p.series.clone().unwrap_or_default())
                .collect::<Vec<_>>(),
        )),
        Arc::new(StringArray::from(
            pts.iter().map(|p| p.input.clone()).collect::<Vec<_>>(),
        )),
    ];
    let batch = RecordBatch::try_new(schema.clone(), cols).expect("columns match the schema");
    let target = chain_io::OutputTarget::parse(&a.output);
    let mut w =
        chain_io::TableWriter::create(&target, schema, chain_io::writer_properties(1 << 20))?;
    w.write(&batch)?;
    let mut meta = vec![(
        COLLECT_KEY.to_owned(),
        serde_json::json!({
            "tool": {"name": crate::render::TOOL, "version": crate::render::VERSION},
            "x": a.x, "y": a.y, "err": a.err,
            "inputs": prov.inputs,
        })
        .to_string(),
    )];
    // One run record, when all inputs share it, keeps the table self-explaining.
    let _ = &mut meta;
    w.finish(meta)?;
    Ok(())
}

/// Where a path is shown in messages.
pub fn show(p: &Path) -> String {
    p.display().to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(v: &[&str]) -> Vec<String> {
        v.iter().map(|x| (*x).to_owned()).collect()
    }

    #[test]
    fn items_split_into_panels() {
        let p = parse_items(&s(&[
            "panel:soft walls",
            "series:steel",
            "y:/sigma",
            "a.json",
            "b.json",
            "fit:f.json",
            "panel:homogeneous",
            "label:Steel",
            "c.parquet",
            "slope:-0.5",
        ]))
        .unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!(p[0].title.as_deref(), Some("soft walls"));
        assert_eq!(p[0].entries.len(), 3);
        match &p[0].entries[1] {
            Entry::File { series, y, .. } => {
                assert_eq!(series.as_deref(), Some("steel"));
                assert_eq!(y.as_deref(), Some("/sigma"));
            }
            e => panic!("{e:?}"),
        }
        match &p[1].entries[0] {
            Entry::File { label, .. } => assert_eq!(label.as_deref(), Some("Steel")),
            e => panic!("{e:?}"),
        }
        assert!(matches!(p[1].entries[1], Entry::Slope(b) if b == -0.5));
        // Without panel: tokens all files form one panel.
        assert_eq!(parse_items(&s(&["a", "b"])).unwrap().len(), 1);
        assert!(parse_items(&s(&["slope:x", "a"])).is_err());
        assert!(parse_items(&s(&["panel:x"])).is_err());
    }

    #[test]
    fn labels_from_specs() {
        assert_eq!(spec_label("rho-dw"), "ρD_w ((mm/µs)⁻²)");
        assert_eq!(spec_label("/parameters/sigma_us/value"), "σ (µs)");
        assert_eq!(spec_label("/parameters/custom/value"), "custom");
        assert_eq!(
            spec_label("abs:result:/impulse_slope_right_mg_mm_per_us2"),
            "|dI/dt| (mg mm/µs²)"
        );
        assert_eq!(spec_label("neg:/x"), "−x");
    }
}
