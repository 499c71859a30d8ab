//! Reading a sweep's JSON one field at a time: every mistake is one error
//! naming the sweep file and the field (`groups[0].members: …`).

use serde_json::{Map, Value};

use crate::error::SimError;

/// `*` matches any run of characters.
pub(super) fn glob(pattern: &str, name: &str) -> bool {
    let parts: Vec<&str> = pattern.split('*').collect();
    if parts.len() == 1 {
        return pattern == name;
    }
    let (first, last) = (parts[0], parts[parts.len() - 1]);
    if !name.starts_with(first) || name.len() < first.len() + last.len() || !name.ends_with(last) {
        return false;
    }
    let mut rest = &name[first.len()..name.len() - last.len()];
    for mid in &parts[1..parts.len() - 1] {
        match rest.find(mid) {
            Some(i) => rest = &rest[i + mid.len()..],
            None => return false,
        }
    }
    true
}

/// Errors name the sweep file and the field.
pub(super) struct Ctx<'a> {
    pub(super) source: &'a str,
}

impl Ctx<'_> {
    pub(super) fn err(&self, field: impl Into<String>, problem: impl Into<String>) -> SimError {
        SimError::Config {
            path: self.source.to_owned(),
            field: field.into(),
            problem: problem.into(),
        }
    }
}

/// A value or a list of values (a list may not be empty).
pub(super) fn one_or_many<'v>(
    v: &'v Value,
    ctx: &Ctx,
    field: &str,
) -> Result<Vec<&'v Value>, SimError> {
    match v {
        Value::Array(items) if items.is_empty() => Err(ctx.err(field, "an empty list")),
        Value::Array(items) => Ok(items.iter().collect()),
        other => Ok(vec![other]),
    }
}

pub(super) fn positive_number(v: &Value, ctx: &Ctx, field: &str) -> Result<f64, SimError> {
    match v.as_f64() {
        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
        _ => Err(ctx.err(
            field,
            format!(
                "expected a number > 0, got {}",
                chain_io::clip(&v.to_string())
            ),
        )),
    }
}

pub(super) fn whole_number(
    v: &Value,
    ctx: &Ctx,
    field: &str,
    lo: u64,
    hi: u64,
) -> Result<u64, SimError> {
    match v.as_u64() {
        Some(x) if (lo..=hi).contains(&x) => Ok(x),
        _ => Err(ctx.err(
            field,
            format!(
                "expected a whole number from {lo} to {hi}, got {}",
                chain_io::clip(&v.to_string())
            ),
        )),
    }
}

pub(super) fn string<'v>(v: &'v Value, ctx: &Ctx, field: &str) -> Result<&'v str, SimError> {
    v.as_str().ok_or_else(|| {
        ctx.err(
            field,
            format!("expected a string, got {}", chain_io::clip(&v.to_string())),
        )
    })
}

pub(super) fn object<'v>(
    v: &'v Value,
    ctx: &Ctx,
    field: &str,
    known: &[&str],
) -> Result<&'v Map<String, Value>, SimError> {
    let obj = v.as_object().ok_or_else(|| {
        ctx.err(
            field,
            format!("expected an object, got {}", chain_io::clip(&v.to_string())),
        )
    })?;
    for key in obj.keys() {
        if !known.contains(&key.as_str()) {
            return Err(ctx.err(
                format!("{field}.{key}").trim_start_matches('.'),
                format!("unknown key; known: {}", known.join(", ")),
            ));
        }
    }
    Ok(obj)
}
