//! A quadratic in log–log space,
//! log10 y = c0 + c1·log10 x + c2·(log10 x)²: the soft-wall curve of
//! Fig. 8 (⟨δ^{3/2}⟩ against ρD_w). `--space linear` fits
//! y = c0 + c1·x + c2·x² instead.

use crate::data::Data;
use crate::error::Result;
use crate::model::{Derived, Model, ParamSpec, Start};
use crate::models::line::{checked, span_and_scale, two_point};
use crate::models::powerlaw::Space;

/// The quadratic model.
#[derive(Debug, Clone, PartialEq)]
pub struct Quadratic {
    /// Where the residuals are taken (and the quadratic is in log10 x or x).
    pub space: Space,
}

impl Model for Quadratic {
    fn name(&self) -> &'static str {
        "quadratic"
    }
    fn formula(&self) -> String {
        match self.space {
            Space::Log => "log10(y) = c0 + c1*log10(x) + c2*log10(x)^2".into(),
            Space::Linear => "y = c0 + c1*x + c2*x^2".into(),
        }
    }
    fn fit_space(&self) -> &'static str {
        match self.space {
            Space::Log => "log10-log10",
            Space::Linear => "linear",
        }
    }
    fn params(&self) -> Vec<ParamSpec> {
        let space = self.fit_space();
        ["c0", "c1", "c2"]
            .iter()
            .enumerate()
            .map(|(k, n)| ParamSpec {
                name: (*n).into(),
                unit: "1".into(),
                description: format!("coefficient of u^{k} ({space})"),
            })
            .collect()
    }
    fn prepare(&self, data: &Data, x_name: &str, y_name: &str) -> Result<Data> {
        data.check_finite(x_name, y_name)?;
        if self.space == Space::Log {
            data.check_positive(x_name, true, "quadratic (log space)")?;
            data.check_positive(y_name, false, "quadratic (log space)")?;
            let logged = data.log10();
            checked(&logged, x_name, y_name, 3, "quadratic")
        } else {
            checked(data, x_name, y_name, 3, "quadratic")
        }
    }
    fn eval(&self, u: f64, p: &[f64]) -> f64 {
        p[0] + u * (p[1] + u * p[2])
    }
    fn gradient(&self, u: f64, _p: &[f64], out: &mut [f64]) {
        out[0] = 1.0;
        out[1] = u;
        out[2] = u * u;
    }
    fn starts(&self, data: &Data) -> Result<Vec<Start>> {
        let (a, b) = two_point(&data.x, &data.y);
        Ok(vec![Start::new("two-point", vec![a, b, 0.0])])
    }
    fn scales(&self, data: &Data, _start: &[f64]) -> Vec<f64> {
        let (span, ys) = span_and_scale(data);
        let umax = data.x.iter().map(|u| u.abs()).fold(0.0, f64::max).max(span);
        vec![ys, ys / umax, ys / (umax * umax)]
    }
    fn derived(&self, p: &[f64], cov: &[Vec<f64>]) -> Vec<Derived> {
        if p[2] == 0.0 {
            return Vec::new();
        }
        // Vertex u* = −c1/(2 c2); gradient (0, −1/(2c2), c1/(2c2²)).
        let u = -p[1] / (2.0 * p[2]);
        let g = [0.0, -1.0 / (2.0 * p[2]), p[1] / (2.0 * p[2] * p[2])];
        let var: f64 = (0..3)
            .flat_map(|i| (0..3).map(move |j| (i, j)))
            .map(|(i, j)| g[i] * cov[i][j] * g[j])
            .sum();
        vec![Derived {
            name: "vertex_u".into(),
            value: u,
            stderr: Some(var.max(0.0).sqrt()),
            unit: "1".into(),
            description: format!("u = −c1/(2 c2) at the extremum ({})", self.fit_space()),
        }]
    }
    fn to_input(&self, v: f64, _is_x: bool) -> f64 {
        match self.space {
            Space::Linear => v,
            Space::Log => 10f64.powf(v),
        }
    }
    fn input_to_fit_space(&self, v: f64, _is_x: bool) -> f64 {
        match self.space {
            Space::Linear => v,
            Space::Log => v.log10(),
        }
    }
    fn legend(&self, r: &crate::result::FitResult) -> String {
        format!(
            "quadratic fit, R² = {}",
            chain_io::numfmt::short_number(r.statistics.r_squared)
        )
    }
    fn settings(&self) -> serde_json::Value {
        serde_json::json!({ "space": self.space })
    }
}
