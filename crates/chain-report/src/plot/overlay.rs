//! What is drawn over a panel's data: `fit:FILE.json` (a chain-fit result,
//! evaluated by chain-fit's library: no model is written twice),
//! `slope:B` (a guide line ∝ x^B through the geometric centre of the
//! panel's points) and `theory:kappa-eq` (κ_eq(N) from chain-physics, at
//! every whole N of the panel's x range).

use std::path::{Path, PathBuf};

use chain_fit::FitResult;
use chain_io::numfmt::short_number;

use crate::draw::limits::{self, on_axis};
use crate::draw::xy::{Mark, Panel, Series};
use crate::error::{Error, Result};
use crate::figure::{InputRecord, Provenance};
use crate::items::{Entry, PanelItems, Theory};
use crate::source::{MAX_JSON_BYTES, regular_file};

/// Samples of a fitted curve.
const CURVE_POINTS: usize = 300;
/// Whole N at which `theory:kappa-eq` is drawn (at most).
const THEORY_POINTS: usize = 48;

/// One overlay of a panel, read.
#[derive(Debug, Clone)]
pub enum Overlay {
    /// A chain-fit result, its curve drawn over the panel.
    Fit {
        /// The result file (named by errors and the sidecar).
        path: PathBuf,
        /// The result, read and checked.
        result: Box<FitResult>,
    },
    /// A guide line ∝ x^B through the geometric centre of the panel's points.
    Slope(f64),
    /// An exact prediction.
    Theory(Theory),
}

/// The overlays of a panel in the order given, fit results read (each
/// listed in `inputs`).
pub fn load(items: &PanelItems, inputs: &mut Provenance) -> Result<Vec<Overlay>> {
    let mut out = Vec::new();
    for entry in &items.entries {
        match entry {
            Entry::Fit(path) => {
                regular_file(path, Some(MAX_JSON_BYTES))?;
                let result = FitResult::read(path)?;
                check_fit(path, &result)?;
                inputs.add_input(InputRecord::of_fit(path, &result));
                out.push(Overlay::Fit {
                    path: path.clone(),
                    result: Box::new(result),
                });
            }
            Entry::Slope(b) => out.push(Overlay::Slope(*b)),
            Entry::Theory(t) => out.push(Overlay::Theory(*t)),
            Entry::File { .. } | Entry::Table { .. } => {}
        }
    }
    Ok(out)
}

/// Whether a fit result can be drawn: its model is one chain-fit knows,
/// its parameters are all there, its fitted x range lies within what an
/// axis shows. An error names the fit file.
pub fn check_fit(path: &Path, result: &FitResult) -> Result<()> {
    let problem = |e: chain_fit::Error| match e {
        chain_fit::Error::Data { problem, .. } | chain_fit::Error::Column { problem, .. } => {
            problem
        }
        other => other.to_string(),
    };
    let model = result
        .rebuild_model()
        .map_err(|e| Error::input(path, problem(e)))?;
    // The model evaluates its parameters by position: they must be its own.
    let names: Vec<String> = model.params().into_iter().map(|p| p.name).collect();
    if names != result.parameter_order {
        return Err(Error::input(
            path,
            format!(
                "parameter_order [{}] is not the parameters of the {} model [{}]",
                chain_io::clip(&result.parameter_order.join(", ")),
                model.name(),
                names.join(", ")
            ),
        ));
    }
    result
        .parameter_values()
        .map_err(|e| Error::input(path, problem(e)))?;
    for (name, v) in [
        ("range.x_first", result.range.x_first),
        ("range.x_last", result.range.x_last),
    ] {
        // null (NaN) means no range: the fit is drawn over the panel's data.
        if !v.is_nan() {
            limits::value(v).map_err(|e| Error::input(path, format!("{name} is {e}")))?;
        }
    }
    Ok(())
}

/// A curve of the panel as a fit of the same run finds it: the run's name,
/// the curve's legend label and its colour.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RunStyle {
    pub(crate) run: String,
    pub(crate) label: String,
    pub(crate) color: usize,
}

/// Adds the overlays to a panel whose data series are in place. The fits'
/// x is in the tables' units; the panel's is that times `x_factor` (a time
/// unit). A fit of one run carries that run's label: the label and colour
/// of the panel's curve of the same run (`runs`, by `chain.run.name`), else
/// the run's label from `label_from`, in black. A fit of many runs (a
/// power law through a collect table: no run record) is black with its
/// key numbers.
pub(crate) fn draw(
    panel: &mut Panel,
    overlays: &[Overlay],
    x_factor: f64,
    runs: &[RunStyle],
    label_from: crate::source::LabelFrom,
) -> Result<()> {
    let extent = Extent::of(panel);
    let mut fits = 0;
    for overlay in overlays {
        let series = match overlay {
            Overlay::Fit { path, result } => {
                let fit = FitOverlay {
                    path,
                    result,
                    x_factor,
                };
                fit.series(panel, &extent, runs, label_from, &mut fits)?
            }
            Overlay::Slope(b) => slope_guide(panel, &extent, *b)?,
            Overlay::Theory(Theory::KappaEq) => kappa_eq_curve(&extent)?,
        };
        panel.series.push(series);
    }
    Ok(())
}

/// The panel's data series' points (x in plotted units) that its axes
/// show, and their x range (infinite bounds, the wrong way round, when
/// there are none).
struct Extent {
    data: Vec<(f64, f64)>,
    xlo: f64,
    xhi: f64,
}

impl Extent {
    /// The extent of the series already in `panel` (no overlay yet).
    fn of(panel: &Panel) -> Extent {
        let data: Vec<(f64, f64)> = panel
            .series
            .iter()
            .flat_map(|s| s.x.iter().copied().zip(s.y.iter().copied()))
            .filter(|&(x, y)| {
                x.is_finite()
                    && y.is_finite()
                    && (!panel.x_log || x > 0.0)
                    && (!panel.y_log || y > 0.0)
            })
            .collect();
        let (xlo, xhi) = data
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &(x, _)| {
                (a.min(x), b.max(x))
            });
        Extent { data, xlo, xhi }
    }
}

/// A fit result to draw, with the factor from its x units to the panel's.
struct FitOverlay<'a> {
    path: &'a Path,
    result: &'a FitResult,
    x_factor: f64,
}

impl FitOverlay<'_> {
    /// The fitted curve over the fit's x range (else the panel's data's),
    /// samples beyond the axes left out, labelled and coloured as the
    /// panel's curve of the same run; `fits` counts the fits drawn in
    /// black or grey so far.
    fn series(
        &self,
        panel: &Panel,
        extent: &Extent,
        runs: &[RunStyle],
        label_from: crate::source::LabelFrom,
        fits: &mut usize,
    ) -> Result<Series> {
        let (result, x_factor) = (self.result, self.x_factor);
        let (a, b) = result.x_span();
        let (lo, hi) = if b > a {
            (a * x_factor, b * x_factor)
        } else if extent.xhi > extent.xlo {
            (extent.xlo, extent.xhi)
        } else {
            return Err(Error::input(
                self.path,
                "no x range to draw the fit over (the fit spans one x and the panel has no data)",
            ));
        };
        // Evaluate in the fit's own x units.
        let (xs, ys) = result.curve(lo / x_factor, hi / x_factor, CURVE_POINTS, panel.x_log)?;
        // Samples beyond what the axes show are left out.
        let (xs, ys) = xs
            .iter()
            .map(|v| v * x_factor)
            .zip(ys)
            .filter(|&(x, y)| on_axis(x, panel.x_log) && on_axis(y, panel.y_log))
            .unzip();
        let same = result
            .provenance
            .run
            .as_ref()
            .and_then(|r| r.name.as_deref())
            .and_then(|name| runs.iter().find(|s| s.run == name));
        let mut s = Series::new(Some(self.legend(same, label_from)), xs, ys, Mark::Fit);
        // The run's colour; else black, then dark grey (the palette's
        // last two).
        s.color = Some(match same {
            Some(s) => s.color,
            None => {
                *fits += 1;
                7 - ((*fits - 1) % 2)
            }
        });
        Ok(s)
    }

    /// The fit's legend: its key numbers after the label of the panel's
    /// curve of the same run (`same`), else after the run's own label,
    /// else (a fit of many runs) alone.
    fn legend(&self, same: Option<&RunStyle>, label_from: crate::source::LabelFrom) -> String {
        let result = self.result;
        match (same, result.provenance.run.as_ref()) {
            (Some(s), _) => format!("{}: {}", s.label, result.legend()),
            (None, Some(r)) => {
                let source = chain_io::pick::Source::from_parts(
                    &self.path.display().to_string(),
                    Some(r.clone()),
                    None,
                );
                format!(
                    "{}: {}",
                    crate::source::label(&source, label_from),
                    result.legend()
                )
            }
            (None, None) => result.legend(),
        }
    }
}

/// `slope:B`: a line ∝ x^B across the data's x range through the
/// geometric centre of the panel's points (log–log panels only).
fn slope_guide(panel: &Panel, extent: &Extent, b: f64) -> Result<Series> {
    let Extent { data, xlo, xhi } = extent;
    if data.is_empty() || xhi.partial_cmp(xlo) != Some(std::cmp::Ordering::Greater) {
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
    let (xs, ys) = [*xlo, *xhi]
        .iter()
        .map(|&x| (x, 10f64.powf(ly + b * (x.log10() - lx))))
        .filter(|&(x, y)| on_axis(x, true) && on_axis(y, true))
        .unzip();
    let mut s = Series::new(
        Some(format!("slope {}", short_number(b))),
        xs,
        ys,
        Mark::Fit,
    );
    s.color = Some(6);
    Ok(s)
}

/// `theory:kappa-eq`, where x is N: whole N across the data's range,
/// log-spaced (a smooth line on the log axis), κ_eq exactly as
/// chain-physics has it.
fn kappa_eq_curve(extent: &Extent) -> Result<Series> {
    let (first, last) = (extent.xlo.ceil(), extent.xhi.floor());
    if extent.data.is_empty() || !(first >= 1.0 && last >= first && last < u32::MAX as f64) {
        return Err(Error::usage(
            "theory:kappa-eq: the panel's x must be the chain length N (whole numbers ≥ 1)",
        ));
    }
    let steps = THEORY_POINTS - 1;
    let mut grains: Vec<u32> = (0..=steps)
        .map(|i| (first * (last / first).powf(i as f64 / steps as f64)).round() as u32)
        .collect();
    grains.dedup();
    let xs: Vec<f64> = grains.iter().map(|&n| n as f64).collect();
    let ys: Vec<f64> = grains
        .iter()
        .map(|&n| chain_physics::equilibrium::kappa_eq(n))
        .collect();
    let mut s = Series::new(Some("κ_eq = √(8/(9N+10))".into()), xs, ys, Mark::Fit);
    s.color = Some(5);
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::LabelFrom;

    fn panel_with_points(xs: Vec<f64>) -> Panel {
        let ys = xs.iter().map(|n| 0.9 / n.sqrt()).collect();
        Panel {
            x_log: true,
            y_log: true,
            series: vec![Series::new(None, xs, ys, Mark::Points)],
            ..Panel::default()
        }
    }

    /// κ_eq over the panel's N, exactly: √(8/(9N+10)) at N = 38 is
    /// √(8/352) = 0.150755…, at N = 10 √(8/100).
    #[test]
    fn kappa_eq_is_drawn_at_the_whole_n_of_the_points() {
        let mut panel = panel_with_points(vec![10.0, 38.0, 320.0]);
        draw(
            &mut panel,
            &[Overlay::Theory(Theory::KappaEq)],
            1.0,
            &[],
            LabelFrom::Name,
        )
        .unwrap();
        let curve = panel.series.last().unwrap();
        assert_eq!(curve.x.first(), Some(&10.0));
        assert_eq!(curve.x.last(), Some(&320.0));
        // At most THEORY_POINTS whole N, log-spaced, the ends and every N
        // of a short range included.
        assert!(curve.x.len() <= THEORY_POINTS && curve.x.len() > 40);
        assert!(curve.x.iter().all(|n| n.fract() == 0.0));
        assert!(curve.x.windows(2).all(|w| w[1] > w[0]));
        let at = |n: f64| curve.y[curve.x.iter().position(|&x| x == n).unwrap()];
        assert_eq!(at(10.0), (8.0f64 / 100.0).sqrt());
        assert_eq!(at(320.0), (8.0f64 / 2890.0).sqrt());
        let mut short = panel_with_points(vec![10.0, 20.0, 38.0]);
        draw(
            &mut short,
            &[Overlay::Theory(Theory::KappaEq)],
            1.0,
            &[],
            LabelFrom::Name,
        )
        .unwrap();
        let curve = short.series.last().unwrap();
        let at = |n: f64| curve.y[curve.x.iter().position(|&x| x == n).unwrap()];
        assert!((at(38.0) - 0.150_755).abs() < 1e-6);
    }

    /// A fit of a run on the panel takes that curve's label and colour; a
    /// fit of a run not on the panel its run's label, in black.
    #[test]
    fn fits_take_their_runs_label_and_colour() {
        let x: Vec<f64> = (1..=10).map(f64::from).collect();
        let y: Vec<f64> = x.iter().map(|v| 2.0 * v + 0.01 * (v * 3.0).sin()).collect();
        let data = chain_fit::Data::new("t.parquet", x.clone(), y.clone());
        let model = chain_fit::models::Line::new("t_us", "y_mm");
        let mut result =
            chain_fit::fit(&model, &data, "t_us", "y_mm", &Default::default()).unwrap();
        let mut run = chain_io::RunRecord::synthetic(&[1.0; 3], &[1.0; 4], 1.0);
        run.name = Some("steel".into());
        result.provenance.run = Some(run);
        let overlays = [Overlay::Fit {
            path: "f.json".into(),
            result: Box::new(result.clone()),
        }];
        let mut panel = Panel {
            series: vec![Series::new(Some("soft walls".into()), x, y, Mark::Line)],
            ..Panel::default()
        };
        let runs = [RunStyle {
            run: "steel".into(),
            label: "soft walls".into(),
            color: 3,
        }];
        draw(&mut panel, &overlays, 1.0, &runs, LabelFrom::Name).unwrap();
        let fit = panel.series.last().unwrap();
        assert_eq!(fit.color, Some(3));
        assert_eq!(
            fit.label.as_deref(),
            Some(format!("soft walls: {}", result.legend()).as_str())
        );
        let mut alone = Panel {
            series: panel.series[..1].to_vec(),
            ..Panel::default()
        };
        draw(&mut alone, &overlays, 1.0, &[], LabelFrom::Name).unwrap();
        let fit = alone.series.last().unwrap();
        assert_eq!(fit.color, Some(7));
        assert!(
            fit.label.as_deref().unwrap().starts_with("steel: "),
            "{:?}",
            fit.label
        );
    }

    #[test]
    fn kappa_eq_needs_chain_lengths_on_x() {
        let mut panel = panel_with_points(vec![0.01, 0.5]);
        assert!(
            draw(
                &mut panel,
                &[Overlay::Theory(Theory::KappaEq)],
                1.0,
                &[],
                LabelFrom::Name
            )
            .is_err()
        );
    }
}
