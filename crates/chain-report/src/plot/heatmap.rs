//! `heatmap`: space–time heatmaps of kinetic-energy density (Figs. 1, 2,
//! 9), one panel per ke-density table. Each table is read twice, streaming
//! (ranges, then bins), so memory stays small; the panels share one
//! logarithmic colour scale. The drawing is [`crate::draw::heat`].

use std::path::{Path, PathBuf};

use chain_io::NullPolicy;
use chain_io::pick::Source;
use chain_io::tables::ke_density;

use crate::draw::heat::{ColorMapName, HeatPanel, Heatmap};
use crate::draw::limits;
use crate::error::{Error, Result};
use crate::figure::{InputRecord, Provenance};
use crate::plot::{FigureOptions, Plot, bad_cell, check_column};
use crate::source::{label, open_table};
use crate::style::{self, TimeUnit};

/// What a time bin shows when it holds several samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Agg {
    /// The largest value (solitary-wave tracks stay visible).
    Max,
    /// The mean.
    Mean,
}

/// The columns a heatmap reads.
#[derive(Debug, Clone)]
pub struct HeatColumns {
    /// The time column, in µs.
    pub t: String,
    /// The grain column (whole numbers).
    pub grain: String,
    /// The column whose values the cells show.
    pub value: String,
}

impl Default for HeatColumns {
    fn default() -> Self {
        HeatColumns {
            t: ke_density::col::t_us.into(),
            grain: ke_density::col::grain.into(),
            value: ke_density::col::ke_norm.into(),
        }
    }
}

/// The heatmap kind and its options.
#[derive(Debug, Clone)]
pub struct HeatmapPlot {
    /// The columns read from each table.
    pub columns: HeatColumns,
    /// Time bins per panel (at most one per sample).
    pub bins: usize,
    /// What a bin shows when several samples fall in it.
    pub agg: Agg,
    /// The member of a per-member table (`--member M`): required there (a
    /// heatmap of every member's rows would silently take the maximum or
    /// the mean over members in each cell).
    pub member: Option<u32>,
    /// The unit the time axis is labelled in.
    pub time_unit: TimeUnit,
    /// Start of the time axis in µs: none, one for all panels, or one per panel.
    pub t_min_us: Vec<f64>,
    /// End of the time axis in µs: likewise.
    pub t_max_us: Vec<f64>,
    /// Bottom of the colour scale (default: `decades` below the top).
    pub vmin: Option<f64>,
    /// Top of the colour scale (default: the largest value, rounded up to a power of ten).
    pub vmax: Option<f64>,
    /// Decades the colour scale spans below its top, where `vmin` is not given.
    pub decades: f64,
    /// The colour map.
    pub colormap: ColorMapName,
    /// The colour bar's label.
    pub colorbar_label: String,
    /// The vertical axis' label.
    pub grain_label: String,
}

impl Default for HeatmapPlot {
    fn default() -> Self {
        HeatmapPlot {
            columns: HeatColumns::default(),
            bins: 600,
            agg: Agg::Max,
            member: None,
            time_unit: TimeUnit::Ms,
            t_min_us: Vec::new(),
            t_max_us: Vec::new(),
            vmin: None,
            vmax: None,
            decades: 6.0,
            colormap: ColorMapName::Viridis,
            colorbar_label: "kinetic energy / E".into(),
            grain_label: "grain".into(),
        }
    }
}

impl Plot for HeatmapPlot {
    type Data = Vec<HeatPanel>;
    type Figure = Heatmap;

    fn name(&self) -> &'static str {
        "heatmap"
    }

    /// ITEMS are tables, each one panel; `label:TITLE` (or `panel:TITLE`)
    /// before a table titles its panel.
    fn load(
        &self,
        items: &[String],
        fig: &FigureOptions,
        inputs: &mut Provenance,
    ) -> Result<Vec<HeatPanel>> {
        let mut files: Vec<(PathBuf, Option<String>)> = Vec::new();
        let mut title = None;
        for item in items {
            if let Some(l) = item
                .strip_prefix("label:")
                .or_else(|| item.strip_prefix("panel:"))
            {
                title = Some(l.to_owned());
            } else {
                files.push((PathBuf::from(item), title.take()));
            }
        }
        if files.is_empty() {
            return Err(Error::usage("heatmap: no input files"));
        }
        let per_panel = |v: &[f64], i: usize, what: &str| -> Result<Option<f64>> {
            let got = match v.len() {
                0 => None,
                1 => Some(v[0]),
                n if n == files.len() => Some(v[i]),
                n => {
                    return Err(Error::usage(format!(
                        "--{what}: {n} values for {} panels (give one, or one per panel)",
                        files.len()
                    )));
                }
            };
            if let Some(t) = got {
                limits::value(t).map_err(|e| Error::usage(format!("--{what} {e}")))?;
            }
            Ok(got)
        };
        let mut panels = Vec::new();
        for (i, (path, title)) in files.iter().enumerate() {
            let t_min = per_panel(&self.t_min_us, i, "t-min-us")?;
            let t_max = per_panel(&self.t_max_us, i, "t-max-us")?;
            if let (Some(a), Some(b)) = (t_min, t_max)
                && a >= b
            {
                return Err(Error::usage(format!(
                    "--t-min-us {a} is not below --t-max-us {b}"
                )));
            }
            let (source, mut panel) = load_panel(
                path,
                &self.columns,
                self.bins.max(1),
                t_min,
                t_max,
                self.agg,
                self.member,
            )?;
            panel.title = title
                .clone()
                .unwrap_or_else(|| label(&source, fig.label_from));
            inputs.add_input(InputRecord::of(&source));
            panels.push(panel);
        }
        Ok(panels)
    }

    fn draw(&self, panels: Vec<HeatPanel>, fig: &FigureOptions) -> Result<Heatmap> {
        if !(self.decades.is_finite() && self.decades <= limits::MAX_DECADES) {
            return Err(Error::usage(format!(
                "--decades {}: expected a number of decades up to {}",
                chain_io::numfmt::compact(self.decades),
                limits::MAX_DECADES
            )));
        }
        let (auto_lo, auto_hi) = Heatmap::auto_range(&panels, self.decades);
        let log10_of = |v: Option<f64>, what: &str| match v {
            Some(v) if v > 0.0 && v.is_finite() => Ok(Some(v.log10())),
            Some(v) => Err(Error::usage(format!(
                "--{what} {}: must be a finite number > 0",
                chain_io::numfmt::compact(v)
            ))),
            None => Ok(None),
        };
        let log_hi = log10_of(self.vmax, "vmax")?.unwrap_or(auto_hi);
        let log_lo = log10_of(self.vmin, "vmin")?.unwrap_or(log_hi - (auto_hi - auto_lo));
        if log_lo >= log_hi {
            return Err(Error::usage("--vmin must be below --vmax"));
        }
        let n = panels.len();
        Ok(Heatmap {
            title: fig.title.clone(),
            panels,
            letters: style::letters(fig.letters.as_deref(), n),
            cols: fig.cols,
            panel_size: fig.panel_size,
            time_unit: self.time_unit,
            log_lo,
            log_hi,
            colormap: self.colormap,
            value_label: self.colorbar_label.clone(),
            grain_label: self.grain_label.clone(),
        })
    }
}

/// The ensemble's member column (`chain_io::tables`' spelling).
const MEMBER_COLUMN: &str = "member";

/// The largest grain index (in magnitude) a heatmap reads.
const MAX_GRAIN: f64 = 1e9;
/// The most cells (grains × time bins) of one panel.
const MAX_CELLS: usize = 10_000_000;

/// Reads a ke-density table into a panel of at most `bins` time bins over
/// `[t_min, t_max]` (default: the file's range), in two streaming passes:
/// `scan_ranges` finds the times and grains, `bin_values` fills the
/// cells.
pub fn load_panel(
    path: &Path,
    cols: &HeatColumns,
    bins: usize,
    t_min: Option<f64>,
    t_max: Option<f64>,
    agg: Agg,
    member: Option<u32>,
) -> Result<(Source, HeatPanel)> {
    if path.as_os_str() == "-" {
        return Err(Error::input(
            path,
            "heatmap reads its input twice (ranges, then bins): give a file, not standard input",
        ));
    }
    let reader = open_table(path)?;
    let source = Source::from_reader(&reader)?;
    let names = [cols.t.as_str(), cols.grain.as_str(), cols.value.as_str()];
    reader.require_numeric(&names)?;
    let pick = MemberPick::of(&reader, path, &names, member)?;
    let scan = scan_ranges(reader, path, cols, pick, (t_min, t_max))?;
    check_members(path, &scan, member)?;
    let grid = Grid::of(path, &scan, bins, t_min, t_max)?;
    let cells = bin_values(path, cols, pick, &grid)?.cells(agg, &grid);
    Ok((
        source,
        HeatPanel {
            title: String::new(),
            t0_us: grid.t0,
            t1_us: grid.t1,
            g0: grid.g0,
            g1: grid.g1,
            bins: grid.bins,
            cells,
        },
    ))
}

/// Which rows a panel reads: an ensemble's table (one with a `member`
/// column) has its member column read too and one member kept; a table of
/// one run has no member to choose.
#[derive(Debug, Clone, Copy)]
struct MemberPick {
    /// Whether the table has a `member` column (not already one of the
    /// heatmap's own columns).
    has_member: bool,
    /// The member asked for (`--member M`).
    member: Option<u32>,
}

impl MemberPick {
    /// The pick for the table `reader`, refusing `--member` on a table of
    /// one run.
    fn of(
        reader: &chain_io::TableReader,
        path: &Path,
        names: &[&str],
        member: Option<u32>,
    ) -> Result<MemberPick> {
        let has_member = reader.schema().field_with_name(MEMBER_COLUMN).is_ok()
            && !names.contains(&MEMBER_COLUMN);
        if !has_member && let Some(m) = member {
            return Err(Error::usage(format!(
                "--member {m}: {} has no `member` column (one run)",
                crate::error::show_path(path)
            )));
        }
        Ok(MemberPick { has_member, member })
    }

    /// Whether a row of member `m` is skipped (another member was asked for).
    fn skips(self, m: u32) -> bool {
        self.has_member && self.member.is_some_and(|want| want != m)
    }
}

/// What the first pass finds: the members present, and the span of times
/// and grains of the rows kept (the chosen member, within the time range).
struct Scan {
    /// The members in order of first appearance (empty for one run).
    members: Vec<u32>,
    /// The earliest and latest time kept.
    lo: f64,
    hi: f64,
    /// The smallest and largest grain index kept.
    g0: i64,
    g1: i64,
    /// How many distinct times the kept rows hold (a new one each time t
    /// changes from one row to the next).
    distinct: usize,
}

/// Pass 1: the times and grain indices (each grain a whole number within
/// ±[`MAX_GRAIN`]) of the rows of the chosen member within `[t_min, t_max]`.
fn scan_ranges(
    reader: chain_io::TableReader,
    path: &Path,
    cols: &HeatColumns,
    pick: MemberPick,
    (t_min, t_max): (Option<f64>, Option<f64>),
) -> Result<Scan> {
    let names: Vec<&str> = [cols.t.as_str(), cols.grain.as_str()]
        .into_iter()
        .chain(pick.has_member.then_some(MEMBER_COLUMN))
        .collect();
    let mut scan = Scan {
        members: Vec::new(),
        lo: f64::INFINITY,
        hi: f64::NEG_INFINITY,
        g0: i64::MAX,
        g1: i64::MIN,
        distinct: 0,
    };
    let mut last = f64::NAN;
    let mut row = 0usize;
    reader.for_each_f64_batch(&names, NullPolicy::Refuse, |c| {
        check_column(path, &cols.t, &c[0], row)?;
        check_grains(path, &cols.grain, &c[1], row)?;
        row += c[0].len();
        for (i, (&t, &g)) in c[0].iter().zip(&c[1]).enumerate() {
            if pick.has_member {
                let m = c[2][i] as u32;
                if !scan.members.contains(&m) {
                    scan.members.push(m);
                }
                if pick.skips(m) {
                    continue;
                }
            }
            if t_min.is_some_and(|m| t < m) || t_max.is_some_and(|m| t > m) {
                continue;
            }
            if t != last {
                scan.distinct += 1;
                last = t;
            }
            scan.lo = scan.lo.min(t);
            scan.hi = scan.hi.max(t);
            scan.g0 = scan.g0.min(g as i64);
            scan.g1 = scan.g1.max(g as i64);
        }
        Ok(())
    })?;
    Ok(scan)
}

/// Refuses a batch's grain value that is not a whole number within
/// ±[`MAX_GRAIN`], naming its row (`first_row` is the batch's first).
fn check_grains(
    path: &Path,
    column: &str,
    grains: &[f64],
    first_row: usize,
) -> chain_io::Result<()> {
    for (i, &g) in grains.iter().enumerate() {
        if !(g.is_finite() && g.fract() == 0.0 && g.abs() <= MAX_GRAIN) {
            let problem = format!(
                "{}, expected a grain index (a whole number within ±{MAX_GRAIN:e})",
                chain_io::numfmt::compact(g)
            );
            return Err(bad_cell(path, column, first_row + i, &problem));
        }
    }
    Ok(())
}

/// Refuses a table of several members without `--member`, a member the
/// table lacks, and a choice that keeps no rows.
fn check_members(path: &Path, scan: &Scan, member: Option<u32>) -> Result<()> {
    if member.is_none() && scan.members.len() > 1 {
        return Err(Error::input(
            path,
            format!(
                "a table of {} members: a heatmap draws one run; choose it with --member M",
                scan.members.len()
            ),
        ));
    }
    if let Some(m) = member
        && !scan.members.contains(&m)
    {
        return Err(Error::input(
            path,
            format!("--member {m}: no rows of member {m} in column `member`"),
        ));
    }
    if scan.distinct == 0 {
        return Err(Error::input(
            path,
            "no rows in the chosen time range: nothing to draw",
        ));
    }
    Ok(())
}

/// The panel's cells: time bins of `width` µs from `t0` to `t1`, one row
/// per grain from `g0` to `g1`.
struct Grid {
    t0: f64,
    t1: f64,
    g0: i64,
    g1: i64,
    /// Time bins: at most the number asked for, and at most one per
    /// distinct time.
    bins: usize,
    /// Grains, `g1 - g0 + 1`.
    rows: usize,
    width: f64,
}

impl Grid {
    /// The grid over `[t_min, t_max]` (default: the scanned range), refusing
    /// grain spans that are not a per-grain table's and grids of more than
    /// [`MAX_CELLS`] cells.
    fn of(
        path: &Path,
        scan: &Scan,
        bins: usize,
        t_min: Option<f64>,
        t_max: Option<f64>,
    ) -> Result<Grid> {
        let t0 = t_min.unwrap_or(scan.lo);
        let t1 = t_max.unwrap_or(scan.hi);
        // One time only (or a span too narrow to draw): a 1 µs wide panel, or
        // wider where 1 µs is below what the bounds resolve.
        let t1 = if limits::too_narrow(t0, t1) {
            t0 + 1f64.max(t0.abs() * 1e-9)
        } else {
            t1
        };
        let (g0, g1) = (scan.g0, scan.g1);
        if g1 - g0 > 100_000 {
            return Err(Error::input(
                path,
                format!("grain indices span {g0}..{g1}: not a per-grain table?"),
            ));
        }
        let bins = bins.min(scan.distinct).max(1);
        let rows = (g1 - g0 + 1) as usize;
        if rows * bins > MAX_CELLS {
            return Err(Error::input(
                path,
                format!(
                    "{rows} grains × {bins} time bins: more than {MAX_CELLS} cells; give fewer --bins"
                ),
            ));
        }
        let width = (t1 - t0) / bins as f64;
        Ok(Grid {
            t0,
            t1,
            g0,
            g1,
            bins,
            rows,
            width,
        })
    }
}

/// Each cell's samples: their sum, count and largest value (NaN: none).
struct Bins {
    sum: Vec<f64>,
    count: Vec<u32>,
    best: Vec<f64>,
}

/// Pass 2: every value of the chosen member inside the grid, added to its
/// cell.
fn bin_values(path: &Path, cols: &HeatColumns, pick: MemberPick, grid: &Grid) -> Result<Bins> {
    let mut names = vec![cols.t.as_str(), cols.grain.as_str(), cols.value.as_str()];
    if pick.has_member {
        names.push(MEMBER_COLUMN);
    }
    let cells = grid.rows * grid.bins;
    let mut out = Bins {
        sum: vec![0.0f64; cells],
        count: vec![0u32; cells],
        best: vec![f64::NAN; cells],
    };
    let Grid {
        t0,
        t1,
        g0,
        g1,
        bins,
        width,
        ..
    } = *grid;
    let mut row = 0usize;
    open_table(path)?.for_each_f64_batch(&names, NullPolicy::Refuse, |c| {
        check_column(path, &cols.value, &c[2], row)?;
        row += c[2].len();
        for (i, ((&t, &g), &v)) in c[0].iter().zip(&c[1]).zip(&c[2]).enumerate() {
            if pick.has_member && pick.skips(c[3][i] as u32) {
                continue;
            }
            let g = g as i64;
            if t < t0 || t > t1 || g < g0 || g > g1 {
                continue;
            }
            let b = (((t - t0) / width) as usize).min(bins - 1);
            let i = (g - g0) as usize * bins + b;
            out.sum[i] += v;
            out.count[i] += 1;
            if out.best[i].is_nan() || v > out.best[i] {
                out.best[i] = v;
            }
        }
        Ok(())
    })?;
    Ok(out)
}

impl Bins {
    /// The cells as `agg` shows them; a bin that caught no sample (uneven
    /// sampling) repeats the previous one in its row.
    fn cells(self, agg: Agg, grid: &Grid) -> Vec<f64> {
        let mut cells: Vec<f64> = match agg {
            Agg::Max => self.best,
            Agg::Mean => self
                .sum
                .iter()
                .zip(&self.count)
                .map(|(&s, &n)| if n > 0 { s / f64::from(n) } else { f64::NAN })
                .collect(),
        };
        let bins = grid.bins;
        for r in 0..grid.rows {
            for b in 1..bins {
                if cells[r * bins + b].is_nan() {
                    cells[r * bins + b] = cells[r * bins + b - 1];
                }
            }
        }
        cells
    }
}
