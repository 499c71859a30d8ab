//! What is drawn over a panel's data: `fit:FILE.json` (a chain-fit result,
//! evaluated by chain-fit's library: no model is written twice) and
//! `slope:B` (a guide line ∝ x^B through the geometric centre of the
//! panel's points).

use std::path::{Path, PathBuf};

use chain_fit::FitResult;
use chain_fit::curve::short_number;

use crate::draw::limits::{self, on_axis};
use crate::draw::xy::{Mark, Panel, Series};
use crate::error::{Error, Result};
use crate::figure::{InputRecord, Provenance};
use crate::items::{Entry, PanelItems};
use crate::source::{MAX_JSON_BYTES, regular_file};

/// Samples of a fitted curve.
const CURVE_POINTS: usize = 300;

/// One overlay of a panel, read.
#[derive(Debug, Clone)]
pub enum Overlay {
    Fit {
        path: PathBuf,
        result: Box<FitResult>,
    },
    Slope(f64),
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

/// Adds the overlays to a panel whose data series are in place. The fits'
/// x is in the tables' units; the panel's is that times `x_factor` (a time
/// unit).
pub fn draw(panel: &mut Panel, overlays: &[Overlay], x_factor: f64) -> Result<()> {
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
    let mut fits = 0;
    for overlay in overlays {
        match overlay {
            Overlay::Fit { path, result } => {
                let (a, b) = result.x_span();
                let (lo, hi) = if b > a {
                    (a * x_factor, b * x_factor)
                } else if xhi > xlo {
                    (xlo, xhi)
                } else {
                    return Err(Error::input(
                        path,
                        "no x range to draw the fit over (the fit spans one x and the panel has no data)",
                    ));
                };
                // Evaluate in the fit's own x units.
                let (xs, ys) =
                    result.curve(lo / x_factor, hi / x_factor, CURVE_POINTS, panel.x_log)?;
                // Samples beyond what the axes show are left out.
                let (xs, ys) = xs
                    .iter()
                    .map(|v| v * x_factor)
                    .zip(ys)
                    .filter(|&(x, y)| on_axis(x, panel.x_log) && on_axis(y, panel.y_log))
                    .unzip();
                let mut s = Series::new(Some(result.legend()), xs, ys, Mark::Fit);
                // Black, then dark grey: the palette's last two.
                s.color = Some(7 - (fits % 2));
                fits += 1;
                panel.series.push(s);
            }
            Overlay::Slope(b) => {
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
                let (xs, ys) = [xlo, xhi]
                    .iter()
                    .map(|&x| (x, 10f64.powf(ly + b * (x.log10() - lx))))
                    .filter(|&(x, y)| on_axis(x, true) && on_axis(y, true))
                    .unzip();
                let mut s = Series::new(
                    Some(format!("slope {}", short_number(*b))),
                    xs,
                    ys,
                    Mark::Fit,
                );
                s.color = Some(6);
                panel.series.push(s);
            }
        }
    }
    Ok(())
}
