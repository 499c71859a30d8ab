//! The checksum record stored under [`CHECKSUM_KEY`]: its fields, the
//! CRC-32 that covers its own description ([`Record::own_crc`]), its checks
//! against the file it sits in ([`Record::checked`]), and the CRC-32 of the
//! other key-value metadata ([`metadata_crc`]).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::{ARROW_SCHEMA_KEY, CHECKSUM_KEY, SCHEME};
use crate::error::clip;

/// The record stored under [`CHECKSUM_KEY`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Record {
    /// [`SCHEME`] when written.
    pub scheme: String,
    /// The footer's `created_by` of the file it was written into.
    pub writer: String,
    /// The footer's row count when written.
    pub rows: u64,
    /// CRC-32 of the other key-value metadata, 8 hex digits.
    pub metadata: String,
    /// Per column: its Arrow type and the CRC-32 of its decoded values.
    pub columns: BTreeMap<String, ColumnSum>,
    /// CRC-32 of the fields above ([`Record::own_crc`]), 8 hex digits.
    pub record: String,
}

impl Record {
    /// CRC-32 of the record's description and sums: every field but
    /// `record`, each length-prefixed.
    pub fn own_crc(&self) -> String {
        let mut h = crc32fast::Hasher::new();
        let mut part = |bytes: &[u8]| {
            h.update(&(bytes.len() as u64).to_le_bytes());
            h.update(bytes);
        };
        part(self.scheme.as_bytes());
        part(self.writer.as_bytes());
        part(&self.rows.to_le_bytes());
        part(self.metadata.as_bytes());
        for (name, sum) in &self.columns {
            part(name.as_bytes());
            part(sum.data_type.as_bytes());
            part(sum.crc32.as_bytes());
        }
        hex(h.finalize())
    }

    /// The record stored as `raw` in a file whose footer says `created_by`
    /// and `rows` and whose other metadata is `metadata`, if it is whole and
    /// matches them; otherwise the problem, as a message says it.
    pub fn checked(
        raw: &str,
        created_by: &str,
        rows: u64,
        metadata: &BTreeMap<String, String>,
    ) -> Result<Record, String> {
        let unreadable = || "not a checksum record: the file is damaged".to_owned();
        let value: serde_json::Value = serde_json::from_str(raw).map_err(|_| unreadable())?;
        match value.get("scheme").and_then(|s| s.as_str()) {
            Some(SCHEME) => {}
            Some(other) => {
                return Err(format!(
                    "checksum scheme `{}` is not {SCHEME}, the one this version checks: the file is damaged, or from another version (write it again)",
                    clip(other)
                ));
            }
            None => return Err(unreadable()),
        }
        let record: Record = serde_json::from_value(value).map_err(|_| unreadable())?;
        if record.record != record.own_crc() {
            return Err(
                "the checksum record does not match its own checksum: the file is damaged".into(),
            );
        }
        // A file another program rewrote, keeping this record: still
        // checked, and a failure names that program.
        let rewritten = if record.writer == created_by {
            String::new()
        } else {
            format!(
                " (rewritten by `{}`, which kept this record: remove the key {CHECKSUM_KEY} to read it unchecked)",
                clip(created_by)
            )
        };
        if record.rows != rows {
            return Err(format!(
                "records {} rows, the footer {rows}: the file is damaged{rewritten}",
                record.rows
            ));
        }
        if record.metadata != metadata_crc(metadata) {
            return Err(format!(
                "the key-value metadata does not match its checksum: the file changed after it was written{rewritten}"
            ));
        }
        Ok(record)
    }
}

/// The checksum of one column.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColumnSum {
    /// The Arrow type, as Arrow prints it (`Float64`, `UInt32`, `Utf8`).
    #[serde(rename = "type")]
    pub data_type: String,
    /// CRC-32 of the decoded values, 8 hex digits.
    pub crc32: String,
}

pub(super) fn hex(crc: u32) -> String {
    format!("{crc:08x}")
}

/// CRC-32 of the key-value metadata other than the record itself and the
/// embedded Arrow schema (which repeats the record), keys in order.
pub fn metadata_crc(metadata: &BTreeMap<String, String>) -> String {
    let mut h = crc32fast::Hasher::new();
    for (k, v) in metadata {
        if k == CHECKSUM_KEY || k == ARROW_SCHEMA_KEY {
            continue;
        }
        for part in [k, v] {
            h.update(&(part.len() as u64).to_le_bytes());
            h.update(part.as_bytes());
        }
    }
    hex(h.finalize())
}
