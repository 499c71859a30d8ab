//! One number picked out of an input's provenance: its run record, an
//! analysis' results, or a JSON document (a fit result), addressed by a
//! [`ValueSpec`]. `chain-fit collect` builds its x–y tables with these, and
//! `chain-report` places its points with the same grammar.
//!
//! Grammar: `[abs:|neg:]BASE`, BASE one of
//!
//! | spec | value |
//! |---|---|
//! | `n` | number of grains N |
//! | `dw` | D_w of the right-wall contact (mm µs²/mg) |
//! | `d` | D of the grain–grain contacts (contact 1) |
//! | `rho-dw` | ρD_w: the density of grain N × D_w of the right wall ((mm/µs)⁻²) |
//! | `rho-d` | ρD of the grains: grain 1's density × D |
//! | `clock` | the clock factor (ρD/ρD_steel)^{2/5} (1 when not recorded) |
//! | `run:/POINTER` | a JSON pointer into `chain.run` |
//! | `result:/POINTER`, `/POINTER` | into `chain.analyze.result` of a table, or into the document of a JSON file |
//!
//! ```
//! use chain_io::pick::{Source, ValueSpec};
//! use chain_io::RunRecord;
//!
//! let run = RunRecord::synthetic(&[1.0, 1.0], &[2.0, 3.0, 4.0], 1.0);
//! let src = Source::from_parts("fit.json", Some(run), Some(serde_json::json!({"kappa_final": -0.15})));
//! assert_eq!(ValueSpec::parse("n")?.eval(&src)?, 2.0);
//! assert_eq!(ValueSpec::parse("abs:/kappa_final")?.eval(&src)?, 0.15);
//! # Ok::<(), chain_io::Error>(())
//! ```

use std::path::{Path, PathBuf};

use chain_physics::Side;
use serde_json::Value;

use crate::error::{Error, Result};
use crate::provenance::{ANALYSIS_RESULT_KEY, RUN_KEY, RunRecord, STAGES_KEY};
use crate::table::TableReader;

/// What an input says about itself: the run record, the scalar results and
/// the stages. For a Parquet table these come from its key-value metadata;
/// for a JSON file (a fit result) the document itself is the result and the
/// run record is at `/provenance/run` (or the first `chain.run` object in it).
#[derive(Debug, Clone)]
pub struct Source {
    /// The input's path.
    pub path: PathBuf,
    /// The run record, when the input has one.
    pub run: Option<RunRecord>,
    /// The scalar results (`chain.analyze.result`, or a fit result's document).
    pub result: Option<Value>,
    /// The stages (`chain.stages`), when recorded.
    pub stages: Option<Value>,
}

impl Source {
    /// Opens a Parquet table's footer, or parses a `.json` file.
    pub fn open(path: &Path) -> Result<Source> {
        if path.extension().and_then(|e| e.to_str()) == Some("json") {
            let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
            let doc: Value = serde_json::from_str(&text).map_err(|e| Error::Invalid {
                path: path.to_path_buf(),
                problem: format!("not valid JSON ({})", crate::error::clip(&e.to_string())),
            })?;
            let run = json_run_record(path, &doc)?;
            let stages = doc
                .pointer("/provenance/stages")
                .or_else(|| find_key(&doc, STAGES_KEY))
                .cloned();
            return Ok(Source {
                path: path.to_path_buf(),
                run,
                result: Some(doc),
                stages,
            });
        }
        let arg = path.to_str().ok_or_else(|| Error::Invalid {
            path: path.to_path_buf(),
            problem: "file name is not UTF-8".into(),
        })?;
        Source::from_reader(&TableReader::open(arg)?)
    }

    /// From a table's footer.
    pub fn from_reader(reader: &TableReader) -> Result<Source> {
        let run = match reader.metadata().get(RUN_KEY) {
            Some(_) => Some(reader.run_record()?),
            None => None,
        };
        Ok(Source {
            path: reader.name().clone(),
            run,
            result: reader.metadata_json(ANALYSIS_RESULT_KEY)?,
            stages: reader.metadata_json(STAGES_KEY)?,
        })
    }

    /// From parts already in memory.
    pub fn from_parts(path: &str, run: Option<RunRecord>, result: Option<Value>) -> Source {
        Source {
            path: PathBuf::from(path),
            run,
            result,
            stages: None,
        }
    }

    /// The run record, or an error saying which spec needed it.
    pub fn run(&self, what: &str) -> Result<&RunRecord> {
        self.run.as_ref().ok_or_else(|| Error::Invalid {
            path: self.path.clone(),
            problem: format!("no `{RUN_KEY}` record, which `{what}` needs"),
        })
    }
}

/// The run record a JSON document embeds: at `/provenance/run` (`null`
/// there: none), else the first `chain.run` object in it. It is parsed and
/// checked as a table's is ([`RunRecord::check`]), so that every value read
/// from it later is present, of its type and in range.
fn json_run_record(path: &Path, doc: &Value) -> Result<Option<RunRecord>> {
    let (key, value) = match doc.pointer("/provenance/run") {
        Some(Value::Null) => return Ok(None),
        Some(v) => ("provenance.run", Some(v)),
        None => (RUN_KEY, find_key(doc, RUN_KEY)),
    };
    let Some(value) = value else {
        return Ok(None);
    };
    let bad = |problem: String| Error::Metadata {
        path: path.to_path_buf(),
        key: key.into(),
        problem,
    };
    if !value.is_object() {
        return Err(bad("expected a run record (an object)".into()));
    }
    let run: RunRecord = serde_path_to_error::deserialize(value).map_err(|e| {
        bad(format!(
            "{}: {}",
            crate::error::clip(&e.path().to_string()),
            crate::error::clip(&e.into_inner().to_string())
        ))
    })?;
    run.check().map_err(|e| {
        bad(format!(
            "not a valid run record ({})",
            crate::error::clip(&e)
        ))
    })?;
    Ok(Some(run))
}

/// First value under `key` in a depth-first walk of `doc`.
fn find_key<'a>(doc: &'a Value, key: &str) -> Option<&'a Value> {
    match doc {
        Value::Object(map) => map
            .get(key)
            .or_else(|| map.values().find_map(|v| find_key(v, key))),
        Value::Array(items) => items.iter().find_map(|v| find_key(v, key)),
        _ => None,
    }
}

/// A parsed value spec (see the module docs for the grammar).
#[derive(Debug, Clone, PartialEq)]
pub struct ValueSpec {
    /// The spec as given.
    pub text: String,
    base: Base,
    transform: Transform,
}

#[derive(Debug, Clone, PartialEq)]
enum Base {
    N,
    Dw,
    D,
    RhoDw,
    RhoD,
    Clock,
    Run(String),
    Result(String),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Transform {
    None,
    Abs,
    Neg,
}

impl ValueSpec {
    /// Parses a value spec (the grammar is in the module docs); a spec it
    /// does not know is a usage error naming it.
    pub fn parse(text: &str) -> Result<ValueSpec> {
        let (transform, rest) = if let Some(r) = text.strip_prefix("abs:") {
            (Transform::Abs, r)
        } else if let Some(r) = text.strip_prefix("neg:") {
            (Transform::Neg, r)
        } else {
            (Transform::None, text)
        };
        let base = match rest {
            "n" => Base::N,
            "dw" => Base::Dw,
            "d" => Base::D,
            "rho-dw" => Base::RhoDw,
            "rho-d" => Base::RhoD,
            "clock" => Base::Clock,
            _ => {
                if let Some(p) = rest.strip_prefix("run:") {
                    Base::Run(check_pointer(text, p)?)
                } else if let Some(p) = rest.strip_prefix("result:") {
                    Base::Result(check_pointer(text, p)?)
                } else if rest.starts_with('/') {
                    Base::Result(rest.to_owned())
                } else {
                    return Err(Error::Usage(format!(
                        "value `{}`: expected n, dw, d, rho-dw, rho-d, clock, run:/POINTER, result:/POINTER or /POINTER (optionally after abs: or neg:)",
                        crate::error::clip(text)
                    )));
                }
            }
        };
        Ok(ValueSpec {
            text: text.to_owned(),
            base,
            transform,
        })
    }

    /// The value for one input; an error names the file and the spec.
    pub fn eval(&self, src: &Source) -> Result<f64> {
        let v = self.eval_base(src)?;
        if !v.is_finite() {
            return Err(self.invalid(src, format!("is {v}, expected a finite number")));
        }
        Ok(match self.transform {
            Transform::None => v,
            Transform::Abs => v.abs(),
            Transform::Neg => -v,
        })
    }

    fn invalid(&self, src: &Source, problem: String) -> Error {
        Error::Invalid {
            path: src.path.clone(),
            problem: format!("`{}` {problem}", crate::error::clip(&self.text)),
        }
    }

    fn eval_base(&self, src: &Source) -> Result<f64> {
        let need = |v: Option<f64>, what: &str| {
            v.ok_or_else(|| self.invalid(src, format!("needs {what}, which chain.run lacks")))
        };
        // What the record says, in range: a prefactor D, a density or a
        // clock factor that is not a positive number is a broken record,
        // not a point to place.
        let positive = |v: f64, field: &str| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(self.invalid(src, format!("needs chain.run {field} > 0, found {v}")))
            }
        };
        let wall = "D_w of the right wall (is it a free end?)";
        let grains = "the grain–grain D (contact 1)";
        let density = |run: &RunRecord, side: Side| {
            let g = run.end_grain(side);
            positive(
                g.material.density_mg_per_mm3,
                &format!("grain {} density_mg_per_mm3", g.grain),
            )
        };
        match &self.base {
            Base::N => Ok(src.run(&self.text)?.grain_count as f64),
            Base::Dw => positive(
                need(src.run(&self.text)?.d_w(Side::Right), wall)?,
                "D_w of the right wall",
            ),
            Base::D => positive(need(src.run(&self.text)?.d_g(), grains)?, "D of contact 1"),
            Base::RhoDw => {
                let run = src.run(&self.text)?;
                positive(need(run.d_w(Side::Right), wall)?, "D_w of the right wall")?;
                density(run, Side::Right)?;
                need(run.rho_d_w(Side::Right), wall)
            }
            Base::RhoD => {
                let run = src.run(&self.text)?;
                positive(need(run.d_g(), grains)?, "D of contact 1")?;
                density(run, Side::Left)?;
                need(run.rho_d(), grains)
            }
            Base::Clock => positive(src.run(&self.text)?.clock_factor(), "clock.factor"),
            Base::Run(p) => {
                let run = serde_json::to_value(src.run(&self.text)?).expect("records serialise");
                run.pointer(p).and_then(Value::as_f64).ok_or_else(|| {
                    self.invalid(
                        src,
                        format!(
                            "chain.run{} is missing or not a number",
                            crate::error::clip(p)
                        ),
                    )
                })
            }
            Base::Result(p) => {
                let res = src.result.as_ref().ok_or_else(|| {
                    self.invalid(
                        src,
                        format!("needs `{ANALYSIS_RESULT_KEY}` metadata, which the file lacks"),
                    )
                })?;
                res.pointer(p).and_then(Value::as_f64).ok_or_else(|| {
                    self.invalid(
                        src,
                        format!("{} is missing or not a number", crate::error::clip(p)),
                    )
                })
            }
        }
    }
}

fn check_pointer(text: &str, p: &str) -> Result<String> {
    if p.starts_with('/') {
        Ok(p.to_owned())
    } else {
        Err(Error::Usage(format!(
            "value `{}`: a JSON pointer starts with `/`",
            crate::error::clip(text)
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_parse_and_evaluate() {
        let mut run = RunRecord::synthetic(&[2.0, 2.0, 2.0], &[1.0, 1.0, 1.0, 1.0], 1.0);
        for c in &mut run.contacts {
            c.d_mm_us2_per_mg = Some(0.5);
        }
        for g in &mut run.grains {
            g.material.density_mg_per_mm3 = 4.0;
        }
        let src = Source::from_parts(
            "t.parquet",
            Some(run),
            Some(serde_json::json!({"a": {"b": -3.0}})),
        );
        let eval = |s: &str| ValueSpec::parse(s).unwrap().eval(&src).unwrap();
        assert_eq!(eval("n"), 3.0);
        assert_eq!(eval("dw"), 0.5);
        assert_eq!(eval("rho-dw"), 2.0);
        assert_eq!(eval("rho-d"), 2.0);
        assert_eq!(eval("clock"), 1.0);
        assert_eq!(eval("/a/b"), -3.0);
        assert_eq!(eval("abs:result:/a/b"), 3.0);
        assert_eq!(eval("neg:run:/grain_count"), -3.0);
        assert!(ValueSpec::parse("bogus").is_err());
        assert!(ValueSpec::parse("run:grain_count").is_err());
        let err = ValueSpec::parse("/nope").unwrap().eval(&src).unwrap_err();
        assert!(err.to_string().contains("/nope is missing"), "{err}");
        let long = format!("/{}", "x".repeat(10_000));
        let err = ValueSpec::parse(&long).unwrap().eval(&src).unwrap_err();
        assert!(err.to_string().len() < 300, "the pointer is clipped");
    }
}
