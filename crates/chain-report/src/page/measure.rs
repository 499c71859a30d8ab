//! The values of `data/paper-values.json`: each statement of the paper,
//! the value the pipelines measured for it (a value spec on a file under
//! `--fits`) and its check, *agrees* or *differs*.
//!
//! ```
//! use chain_report::page::measure::Check;
//!
//! let check = Check::from_entry(&serde_json::json!({"check": {"value": -0.5, "abs_tol": 0.1}})).unwrap();
//! assert!(check.verdict(-0.52, Some(0.03)).agrees);
//! assert!(!check.verdict(-0.8, Some(0.01)).agrees);
//! ```

use std::path::{Path, PathBuf};

use chain_fit::curve::short_number;
use chain_io::pick::ValueSpec;
use serde_json::Value;

use crate::error::{Error, Result};
use crate::source::{MAX_JSON_BYTES, open_source, regular_file};

/// The paper's values file, read.
#[derive(Debug, Clone)]
pub struct PaperValues {
    pub path: PathBuf,
    /// The paper's citation.
    pub paper: Option<String>,
    pub entries: Vec<Value>,
}

impl PaperValues {
    pub fn read(path: &Path) -> Result<PaperValues> {
        regular_file(path, Some(MAX_JSON_BYTES))?;
        let text = std::fs::read_to_string(path).map_err(|e| Error::file(path, e))?;
        let doc: Value = serde_json::from_str(&text).map_err(|e| {
            Error::input(
                path,
                format!("not valid JSON ({})", chain_io::clip(&e.to_string())),
            )
        })?;
        let entries = doc
            .get("values")
            .and_then(Value::as_array)
            .cloned()
            .ok_or_else(|| Error::input(path, "expected an object with a `values` array"))?;
        Ok(PaperValues {
            path: path.to_path_buf(),
            paper: doc.get("paper").and_then(Value::as_str).map(str::to_owned),
            entries,
        })
    }
}

/// One statement of the paper beside what was measured.
#[derive(Debug, Clone)]
pub struct Statement {
    pub quantity: String,
    pub figure: String,
    /// What the paper says.
    pub paper: String,
    /// The prediction of the exact scaling, with its basis, where there is one.
    pub prediction: String,
    /// The paper's sentence.
    pub source: String,
    pub measured: Vec<Measured>,
}

/// One measured value of a statement.
#[derive(Debug, Clone)]
pub struct Measured {
    pub label: String,
    pub outcome: Outcome,
}

#[derive(Debug, Clone)]
pub enum Outcome {
    /// The file does not exist yet (`measured.file`).
    NotBuilt(String),
    /// The value ± its standard error, and the check's verdict (if the
    /// statement has a check).
    Value {
        value: f64,
        stderr: Option<f64>,
        verdict: Option<Verdict>,
    },
}

/// Whether a value agrees, and against what.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    pub agrees: bool,
    /// "within [lo, hi]" or "target ± tol (± 2 s.e.)".
    pub why: String,
}

/// The check of a statement: a range to overlap, or a target within a
/// tolerance (absolute or relative), allowing 2 standard errors.
#[derive(Debug, Clone, PartialEq)]
pub enum Check {
    Range { lo: f64, hi: f64 },
    Target { value: f64, tol: f64 },
}

impl Check {
    /// The entry's `check`, if it has one that says something.
    pub fn from_entry(entry: &Value) -> Option<Check> {
        let check = entry.get("check")?;
        if let Some(r) = check.get("range").and_then(Value::as_array) {
            return Some(Check::Range {
                lo: r
                    .first()
                    .and_then(Value::as_f64)
                    .unwrap_or(f64::NEG_INFINITY),
                hi: r.get(1).and_then(Value::as_f64).unwrap_or(f64::INFINITY),
            });
        }
        let value = check.get("value").and_then(Value::as_f64)?;
        let tol = check
            .get("abs_tol")
            .and_then(Value::as_f64)
            .or_else(|| {
                check
                    .get("rel_tol")
                    .and_then(Value::as_f64)
                    .map(|r| r * value.abs())
            })
            .unwrap_or(0.0);
        Some(Check::Target { value, tol })
    }

    /// The verdict on `v` ± `e`.
    pub fn verdict(&self, v: f64, e: Option<f64>) -> Verdict {
        let e = e.unwrap_or(0.0).abs();
        match *self {
            Check::Range { lo, hi } => Verdict {
                agrees: v + e >= lo && v - e <= hi,
                why: format!("within [{}, {}]", short_number(lo), short_number(hi)),
            },
            Check::Target { value, tol } => Verdict {
                agrees: (v - value).abs() <= tol + 2.0 * e,
                why: format!("{} ± {} (± 2 s.e.)", short_number(value), short_number(tol)),
            },
        }
    }
}

/// Every statement with its measured values; `base` is the folder the
/// `measured.file` paths are relative to.
pub fn measure_all(values: &PaperValues, base: &Path) -> Result<Vec<Statement>> {
    values
        .entries
        .iter()
        .map(|e| statement(e, base, &values.path))
        .collect()
}

fn statement(entry: &Value, base: &Path, values_path: &Path) -> Result<Statement> {
    let get = |k: &str| {
        entry
            .get(k)
            .and_then(Value::as_str)
            .unwrap_or("")
            .to_owned()
    };
    let prediction = match entry.get("prediction") {
        Some(Value::String(s)) => s.clone(),
        Some(Value::Object(o)) => format!(
            "{}{}",
            o.get("text").and_then(Value::as_str).unwrap_or(""),
            o.get("basis")
                .and_then(Value::as_str)
                .map(|b| format!(" ({b})"))
                .unwrap_or_default()
        ),
        _ => String::new(),
    };
    Ok(Statement {
        quantity: get("quantity"),
        figure: get("figure"),
        paper: get("paper"),
        prediction,
        source: get("source"),
        measured: measure(entry, base, values_path)?,
    })
}

fn measure(entry: &Value, base: &Path, values_path: &Path) -> Result<Vec<Measured>> {
    let id = chain_io::clip(entry.get("id").and_then(Value::as_str).unwrap_or("?"));
    let list = match entry.get("measured") {
        None | Some(Value::Null) => return Ok(Vec::new()),
        Some(Value::Array(a)) => a.clone(),
        Some(v @ Value::Object(_)) => vec![v.clone()],
        Some(_) => {
            return Err(Error::input(
                values_path,
                format!("entry `{id}`: `measured` must be an object or an array of objects"),
            ));
        }
    };
    let check = Check::from_entry(entry);
    let spec = |text: &str| {
        ValueSpec::parse(text).map_err(|e| Error::input(values_path, format!("entry `{id}`: {e}")))
    };
    let mut out = Vec::new();
    for m in list {
        let file = m.get("file").and_then(Value::as_str).ok_or_else(|| {
            Error::input(values_path, format!("entry `{id}`: measured.file missing"))
        })?;
        let value_spec = m.get("value").and_then(Value::as_str).ok_or_else(|| {
            Error::input(
                values_path,
                format!(
                    "entry `{id}`: measured.value (a value spec, e.g. /parameters/b/value) missing"
                ),
            )
        })?;
        let label = m
            .get("label")
            .and_then(Value::as_str)
            .unwrap_or(file)
            .to_owned();
        let path = base.join(file);
        if !path.exists() {
            out.push(Measured {
                label,
                outcome: Outcome::NotBuilt(file.to_owned()),
            });
            continue;
        }
        let source = open_source(&path)?;
        let v = spec(value_spec)?.eval(&source)?;
        let scale = m.get("scale").and_then(Value::as_f64).unwrap_or(1.0);
        let e = match m.get("stderr").and_then(Value::as_str) {
            Some(es) => Some(spec(es)?.eval(&source)?),
            None => None,
        };
        let (value, stderr) = (v * scale, e.map(|e| e * scale));
        out.push(Measured {
            label,
            outcome: Outcome::Value {
                value,
                stderr,
                verdict: check.as_ref().map(|c| c.verdict(value, stderr)),
            },
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn verdict(entry: Value, v: f64, e: Option<f64>) -> Option<bool> {
        Check::from_entry(&entry).map(|c| c.verdict(v, e).agrees)
    }

    #[test]
    fn checks_use_range_and_tolerance() {
        let e = json!({"check": {"range": [0.5, 0.6]}});
        assert_eq!(verdict(e.clone(), 0.55, None), Some(true));
        assert_eq!(verdict(e.clone(), 0.7, Some(0.01)), Some(false));
        assert_eq!(verdict(e, 0.62, Some(0.05)), Some(true));
        let e = json!({"check": {"value": -0.5, "abs_tol": 0.1}});
        assert_eq!(verdict(e.clone(), -0.45, None), Some(true));
        assert_eq!(verdict(e, -0.8, Some(0.01)), Some(false));
        let e = json!({"check": {"value": 0.15, "rel_tol": 0.2}});
        assert_eq!(verdict(e.clone(), 0.179, None), Some(true));
        assert_eq!(verdict(e, 0.181, None), Some(false));
        assert_eq!(verdict(json!({}), 1.0, None), None);
        assert_eq!(verdict(json!({"check": {"note": "x"}}), 1.0, None), None);
        assert_eq!(
            Check::from_entry(&json!({"check": {"range": [0.5, 0.6]}}))
                .unwrap()
                .verdict(0.55, None)
                .why,
            "within [0.5, 0.6]"
        );
    }
}
