//! `--set POINTER=VALUE`: one field of a run description changed through an
//! RFC 6901 JSON pointer (`/walls/left/d_w=19`, `/grains/0/count=40`)
//! before the description is checked, as a sweep's pointer overrides do.
//!
//! The pointer's every step but the last must exist (a key of an object, an
//! index of a list); the last may be a key the object lacks (`/damping/gamma`
//! on a damped chain without its own `gamma`): the typed parse of the
//! result then refuses a key the description does not know, so a typo is
//! never silently added. A list entry past the end is refused. Pointers hold
//! only letters, digits and `_-.+` between their `/` (no `~` escapes: no
//! field of a description needs them, and they stay shell- and make-safe).

use serde_json::Value;

/// The value of `--set P=TEXT`: the JSON TEXT is (`19`, `1e-5`, `true`,
/// `null`), else TEXT as a string (`rubber-hard`).
pub fn value(text: &str) -> Value {
    serde_json::from_str(text).unwrap_or_else(|_| Value::String(text.to_owned()))
}

/// `POINTER=VALUE` split at the first `=`, the pointer checked.
pub fn split(arg: &str) -> Result<(String, String), String> {
    let (pointer, value) = arg
        .split_once('=')
        .ok_or_else(|| format!("`{}`: expected POINTER=VALUE", chain_io::clip(arg)))?;
    tokens(pointer)?;
    Ok((pointer.to_owned(), value.to_owned()))
}

/// The keys and indices of a pointer: `/walls/left/d_w` is `walls`, `left`,
/// `d_w`; an error unless it is `/` and non-empty keys of letters, digits
/// and `_-.+`.
pub fn tokens(pointer: &str) -> Result<Vec<&str>, String> {
    let bad = || {
        format!(
            "`{}`: a pointer is /KEY/KEY… (letters, digits, _-.+)",
            chain_io::clip(pointer)
        )
    };
    let rest = pointer.strip_prefix('/').ok_or_else(bad)?;
    let out: Vec<&str> = rest.split('/').collect();
    let fine = |t: &&str| {
        !t.is_empty()
            && t.chars()
                .all(|c| c.is_ascii_alphanumeric() || "_-.+".contains(c))
    };
    if out.iter().all(fine) {
        Ok(out)
    } else {
        Err(bad())
    }
}

/// Sets the field `pointer` names in `doc` to `v`; the error says what it
/// names no field of.
pub fn set(doc: &mut Value, pointer: &str, v: Value) -> Result<(), String> {
    let tokens = tokens(pointer)?;
    let (last, parents) = tokens.split_last().expect("a pointer has a key");
    let mut at = doc;
    let mut walked = String::new();
    for t in parents {
        let next = match at {
            Value::Object(m) => m.get_mut(*t),
            Value::Array(a) => index(t).and_then(|i| a.get_mut(i)),
            _ => None,
        };
        at = next.ok_or_else(|| format!("names no field: {} has no `{t}`", place(&walked)))?;
        walked = format!("{walked}/{t}");
    }
    match at {
        Value::Object(m) => {
            m.insert((*last).to_owned(), v);
            Ok(())
        }
        Value::Array(a) => match index(last).filter(|&i| i < a.len()) {
            Some(i) => {
                a[i] = v;
                Ok(())
            }
            None => Err(format!(
                "names no field: {} has {} entries (0 to {})",
                place(&walked),
                a.len(),
                a.len().saturating_sub(1)
            )),
        },
        _ => Err(format!(
            "names no field: {} is a value, not an object or a list",
            place(&walked)
        )),
    }
}

fn place(walked: &str) -> &str {
    if walked.is_empty() {
        "the description"
    } else {
        walked
    }
}

/// A list index: digits, without leading zeros (RFC 6901).
fn index(t: &str) -> Option<usize> {
    if t.len() > 1 && t.starts_with('0') {
        return None;
    }
    t.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn sets_existing_fields_and_new_keys_of_objects() {
        let mut d = json!({"walls": {"left": {"d_w": 5}}, "grains": [{"count": 3}]});
        set(&mut d, "/walls/left/d_w", json!(19)).unwrap();
        set(&mut d, "/grains/0/count", json!(40)).unwrap();
        set(&mut d, "/walls/left/free", json!(true)).unwrap();
        assert_eq!(
            d,
            json!({"walls": {"left": {"d_w": 19, "free": true}}, "grains": [{"count": 40}]})
        );
    }

    #[test]
    fn names_what_it_names_no_field_of() {
        let mut d = json!({"walls": {"left": {}}, "grains": [{"count": 3}], "t": 1});
        let e = |d: &mut Value, p| set(d, p, json!(1)).unwrap_err();
        assert!(e(&mut d, "/walls/lft/d_w").contains("/walls has no `lft`"));
        assert!(e(&mut d, "/grains/1/count").contains("/grains has no `1`"));
        assert!(e(&mut d, "/grains/1").contains("1 entries (0 to 0)"));
        assert!(e(&mut d, "/grains/01/count").contains("no `01`"));
        assert!(e(&mut d, "/t/x").contains("/t is a value"));
        for p in ["walls", "/", "/a//b", "/a~1b", "/a b", "/a$"] {
            assert!(e(&mut d, p).contains("a pointer is"), "{p}");
        }
    }

    #[test]
    fn values_read_as_json_or_else_as_text() {
        assert_eq!(value("19"), json!(19));
        assert_eq!(value("1e-5"), json!(1e-5));
        assert_eq!(value("true"), json!(true));
        assert_eq!(value("rubber-hard"), json!("rubber-hard"));
        assert_eq!(
            split("/a/b=x=1").unwrap(),
            ("/a/b".to_owned(), "x=1".to_owned())
        );
        assert!(split("/a/b").is_err());
    }
}
