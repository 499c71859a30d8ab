//! Fitted curves from a result: the model that wrote a [`FitResult`] is
//! rebuilt from its name and settings ([`crate::models::rebuild`]), so that
//! a reader (chain-report) draws a fit without a second copy of any model.
//!
//! ```
//! use chain_fit::{Data, FitOptions, fit, models::Line};
//!
//! let x: Vec<f64> = (0..10).map(f64::from).collect();
//! let y: Vec<f64> = x.iter().map(|x| 1.0 + 2.0 * x + 0.01 * (x * 7.0).sin()).collect();
//! let r = fit(&Line::new("t_us", "y_mm"), &Data::new("ex", x, y), "t_us", "y_mm", &FitOptions::default())?;
//! assert!((r.eval(20.0)? - 41.0).abs() < 0.05);
//! assert!(r.legend().starts_with("line fit: slope = "), "{}", r.legend());
//! # Ok::<(), chain_fit::Error>(())
//! ```

use std::path::Path;

use chain_io::numfmt::short_number;

use crate::error::{Error, Result};
use crate::model::Model;
use crate::result::{FitResult, SCHEMA, SCHEMA_V1, upgrade_v1};

impl FitResult {
    /// Reads a result file written by `chain-fit`: schema `chain-fit/2`, or
    /// `chain-fit/1` with its fields mapped onto /2's
    /// ([`crate::result::upgrade_v1`]: `stderr` is then the honest error
    /// for both).
    pub fn read(path: &Path) -> Result<FitResult> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| {
            Error::Io(chain_io::Error::Io {
                path: path.to_path_buf(),
                source: e,
            })
        })?;
        let not_a_result = |problem: &str| {
            Error::data(
                &name,
                format!(
                    "not a chain-fit result ({}; see docs/fit.md)",
                    chain_io::clip(problem)
                ),
            )
        };
        let mut doc: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| not_a_result(&e.to_string()))?;
        // The schema first: a file of another version is named as such,
        // not by the first field that does not read.
        match doc.get("schema").and_then(serde_json::Value::as_str) {
            Some(SCHEMA) => {}
            Some(SCHEMA_V1) => upgrade_v1(&mut doc),
            Some(other) => {
                return Err(Error::data(
                    &name,
                    format!(
                        "schema `{}`, expected `{SCHEMA}` (or `{SCHEMA_V1}`)",
                        chain_io::clip(other)
                    ),
                ));
            }
            None => return Err(not_a_result("no `schema` string")),
        }
        // The field that does not read is named (`provenance.run.grains`).
        let result: FitResult = serde_path_to_error::deserialize(doc).map_err(|e| {
            let at = e.path().to_string();
            let inner = e.into_inner().to_string();
            if at == "." || at == "?" {
                not_a_result(&inner)
            } else {
                not_a_result(&format!("{at}: {inner}"))
            }
        })?;
        // The embedded run record is checked as a table's is, so that what
        // a reader takes from it is there and in range.
        if let Some(run) = &result.provenance.run {
            run.check().map_err(|e| {
                Error::data(
                    &name,
                    format!(
                        "provenance.run: not a valid run record ({})",
                        chain_io::clip(&e)
                    ),
                )
            })?;
        }
        Ok(result)
    }

    /// The model that produced this result.
    pub fn rebuild_model(&self) -> Result<Box<dyn Model>> {
        crate::models::rebuild(&self.model, &self.x_column, &self.y_column, &self.settings)
            .ok_or_else(|| {
                Error::data(
                    &self.input,
                    format!(
                        "unknown model `{}` (this chain-fit knows {})",
                        chain_io::clip(&self.model),
                        crate::models::NAMES.join(", ")
                    ),
                )
            })
    }

    /// The fitted parameters in the model's order.
    pub fn parameter_values(&self) -> Result<Vec<f64>> {
        self.parameter_order
            .iter()
            .map(|name| {
                self.parameters.get(name).map(|p| p.value).ok_or_else(|| {
                    Error::data(
                        &self.input,
                        format!("parameter `{name}` is listed in parameter_order but missing"),
                    )
                })
            })
            .collect()
    }

    /// The fitted curve at `x`, both in the input's units (a log-space fit
    /// is evaluated in log space and mapped back).
    pub fn eval(&self, x: f64) -> Result<f64> {
        let model = self.rebuild_model()?;
        let p = self.parameter_values()?;
        Ok(model.to_input(model.eval(model.input_to_fit_space(x, true), &p), false))
    }

    /// `points` samples of the curve over `[lo, hi]` (log-spaced when `log`
    /// and the bounds are positive); non-finite values are left out.
    pub fn curve(
        &self,
        lo: f64,
        hi: f64,
        points: usize,
        log: bool,
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        let model = self.rebuild_model()?;
        let p = self.parameter_values()?;
        let n = points.max(2);
        let (mut xs, mut ys) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for i in 0..n {
            let f = i as f64 / (n - 1) as f64;
            let x = if log && lo > 0.0 && hi > 0.0 {
                10f64.powf(lo.log10() + f * (hi.log10() - lo.log10()))
            } else {
                lo + f * (hi - lo)
            };
            let y = model.to_input(model.eval(model.input_to_fit_space(x, true), &p), false);
            if y.is_finite() {
                xs.push(x);
                ys.push(y);
            }
        }
        Ok((xs, ys))
    }

    /// The x span of the fitted points (input units).
    pub fn x_span(&self) -> (f64, f64) {
        let (a, b) = (self.range.x_first, self.range.x_last);
        (a.min(b), a.max(b))
    }

    /// A legend line: the model and its key numbers.
    pub fn legend(&self) -> String {
        match self.rebuild_model() {
            Ok(m) => m.legend(self),
            Err(_) => format!("{} fit", self.model),
        }
    }

    /// `value ± stderr` of a parameter or derived quantity, short.
    pub fn value_with_error(&self, name: &str) -> String {
        match (self.value(name), self.stderr(name)) {
            (Some(v), Some(e)) if e.is_finite() && e > 0.0 => {
                format!("{} ± {}", short_number(v), short_number(e))
            }
            (Some(v), _) => short_number(v),
            _ => "?".into(),
        }
    }
}
