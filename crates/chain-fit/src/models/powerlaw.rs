//! A power law y = a·x^b: σ and τ* against ρD (Fig. 4c, d), κ(∞) against N
//! (Fig. 5b, d; the paper finds b ≈ −0.5), a late-time tail κ(t) ~ t^b.
//!
//! By default fitted as a straight line in log10–log10 space
//! (log10 y = log10_a + b·log10 x: relative errors, what a log–log plot
//! shows); `--space linear` fits a·x^b to y itself (absolute errors).

use chain_io::tables::fluctuation;

use crate::data::Data;
use crate::error::Result;
use crate::model::{Derived, Model, ParamSpec, Start, unit_of};
use crate::models::line::{checked, span_and_scale, two_point};

/// The columns `chain-fit powerlaw` fits by default: κ(t) of
/// `chain-analyze fluctuation` (the late-time tail, with `--range`).
pub const DEFAULT_COLUMNS: (&str, &str) = (fluctuation::col::t_end_us, fluctuation::col::kappa);

/// Where the residuals are taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Space {
    /// log10 y against log10 x (residuals in log10 y)
    Log,
    /// y against x (residuals in y)
    Linear,
}

/// The power-law model.
#[derive(Debug, Clone, PartialEq)]
pub struct PowerLaw {
    /// Where the residuals are taken.
    pub space: Space,
    /// The unit of x, from the x column's name.
    pub x_unit: String,
    /// The unit of y, from the y column's name.
    pub y_unit: String,
}

impl PowerLaw {
    /// The model for x in `x_column` and y in `y_column` (their units from
    /// the names), fitted in `space`.
    pub fn new(x_column: &str, y_column: &str, space: Space) -> Self {
        PowerLaw {
            space,
            x_unit: unit_of(x_column),
            y_unit: unit_of(y_column),
        }
    }
}

impl Model for PowerLaw {
    fn name(&self) -> &'static str {
        "powerlaw"
    }
    fn formula(&self) -> String {
        match self.space {
            Space::Log => "log10(y) = log10_a + b*log10(x)   (y = a*x^b)".into(),
            Space::Linear => "y = a*x^b".into(),
        }
    }
    fn fit_space(&self) -> &'static str {
        match self.space {
            Space::Log => "log10-log10",
            Space::Linear => "linear",
        }
    }
    fn params(&self) -> Vec<ParamSpec> {
        let b = ParamSpec {
            name: "b".into(),
            unit: "1".into(),
            description: "exponent".into(),
        };
        match self.space {
            Space::Log => vec![
                ParamSpec {
                    name: "log10_a".into(),
                    unit: "1".into(),
                    description: format!("log10 of a (a in {} at x = 1)", self.y_unit),
                },
                b,
            ],
            Space::Linear => vec![
                ParamSpec {
                    name: "a".into(),
                    unit: format!("{} at x = 1 {}", self.y_unit, self.x_unit),
                    description: "prefactor".into(),
                },
                b,
            ],
        }
    }
    fn prepare(&self, data: &Data, x_name: &str, y_name: &str) -> Result<Data> {
        data.check_finite(x_name, y_name)?;
        data.check_positive(x_name, true, "powerlaw")?;
        if self.space == Space::Log {
            data.check_positive(y_name, false, "powerlaw (log space)")?;
            let logged = data.log10();
            checked(&logged, x_name, y_name, 2, "powerlaw")
        } else {
            checked(data, x_name, y_name, 2, "powerlaw")
        }
    }
    fn eval(&self, x: f64, p: &[f64]) -> f64 {
        match self.space {
            Space::Log => p[0] + p[1] * x,
            Space::Linear => p[0] * x.powf(p[1]),
        }
    }
    fn gradient(&self, x: f64, p: &[f64], out: &mut [f64]) {
        match self.space {
            Space::Log => {
                out[0] = 1.0;
                out[1] = x;
            }
            Space::Linear => {
                let xb = x.powf(p[1]);
                out[0] = xb;
                out[1] = p[0] * xb * x.ln();
            }
        }
    }
    fn starts(&self, data: &Data) -> Result<Vec<Start>> {
        match self.space {
            Space::Log => {
                let (a, b) = two_point(&data.x, &data.y);
                Ok(vec![Start::new("two-point", vec![a, b])])
            }
            Space::Linear => {
                // Two-point line in log space through the positive points.
                let (lx, ly): (Vec<f64>, Vec<f64>) = data
                    .x
                    .iter()
                    .zip(&data.y)
                    .filter(|(_, y)| **y > 0.0)
                    .map(|(x, y)| (x.ln(), y.ln()))
                    .unzip();
                if lx.len() >= 2 {
                    let (la, b) = two_point(&lx, &ly);
                    Ok(vec![Start::new("two-point", vec![la.exp(), b])])
                } else {
                    let mean = data.y.iter().sum::<f64>() / data.len() as f64;
                    Ok(vec![Start::new("mean", vec![mean, 0.0])])
                }
            }
        }
    }
    fn scales(&self, data: &Data, start: &[f64]) -> Vec<f64> {
        match self.space {
            Space::Log => {
                let (span, ys) = span_and_scale(data);
                vec![ys.max(1.0), (ys / span).max(0.1)]
            }
            Space::Linear => vec![
                start[0].abs().max(f64::MIN_POSITIVE),
                0.1 + 0.1 * start[1].abs(),
            ],
        }
    }
    /// In log space the model is the line log10 y = log10_a + b·log10 x:
    /// solved in closed form. In linear space it is not linear in b.
    fn closed_form(&self, data: &Data, w: Option<&[f64]>) -> Option<crate::solver::ClosedForm> {
        match self.space {
            Space::Log => crate::solver::straight_line(&data.x, &data.y, w),
            Space::Linear => None,
        }
    }
    fn derived(&self, p: &[f64], cov: &[Vec<f64>]) -> Vec<Derived> {
        match self.space {
            Space::Log => {
                let a = 10f64.powf(p[0]);
                vec![Derived {
                    name: "a".into(),
                    value: a,
                    stderr: Some(a * std::f64::consts::LN_10 * cov[0][0].max(0.0).sqrt()),
                    unit: format!("{} at x = 1 {}", self.y_unit, self.x_unit),
                    description: "prefactor 10^log10_a (delta-method standard error)".into(),
                }]
            }
            Space::Linear => Vec::new(),
        }
    }
    fn to_input(&self, v: f64, is_x: bool) -> f64 {
        match (self.space, is_x) {
            // Linear-space power laws take x and y as they are.
            (Space::Linear, _) => v,
            (Space::Log, _) => 10f64.powf(v),
        }
    }
    fn input_to_fit_space(&self, v: f64, _is_x: bool) -> f64 {
        match self.space {
            Space::Linear => v,
            Space::Log => v.log10(),
        }
    }
    fn legend(&self, r: &crate::result::FitResult) -> String {
        format!("fit ∝ x^b, b = {}", r.value_with_error("b"))
    }
    fn settings(&self) -> serde_json::Value {
        serde_json::json!({ "space": self.space })
    }
}
