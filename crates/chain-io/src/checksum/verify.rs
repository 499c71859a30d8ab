//! The reader's side of the checksum: the record taken out of a file's
//! metadata and checked when the file opens ([`take_checked`]), and the
//! columns read compared with it once every batch is read ([`Verifier`]).

use std::collections::BTreeMap;
use std::path::Path;

use super::record::{ColumnSum, Record};
use super::sums::Sums;
use super::{CHECKSUM_KEY, RECORD_START};
use crate::error::{Error, clip};

/// The reader's side: the record, and the sums of the columns read.
#[derive(Debug, Clone)]
pub(crate) struct Verifier {
    pub expected: BTreeMap<String, ColumnSum>,
    pub rows: u64,
    pub sums: Sums,
}

impl Verifier {
    pub fn new(record: &Record, columns: &[String]) -> Verifier {
        Verifier {
            expected: record.columns.clone(),
            rows: record.rows,
            sums: Sums::expecting(&record.columns, columns),
        }
    }

    /// Once every batch is read: the error naming `name` when the rows or
    /// a column read do not match the record.
    pub fn mismatch(&self, name: &Path) -> Option<Error> {
        let damaged = |what: String| Error::Invalid {
            path: name.to_path_buf(),
            problem: format!(
                "{what} does not match the file's checksum (chain.checksum): the file changed after it was written"
            ),
        };
        if self.sums.rows() != self.rows {
            return Some(damaged(format!(
                "the number of rows read ({})",
                self.sums.rows()
            )));
        }
        self.sums
            .mismatch(&self.expected)
            .map(|c| damaged(format!("column `{}`", clip(&c))))
    }
}

/// The record of a file opened for reading, taken out of its key-value
/// `metadata` and checked ([`Record::checked`]) against the rest, the
/// footer's `created_by` and its `rows`: `None` for a file without one;
/// an error naming the file (`name`) for a record that is damaged, does not
/// match, or sits under another key (it is known by its content too, so a
/// damaged key is no way around the check).
pub(crate) fn take_checked(
    name: &Path,
    metadata: &mut BTreeMap<String, String>,
    created_by: &str,
    rows: u64,
) -> crate::Result<Option<Record>> {
    if let Some(key) = metadata
        .iter()
        .find(|(k, v)| *k != CHECKSUM_KEY && v.starts_with(RECORD_START))
        .map(|(k, _)| k.clone())
    {
        return Err(Error::Metadata {
            path: name.to_path_buf(),
            key: clip(&key),
            problem: "holds a checksum record under another key: the file is damaged".into(),
        });
    }
    let Some(raw) = metadata.remove(CHECKSUM_KEY) else {
        return Ok(None);
    };
    Record::checked(&raw, created_by, rows, metadata)
        .map(Some)
        .map_err(|problem| Error::Metadata {
            path: name.to_path_buf(),
            key: CHECKSUM_KEY.into(),
            problem,
        })
}
