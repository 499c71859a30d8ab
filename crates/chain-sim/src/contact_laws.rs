//! `"contacts"`: the law F = k δ^p of single contacts or ranges of them,
//! over what the segments set — an interface between two media, or a
//! wall's own law (contact 0 is the left wall, N the right).
//!
//! ```json
//! "contacts": [
//!   {"contact": 19, "exponent": 2.0, "stiffness": 5e4},
//!   {"from": 0, "to": 0, "exponent": 1.0, "stiffness": 100.0}
//! ]
//! ```
//!
//! Each entry names one contact (`contact`) or an inclusive range
//! (`from`, `to`), and gives `exponent` p > 0 and `stiffness` k > 0
//! (mg·mm^{1−p}·µs⁻²) together; later entries win over earlier ones. A
//! free end has no law to override and is refused.

use chain_io::{ContactKind, ContactRecord};
use serde::{Deserialize, Serialize};

use crate::error::SimError;
use crate::numfmt::echo;

/// One entry of `"contacts"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ContactOverride {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact: Option<i64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<i64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<i64>,
    pub exponent: f64,
    pub stiffness: f64,
}

impl ContactOverride {
    /// The contacts first..=last it names among 0..=n, checked.
    fn range(&self, n: usize, source: &str, i: usize) -> Result<(usize, usize), SimError> {
        let err = |field: &str, problem: String| SimError::Config {
            path: source.into(),
            field: format!("contacts[{i}].{field}"),
            problem,
        };
        let (first, last, field) = match (self.contact, self.from, self.to) {
            (Some(k), None, None) => (k, k, "contact"),
            (None, Some(a), Some(b)) => (a, b, "from"),
            _ => {
                return Err(err(
                    "contact",
                    "give either \"contact\": k or \"from\" and \"to\"".into(),
                ));
            }
        };
        if first < 0 || last > n as i64 || first > last {
            return Err(err(
                field,
                format!(
                    "expected contacts in 0..={n} (0 and {n} are the walls), got {first}..={last}"
                ),
            ));
        }
        if !(self.exponent.is_finite() && self.exponent > 0.0) {
            return Err(err(
                "exponent",
                format!("must be a number > 0, got {}", echo(self.exponent)),
            ));
        }
        if !(self.stiffness.is_finite() && self.stiffness > 0.0) {
            return Err(err(
                "stiffness",
                format!(
                    "must be a number > 0 (mg·mm^(1−p)·µs⁻²), got {}",
                    echo(self.stiffness)
                ),
            ));
        }
        Ok((first as usize, last as usize))
    }
}

/// The contact records with the overrides applied: runs split where a law
/// changes and merged again where neighbours agree.
pub fn apply(
    contacts: Vec<ContactRecord>,
    overrides: &[ContactOverride],
    n: usize,
    source: &str,
) -> Result<Vec<ContactRecord>, SimError> {
    if overrides.is_empty() {
        return Ok(contacts);
    }
    let mut laws: Vec<Option<(f64, f64)>> = vec![None; n + 1];
    for (i, o) in overrides.iter().enumerate() {
        let (first, last) = o.range(n, source, i)?;
        for law in &mut laws[first..=last] {
            *law = Some((o.exponent, o.stiffness));
        }
    }
    edit_each(contacts, |k, one| {
        if let Some((p, stiffness)) = laws[k as usize] {
            if one.kind == ContactKind::FreeEnd {
                return Err(SimError::Config {
                    path: source.into(),
                    field: "contacts".into(),
                    problem: format!("contact {k} is a free end: it has no law to set"),
                });
            }
            one.exponent = Some(p);
            one.stiffness = Some(stiffness);
        }
        Ok(())
    })
}

/// Contiguous runs of contact records (stride 1) taken contact by
/// contact, each edited by `edit(k, record of contact k alone)`, and
/// merged again into runs wherever neighbours came out identical: how a
/// per-contact setting (a law here, a damping in `crate::chain`) splits
/// the runs exactly where it changes.
pub(crate) fn edit_each<E>(
    contacts: Vec<ContactRecord>,
    mut edit: impl FnMut(u32, &mut ContactRecord) -> Result<(), E>,
) -> Result<Vec<ContactRecord>, E> {
    let mut out: Vec<ContactRecord> = Vec::with_capacity(contacts.len());
    for c in contacts {
        for k in c.contact..c.contact + c.count {
            let mut one = ContactRecord {
                contact: k,
                count: 1,
                ..c.clone()
            };
            edit(k, &mut one)?;
            match out.last_mut() {
                Some(last)
                    if last.contact + last.count == k
                        && ContactRecord {
                            contact: k,
                            count: 1,
                            ..last.clone()
                        } == one =>
                {
                    last.count += 1
                }
                _ => out.push(one),
            }
        }
    }
    Ok(out)
}
