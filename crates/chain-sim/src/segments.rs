//! The entries of a config's `grains` list: a segment, or a pattern of
//! segments repeated, so that a periodic chain is written in O(period):
//!
//! ```json
//! "grains": [
//!   {"count": 3, "radius_mm": 6.0, "material": "stainless-steel"},
//!   {"repeat": 50000, "grains": [
//!     {"count": 1, "radius_mm": 6.0, "material": "stainless-steel"},
//!     {"count": 1, "radius_mm": 4.0, "material": "stainless-steel"}
//!   ]}
//! ]
//! ```
//!
//! `{"repeat": R, "grains": [segment, …]}` stands for its inner segments
//! written out R times in order (R a whole number ≥ 1, the list not empty,
//! its entries plain segments: a repeat inside a repeat is refused; other
//! keys are errors). [`expand`] writes the list out once, for
//! `Chain::from_config`, after counting the grains of the compact form
//! against `MAX_GRAINS`, so a huge R is refused before anything is built.
//! The run record keeps the config as given (`chain.run.config`), repeat and
//! all.
//!
//! `{"table": PATH}` stands for the grains a CSV or Parquet table lists,
//! one row each ([`crate::chain_table`]); the table is read when the
//! config is parsed, and its runs of equal rows are segments from then on.

use std::fmt;

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::chain::MAX_GRAINS;
use crate::config::Segment;
use crate::error::SimError;

/// One entry of `grains`.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(untagged)]
pub enum GrainsEntry {
    Segment(Segment),
    Repeat(Repeat),
    Table(crate::chain_table::ChainTable),
}

impl From<Segment> for GrainsEntry {
    fn from(s: Segment) -> Self {
        GrainsEntry::Segment(s)
    }
}

impl GrainsEntry {
    /// The segment, when the entry is one.
    pub fn segment(&self) -> Option<&Segment> {
        match self {
            GrainsEntry::Segment(s) => Some(s),
            GrainsEntry::Repeat(_) | GrainsEntry::Table(_) => None,
        }
    }
}

/// `{"repeat": R, "grains": [...]}`: the inner list written out R times.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Repeat {
    /// R, a whole number ≥ 1 (checked by [`expand`], so that 2.5 or −1 get
    /// a message naming the field).
    #[schemars(with = "u64", range(min = 1))]
    pub repeat: serde_json::Number,
    /// The pattern, left to right; plain segments only.
    pub grains: Vec<GrainsEntry>,
}

/// Marks the path inside an entry in the message of an error raised from a
/// buffered entry (the path serde tracks ends at the entry); the config
/// parser joins it to the entry's path ([`join_inner_path`]).
const PATH_MARK: char = '\u{1f}';

impl<'de> Deserialize<'de> for GrainsEntry {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        // Buffered, to tell a repeat (a `repeat` or `grains` key) from a
        // segment; each is then parsed with its own path tracked, so an
        // error still names the field (`grains[1].grains[0].radius_mm`).
        let value = Value::deserialize(d)?;
        let repeat = value
            .as_object()
            .is_some_and(|o| o.contains_key("repeat") || o.contains_key("grains"));
        let table = value.as_object().is_some_and(|o| o.contains_key("table"));
        let marked = |e: serde_path_to_error::Error<serde_json::Error>| {
            let path = e.path().to_string();
            let (path, problem) = join_inner_path(&path, &e.into_inner().to_string());
            serde::de::Error::custom(if path.is_empty() {
                problem
            } else {
                format!("{PATH_MARK}{path}{PATH_MARK}{problem}")
            })
        };
        if table && !repeat {
            let mut t: crate::chain_table::ChainTable =
                serde_path_to_error::deserialize(&value).map_err(marked)?;
            t.segments = crate::chain_table::read(&t.table).map_err(|problem| {
                serde::de::Error::custom(format!("{PATH_MARK}table{PATH_MARK}{problem}"))
            })?;
            Ok(GrainsEntry::Table(t))
        } else if repeat {
            serde_path_to_error::deserialize(&value)
                .map(GrainsEntry::Repeat)
                .map_err(marked)
        } else {
            serde_path_to_error::deserialize(&value)
                .map(GrainsEntry::Segment)
                .map_err(marked)
        }
    }
}

/// The field path and message of a parse error at `path` whose message may
/// carry the path inside a `grains` entry: `grains[1]` and
/// `␟radius_mm␟invalid type…` become `grains[1].radius_mm` and
/// `invalid type…`. Paths serde writes as `.` (the top) are empty.
pub fn join_inner_path(path: &str, message: &str) -> (String, String) {
    let path = if path == "." { "" } else { path };
    let Some((inner, problem)) = message
        .strip_prefix(PATH_MARK)
        .and_then(|rest| rest.split_once(PATH_MARK))
    else {
        return (path.to_owned(), message.to_owned());
    };
    let joined = match (path, inner) {
        ("", inner) => inner.to_owned(),
        (outer, inner) if inner.starts_with('[') => format!("{outer}{inner}"),
        (outer, inner) => format!("{outer}.{inner}"),
    };
    (joined, problem.to_owned())
}

/// Where a segment of the written-out list was given: `grains[i]`, or
/// `grains[i].grains[j]` inside a repeat or for the j-th segment of the
/// rows of a table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SegmentPath {
    pub entry: usize,
    pub inner: Option<usize>,
}

impl fmt::Display for SegmentPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "grains[{}]", self.entry)?;
        if let Some(j) = self.inner {
            write!(f, ".grains[{j}]")?;
        }
        Ok(())
    }
}

/// R of a repeat, or the line that says why it is not one.
fn repeats(r: &Repeat, at: usize, source: &str) -> Result<u64, SimError> {
    let err = |field: &str, problem: String| SimError::Config {
        path: source.into(),
        field: format!("grains[{at}].{field}"),
        problem,
    };
    let times = r.repeat.as_u64().filter(|&t| t >= 1).ok_or_else(|| {
        err(
            "repeat",
            format!(
                "must be a whole number ≥ 1 (how many times the inner grains repeat), got {}",
                chain_io::clip(&r.repeat.to_string())
            ),
        )
    })?;
    if r.grains.is_empty() {
        return Err(err(
            "grains",
            "expected at least one segment to repeat".into(),
        ));
    }
    if let Some(j) = r.grains.iter().position(|e| e.segment().is_none()) {
        let inner = match r.grains[j] {
            GrainsEntry::Table(_) => "a table",
            _ => "a repeat",
        };
        return Err(err(
            &format!("grains[{j}]"),
            format!("{inner} inside a repeat is not supported: write the inner pattern out"),
        ));
    }
    Ok(times)
}

/// The grains of `entries` (`None` when some count or repeat is not ≥ 1,
/// or the total overflows), from the compact form: nothing written out.
pub fn grain_total(entries: &[GrainsEntry]) -> Option<u64> {
    let count = |s: &Segment| u64::try_from(s.count).ok().filter(|&c| c > 0);
    entries.iter().try_fold(0u64, |total, e| {
        let grains = match e {
            GrainsEntry::Segment(s) => count(s)?,
            GrainsEntry::Repeat(r) => {
                let times = r.repeat.as_u64().filter(|&t| t >= 1)?;
                let once = r
                    .grains
                    .iter()
                    .try_fold(0u64, |sum, e| sum.checked_add(count(e.segment()?)?))?;
                (once > 0).then_some(once)?.checked_mul(times)?
            }
            GrainsEntry::Table(t) => t
                .segments
                .iter()
                .try_fold(0u64, |sum, s| sum.checked_add(count(s)?))?,
        };
        total.checked_add(grains)
    })
}

/// The number of segments `entries` write out, after checking every
/// count (≥ 1), every repeat and the running total against
/// [`MAX_GRAINS`], on the compact form ([`expand`]).
fn count_checked(entries: &[GrainsEntry], source: &str) -> Result<usize, SimError> {
    let err = |field: String, problem: String| SimError::Config {
        path: source.into(),
        field,
        problem,
    };
    let counted = |path: SegmentPath, s: &Segment| {
        u64::try_from(s.count)
            .ok()
            .filter(|&c| c >= 1)
            .ok_or_else(|| {
                err(
                    format!("{path}.count"),
                    format!("must be ≥ 1, got {}", s.count),
                )
            })
    };
    let past_cap = |field: String, total: u64| {
        err(
            field,
            format!(
                "the chain would have {total} grains or more; this tool handles up to \
                 {MAX_GRAINS} in all"
            ),
        )
    };
    let mut total: u64 = 0;
    let mut segments = 0usize;
    for (i, e) in entries.iter().enumerate() {
        match e {
            GrainsEntry::Segment(s) => {
                let path = SegmentPath {
                    entry: i,
                    inner: None,
                };
                total = total.saturating_add(counted(path, s)?);
                if total > MAX_GRAINS {
                    return Err(past_cap(format!("{path}.count"), total));
                }
                segments += 1;
            }
            GrainsEntry::Repeat(r) => {
                let times = repeats(r, i, source)?;
                let mut once: u64 = 0;
                for (j, inner) in r.grains.iter().enumerate() {
                    let path = SegmentPath {
                        entry: i,
                        inner: Some(j),
                    };
                    let s = inner.segment().expect("checked by `repeats`");
                    once = once.saturating_add(counted(path, s)?);
                }
                total = total.saturating_add(once.saturating_mul(times));
                if total > MAX_GRAINS {
                    return Err(past_cap(format!("grains[{i}].repeat"), total));
                }
                // Each segment has a grain at least: ≤ MAX_GRAINS in all.
                segments += r.grains.len() * times as usize;
            }
            GrainsEntry::Table(t) => {
                for (j, s) in t.segments.iter().enumerate() {
                    let path = SegmentPath {
                        entry: i,
                        inner: Some(j),
                    };
                    total = total.saturating_add(counted(path, s)?);
                }
                if total > MAX_GRAINS {
                    return Err(past_cap(format!("grains[{i}].table"), total));
                }
                segments += t.segments.len();
            }
        }
    }
    Ok(segments)
}

/// The segments of `entries` left to right, each repeat written out, with
/// where each was given. Checks first, on the compact form, every count
/// (≥ 1), every repeat (above) and the total against [`MAX_GRAINS`], so a
/// list of more than `MAX_GRAINS` segments is never built. `source` names
/// the file in errors.
pub fn expand<'a>(
    entries: &'a [GrainsEntry],
    source: &str,
) -> Result<Vec<(SegmentPath, &'a Segment)>, SimError> {
    let segments = count_checked(entries, source)?;
    let mut out = Vec::with_capacity(segments);
    for (i, e) in entries.iter().enumerate() {
        match e {
            GrainsEntry::Segment(s) => out.push((
                SegmentPath {
                    entry: i,
                    inner: None,
                },
                s,
            )),
            GrainsEntry::Repeat(r) => {
                let times = r.repeat.as_u64().unwrap_or(0);
                for _ in 0..times {
                    out.extend(r.grains.iter().enumerate().filter_map(|(j, inner)| {
                        Some((
                            SegmentPath {
                                entry: i,
                                inner: Some(j),
                            },
                            inner.segment()?,
                        ))
                    }));
                }
            }
            GrainsEntry::Table(t) => out.extend(t.segments.iter().enumerate().map(|(j, s)| {
                (
                    SegmentPath {
                        entry: i,
                        inner: Some(j),
                    },
                    s,
                )
            })),
        }
    }
    Ok(out)
}
