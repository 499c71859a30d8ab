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
    pub t: String,
    pub grain: String,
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
    pub columns: HeatColumns,
    /// Time bins per panel (at most one per sample).
    pub bins: usize,
    pub agg: Agg,
    /// The member of a per-member table (`--member M`): required there (a
    /// heatmap of every member's rows would silently take the maximum or
    /// the mean over members in each cell).
    pub member: Option<u32>,
    pub time_unit: TimeUnit,
    /// Start of the time axis in µs: none, one for all panels, or one per panel.
    pub t_min_us: Vec<f64>,
    /// End of the time axis in µs: likewise.
    pub t_max_us: Vec<f64>,
    /// Bottom of the colour scale (default: `decades` below the top).
    pub vmin: Option<f64>,
    /// Top of the colour scale (default: the largest value, rounded up to a power of ten).
    pub vmax: Option<f64>,
    pub decades: f64,
    pub colormap: ColorMapName,
    pub colorbar_label: String,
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
/// `[t_min, t_max]` (default: the file's range), in two streaming passes.
pub fn load_panel(
    path: &Path,
    cols: &HeatColumns,
    bins: usize,
    t_min: Option<f64>,
    t_max: Option<f64>,
    agg: Agg,
    member: Option<u32>,
) -> Result<(Source, HeatPanel)> {
    let mut names = vec![cols.t.as_str(), cols.grain.as_str(), cols.value.as_str()];
    if path.as_os_str() == "-" {
        return Err(Error::input(
            path,
            "heatmap reads its input twice (ranges, then bins): give a file, not standard input",
        ));
    }
    // Pass 1: ranges and the number of distinct times.
    let reader = open_table(path)?;
    let source = Source::from_reader(&reader)?;
    reader.require_numeric(&names)?;
    // An ensemble's table: the member column read too, one member kept.
    let has_member =
        reader.schema().field_with_name(MEMBER_COLUMN).is_ok() && !names.contains(&MEMBER_COLUMN);
    if has_member {
        names.push(MEMBER_COLUMN);
    } else if let Some(m) = member {
        return Err(Error::usage(format!(
            "--member {m}: {} has no `member` column (one run)",
            crate::error::show_path(path)
        )));
    }
    let pass1: Vec<&str> = [names[0], names[1]]
        .into_iter()
        .chain(has_member.then_some(MEMBER_COLUMN))
        .collect();
    let mut members: Vec<u32> = Vec::new();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut g0, mut g1) = (i64::MAX, i64::MIN);
    let mut distinct = 0usize;
    let mut last = f64::NAN;
    let mut row = 0usize;
    reader.for_each_f64_batch(&pass1, NullPolicy::Refuse, |c| {
        check_column(path, &cols.t, &c[0], row)?;
        for (i, &g) in c[1].iter().enumerate() {
            if !(g.is_finite() && g.fract() == 0.0 && g.abs() <= MAX_GRAIN) {
                let problem = format!(
                    "{}, expected a grain index (a whole number within ±{MAX_GRAIN:e})",
                    chain_io::numfmt::compact(g)
                );
                return Err(bad_cell(path, &cols.grain, row + i, &problem));
            }
        }
        row += c[0].len();
        for (i, (&t, &g)) in c[0].iter().zip(&c[1]).enumerate() {
            if has_member {
                let m = c[2][i] as u32;
                if !members.contains(&m) {
                    members.push(m);
                }
                if member.is_some_and(|want| want != m) {
                    continue;
                }
            }
            if t_min.is_some_and(|m| t < m) || t_max.is_some_and(|m| t > m) {
                continue;
            }
            if t != last {
                distinct += 1;
                last = t;
            }
            lo = lo.min(t);
            hi = hi.max(t);
            g0 = g0.min(g as i64);
            g1 = g1.max(g as i64);
        }
        Ok(())
    })?;
    if member.is_none() && members.len() > 1 {
        return Err(Error::input(
            path,
            format!(
                "a table of {} members: a heatmap draws one run; choose it with --member M",
                members.len()
            ),
        ));
    }
    if let Some(m) = member
        && !members.contains(&m)
    {
        return Err(Error::input(
            path,
            format!("--member {m}: no rows of member {m} in column `member`"),
        ));
    }
    if distinct == 0 {
        return Err(Error::input(
            path,
            "no rows in the chosen time range: nothing to draw",
        ));
    }
    let t0 = t_min.unwrap_or(lo);
    let t1 = t_max.unwrap_or(hi);
    // One time only (or a span too narrow to draw): a 1 µs wide panel, or
    // wider where 1 µs is below what the bounds resolve.
    let t1 = if limits::too_narrow(t0, t1) {
        t0 + 1f64.max(t0.abs() * 1e-9)
    } else {
        t1
    };
    if g1 - g0 > 100_000 {
        return Err(Error::input(
            path,
            format!("grain indices span {g0}..{g1}: not a per-grain table?"),
        ));
    }
    // Pass 2: the bins.
    let bins = bins.min(distinct).max(1);
    let rows = (g1 - g0 + 1) as usize;
    if rows * bins > MAX_CELLS {
        return Err(Error::input(
            path,
            format!(
                "{rows} grains × {bins} time bins: more than {MAX_CELLS} cells; give fewer --bins"
            ),
        ));
    }
    let mut sum = vec![0.0f64; rows * bins];
    let mut count = vec![0u32; rows * bins];
    let mut best = vec![f64::NAN; rows * bins];
    let width = (t1 - t0) / bins as f64;
    let mut row = 0usize;
    open_table(path)?.for_each_f64_batch(&names, NullPolicy::Refuse, |c| {
        check_column(path, &cols.value, &c[2], row)?;
        row += c[2].len();
        for (i, ((&t, &g), &v)) in c[0].iter().zip(&c[1]).zip(&c[2]).enumerate() {
            if has_member && member.is_some_and(|want| c[3][i] as u32 != want) {
                continue;
            }
            let g = g as i64;
            if t < t0 || t > t1 || g < g0 || g > g1 {
                continue;
            }
            let b = (((t - t0) / width) as usize).min(bins - 1);
            let i = (g - g0) as usize * bins + b;
            sum[i] += v;
            count[i] += 1;
            if best[i].is_nan() || v > best[i] {
                best[i] = v;
            }
        }
        Ok(())
    })?;
    let mut cells: Vec<f64> = match agg {
        Agg::Max => best,
        Agg::Mean => sum
            .iter()
            .zip(&count)
            .map(|(&s, &n)| if n > 0 { s / f64::from(n) } else { f64::NAN })
            .collect(),
    };
    // Bins that caught no sample (uneven sampling) repeat the previous one.
    for r in 0..rows {
        for b in 1..bins {
            if cells[r * bins + b].is_nan() {
                cells[r * bins + b] = cells[r * bins + b - 1];
            }
        }
    }
    Ok((
        source,
        HeatPanel {
            title: String::new(),
            t0_us: t0,
            t1_us: t1,
            g0,
            g1,
            bins,
            cells,
        },
    ))
}
