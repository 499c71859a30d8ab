//! Fit results written by `chain-fit` (schema `chain-fit/1`, see
//! `docs/fit.md`): reading the parameters and evaluating the fitted curve
//! so that it can be drawn over the data.
//!
//! The JSON is read as an untyped document so that an added field never
//! breaks the report; what is needed is `model`, `fit_space`,
//! `parameters.NAME.value` (and `.stderr`), `statistics.r_squared` and
//! `range.x_first`/`range.x_last`.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::data::fmt_num;
use crate::error::{Error, Result};

/// A fit result as far as drawing and the report need it.
#[derive(Debug, Clone)]
pub struct Fit {
    pub path: PathBuf,
    pub model: String,
    pub log_space: bool,
    pub doc: Value,
}

impl Fit {
    pub fn open(path: &Path) -> Result<Fit> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::file(path, e))?;
        let doc: Value = serde_json::from_str(&text)
            .map_err(|e| Error::input(path, format!("not valid JSON ({e})")))?;
        Fit::from_value(path, doc)
    }

    pub fn from_value(path: &Path, doc: Value) -> Result<Fit> {
        let model = doc
            .get("model")
            .and_then(Value::as_str)
            .ok_or_else(|| {
                Error::input(
                    path,
                    "no `model` field: not a chain-fit result (docs/fit.md)",
                )
            })?
            .to_owned();
        if doc.get("parameters").and_then(Value::as_object).is_none() {
            return Err(Error::input(
                path,
                "no `parameters` object: not a chain-fit result (docs/fit.md)",
            ));
        }
        let log_space = doc
            .get("fit_space")
            .and_then(Value::as_str)
            .is_some_and(|s| s.starts_with("log"));
        Ok(Fit {
            path: path.to_path_buf(),
            model,
            log_space,
            doc,
        })
    }

    /// Value of a parameter, or of a derived quantity.
    pub fn value(&self, name: &str) -> Option<f64> {
        self.doc
            .pointer(&format!("/parameters/{name}/value"))
            .or_else(|| self.doc.pointer(&format!("/derived/{name}/value")))
            .and_then(Value::as_f64)
    }

    pub fn stderr(&self, name: &str) -> Option<f64> {
        self.doc
            .pointer(&format!("/parameters/{name}/stderr"))
            .or_else(|| self.doc.pointer(&format!("/derived/{name}/stderr")))
            .and_then(Value::as_f64)
    }

    pub fn r_squared(&self) -> Option<f64> {
        self.doc
            .pointer("/statistics/r_squared")
            .and_then(Value::as_f64)
    }

    /// The x span of the fitted points.
    pub fn x_range(&self) -> Option<(f64, f64)> {
        let a = self.doc.pointer("/range/x_first").and_then(Value::as_f64)?;
        let b = self.doc.pointer("/range/x_last").and_then(Value::as_f64)?;
        Some((a.min(b), a.max(b)))
    }

    fn need(&self, name: &str) -> Result<f64> {
        self.value(name).ok_or_else(|| {
            Error::input(
                &self.path,
                format!("model `{}` without parameter `{name}`", self.model),
            )
        })
    }

    /// The fitted curve at `x`, in the data's units.
    pub fn eval(&self, x: f64) -> Result<f64> {
        Ok(match self.model.as_str() {
            "erfc" => {
                let (a, tau, s, b) = (
                    self.need("v_a")?,
                    self.need("tau_star_us")?,
                    self.need("sigma_us")?,
                    self.need("v_b")?,
                );
                a * erfc((x - tau) / s) + b
            }
            "powerlaw" => {
                let b = self.need("b")?;
                let a = match self.value("a") {
                    Some(a) => a,
                    None => 10f64.powf(self.need("log10_a")?),
                };
                a * x.powf(b)
            }
            "line" => self.need("intercept")? + self.need("slope")? * x,
            "quadratic" => {
                let (c0, c1, c2) = (self.need("c0")?, self.need("c1")?, self.need("c2")?);
                if self.log_space {
                    let u = x.log10();
                    10f64.powf(c0 + c1 * u + c2 * u * u)
                } else {
                    c0 + c1 * x + c2 * x * x
                }
            }
            "maxwell" => {
                let norm = self.need("norm")?;
                let mean = self.value("mean").unwrap_or(0.0);
                let s = self.need("sigma_v")?;
                let d = x - mean;
                norm / ((2.0 * std::f64::consts::PI).sqrt() * s) * (-d * d / (2.0 * s * s)).exp()
            }
            other => {
                return Err(Error::input(
                    &self.path,
                    format!("model `{other}`: expected erfc, powerlaw, line, quadratic or maxwell"),
                ));
            }
        })
    }

    /// `points` samples of the curve over `[lo, hi]` (log-spaced if `log`).
    pub fn curve(
        &self,
        lo: f64,
        hi: f64,
        points: usize,
        log: bool,
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        let n = points.max(2);
        let mut xs = Vec::with_capacity(n);
        let mut ys = Vec::with_capacity(n);
        for i in 0..n {
            let f = i as f64 / (n - 1) as f64;
            let x = if log && lo > 0.0 && hi > 0.0 {
                10f64.powf(lo.log10() + f * (hi.log10() - lo.log10()))
            } else {
                lo + f * (hi - lo)
            };
            let y = self.eval(x)?;
            if y.is_finite() {
                xs.push(x);
                ys.push(y);
            }
        }
        Ok((xs, ys))
    }

    /// A legend line: the model and its key numbers.
    pub fn legend(&self) -> String {
        let pm = |name: &str| -> String {
            match (self.value(name), self.stderr(name)) {
                (Some(v), Some(e)) if e.is_finite() && e > 0.0 => {
                    format!("{} ± {}", fmt_num(v), fmt_num(e))
                }
                (Some(v), _) => fmt_num(v),
                _ => "?".into(),
            }
        };
        let r2 = self
            .r_squared()
            .map(|r| format!(", R² = {}", fmt_num(r)))
            .unwrap_or_default();
        match self.model.as_str() {
            "erfc" => format!("erfc fit: σ = {} µs{r2}", pm("sigma_us")),
            "powerlaw" => format!("fit ∝ x^b, b = {}", pm("b")),
            "line" => format!("line fit: slope = {}", pm("slope")),
            "quadratic" => format!("quadratic fit{r2}"),
            "maxwell" => match self.value("kbt_mg_mm2_per_us2") {
                Some(t) => format!("Maxwell–Boltzmann, k_BT = {}", fmt_num(t)),
                None => format!("Maxwell–Boltzmann, σ_v = {}", pm("sigma_v")),
            },
            other => format!("{other} fit"),
        }
    }
}

/// Complementary error function, |relative error| < 1.2e-7 (Numerical
/// Recipes' Chebyshev fit): enough to draw a fitted curve.
pub fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let r = t
        * (-z * z - 1.265_512_23
            + t * (1.000_023_68
                + t * (0.374_091_96
                    + t * (0.096_784_18
                        + t * (-0.186_288_06
                            + t * (0.278_868_07
                                + t * (-1.135_203_98
                                    + t * (1.488_515_87
                                        + t * (-0.822_152_23 + t * 0.170_872_77)))))))))
            .exp();
    if x >= 0.0 { r } else { 2.0 - r }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn erfc_known_values() {
        assert!((erfc(0.0) - 1.0).abs() < 1e-7);
        assert!((erfc(1.0) - 0.157_299_207_050_285_1).abs() < 1e-7);
        assert!((erfc(-1.0) - 1.842_700_792_949_715).abs() < 1e-7);
        assert!(erfc(6.0) < 1e-15);
    }

    fn fit(doc: Value) -> Fit {
        Fit::from_value(Path::new("f.json"), doc).unwrap()
    }

    #[test]
    fn models_evaluate() {
        let p = |v: f64| json!({"value": v, "stderr": 0.01});
        let pl = fit(json!({"model": "powerlaw", "fit_space": "log10-log10",
            "parameters": {"log10_a": p(1.0), "b": p(-0.5)}}));
        assert!((pl.eval(100.0).unwrap() - 1.0).abs() < 1e-12);
        assert!(pl.legend().contains("-0.5"), "{}", pl.legend());
        let q = fit(json!({"model": "quadratic", "fit_space": "log10-log10",
            "parameters": {"c0": p(0.0), "c1": p(1.0), "c2": p(1.0)}}));
        assert!((q.eval(10.0).unwrap() - 100.0).abs() < 1e-9);
        let l = fit(json!({"model": "line", "parameters": {"intercept": p(1.0), "slope": p(2.0)}}));
        assert_eq!(l.eval(3.0).unwrap(), 7.0);
        let m = fit(json!({"model": "maxwell", "parameters": {"norm": p(1.0), "sigma_v": p(2.0)}}));
        let peak = 1.0 / ((2.0 * std::f64::consts::PI).sqrt() * 2.0);
        assert!((m.eval(0.0).unwrap() - peak).abs() < 1e-12);
        let e = fit(
            json!({"model": "erfc", "parameters": {"v_a": p(1.0), "tau_star_us": p(10.0),
            "sigma_us": p(2.0), "v_b": p(0.5)}}),
        );
        assert!((e.eval(10.0).unwrap() - 1.5).abs() < 1e-7);
        assert!(Fit::from_value(Path::new("x.json"), json!({"a": 1})).is_err());
    }
}
