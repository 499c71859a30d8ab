//! A straight line y = intercept + slope·x: the slope of the cumulative
//! wall impulse (the mean force, Fig. 7b, d) and any other line.
//!
//! The points of a cumulative series are strongly correlated, so the
//! standard errors from s²(JᵀJ)⁻¹ (which assume independent residuals)
//! understate the slope's real uncertainty there; they are exact for
//! independent noise.

use chain_io::tables::impulse;

use crate::data::{Data, median};
use crate::error::Result;
use crate::model::{Model, ParamSpec, Start, unit_of, unit_ratio};

/// The columns `chain-fit line` fits by default: the left wall's
/// cumulative impulse of `chain-analyze impulse`.
pub const DEFAULT_COLUMNS: (&str, &str) =
    (impulse::col::t_us, impulse::col::impulse_left_mg_mm_per_us);

/// The straight-line model.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    /// The unit of x, from the x column's name.
    pub x_unit: String,
    /// The unit of y, from the y column's name.
    pub y_unit: String,
}

impl Line {
    /// The model for x in `x_column` and y in `y_column` (their units from
    /// the names).
    pub fn new(x_column: &str, y_column: &str) -> Self {
        Line {
            x_unit: unit_of(x_column),
            y_unit: unit_of(y_column),
        }
    }
}

/// A crude two-point line through the medians of the first and last
/// thirds (x sorted): a start the solver then improves.
pub fn two_point(x: &[f64], y: &[f64]) -> (f64, f64) {
    let n = x.len();
    let k = (n / 3).max(1);
    let (xa, ya) = (median(&x[..k]), median(&y[..k]));
    let (xb, yb) = (median(&x[n - k..]), median(&y[n - k..]));
    let slope = if xb > xa { (yb - ya) / (xb - xa) } else { 0.0 };
    (ya - slope * xa, slope)
}

/// Sorted copy with the standard checks for a model of `k` parameters.
pub(crate) fn checked(
    data: &Data,
    x_name: &str,
    y_name: &str,
    k: usize,
    model: &str,
) -> Result<Data> {
    data.check_finite(x_name, y_name)?;
    data.check_count(k, model)?;
    data.check_not_constant(y_name)?;
    data.check_x_spread(x_name, k, model)?;
    let mut d = data.clone();
    d.sort_by_x();
    Ok(d)
}

pub(crate) fn span_and_scale(data: &Data) -> (f64, f64) {
    let n = data.len();
    let span = (data.x[n - 1] - data.x[0]).abs().max(f64::MIN_POSITIVE);
    let ys = data.y.iter().map(|y| y.abs()).fold(0.0, f64::max);
    (span, if ys > 0.0 { ys } else { 1.0 })
}

impl Model for Line {
    fn name(&self) -> &'static str {
        "line"
    }
    fn formula(&self) -> String {
        "y = intercept + slope*x".into()
    }
    fn fit_space(&self) -> &'static str {
        "linear"
    }
    fn legend(&self, r: &crate::result::FitResult) -> String {
        format!("line fit: slope = {}", r.value_with_error("slope"))
    }
    fn params(&self) -> Vec<ParamSpec> {
        vec![
            ParamSpec {
                name: "intercept".into(),
                unit: self.y_unit.clone(),
                description: "y at x = 0".into(),
            },
            ParamSpec {
                name: "slope".into(),
                unit: unit_ratio(&self.y_unit, &self.x_unit),
                description: "dy/dx".into(),
            },
        ]
    }
    fn prepare(&self, data: &Data, x_name: &str, y_name: &str) -> Result<Data> {
        checked(data, x_name, y_name, 2, "line")
    }
    fn eval(&self, x: f64, p: &[f64]) -> f64 {
        p[0] + p[1] * x
    }
    fn gradient(&self, x: f64, _p: &[f64], out: &mut [f64]) {
        out[0] = 1.0;
        out[1] = x;
    }
    fn starts(&self, data: &Data) -> Result<Vec<Start>> {
        let (a, b) = two_point(&data.x, &data.y);
        Ok(vec![Start::new("two-point", vec![a, b])])
    }
    fn scales(&self, data: &Data, _start: &[f64]) -> Vec<f64> {
        let (span, ys) = span_and_scale(data);
        vec![ys, ys / span]
    }
    fn closed_form(&self, data: &Data, w: Option<&[f64]>) -> Option<crate::solver::ClosedForm> {
        crate::solver::straight_line(&data.x, &data.y, w)
    }
}
