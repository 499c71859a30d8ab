//! Reading a run description: at most [`CONFIG_LIMIT`] bytes, one JSON
//! object, and serde's errors made one line naming the field (an unknown
//! key's long list of known ones shortened to the closest).

use serde_json::Value;

use super::RunConfig;
use crate::error::SimError;

impl RunConfig {
    /// Parses JSON text: one JSON object and nothing after it; `source`
    /// names the file in messages.
    pub fn from_json(text: &str, source: &str) -> Result<RunConfig, SimError> {
        // Syntax first, and the whole text: a typed parse alone accepts
        // trailing text and (serde's sequence form of a struct) an array.
        let value: Value = serde_json::from_str(text).map_err(|e| json_error(e, source))?;
        if !value.is_object() {
            return Err(SimError::Config {
                path: source.into(),
                field: String::new(),
                problem: format!(
                    "expected a JSON object (a run description: {{\"grains\": …, \"walls\": …}}), found {}",
                    kind_of(&value)
                ),
            });
        }
        let de = &mut serde_json::Deserializer::from_str(text);
        serde_path_to_error::deserialize(de).map_err(|err| {
            let path = err.path().to_string();
            let inner = err.into_inner();
            // Syntax errors have no meaningful field path (serde's is `?`).
            let (field, problem) = if inner.is_eof() {
                (
                    String::new(),
                    format!(
                        "the JSON ends early (line {}); is the file truncated?",
                        inner.line()
                    ),
                )
            } else if inner.is_syntax() {
                (
                    String::new(),
                    format!(
                        "malformed JSON at line {} column {}: {}",
                        inner.line(),
                        inner.column(),
                        clean_serde_message(&inner.to_string())
                    ),
                )
            } else {
                // A `grains` entry's error carries the path inside it.
                let (field, problem) = crate::segments::join_inner_path(&path, &inner.to_string());
                (field, clean_serde_message(&problem))
            };
            SimError::Config {
                path: source.into(),
                field,
                problem,
            }
        })
    }

    /// Reads and parses a file (at most `CONFIG_LIMIT`, 16 MiB).
    pub fn from_file(path: &std::path::Path) -> Result<RunConfig, SimError> {
        let source = path.display().to_string();
        let text = read_limited(open_config_file(path, &source)?, &source)?;
        RunConfig::from_json(&text, &source)
    }
}

/// The longest run description read, bytes: a config is a few kilobytes;
/// this stops `/dev/zero` or a wrong file from filling the memory.
pub const CONFIG_LIMIT: u64 = 16 << 20;

/// Reads at most [`CONFIG_LIMIT`] bytes of text from `reader`.
pub fn read_limited(reader: impl std::io::Read, source: &str) -> Result<String, SimError> {
    use std::io::Read;
    let mut bytes = Vec::new();
    reader
        .take(CONFIG_LIMIT + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| SimError::Config {
            path: source.into(),
            field: String::new(),
            problem: format!("cannot read the run description: {e}"),
        })?;
    if bytes.len() as u64 > CONFIG_LIMIT {
        return Err(SimError::Config {
            path: source.into(),
            field: String::new(),
            problem: format!(
                "longer than {} MiB: not a run description",
                CONFIG_LIMIT >> 20
            ),
        });
    }
    String::from_utf8(bytes).map_err(|e| SimError::Config {
        path: source.into(),
        field: String::new(),
        problem: format!(
            "not UTF-8 text (byte {}): not a run description",
            e.utf8_error().valid_up_to()
        ),
    })
}

/// Opens a config file for reading; a folder is an error.
pub fn open_config_file(path: &std::path::Path, source: &str) -> Result<std::fs::File, SimError> {
    let err = |problem: String| SimError::Config {
        path: source.into(),
        field: String::new(),
        problem,
    };
    let file = std::fs::File::open(path)
        .map_err(|e| err(format!("cannot read the run description: {e}")))?;
    if file.metadata().is_ok_and(|m| m.is_dir()) {
        return Err(err("is a folder, expected a JSON file".into()));
    }
    Ok(file)
}

/// A syntax error of the whole text, one line.
fn json_error(inner: serde_json::Error, source: &str) -> SimError {
    let problem = if inner.is_eof() {
        format!(
            "the JSON ends early (line {}); is the file truncated?",
            inner.line()
        )
    } else {
        format!(
            "malformed JSON at line {} column {}: {}",
            inner.line(),
            inner.column(),
            clean_serde_message(&inner.to_string())
        )
    };
    SimError::Config {
        path: source.into(),
        field: String::new(),
        problem,
    }
}

fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// serde's messages end with " at line L column C"; the path already says
/// where, and a trailing position of the whole document misleads.
fn clean_serde_message(msg: &str) -> String {
    let msg = match msg.rfind(" at line ") {
        Some(i) => &msg[..i],
        None => msg,
    };
    shorten_expected_list(msg)
}

/// serde's "unknown field `x`, expected one of `a`, `b`, …" (or "unknown
/// variant"), when longer than 100 characters, as the unknown name and the
/// closest known one: the whole list would not fit one line.
fn shorten_expected_list(msg: &str) -> String {
    let Some((head, list)) = msg.split_once(", expected one of ") else {
        return msg.to_owned();
    };
    if msg.chars().count() <= 100 {
        return msg.to_owned();
    }
    let unknown = head.split('`').nth(1).unwrap_or("");
    let known: Vec<&str> = list.split('`').skip(1).step_by(2).collect();
    match known
        .iter()
        .min_by_key(|k| crate::materials::edit_distance(unknown, k))
    {
        Some(best) => format!("{head}; did you mean `{best}`? ({} known)", known.len()),
        None => msg.to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_lists_of_known_names_become_the_closest() {
        let long = "unknown field `t_end`, expected one of `name`, `description`, `grains`, `walls`, `kicks`, `dt_us`, `t_end_us`, `sample_every_us`, `integrator`, `ensemble`";
        assert_eq!(
            shorten_expected_list(long),
            "unknown field `t_end`; did you mean `t_end_us`? (10 known)"
        );
        let short = "unknown field `radius`, expected one of `count`, `radius_mm`, `material`";
        assert_eq!(shorten_expected_list(short), short);
    }
}
