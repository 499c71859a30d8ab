//! The values of `data/paper-values.json`: each statement of the paper,
//! the value the pipelines measured for it (a value spec on a file under
//! `--fits`) and its check.
//!
//! **The criterion** ([`CRITERION`], written once on the page): a value
//! *agrees* when it lies within 2 combined standard errors of the number it
//! is checked against — the exact prediction where there is one (2/5, 3/5,
//! 5/9, κ_eq = √(8/(9N+10))), else the number the paper states — or inside
//! a range the paper states (widened by 2 standard errors); otherwise it
//! *differs*, and the page says by how many standard errors. A statement
//! without a number (no `check`) is *shown*; so is a value checked against a
//! number that carries no standard error (nothing to judge the distance by).
//!
//! The standard error is the one the input carries: a chain-fit result's
//! `stderr`, the jackknife over an ensemble's members where its
//! `stderr_kind` says so (a `chain-fit/1` file's `stderr_members`), else
//! the classical one (which assumes independent residuals: for one chaotic
//! run, optimistic); an analysis table's `across_members/FIELD/sem`
//! (over K members). Each value on the page says which it is.
//!
//! The file is read and typed in `values`, a value is judged in `check`,
//! its standard error found in `uncertainty`; this module puts them together
//! ([`measure_all`]).
//!
//! ```
//! use chain_report::page::measure::{Check, Judgement};
//!
//! let check = Check::parse(&serde_json::json!({"value": 0.4})).unwrap().unwrap();
//! assert_eq!(check.verdict(0.381, Some(0.01), None).judgement, Judgement::Agrees);
//! let v = check.verdict(0.369, Some(0.01), None);
//! assert_eq!(v.judgement, Judgement::Differs);
//! assert_eq!(v.text(), "differs (3.1 s.e.)");
//! ```

mod check;
mod uncertainty;
mod values;

use std::path::Path;

use chain_io::pick::ValueSpec;

use crate::error::{Error, Result};
use crate::source::open_source;

pub use check::{Check, Judgement, Target, Verdict};
pub use uncertainty::ErrorKind;
use uncertainty::uncertainty;
pub use values::{
    CheckSpec, Entry, MeasuredList, MeasuredSpec, PaperValues, Prediction, PredictionBasis,
};

/// How many combined standard errors a value may lie from its number.
pub const SE_LIMIT: f64 = 2.0;

/// The check column's criterion, as the page states it (once, above the table).
pub const CRITERION: &str = "agrees: the measured value lies within 2 combined standard errors \
    of the number it is checked against (the exact prediction where there is one, else the \
    number the paper states), or inside a range the paper states (widened by 2 standard errors). \
    differs: otherwise, with the distance in standard errors (from the range's nearer end). \
    shown: the paper states no number, or the value carries no standard error to judge by. \
    The standard error is the jackknife one over the ensemble's members where a fit has it, \
    the standard error of the mean over the members for an analysis result, and otherwise a \
    fit's classical one, labelled as such: it assumes independent residuals, which one chaotic \
    run does not have, and is optimistic.";
/// One statement of the paper beside what was measured.
#[derive(Debug, Clone)]
pub struct Statement {
    /// What is measured, as the values file names it.
    pub quantity: String,
    /// The paper's figure the statement is about.
    pub figure: String,
    /// What the paper says.
    pub paper: String,
    /// The prediction of the exact scaling, with its basis, where there is one.
    pub prediction: String,
    /// The paper's sentence.
    pub source: String,
    /// The pipelines' values, one per `measured` spec.
    pub measured: Vec<Measured>,
}

/// One measured value of a statement.
#[derive(Debug, Clone)]
pub struct Measured {
    /// The value's label on the page (its spec's `label`, else its file).
    pub label: String,
    /// The value and its check, or that its file is not built.
    pub outcome: Outcome,
}

/// What became of one measured value.
#[derive(Debug, Clone)]
pub enum Outcome {
    /// The file does not exist yet (`measured.file`).
    NotBuilt(String),
    /// The value ± its standard error (and where that comes from), and the
    /// check's verdict.
    Value {
        /// The value (times the spec's `scale`).
        value: f64,
        /// Its standard error, where the input carries one.
        stderr: Option<f64>,
        /// Where the standard error comes from.
        error_kind: Option<ErrorKind>,
        /// The check's verdict on the value.
        verdict: Verdict,
    },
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

fn statement(entry: &Entry, base: &Path, values_path: &Path) -> Result<Statement> {
    Ok(Statement {
        quantity: entry.quantity.clone(),
        figure: entry.figure.clone(),
        paper: entry.paper.clone(),
        prediction: entry
            .prediction
            .as_ref()
            .map(Prediction::describe)
            .unwrap_or_default(),
        source: entry.source.clone(),
        measured: measure(entry, base, values_path)?,
    })
}
fn measure(entry: &Entry, base: &Path, values_path: &Path) -> Result<Vec<Measured>> {
    let id = chain_io::clip(entry.id.as_deref().unwrap_or("?"));
    let check = match &entry.check {
        Some(spec) => Check::from_spec(spec)
            .map_err(|e| Error::input(values_path, format!("entry `{id}`: {e}")))?,
        None => None,
    };
    let spec = |text: &str| {
        ValueSpec::parse(text).map_err(|e| Error::input(values_path, format!("entry `{id}`: {e}")))
    };
    let mut out = Vec::new();
    for m in &entry.measured.0 {
        let label = m.label.clone().unwrap_or_else(|| m.file.clone());
        let path = base.join(&m.file);
        if !path.exists() {
            out.push(Measured {
                label,
                outcome: Outcome::NotBuilt(m.file.clone()),
            });
            continue;
        }
        let source = open_source(&path)?;
        let v = spec(&m.value)?.eval(&source)?;
        let scale = m.scale.unwrap_or(1.0);
        if let Some(s) = &m.stderr {
            spec(s)?;
        }
        let (e, error_kind) = uncertainty(&source, &m.value, m.stderr.as_deref())
            .map_err(|e| Error::input(&path, format!("entry `{id}`: measured.stderr: {e}")))?;
        let (value, stderr) = (v * scale, e.map(|e| (e * scale).abs()));
        let grains = source.run.as_ref().map(|r| r.grain_count);
        let verdict = match &check {
            Some(c) => c.verdict(value, stderr, grains),
            None => Verdict::shown("the paper states no number"),
        };
        out.push(Measured {
            label,
            outcome: Outcome::Value {
                value,
                stderr,
                error_kind,
                verdict,
            },
        });
    }
    Ok(out)
}
