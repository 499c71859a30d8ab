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
//! ```
//! use chain_report::page::measure::{Check, Judgement};
//!
//! let check = Check::parse(&serde_json::json!({"value": 0.4})).unwrap().unwrap();
//! assert_eq!(check.verdict(0.381, Some(0.01), None).judgement, Judgement::Agrees);
//! let v = check.verdict(0.369, Some(0.01), None);
//! assert_eq!(v.judgement, Judgement::Differs);
//! assert_eq!(v.text(), "differs (3.1 s.e.)");
//! ```

use std::path::{Path, PathBuf};

use chain_io::numfmt::short_number;
use chain_io::pick::{Source, ValueSpec};
use chain_physics::equilibrium::{VIRIAL_KINETIC_FRACTION, kappa_eq};
use serde::{Deserialize, Deserializer};
use serde_json::Value;

use crate::error::{Error, Result};
use crate::source::{MAX_JSON_BYTES, open_source, regular_file};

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

/// The paper's values file, read: every entry typed ([`Entry`]), so a
/// key the format does not have is refused with the entry it is in.
#[derive(Debug, Clone)]
pub struct PaperValues {
    pub path: PathBuf,
    /// The paper's citation.
    pub paper: Option<String>,
    pub entries: Vec<Entry>,
}

/// `data/paper-values.json` as written: the citation, what the file is,
/// the entries (each read on its own, so that an error names its entry).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ValuesFile {
    paper: Option<String>,
    #[serde(default, rename = "about")]
    _about: Option<String>,
    values: Vec<Value>,
}

/// One statement of the paper (an element of `values`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Entry {
    pub id: Option<String>,
    #[serde(default)]
    pub quantity: String,
    #[serde(default)]
    pub figure: String,
    /// What the paper says.
    #[serde(default)]
    pub paper: String,
    /// The paper's sentence.
    #[serde(default)]
    pub source: String,
    pub prediction: Option<Prediction>,
    /// How the value is checked; absent: shown.
    pub check: Option<CheckSpec>,
    /// Where the pipelines' measurement is.
    #[serde(default)]
    pub measured: MeasuredList,
}

/// What the exact scaling or a textbook argument predicts: a sentence, or
/// one with its basis.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum Prediction {
    Text(String),
    Based(PredictionBasis),
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PredictionBasis {
    pub text: String,
    pub basis: Option<String>,
}

impl Prediction {
    /// `text (basis)`.
    fn describe(&self) -> String {
        match self {
            Prediction::Text(t) => t.clone(),
            Prediction::Based(PredictionBasis { text, basis }) => match basis {
                Some(b) => format!("{text} ({b})"),
                None => text.clone(),
            },
        }
    }
}

/// `check` as written: `{"value": X}`, `{"exact": NAME}` or `{"range":
/// [lo, hi]}`, optionally with `stderr` (the number's own) and a `note`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckSpec {
    pub value: Option<f64>,
    pub exact: Option<String>,
    pub range: Option<Vec<f64>>,
    pub stderr: Option<f64>,
    pub note: Option<String>,
}

/// One measurement of a statement: a value spec (and optionally a
/// standard-error spec) on a file under `--fits`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasuredSpec {
    pub file: String,
    /// A value spec, e.g. `/parameters/b/value`.
    pub value: String,
    pub label: Option<String>,
    pub stderr: Option<String>,
    /// A factor the value and its error are multiplied by.
    pub scale: Option<f64>,
}

/// `measured`: one [`MeasuredSpec`] or a list of them.
#[derive(Debug, Clone, Default)]
pub struct MeasuredList(pub Vec<MeasuredSpec>);

impl<'de> Deserialize<'de> for MeasuredList {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        use serde::de::Error as _;
        let list = match Value::deserialize(d)? {
            Value::Null => Vec::new(),
            Value::Array(a) => a,
            v @ Value::Object(_) => vec![v],
            _ => {
                return Err(D::Error::custom(
                    "`measured` must be an object or an array of objects",
                ));
            }
        };
        list.into_iter()
            .map(|m| {
                MeasuredSpec::deserialize(m).map_err(|e| D::Error::custom(format!("measured: {e}")))
            })
            .collect::<std::result::Result<_, _>>()
            .map(MeasuredList)
    }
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
        let file = ValuesFile::deserialize(doc).map_err(|e| {
            Error::input(
                path,
                format!(
                    "expected an object with a `values` array ({})",
                    chain_io::clip(&e.to_string())
                ),
            )
        })?;
        let entries = file
            .values
            .into_iter()
            .enumerate()
            .map(|(i, v)| {
                let id = match v.pointer("/id") {
                    Some(Value::String(id)) => format!("entry `{}`", chain_io::clip(id)),
                    _ => format!("values[{i}]"),
                };
                Entry::deserialize(v).map_err(|e| {
                    Error::input(path, format!("{id}: {}", entry_error(&e.to_string())))
                })
            })
            .collect::<Result<Vec<Entry>>>()?;
        Ok(PaperValues {
            path: path.to_path_buf(),
            paper: file.paper,
            entries,
        })
    }
}

/// A tolerance is no check: the one key of `check` refused with why.
const NO_TOLERANCE: &str = "a tolerance is no check; a value agrees within 2 standard errors \
    of its number, or inside a range the paper states (\"range\": [lo, hi])";

/// A serde error on an entry as the page says it: a tolerance key with
/// why there is none, anything else clipped.
fn entry_error(e: &str) -> String {
    for k in ["abs_tol", "rel_tol"] {
        if e.contains(&format!("unknown field `{k}`")) {
            return format!("check.{k}: {NO_TOLERANCE}");
        }
    }
    chain_io::clip(e)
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
    /// The value ± its standard error (and where that comes from), and the
    /// check's verdict.
    Value {
        value: f64,
        stderr: Option<f64>,
        error_kind: Option<ErrorKind>,
        verdict: Verdict,
    },
}

/// Where a standard error comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum ErrorKind {
    /// A fit's jackknife over an ensemble's members (`stderr` of kind
    /// `members-jackknife`; `stderr_members` in `chain-fit/1`); the
    /// classical one beside it, if the fit has it.
    Jackknife {
        members: Option<u64>,
        classical: Option<f64>,
    },
    /// The standard error of the mean over an ensemble's members
    /// (`across_members/FIELD/sem`).
    Members { members: Option<u64> },
    /// A fit's classical standard error of one series: assumes independent
    /// residuals. `members`: the fitted series was an ensemble's rows
    /// (K members taken as one series); `one_run`: it was one run's.
    Classical { one_run: bool, members: Option<u64> },
    /// A weighted fit's: from the errors of its points, taken as exact.
    Weighted,
    /// Given by the values file's `stderr` spec, of no known kind.
    Given,
}

impl ErrorKind {
    /// How the page labels it.
    pub fn label(&self) -> String {
        let k = |m: &Option<u64>| m.map(|m| format!(" over {m} members")).unwrap_or_default();
        match self {
            ErrorKind::Jackknife { members, classical } => format!(
                "jackknife s.e.{}{}",
                k(members),
                classical
                    .filter(|c| c.is_finite())
                    .map(|c| format!("; classical s.e. {}", short_number(c)))
                    .unwrap_or_default()
            ),
            ErrorKind::Members { members } => format!("s.e. of the mean{}", k(members)),
            ErrorKind::Classical {
                members: Some(m), ..
            } => format!(
                "classical s.e., the {m} members' rows fitted as one series: assumes independent residuals"
            ),
            ErrorKind::Classical { one_run: true, .. } => {
                "classical s.e. of one run, assumes independent residuals".to_owned()
            }
            ErrorKind::Classical { .. } => {
                "classical s.e., assumes independent residuals".to_owned()
            }
            ErrorKind::Weighted => "s.e. of a weighted fit, from its points' errors".to_owned(),
            ErrorKind::Given => "s.e.".to_owned(),
        }
    }
}

/// The check's outcome.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Judgement {
    Agrees,
    Differs,
    /// Nothing to judge by: no stated number, or no standard error.
    Shown,
}

impl Judgement {
    /// The word on the page (also its CSS class).
    pub fn word(self) -> &'static str {
        match self {
            Judgement::Agrees => "agrees",
            Judgement::Differs => "differs",
            Judgement::Shown => "shown",
        }
    }
}

/// A value's verdict, and against what.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    pub judgement: Judgement,
    /// The distance from the number (or the range's nearer end; 0 inside
    /// it) in combined standard errors, where there is one.
    pub distance_se: Option<f64>,
    /// "0.4 ± 2 s.e.", "within [lo, hi]", "no number stated", …
    pub why: String,
}

impl Verdict {
    /// The cell's text: `agrees (1.2 s.e.)`, `differs (3.1 s.e.)`, `shown`.
    pub fn text(&self) -> String {
        match (self.judgement, self.distance_se) {
            (Judgement::Shown, _) => "shown".to_owned(),
            (j, Some(d)) if d.is_finite() => format!("{} ({:.1} s.e.)", j.word(), d),
            (j, _) => j.word().to_owned(),
        }
    }

    fn shown(why: impl Into<String>) -> Verdict {
        Verdict {
            judgement: Judgement::Shown,
            distance_se: None,
            why: why.into(),
        }
    }

    /// The rule, in one place: agrees within [`SE_LIMIT`] standard errors
    /// (`distance_se`), else differs.
    fn by_distance(distance_se: f64, why: String) -> Verdict {
        Verdict {
            judgement: if distance_se <= SE_LIMIT {
                Judgement::Agrees
            } else {
                Judgement::Differs
            },
            distance_se: Some(distance_se),
            why,
        }
    }
}

/// The number a value is checked against: given, or exact theory.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// A number (the paper's, or a prediction written out: 0.4, 0.6, 1).
    Number(f64),
    /// 5/9 (`chain_physics::equilibrium::VIRIAL_KINETIC_FRACTION`).
    VirialKineticFraction,
    /// κ_eq = √(8/(9N+10)) with N from the measured file's run record.
    KappaEq,
}

/// The check of a statement.
#[derive(Debug, Clone, PartialEq)]
pub enum Check {
    /// Within [`SE_LIMIT`] combined standard errors of a number (which may
    /// carry its own standard error, `stderr`, combined in quadrature).
    Target { target: Target, stderr: f64 },
    /// Inside a range the paper states.
    Range { lo: f64, hi: f64 },
}

impl Check {
    /// A `check` object as JSON: `Ok(None)` when it names no number (the
    /// value is shown); an error names what is wrong with it.
    pub fn parse(check: &Value) -> std::result::Result<Option<Check>, String> {
        let spec = CheckSpec::deserialize(check).map_err(|e| {
            let e = entry_error(&e.to_string());
            if e.starts_with("check.") {
                e
            } else {
                format!("check: {e}")
            }
        })?;
        Check::from_spec(&spec)
    }

    /// The check `spec` states: `Ok(None)` when it names no number.
    pub fn from_spec(spec: &CheckSpec) -> std::result::Result<Option<Check>, String> {
        if let Some(r) = &spec.range {
            return match r[..] {
                [lo, hi] if lo <= hi => Ok(Some(Check::Range { lo, hi })),
                _ => Err("check.range: expected [lo, hi], two numbers with lo ≤ hi".into()),
            };
        }
        let target = match (spec.value, spec.exact.as_deref()) {
            (Some(v), None) => Target::Number(
                Some(v)
                    .filter(|v| v.is_finite())
                    .ok_or("check.value: expected a number")?,
            ),
            (None, Some(name)) => match name {
                "virial_kinetic_fraction" => Target::VirialKineticFraction,
                "kappa_eq" => Target::KappaEq,
                other => {
                    return Err(format!(
                        "check.exact: `{}` is none of virial_kinetic_fraction, kappa_eq",
                        chain_io::clip(other)
                    ));
                }
            },
            (Some(_), Some(_)) => return Err("check: give value or exact, not both".into()),
            (None, None) => return Ok(None),
        };
        let stderr = match spec.stderr {
            None => 0.0,
            Some(e) => Some(e)
                .filter(|e| e.is_finite() && *e >= 0.0)
                .ok_or("check.stderr: expected a number ≥ 0")?,
        };
        Ok(Some(Check::Target { target, stderr }))
    }

    /// The number a target stands for; `grains` is N of the measured run.
    fn number(target: &Target, grains: Option<u32>) -> Option<(f64, String)> {
        match target {
            Target::Number(v) => Some((*v, short_number(*v))),
            Target::VirialKineticFraction => Some((VIRIAL_KINETIC_FRACTION, "5/9".into())),
            Target::KappaEq => grains.filter(|n| *n > 0).map(|n| {
                let k = kappa_eq(n);
                (k, format!("κ_eq(N = {n}) = {}", short_number(k)))
            }),
        }
    }

    /// The verdict on `v` ± `e` (`e` its standard error, if it has one);
    /// `grains`: N of the measured run (for κ_eq).
    pub fn verdict(&self, v: f64, e: Option<f64>, grains: Option<u32>) -> Verdict {
        let e = e.filter(|e| e.is_finite() && *e > 0.0);
        if !v.is_finite() {
            return Verdict::shown("the value is not a number");
        }
        match self {
            Check::Range { lo, hi } => {
                let why = format!("within [{}, {}]", short_number(*lo), short_number(*hi));
                let gap = if v < *lo {
                    lo - v
                } else if v > *hi {
                    v - hi
                } else {
                    0.0
                };
                match e {
                    Some(e) => Verdict::by_distance(gap / e, format!("{why} (± 2 s.e.)")),
                    None => Verdict {
                        judgement: if gap == 0.0 {
                            Judgement::Agrees
                        } else {
                            Judgement::Differs
                        },
                        distance_se: None,
                        why: if gap == 0.0 {
                            why
                        } else {
                            format!("outside [{}, {}]", short_number(*lo), short_number(*hi))
                        },
                    },
                }
            }
            Check::Target { target, stderr } => {
                let Some((t, name)) = Check::number(target, grains) else {
                    return Verdict::shown("κ_eq needs N: the measured file has no run record");
                };
                let combined = (e.unwrap_or(0.0).powi(2) + stderr.powi(2)).sqrt();
                if combined <= 0.0 {
                    return Verdict::shown(format!(
                        "against {name}: no standard error to judge the distance by"
                    ));
                }
                Verdict::by_distance(
                    (v - t).abs() / combined,
                    format!("{name} ± 2 combined s.e."),
                )
            }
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

/// A number at `pointer` in the source's result document.
fn at(source: &Source, pointer: &str) -> Option<f64> {
    source
        .result
        .as_ref()?
        .pointer(pointer)?
        .as_f64()
        .filter(|v| v.is_finite())
}

fn count_at(source: &Source, pointer: &str) -> Option<u64> {
    source.result.as_ref()?.pointer(pointer)?.as_u64()
}

/// The JSON pointer of a plain `/POINTER` or `result:/POINTER` spec.
fn pointer_of(spec: &str) -> Option<&str> {
    let p = spec.strip_prefix("result:").unwrap_or(spec);
    p.starts_with('/').then_some(p)
}

/// The standard error the input carries for the value at `value_spec`, and
/// its kind: a fit's `…/stderr` (the jackknife where `…/stderr_kind` says
/// so, or a `chain-fit/1` file's `…/stderr_members`) beside
/// `…/value`; an analysis result's `/across_members/FIELD/sem`. With
/// `stderr_spec` given, that (upgraded to the jackknife sibling of a
/// `…/stderr` where the fit has one).
fn uncertainty(
    source: &Source,
    value_spec: &str,
    stderr_spec: Option<&str>,
) -> std::result::Result<(Option<f64>, Option<ErrorKind>), String> {
    let members = count_at(source, "/uncertainty/members");
    // chain-fit/2: `stderr` is the jackknife when `stderr_kind` says so,
    // the classical one beside it; chain-fit/1: `stderr_members` beside the
    // classical `stderr`.
    let jackknife = |base: &str| {
        let kind = source
            .result
            .as_ref()
            .and_then(|r| r.pointer(&format!("{base}/stderr_kind")))
            .and_then(Value::as_str);
        if kind == Some("members-jackknife") {
            return at(source, &format!("{base}/stderr")).map(|e| {
                (
                    Some(e),
                    Some(ErrorKind::Jackknife {
                        members,
                        classical: at(source, &format!("{base}/stderr_classical")),
                    }),
                )
            });
        }
        at(source, &format!("{base}/stderr_members")).map(|e| {
            (
                Some(e),
                Some(ErrorKind::Jackknife {
                    members,
                    classical: at(source, &format!("{base}/stderr")),
                }),
            )
        })
    };
    let classical = || {
        // A fit of one series (or a weighted fit): its stderr is classical.
        let doc = source.result.as_ref();
        match doc
            .and_then(|r| r.pointer("/uncertainty/method"))
            .and_then(Value::as_str)
        {
            Some("weights") => ErrorKind::Weighted,
            _ => ErrorKind::Classical {
                one_run: doc
                    .and_then(|r| r.pointer("/provenance/run"))
                    .is_some_and(|r| !r.is_null()),
                members: count_at(source, "/provenance/run/ensemble/members").filter(|m| *m > 1),
            },
        }
    };
    if let Some(spec) = stderr_spec {
        if let Some(base) = pointer_of(spec).and_then(|p| p.strip_suffix("/stderr")) {
            if let Some(j) = jackknife(base) {
                return Ok(j);
            }
            let e = ValueSpec::parse(spec)
                .and_then(|s| s.eval(source))
                .map_err(|e| e.to_string())?;
            return Ok((Some(e), Some(classical())));
        }
        let e = ValueSpec::parse(spec)
            .and_then(|s| s.eval(source))
            .map_err(|e| e.to_string())?;
        let kind = if spec.contains("across_members") && spec.ends_with("/sem") {
            ErrorKind::Members {
                members: count_at(source, &spec.replace("/sem", "/n")),
            }
        } else {
            ErrorKind::Given
        };
        return Ok((Some(e), Some(kind)));
    }
    let Some(p) = pointer_of(value_spec) else {
        return Ok((None, None));
    };
    if let Some(base) = p.strip_suffix("/value") {
        if let Some(j) = jackknife(base) {
            return Ok(j);
        }
        if let Some(e) = at(source, &format!("{base}/stderr")) {
            return Ok((Some(e), Some(classical())));
        }
    }
    let field = &p[1..];
    if let Some(e) = at(source, &format!("/across_members/{field}/sem")) {
        return Ok((
            Some(e),
            Some(ErrorKind::Members {
                members: count_at(source, &format!("/across_members/{field}/n")),
            }),
        ));
    }
    Ok((None, None))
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

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn check(c: Value) -> Check {
        Check::parse(&c).unwrap().unwrap()
    }

    #[test]
    fn two_standard_errors_decide() {
        let c = check(json!({"value": 0.4}));
        let v = c.verdict(0.4 + 1.9 * 0.02, Some(0.02), None);
        assert_eq!(v.judgement, Judgement::Agrees);
        assert_eq!(v.text(), "agrees (1.9 s.e.)");
        let v = c.verdict(0.4 - 2.1 * 0.02, Some(0.02), None);
        assert_eq!(v.judgement, Judgement::Differs);
        assert_eq!(v.text(), "differs (2.1 s.e.)");
        // The issue's case: 0.3545 ± 0.021 against 2/5 differs.
        assert_eq!(
            c.verdict(0.3545, Some(0.021), None).text(),
            "differs (2.2 s.e.)"
        );
        // Combined in quadrature with the number's own error.
        let c = check(json!({"value": 1.0, "stderr": 0.3}));
        assert_eq!(c.verdict(1.9, Some(0.4), None).text(), "agrees (1.8 s.e.)");
        // No standard error: nothing to judge by.
        let v = check(json!({"value": 0.4})).verdict(0.4, None, None);
        assert_eq!(v.judgement, Judgement::Shown);
    }

    #[test]
    fn exact_predictions_from_chain_physics() {
        let c = check(json!({"exact": "kappa_eq"}));
        let k = (8.0f64 / (9.0 * 38.0 + 10.0)).sqrt();
        assert_eq!(
            c.verdict(k, Some(1e-3), Some(38)).text(),
            "agrees (0.0 s.e.)"
        );
        assert_eq!(
            c.verdict(k * 0.95, Some(1e-3), Some(38)).judgement,
            Judgement::Differs
        );
        assert!(c.verdict(k, Some(1e-3), Some(38)).why.contains("N = 38"));
        assert_eq!(
            c.verdict(k, Some(1e-3), None).judgement,
            Judgement::Shown,
            "κ_eq needs N"
        );
        let c = check(json!({"exact": "virial_kinetic_fraction"}));
        assert_eq!(
            c.verdict(5.0 / 9.0 + 0.019, Some(0.01), None).judgement,
            Judgement::Agrees
        );
        assert_eq!(
            c.verdict(5.0 / 9.0 + 0.021, Some(0.01), None).judgement,
            Judgement::Differs
        );
    }

    #[test]
    fn ranges_the_paper_states() {
        let c = check(json!({"range": [4000, 5000]}));
        assert_eq!(c.verdict(4500.0, None, None).text(), "agrees");
        let v = c.verdict(780.0, None, None);
        assert_eq!(v.text(), "differs");
        assert_eq!(v.why, "outside [4000, 5000]");
        assert_eq!(
            c.verdict(5190.0, Some(100.0), None).text(),
            "agrees (1.9 s.e.)"
        );
        assert_eq!(
            c.verdict(3790.0, Some(100.0), None).text(),
            "differs (2.1 s.e.)"
        );
        assert_eq!(
            c.verdict(4200.0, Some(100.0), None).text(),
            "agrees (0.0 s.e.)"
        );
    }

    #[test]
    fn no_number_is_shown_and_tolerances_are_refused() {
        assert_eq!(Check::parse(&json!({})), Ok(None));
        let e = Check::parse(&json!({"value": 0.15, "rel_tol": 0.33})).unwrap_err();
        assert!(
            e.contains("rel_tol") && e.contains("2 standard errors"),
            "{e}"
        );
        assert!(Check::parse(&json!({"value": 1, "abs_tol": 0.1})).is_err());
        assert!(Check::parse(&json!({"range": [2, 1]})).is_err());
        assert!(Check::parse(&json!({"range": [1, 2, 3]})).is_err());
        assert!(Check::parse(&json!({"exact": "pi"})).is_err());
        assert!(Check::parse(&json!({"value": "0.4"})).is_err());
        let e = Check::parse(&json!({"valeu": 1})).unwrap_err();
        assert!(e.starts_with("check: unknown field `valeu`"), "{e}");
    }

    /// The values file is typed: a key it does not have is refused with
    /// its entry, a tolerance with why, a shipped-like entry reads.
    #[test]
    fn unknown_keys_are_refused_by_the_type_with_their_entry() {
        let dir = std::env::temp_dir().join(format!("measure-typed-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let read = |doc: Value| {
            let path = dir.join("values.json");
            std::fs::write(&path, doc.to_string()).unwrap();
            PaperValues::read(&path).map_err(|e| e.to_string())
        };
        let good = json!({"id": "b", "quantity": "q", "figure": "Fig. 4", "paper": "0.4",
            "source": "s", "prediction": {"text": "2/5", "basis": "scaling"},
            "check": {"value": 0.4}, "measured": {"file": "f.json", "value": "/parameters/b/value"}});
        let v = read(json!({"paper": "P", "values": [good]})).unwrap();
        assert_eq!(v.entries[0].measured.0[0].file, "f.json");
        assert_eq!(
            v.entries[0].prediction.as_ref().unwrap().describe(),
            "2/5 (scaling)"
        );
        let mut typo = good.clone();
        typo["quantitiy"] = json!("q");
        let e = read(json!({"values": [typo]})).unwrap_err();
        assert!(e.contains("entry `b`: unknown field `quantitiy`"), "{e}");
        let mut tolerance = good.clone();
        tolerance["check"]["rel_tol"] = json!(0.1);
        let e = read(json!({"values": [tolerance]})).unwrap_err();
        assert!(
            e.contains("entry `b`: check.rel_tol: a tolerance is no check"),
            "{e}"
        );
        let mut measured = good.clone();
        measured["measured"]["fille"] = json!("f.json");
        let e = read(json!({"values": [measured]})).unwrap_err();
        assert!(
            e.contains("entry `b`: measured: unknown field `fille`"),
            "{e}"
        );
        let e = read(json!({"values": [good], "extra": 1})).unwrap_err();
        assert!(e.contains("unknown field `extra`"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    fn src(doc: Value) -> Source {
        Source::from_parts("fit.json", None, Some(doc))
    }

    #[test]
    fn the_uncertainty_the_input_carries() {
        // A fit of an ensemble: the jackknife error, the classical one beside it.
        let fit = src(
            json!({"parameters": {"b": {"value": 0.39, "stderr": 0.002, "stderr_members": 0.02}},
                             "uncertainty": {"method": "jackknife", "members": 32}}),
        );
        // chain-fit/2: the same errors under their new names.
        let fit2 = src(json!({"parameters": {"b": {"value": 0.39, "stderr": 0.02,
                                   "stderr_kind": "members-jackknife", "stderr_classical": 0.002}},
                              "uncertainty": {"method": "jackknife", "members": 32}}));
        for fit in [&fit, &fit2] {
            for stderr in [None, Some("/parameters/b/stderr")] {
                let (e, kind) = uncertainty(fit, "/parameters/b/value", stderr).unwrap();
                assert_eq!(e, Some(0.02));
                let kind = kind.unwrap();
                assert_eq!(
                    kind.label(),
                    "jackknife s.e. over 32 members; classical s.e. 0.002"
                );
            }
        }
        // A fit of one series: classical, and labelled so.
        let fit = src(json!({"parameters": {"b": {"value": 0.39, "stderr": 0.002}}}));
        let (e, kind) = uncertainty(&fit, "/parameters/b/value", None).unwrap();
        let classical = ErrorKind::Classical {
            one_run: false,
            members: None,
        };
        assert_eq!((e, kind.clone()), (Some(0.002), Some(classical)));
        let fit = src(
            json!({"parameters": {"b": {"value": 0.39, "stderr": 0.002}},
                             "provenance": {"run": {"name": "steel"}}}),
        );
        let (_, one) = uncertainty(&fit, "/parameters/b/value", None).unwrap();
        assert_eq!(
            one.unwrap().label(),
            "classical s.e. of one run, assumes independent residuals"
        );
        let fit = src(
            json!({"parameters": {"b": {"value": 0.39, "stderr": 0.002}},
                             "provenance": {"run": {"name": "steel", "ensemble": {"members": 4}}}}),
        );
        let (_, rows) = uncertainty(&fit, "/parameters/b/value", None).unwrap();
        assert!(
            rows.unwrap()
                .label()
                .contains("the 4 members' rows fitted as one series")
        );
        assert!(
            kind.unwrap()
                .label()
                .contains("assumes independent residuals")
        );
        // An analysis result of an ensemble: the s.e. of the mean.
        let table = src(json!({"kappa_final": 0.14,
            "across_members": {"kappa_final": {"mean": 0.14, "std": 0.01, "sem": 0.002, "n": 25}}}));
        let (e, kind) = uncertainty(&table, "/kappa_final", None).unwrap();
        assert_eq!(e, Some(0.002));
        assert_eq!(kind.unwrap().label(), "s.e. of the mean over 25 members");
        // One run, no error anywhere.
        let (e, kind) =
            uncertainty(&src(json!({"kappa_final": 0.14})), "/kappa_final", None).unwrap();
        assert_eq!((e, kind), (None, None));
        assert!(uncertainty(&fit, "/parameters/b/value", Some("/nope")).is_err());
    }
}
