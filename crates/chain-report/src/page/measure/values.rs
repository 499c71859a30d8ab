//! The values file as written: `data/paper-values.json` read into typed
//! entries, so that a key the format does not have is refused with the
//! entry it is in (and a tolerance key with why there is none).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Deserializer};
use serde_json::Value;

use crate::error::{Error, Result};
use crate::source::{MAX_JSON_BYTES, regular_file};

/// The paper's values file, read: every entry typed ([`Entry`]), so a
/// key the format does not have is refused with the entry it is in.
#[derive(Debug, Clone)]
pub struct PaperValues {
    /// The file read, named by errors about its entries.
    pub path: PathBuf,
    /// The paper's citation.
    pub paper: Option<String>,
    /// The statements, in the file's order.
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
    /// The entry's name, which errors about it quote.
    pub id: Option<String>,
    /// What is measured (a column of the page's table).
    #[serde(default)]
    pub quantity: String,
    /// The paper's figure the statement is about.
    #[serde(default)]
    pub figure: String,
    /// What the paper says.
    #[serde(default)]
    pub paper: String,
    /// The paper's sentence.
    #[serde(default)]
    pub source: String,
    /// What exact scaling or theory predicts, if anything.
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
    /// A sentence.
    Text(String),
    /// A sentence and what it rests on.
    Based(PredictionBasis),
}

/// A prediction with its basis, `{"text": …, "basis": …}`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PredictionBasis {
    /// The prediction.
    pub text: String,
    /// What it rests on (the page shows it in parentheses).
    pub basis: Option<String>,
}

impl Prediction {
    /// `text (basis)`.
    pub(super) fn describe(&self) -> String {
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
    /// The number the paper states.
    pub value: Option<f64>,
    /// An exact prediction by name: `virial_kinetic_fraction` or `kappa_eq`.
    pub exact: Option<String>,
    /// A range the paper states, `[lo, hi]`.
    pub range: Option<Vec<f64>>,
    /// The number's own standard error, combined in quadrature with the value's.
    pub stderr: Option<f64>,
    /// A remark for the reader of the values file; not checked.
    pub note: Option<String>,
}

/// One measurement of a statement: a value spec (and optionally a
/// standard-error spec) on a file under `--fits`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasuredSpec {
    /// The file, relative to `--fits`.
    pub file: String,
    /// A value spec, e.g. `/parameters/b/value`.
    pub value: String,
    /// The value's label on the page; the file name when absent.
    pub label: Option<String>,
    /// A value spec of its standard error; absent: the one the input carries beside the value.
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
    /// Reads and types the values file at `path`; an error names the file and the entry.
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
pub(super) fn entry_error(e: &str) -> String {
    for k in ["abs_tol", "rel_tol"] {
        if e.contains(&format!("unknown field `{k}`")) {
            return format!("check.{k}: {NO_TOLERANCE}");
        }
    }
    chain_io::clip(e)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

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
}
