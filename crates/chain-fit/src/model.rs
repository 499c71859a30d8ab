//! What a model is: its parameters, its function and derivatives in the
//! space the fit is done in, its starting values, and what follows from
//! its parameters.

use crate::data::Data;
use crate::error::Result;

/// One parameter as reported.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamSpec {
    /// Field name in the result (a unit suffix where the model fixes it,
    /// e.g. `sigma_us`).
    pub name: String,
    /// Unit, in the toolkit's spelling (`us`, `mm_per_us`, `1`, …).
    pub unit: String,
    /// What the parameter is, in words.
    pub description: String,
}

/// A quantity computed from the fitted parameters, with its standard
/// error by the delta method where it has one.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Derived {
    /// Field name in the result.
    pub name: String,
    /// Its value at the fitted parameters.
    pub value: f64,
    /// Its standard error by the delta method, where it has one.
    pub stderr: Option<f64>,
    /// Unit, in the toolkit's spelling.
    pub unit: String,
    /// What the quantity is, in words.
    pub description: String,
}

/// A starting point of the solver, with the name a result reports it by.
#[derive(Debug, Clone, PartialEq)]
pub struct Start {
    /// `data` (derived from the data), `grid` (a coarse search), `optimum`
    /// (a refit from a known solution), …
    pub name: String,
    /// The parameters, in the model's order.
    pub params: Vec<f64>,
}

impl Start {
    /// A start called `name` at `params`.
    pub fn new(name: &str, params: Vec<f64>) -> Start {
        Start {
            name: name.to_owned(),
            params,
        }
    }
}

/// A model `y = f(x; p)` fitted by least squares in the space it names.
pub trait Model {
    /// The name on the command line (`erfc`, `powerlaw`, …).
    fn name(&self) -> &'static str;
    /// The formula in the fit space, with the parameter names.
    fn formula(&self) -> String;
    /// `linear`, `log10-log10`, …: where the residuals are taken.
    fn fit_space(&self) -> &'static str;
    /// The parameters, in the order of `p`.
    fn params(&self) -> Vec<ParamSpec>;
    /// Checks the raw points (finite, enough of them, positive for logs,
    /// not constant) and maps them to the fit space.
    fn prepare(&self, data: &Data, x_name: &str, y_name: &str) -> Result<Data>;
    /// f(x; p), x in the fit space.
    fn eval(&self, x: f64, p: &[f64]) -> f64;
    /// ∂f/∂p_j at x, into `out` (length = number of parameters).
    fn gradient(&self, x: f64, p: &[f64], out: &mut [f64]);
    /// f at every x into `f`, and with `jac` ∂f/∂p_k at x_i into
    /// `jac[k·n + i]` (n = x.len(): contiguous columns, what the solver's
    /// sums read). The default calls [`Model::eval`] and
    /// [`Model::gradient`]; a model whose value and derivatives share work
    /// (erfc) computes both in one go.
    fn eval_many(&self, x: &[f64], p: &[f64], f: &mut [f64], jac: Option<&mut [f64]>) {
        let n = x.len();
        match jac {
            None => {
                for (fi, &xi) in f.iter_mut().zip(x) {
                    *fi = self.eval(xi, p);
                }
            }
            Some(jac) => {
                let mut g = vec![0.0; p.len()];
                for (i, &xi) in x.iter().enumerate() {
                    f[i] = self.eval(xi, p);
                    self.gradient(xi, p, &mut g);
                    for (k, gk) in g.iter().enumerate() {
                        jac[k * n + i] = *gk;
                    }
                }
            }
        }
    }
    /// Starting values derived from the (prepared) data, most trusted
    /// first; the solver is run from each and the lowest cost wins.
    fn starts(&self, data: &Data) -> Result<Vec<Start>>;
    /// The least-squares solution in closed form, for a model that is a
    /// straight line in its fit space (`line`, `powerlaw` in log space):
    /// then the solver is not run ([`ClosedForm`](crate::ClosedForm)). `w` is
    /// 1/err of a weighted fit. `None` (the default): solve iteratively.
    fn closed_form(&self, _data: &Data, _w: Option<&[f64]>) -> Option<crate::solver::ClosedForm> {
        None
    }
    /// Typical size of each parameter, for the scaled variables the solver
    /// works in (p = p_start + scale ⊙ q).
    fn scales(&self, data: &Data, start: &[f64]) -> Vec<f64>;
    /// Maps a solution to its canonical form (e.g. σ > 0 for erfc).
    fn canonical(&self, _p: &mut [f64]) {}
    /// Quantities that follow from the parameters.
    fn derived(&self, _p: &[f64], _cov: &[Vec<f64>]) -> Vec<Derived> {
        Vec::new()
    }
    /// Cautions about a solution (e.g. τ* outside the fitted range).
    fn warnings(&self, _data: &Data, _p: &[f64], _se: &[f64]) -> Vec<String> {
        Vec::new()
    }
    /// Maps a value of the fit space back to the input's units (10^v for
    /// the log10 axes of log-space fits); `is_x` picks the axis.
    fn to_input(&self, v: f64, _is_x: bool) -> f64 {
        v
    }
    /// The inverse of [`Model::to_input`]: an input value in the fit space
    /// (log10 for the log axes).
    fn input_to_fit_space(&self, v: f64, _is_x: bool) -> f64 {
        v
    }
    /// A legend line for a result of this model (figures draw it).
    fn legend(&self, result: &crate::result::FitResult) -> String {
        format!("{} fit", result.model)
    }
    /// The model's settings, recorded in the result and the stage record.
    fn settings(&self) -> serde_json::Value {
        serde_json::json!({})
    }
}

/// The unit carried by a column name: everything from the first unit
/// token on (`vmax_mm_per_us` → `mm_per_us`, `t_us` → `us`), `1` if none.
pub fn unit_of(column: &str) -> String {
    const TOKENS: [&str; 11] = [
        "us", "mm", "mg", "per", "hz", "s", "ms", "gpa", "mm2", "mm3", "us2",
    ];
    let parts: Vec<&str> = column.split('_').collect();
    for (i, part) in parts.iter().enumerate().skip(1) {
        let base = part.trim_end_matches(|c: char| c.is_ascii_digit());
        if TOKENS.contains(part) || TOKENS.contains(&base) {
            return parts[i..].join("_");
        }
    }
    "1".into()
}

/// `a_per_b`-style unit of a ratio (`1` cancels).
pub fn unit_ratio(num: &str, den: &str) -> String {
    match (num, den) {
        (n, "1") => n.to_owned(),
        ("1", d) => format!("per_{d}"),
        (n, d) if n == d => "1".to_owned(),
        (n, d) => format!("{n}_per_{d}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_from_column_names() {
        assert_eq!(unit_of("t_us"), "us");
        assert_eq!(unit_of("vmax_mm_per_us"), "mm_per_us");
        assert_eq!(unit_of("density_per_mm_per_us"), "per_mm_per_us");
        assert_eq!(unit_of("impulse_left_mg_mm_per_us"), "mg_mm_per_us");
        assert_eq!(unit_of("kappa"), "1");
        assert_eq!(unit_of("sigma_k"), "1");
        assert_eq!(unit_of("rho_d_us2_per_mm2"), "us2_per_mm2");
        assert_eq!(unit_ratio("mm", "us"), "mm_per_us");
        assert_eq!(unit_ratio("us", "us"), "1");
    }
}
