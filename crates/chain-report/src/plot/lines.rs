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

pub use super::decimate::{decimate, decimate_indices};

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
    /// What a per-member table draws when no `--member`/`--mean`/
    /// `--members` is given: `series` draws the mean ± 1 sd; the other
    /// kinds refuse the table (one line through every member's rows would
    /// be a zig-zag that looks like data).
    const MEAN_BY_DEFAULT: bool = false;
}

/// Which rows of a table with a `member` column (an ensemble's, one row
/// per member per x) a figure draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Members {
    /// One member's rows (`--member M`).
    One(u32),
    /// The mean over the members at every x, with a band of ± one
    /// standard deviation (ddof 1) across them (`--mean`).
    Mean,
    /// One line per member (`--members`).
    Each,
}

/// The ensemble's member column and a ke-density table's grain column.
const MEMBER_COLUMN: &str = "member";
const GRAIN_COLUMN: &str = "grain";

/// Options of the line kinds.
#[derive(Debug, Clone)]
pub struct LineOptions {
    /// x column (default: the kind's).
    pub x_col: Option<String>,
    /// y column (default: the kind's).
    pub y_col: Option<String>,
    /// Unit of the time axis when the x column is in µs (`*_us`).
    pub time_unit: TimeUnit,
    /// Scales, labels and ranges of the axes, over the kind's defaults.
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
    /// Which members of a per-member table (`None`: the kind's default,
    /// [`LineKind::MEAN_BY_DEFAULT`]).
    pub members: Option<Members>,
    /// The grain of a table with one row per grain and x (`--grain G`):
    /// required there, refused elsewhere.
    pub grain: Option<u32>,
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
            members: None,
            grain: None,
        }
    }
}

/// A line kind with its options: the [`Plot`].
#[derive(Debug, Clone)]
pub struct Lines<K> {
    /// The kind: its columns, axes and marks.
    pub kind: K,
    /// The command line's options.
    pub options: LineOptions,
}

/// One panel's curves as read (x already in the axis' unit, thinned), and
/// its overlays.
#[derive(Debug, Clone)]
pub struct LinePanel {
    /// The panel's items as given.
    pub items: PanelItems,
    /// Its curves, one per table (or member), in order.
    pub curves: Vec<Curve>,
    /// Its fits, slopes and predictions, read.
    pub overlays: Vec<Overlay>,
}

/// One table's curve (or one member's, or the members' mean).
#[derive(Debug, Clone)]
pub struct Curve {
    /// The legend label: its table's (as `--label-from` says), with the
    /// member, or the members' mean, it shows.
    pub label: String,
    /// The run's `chain.run.name`, so that a fit of the same run is drawn
    /// in this curve's colour.
    pub run: Option<String>,
    /// x in the axis' unit.
    pub x: Vec<f64>,
    /// y, paired with `x` by position.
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

    /// One table's curves, labelled as `label_from` says: one, or one per
    /// member (`--members`), after the member and grain choices.
    fn read_curves(&self, path: &Path, label_from: LabelFrom) -> Result<(Source, Vec<Curve>)> {
        let (x_col, y_col) = self.columns();
        let reader = open_table(path)?;
        let source = Source::from_reader(&reader)?;
        let has = |c: &str| reader.schema().field_with_name(c).is_ok();
        let (has_member, has_grain) = (
            has(MEMBER_COLUMN) && x_col != MEMBER_COLUMN && y_col != MEMBER_COLUMN,
            has(GRAIN_COLUMN) && x_col != GRAIN_COLUMN && y_col != GRAIN_COLUMN,
        );
        let mut names: Vec<&str> = vec![&x_col, &y_col];
        if let Some(b) = &self.options.band_col {
            names.push(b);
        }
        let band_at = self.options.band_col.as_ref().map(|_| 2);
        let member_at = has_member.then(|| {
            names.push(MEMBER_COLUMN);
            names.len() - 1
        });
        let grain_at = has_grain.then(|| {
            names.push(GRAIN_COLUMN);
            names.len() - 1
        });
        let cols = reader.read_f64(&names, NullPolicy::Refuse)?;
        if cols[0].is_empty() {
            return Err(Error::input(path, "the table has no rows"));
        }
        for (i, name) in names.iter().enumerate() {
            check_column(path, name, &cols[i], 0)?;
        }
        let rows = self.chosen_rows(path, &cols, member_at, grain_at)?;
        let factor = self.x_factor() / self.clock_divisor(path, &source)?;
        let y_factor = self.kick_factor(path, &source)?;
        let base = label(&source, label_from);
        let run = source.run.as_ref().and_then(|r| r.name.clone());
        let curve = |suffix: Option<String>, x: Vec<f64>, y: Vec<f64>, band: Option<Vec<f64>>| {
            let label = suffix.map_or_else(|| base.clone(), |s| format!("{base}{s}"));
            self.scaled_curve(label, run.clone(), (factor, y_factor), (x, y, band))
        };
        let column = |at: usize, rows: &[usize]| rows.iter().map(|&i| cols[at][i]).collect();
        let curves = match rows {
            Chosen::One(rows) => vec![curve(
                None,
                column(0, &rows),
                column(1, &rows),
                band_at.map(|b| column(b, &rows)),
            )],
            Chosen::Each(groups) => groups
                .into_iter()
                .map(|(m, rows)| {
                    curve(
                        Some(format!(", member {m}")),
                        column(0, &rows),
                        column(1, &rows),
                        None,
                    )
                })
                .collect(),
            Chosen::Mean(groups) => {
                let (x, mean, sd) = members_mean(path, &x_col, &cols[0], &cols[1], &groups)?;
                vec![curve(
                    Some(format!(", mean of {} members ± 1 sd", groups.len())),
                    x,
                    mean,
                    Some(sd),
                )]
            }
        };
        Ok((source, curves))
    }

    /// A curve of the table's values `x`, `y` (and `band`) in the axes'
    /// units (`factor` on x, `y_factor` on y and the band), thinned where
    /// the kind thins.
    fn scaled_curve(
        &self,
        label: String,
        run: Option<String>,
        (factor, y_factor): (f64, f64),
        (x, y, band): (Vec<f64>, Vec<f64>, Option<Vec<f64>>),
    ) -> Curve {
        let x: Vec<f64> = x.iter().map(|v| v * factor).collect();
        let y: Vec<f64> = y.iter().map(|v| v * y_factor).collect();
        let band = band.map(|b| b.iter().map(|v| v.abs() * y_factor).collect::<Vec<f64>>());
        let keep = if K::THIN {
            decimate_indices(&y, self.options.max_points)
        } else {
            (0..x.len().min(y.len())).collect()
        };
        let pick = |v: &[f64]| keep.iter().map(|&i| v[i]).collect::<Vec<f64>>();
        Curve {
            label,
            run,
            x: pick(&x),
            y: pick(&y),
            band: band.as_deref().map(pick),
        }
    }

    /// The rows to draw: one member's (or all, for a table of one member),
    /// every member's apart, or every member's for their mean; of one grain
    /// where the table has several per x.
    fn chosen_rows(
        &self,
        path: &Path,
        cols: &[Vec<f64>],
        member_at: Option<usize>,
        grain_at: Option<usize>,
    ) -> Result<Chosen> {
        // The grain first: a ke-density table holds every grain at every x.
        let rows = self.grain_rows(path, cols, grain_at)?;
        let mut groups = member_groups(cols, &rows, member_at);
        // Several grains at one x of one member: one line through them
        // would zig-zag between grains.
        if self.options.grain.is_none()
            && let Some(g) = grain_at
            && groups.iter().any(|(_, r)| {
                r.windows(2)
                    .any(|w| cols[0][w[0]] == cols[0][w[1]] && cols[g][w[0]] != cols[g][w[1]])
            })
        {
            return Err(Error::input(
                path,
                "a table of several grains at each x (column `grain`): choose one with --grain G",
            ));
        }
        let ids = || {
            let first = groups.first().map_or(0, |g| g.0);
            let last = groups.last().map_or(0, |g| g.0);
            format!("{} members ({first}..{last})", groups.len())
        };
        let choice = self
            .options
            .members
            .or(K::MEAN_BY_DEFAULT.then_some(Members::Mean));
        match choice {
            Some(Members::One(m)) => match groups.into_iter().find(|(id, _)| *id == m) {
                Some((_, rows)) => Ok(Chosen::One(rows)),
                None if member_at.is_none() => Err(Error::usage(format!(
                    "--member {m}: {} has no `member` column (one run)",
                    show_path(path)
                ))),
                None => Err(Error::input(
                    path,
                    format!("--member {m}: no rows of member {m} in column `member`"),
                )),
            },
            _ if groups.len() <= 1 => {
                Ok(Chosen::One(groups.pop().map(|g| g.1).unwrap_or_default()))
            }
            Some(Members::Mean) if self.options.band_col.is_some() => Err(Error::usage(
                "--band-col and the members' mean (--mean, series' default) both draw a band: \
                 give --band-col with an ensemble's mean table, --mean with a per-member one",
            )),
            Some(Members::Mean) => Ok(Chosen::Mean(groups)),
            Some(Members::Each) => Ok(Chosen::Each(groups)),
            None => Err(Error::input(
                path,
                format!(
                    "a table of {}: choose --member M, --mean (the mean ± 1 sd) or --members (one line each)",
                    ids()
                ),
            )),
        }
    }

    /// The rows of the grain `--grain` chooses (all rows without it);
    /// refused where the table has no grain column or no rows of it.
    fn grain_rows(
        &self,
        path: &Path,
        cols: &[Vec<f64>],
        grain_at: Option<usize>,
    ) -> Result<Vec<usize>> {
        let mut rows: Vec<usize> = (0..cols[0].len()).collect();
        match (grain_at, self.options.grain) {
            (Some(g), Some(want)) => {
                rows.retain(|&i| cols[g][i] == f64::from(want));
                if rows.is_empty() {
                    return Err(Error::input(
                        path,
                        format!("--grain {want}: no rows of grain {want} in column `grain`"),
                    ));
                }
            }
            (None, Some(want)) => {
                return Err(Error::usage(format!(
                    "--grain {want}: {} has no `grain` column",
                    show_path(path)
                )));
            }
            _ => {}
        }
        Ok(rows)
    }

    /// The divisor of x: the run's clock factor with `--x-over-clock`.
    fn clock_divisor(&self, path: &Path, source: &Source) -> Result<f64> {
        if !self.options.x_over_clock {
            return Ok(1.0);
        }
        let clock = source.run.as_ref().and_then(|r| r.clock.as_ref()).ok_or_else(|| {
            Error::input(
                path,
                "--x-over-clock: chain.run has no clock factor (no run record, or grains of mixed materials or radii)",
            )
        })?;
        Ok(clock.factor)
    }

    /// The factor of y: 1/v0 with `--y-over-kick`.
    fn kick_factor(&self, path: &Path, source: &Source) -> Result<f64> {
        if !self.options.y_over_kick {
            return Ok(1.0);
        }
        let v0 = source
            .run
            .as_ref()
            .map(|r| {
                r.kicks
                    .iter()
                    .fold(0.0f64, |m, k| m.max(k.v_mm_per_us.abs()))
            })
            .filter(|v| v.is_finite() && *v > 0.0)
            .ok_or_else(|| Error::input(path, "--y-over-kick: chain.run records no kick (v0)"))?;
        Ok(1.0 / v0)
    }
}

/// The rows [`Lines::chosen_rows`] picked.
enum Chosen {
    One(Vec<usize>),
    Each(Vec<(u32, Vec<usize>)>),
    Mean(Vec<(u32, Vec<usize>)>),
}

/// The members' mean and standard deviation (ddof 1) at every x: every
/// member must hold the same x, in the same order (an ensemble's table
/// does: rows sorted by x, then member).
fn members_mean(
    path: &Path,
    x_col: &str,
    x: &[f64],
    y: &[f64],
    groups: &[(u32, Vec<usize>)],
) -> Result<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let first = &groups[0].1;
    for (m, rows) in &groups[1..] {
        if rows.len() != first.len() || rows.iter().zip(first).any(|(&a, &b)| x[a] != x[b]) {
            return Err(Error::input(
                path,
                format!(
                    "member {m} does not hold the x (`{x_col}`) of member {}: no mean over members",
                    groups[0].0
                ),
            ));
        }
    }
    let k = groups.len() as f64;
    let (mut mean, mut sd) = (
        Vec::with_capacity(first.len()),
        Vec::with_capacity(first.len()),
    );
    for j in 0..first.len() {
        let m = groups.iter().map(|(_, r)| y[r[j]]).sum::<f64>() / k;
        let var = groups
            .iter()
            .map(|(_, r)| (y[r[j]] - m).powi(2))
            .sum::<f64>()
            / (k - 1.0);
        mean.push(m);
        sd.push(var.sqrt());
    }
    Ok((first.iter().map(|&i| x[i]).collect(), mean, sd))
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
                        let (source, mut read) = self.read_curves(path, fig.label_from)?;
                        // `label:` replaces the run's label; a member's or
                        // the mean's suffix stays.
                        if let Some(l) = label {
                            let base = crate::source::label(&source, fig.label_from);
                            for c in &mut read {
                                c.label = format!("{l}{}", &c.label[base.len()..]);
                            }
                        }
                        inputs.add_input(InputRecord::of(&source));
                        curves.extend(read);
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
            let mut runs = Vec::new();
            for (i, c) in p.curves.into_iter().enumerate() {
                if let Some(run) = &c.run {
                    runs.push(overlay::RunStyle {
                        run: run.clone(),
                        label: c.label.clone(),
                        color: i,
                    });
                }
                let mut s = Series::new(Some(c.label), c.x, c.y, K::MARK);
                s.color = Some(i);
                s.err = c.band;
                panel.series.push(s);
            }
            overlay::draw(
                &mut panel,
                &p.overlays,
                self.x_factor(),
                &runs,
                fig.label_from,
            )?;
            panels.push(panel);
        }
        Ok(fig.xy_figure(panels))
    }
}

/// `rows` by member (column `member_at`; all member 0 without one), the
/// members in order of first appearance, each one's rows in table order.
fn member_groups(
    cols: &[Vec<f64>],
    rows: &[usize],
    member_at: Option<usize>,
) -> Vec<(u32, Vec<usize>)> {
    let mut groups: Vec<(u32, Vec<usize>)> = Vec::new();
    for &i in rows {
        let m = member_at.map_or(0, |c| cols[c][i] as u32);
        match groups.iter_mut().find(|(id, _)| *id == m) {
            Some((_, g)) => g.push(i),
            None => groups.push((m, vec![i])),
        }
    }
    groups
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The members' mean and sd (ddof 1) at each x: members 1, 2, 3 at
    /// x = 0 give 2 ± 1; a member on another x grid is refused.
    #[test]
    fn mean_over_members_by_hand() {
        let x = [0.0, 0.0, 0.0, 1.0, 1.0, 1.0];
        let y = [1.0, 2.0, 3.0, 4.0, 4.0, 4.0];
        let groups = vec![(0, vec![0, 3]), (1, vec![1, 4]), (2, vec![2, 5])];
        let (mx, mean, sd) = members_mean(Path::new("t"), "t_us", &x, &y, &groups).unwrap();
        assert_eq!(
            (mx, mean, sd),
            (vec![0.0, 1.0], vec![2.0, 4.0], vec![1.0, 0.0])
        );
        let ragged = vec![(0, vec![0, 3]), (1, vec![1])];
        let e = members_mean(Path::new("t"), "t_us", &x, &y, &ragged).unwrap_err();
        assert!(
            e.to_string().contains("member 1 does not hold the x"),
            "{e}"
        );
    }
}
