//! The sweep file, typed: each object's keys are its struct's fields
//! (`deny_unknown_fields`; an overrides grid's are its named keys,
//! `combine`, and JSON pointers), each value's range is its type's. A
//! mistake is one error naming the file and the field
//! (`groups[0].overrides.t_end_us[1]: expected a number > 0, got -2`,
//! [`read`]); what needs more than one field (a preset that exists, an
//! analysis's name, seeds without members) is checked where the runs are
//! made ([`super::sweep`]).

use std::fmt;
use std::marker::PhantomData;

use serde::de::{self, DeserializeSeed, Deserializer, IntoDeserializer, MapAccess, SeqAccess};
use serde::{Deserialize, de::Error as _};
use serde_json::Value;

use super::TimeStep;
use super::json::Ctx;
use crate::error::SimError;

/// `{"about": …, "max_step_hours": H, "groups": [GROUP, …]}`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SweepFile {
    pub about: Option<String>,
    pub max_step_hours: Option<Positive>,
    pub groups: Option<Vec<Obj<GroupFile>>>,
}

/// One group: systems × overrides × members × seeds, and its analyses.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct GroupFile {
    #[allow(dead_code)] // a note for people: the plan does not print it
    pub about: Option<String>,
    pub presets: Option<OneOrMany<String>>,
    pub configs: Option<OneOrMany<String>>,
    #[serde(default)]
    pub steel_clock: Flag,
    pub overrides: Option<OneOrMany<Grid>>,
    pub members: Option<OneOrMany<Members>>,
    pub seeds: Option<OneOrMany<Seed>>,
    pub analyses: Option<Vec<AnalysisFile>>,
    pub trajectory: Option<Trajectory>,
}

/// An analysis: its name, or `{"analysis", "args", "name"}`.
pub(super) enum AnalysisFile {
    Name(String),
    Spec(AnalysisObject),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct AnalysisObject {
    pub analysis: String,
    #[serde(default)]
    pub args: Vec<Arg>,
    pub name: Option<String>,
}

/// One grid of overrides, its keys in the file's order: the named ones
/// (`t_end_us`, `sample_every_us`, `dt_us`), `combine`, and pointers.
#[derive(Default)]
pub(super) struct Grid {
    pub t_end_us: Option<OneOrMany<Positive>>,
    pub sample_every_us: Option<OneOrMany<Positive>>,
    pub dt_us: Option<OneOrMany<Dt>>,
    pub zip: bool,
    pub pointers: Vec<(String, OneOrMany<PointerValue>)>,
}

/// A value, or a non-empty list of them (`many`: it was a list, and its
/// items are named `KEY[i]`).
pub(super) struct OneOrMany<T> {
    pub items: Vec<T>,
    pub many: bool,
}

/// An object, never the list serde would also take for a struct.
pub(super) struct Obj<T>(pub T);

/// A number > 0.
pub(super) struct Positive(pub f64);
/// K of an ensemble, 1 ..= [`crate::ensemble::MAX_MEMBERS`].
pub(super) struct Members(pub u64);
/// A seed, a whole number ≥ 0.
pub(super) struct Seed(pub u64);
/// A number > 0 or `"auto"`.
pub(super) struct Dt(pub TimeStep);
/// `true` or `false`.
#[derive(Default)]
pub(super) struct Flag(pub bool);
/// An argument of an analysis: a string, or a number written as given.
pub(super) struct Arg(pub String);

/// `"keep"` or `"pipe"`.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Trajectory {
    Keep,
    Pipe,
}

/// A pointer's value as it goes onto the command line (`value`, read back
/// by [`crate::pointer::value`]) and into a run's name (`shown`).
pub(super) struct PointerValue {
    pub value: String,
    pub shown: String,
}

/// Reads a sweep file (JSON text, already known to be an object).
pub(super) fn read(text: &str, ctx: &Ctx) -> Result<SweepFile, SimError> {
    let de = &mut serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let path = if path == "." { String::new() } else { path };
        let message = e.into_inner().to_string();
        let message = match message.rfind(" at line ") {
            Some(i) => message[..i].to_owned(),
            None => message,
        };
        // serde's "unknown field `x`, expected one of `a`, `b`" as the
        // field it is and the keys known there.
        match message
            .strip_prefix("unknown field `")
            .and_then(|m| m.split_once('`'))
        {
            Some((key, rest)) => {
                let known: Vec<&str> = rest.split('`').skip(1).step_by(2).collect();
                // The path names the key already, or stops at its object.
                let field = if path == key || path.ends_with(&format!(".{key}")) {
                    path
                } else if path.is_empty() {
                    key.to_owned()
                } else {
                    format!("{path}.{key}")
                };
                ctx.err(field, format!("unknown key; known: {}", known.join(", ")))
            }
            None => ctx.err(path, message),
        }
    })
}

/// A leaf read whole, then checked by `check` (its message is the error).
fn leaf<'de, D: Deserializer<'de>, T>(
    d: D,
    check: impl FnOnce(&Value) -> Result<T, String>,
) -> Result<T, D::Error> {
    let v = Value::deserialize(d)?;
    check(&v).map_err(D::Error::custom)
}

fn shown(v: &Value) -> String {
    chain_io::clip(&v.to_string())
}

fn positive(v: &Value) -> Result<f64, String> {
    match v.as_f64() {
        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
        _ => Err(format!("expected a number > 0, got {}", shown(v))),
    }
}

fn whole(v: &Value, lo: u64, hi: u64) -> Result<u64, String> {
    match v.as_u64() {
        Some(x) if (lo..=hi).contains(&x) => Ok(x),
        _ => Err(format!(
            "expected a whole number from {lo} to {hi}, got {}",
            shown(v)
        )),
    }
}

impl<'de> Deserialize<'de> for Positive {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        leaf(d, |v| positive(v).map(Positive))
    }
}

impl<'de> Deserialize<'de> for Members {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let most = crate::ensemble::MAX_MEMBERS as u64;
        leaf(d, |v| whole(v, 1, most).map(Members))
    }
}

impl<'de> Deserialize<'de> for Seed {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        leaf(d, |v| whole(v, 0, u64::MAX).map(Seed))
    }
}

impl<'de> Deserialize<'de> for Dt {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        leaf(d, |v| match v.as_str() {
            Some("auto") => Ok(Dt(TimeStep::Auto)),
            _ => positive(v)
                .map(|x| Dt(TimeStep::Us(x)))
                .map_err(|_| format!("expected a number > 0 or \"auto\", got {}", shown(v))),
        })
    }
}

impl<'de> Deserialize<'de> for Flag {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        leaf(d, |v| {
            v.as_bool()
                .map(Flag)
                .ok_or_else(|| "expected true or false".to_owned())
        })
    }
}

impl<'de> Deserialize<'de> for Trajectory {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        leaf(d, |v| match v.as_str() {
            Some("keep") => Ok(Trajectory::Keep),
            Some("pipe") => Ok(Trajectory::Pipe),
            _ => Err("expected \"keep\" or \"pipe\"".to_owned()),
        })
    }
}

impl<'de> Deserialize<'de> for Arg {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        leaf(d, |v| match v {
            Value::Number(n) => Ok(Arg(n.to_string())),
            Value::String(s) => Ok(Arg(s.clone())),
            other => Err(format!("expected a string, got {}", shown(other))),
        })
    }
}

impl<'de> Deserialize<'de> for PointerValue {
    /// A number, `true`/`false`, or a string of letters, digits and `._-+`
    /// that does not read as JSON: what goes onto the command line and into
    /// the run's name as it is. Whether it fits the field, the run
    /// description's parse says when the point is resolved.
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        leaf(d, |v| {
            let (value, shown) = match v {
                Value::Number(n) if n.is_f64() => (
                    n.to_string(),
                    n.as_f64().map_or(n.to_string(), super::number),
                ),
                Value::Number(n) => (n.to_string(), n.to_string()),
                Value::Bool(b) => (b.to_string(), b.to_string()),
                Value::String(s) if !super::safe(s, "") || s.contains('/') => {
                    return Err(format!(
                        "`{}`: a value may hold only letters, digits and ._-+ (it goes into run names)",
                        chain_io::clip(s)
                    ));
                }
                Value::String(s) if serde_json::from_str::<Value>(s).is_ok() => {
                    return Err(format!(
                        "\"{s}\" would reach the run as JSON, not a string: give it unquoted"
                    ));
                }
                Value::String(s) => (s.clone(), s.clone()),
                other => {
                    return Err(format!(
                        "expected a number, a string or true/false (it goes onto a command line), got {}",
                        self::shown(other)
                    ));
                }
            };
            Ok(PointerValue { value, shown })
        })
    }
}

impl<'de> Deserialize<'de> for AnalysisFile {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> de::Visitor<'de> for V {
            type Value = AnalysisFile;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an analysis's name or {\"analysis\", \"args\", \"name\"}")
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<AnalysisFile, E> {
                Ok(AnalysisFile::Name(s.to_owned()))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<AnalysisFile, A::Error> {
                AnalysisObject::deserialize(de::value::MapAccessDeserializer::new(map))
                    .map(AnalysisFile::Spec)
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Obj<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(PhantomData<T>);
        impl<'de, T: Deserialize<'de>> de::Visitor<'de> for V<T> {
            type Value = Obj<T>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an object")
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Obj<T>, A::Error> {
                T::deserialize(de::value::MapAccessDeserializer::new(map)).map(Obj)
            }
        }
        d.deserialize_any(V(PhantomData))
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for OneOrMany<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        // Not buffered: serde_path_to_error names each item (`KEY[1]`).
        struct V<T>(PhantomData<T>);
        fn one<T>(t: T) -> OneOrMany<T> {
            OneOrMany {
                items: vec![t],
                many: false,
            }
        }
        impl<'de, T: Deserialize<'de>> de::Visitor<'de> for V<T> {
            type Value = OneOrMany<T>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a value or a list of values")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<OneOrMany<T>, A::Error> {
                let mut items = Vec::new();
                while let Some(t) = seq.next_element()? {
                    items.push(t);
                }
                if items.is_empty() {
                    return Err(A::Error::custom("an empty list"));
                }
                Ok(OneOrMany { items, many: true })
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<OneOrMany<T>, A::Error> {
                T::deserialize(de::value::MapAccessDeserializer::new(map)).map(one)
            }
            fn visit_bool<E: de::Error>(self, v: bool) -> Result<OneOrMany<T>, E> {
                T::deserialize(v.into_deserializer()).map(one)
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<OneOrMany<T>, E> {
                T::deserialize(v.into_deserializer()).map(one)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<OneOrMany<T>, E> {
                T::deserialize(v.into_deserializer()).map(one)
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<OneOrMany<T>, E> {
                T::deserialize(v.into_deserializer()).map(one)
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<OneOrMany<T>, E> {
                T::deserialize(v.into_deserializer()).map(one)
            }
            fn visit_unit<E: de::Error>(self) -> Result<OneOrMany<T>, E> {
                T::deserialize(().into_deserializer()).map(one)
            }
        }
        d.deserialize_any(V(PhantomData))
    }
}

/// The error a key's value gives in its place, so that the path names the
/// key (`groups[0].overrides.dt: unknown key`).
struct Refuse(String);

impl<'de> DeserializeSeed<'de> for Refuse {
    type Value = ();
    fn deserialize<D: Deserializer<'de>>(self, _: D) -> Result<(), D::Error> {
        Err(D::Error::custom(self.0))
    }
}

impl<'de> Deserialize<'de> for Grid {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> de::Visitor<'de> for V {
            type Value = Grid;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an object of overrides, {KEY: VALUE or [VALUES]}")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Grid, A::Error> {
                let mut g = Grid::default();
                let mut seen: Vec<String> = Vec::new();
                while let Some(key) = map.next_key::<String>()? {
                    if seen.contains(&key) {
                        map.next_value_seed(Refuse("given twice".into()))?;
                    }
                    seen.push(key.clone());
                    match key.as_str() {
                        "t_end_us" => g.t_end_us = Some(map.next_value()?),
                        "sample_every_us" => g.sample_every_us = Some(map.next_value()?),
                        "dt_us" => g.dt_us = Some(map.next_value()?),
                        "combine" => g.zip = map.next_value::<Combine>()?.0,
                        p if p.starts_with('/') => {
                            if let Err(e) = crate::pointer::tokens(p) {
                                map.next_value_seed(Refuse(e))?;
                            }
                            // Its own key puts it on the steel clock and in
                            // the name as such; the flag would win anyway.
                            if let Some(own) = ["t_end_us", "sample_every_us", "dt_us"]
                                .into_iter()
                                .find(|k| p[1..] == **k)
                            {
                                map.next_value_seed(Refuse(format!(
                                    "{p} has its own key: give \"{own}\""
                                )))?;
                            }
                            let values = map.next_value()?;
                            g.pointers.push((key, values));
                        }
                        _ => map.next_value_seed(Refuse(
                            "unknown key; known: t_end_us, sample_every_us, dt_us, combine, \
                             or a pointer /KEY/…"
                                .into(),
                        ))?,
                    }
                }
                Ok(g)
            }
        }
        d.deserialize_map(V)
    }
}

/// `"combine"`: `"grid"` (false) or `"zip"` (true).
struct Combine(bool);

impl<'de> Deserialize<'de> for Combine {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        leaf(d, |v| match v.as_str() {
            Some("grid") => Ok(Combine(false)),
            Some("zip") => Ok(Combine(true)),
            _ => Err("expected \"grid\" or \"zip\"".to_owned()),
        })
    }
}
