//! A checksum of what a table holds, written by every [`TableWriter`]
//! and verified by every [`TableReader`], so that a damaged file (a bit
//! flipped on disk or on the way) is an error instead of changed numbers.
//!
//! The parquet crate (60.2) verifies a page's CRC on read when the page
//! header has one (feature `crc`, enabled here, for files from writers
//! that write them, e.g. pyarrow's `write_page_checksum=True`), but its
//! writer never writes one. Page CRCs would also leave the footer open: a
//! flip there (a page offset, a row count, the `chain.run` record) still
//! decodes to changed data. So the toolkit keeps its own record under the
//! key-value metadata key [`CHECKSUM_KEY`] (`chain.checksum`):
//!
//! ```json
//! {"scheme": "crc32/2", "writer": "parquet-rs version 60.2.0", "rows": 76,
//!  "metadata": "1c291ca3",
//!  "columns": {"t_us": {"type": "Float64", "crc32": "8a3f…"}, …},
//!  "record": "5d0e…"}
//! ```
//!
//! * `columns`: per column the Arrow type and a CRC-32 of the *decoded*
//!   values in row order (little-endian bytes; a null counts as a marker),
//!   so any damage that changes what a reader gets is seen, wherever it
//!   is: data pages, dictionaries, page headers or the footer's offsets.
//!   A reader checks the columns it reads when it has read them all (the
//!   end of [`TableReader::batches`]), before the stage commits anything.
//! * `metadata`: a CRC-32 of every other key-value entry but the embedded
//!   `ARROW:schema` (which repeats them all, the record too, for pyarrow;
//!   the types the readers take from it are in the column sums), checked
//!   when the file opens, so a changed `chain.run` is refused before any
//!   work.
//! * `rows`: checked against the footer's row count when the file opens.
//! * `record`: a CRC-32 of the record's own fields (`scheme`, `writer`,
//!   `rows`, `metadata`, every column's name, type and sum), checked when
//!   the file opens: the checksum covers its own description, so no edit of
//!   the record (a column's name, the scheme) turns a check off.
//! * `scheme`: [`SCHEME`]; any other (a damaged one, `crc32/1` of earlier
//!   versions, whose records did not cover themselves) is an error, never
//!   a file read unchecked.
//! * The record is recognised by its start (`{"scheme":"crc`) as well as
//!   by its key: a record under another key (a bit flip in the key) is an
//!   error, not a file without checksum.
//! * `writer`: the footer's `created_by` when written. A record is always
//!   checked, whoever wrote the file: a file that another program rewrote
//!   keeping the metadata it read (pyarrow keeps every key) reads when its
//!   values, rows and metadata are still those recorded, and is refused
//!   otherwise, the message naming that writer (remove the key
//!   `chain.checksum` to read such a file unchecked). Only a file without
//!   any record (from any other writer) is read unchecked; the readers'
//!   checks of the data against the run record apply to every file.
//!
//! [`TableWriter`]: crate::TableWriter
//! [`TableReader`]: crate::TableReader
//! [`TableReader::batches`]: crate::TableReader::batches

use std::collections::BTreeMap;
use std::path::Path;

use arrow_array::{Array, RecordBatch, cast::AsArray};
use arrow_schema::{DataType, Schema};
use serde::{Deserialize, Serialize};

use crate::error::{Error, clip};

/// The key-value metadata key of the record.
pub const CHECKSUM_KEY: &str = "chain.checksum";

/// The key under which Parquet files keep their Arrow schema (which
/// repeats every other entry, so [`metadata_crc`] leaves it out).
pub const ARROW_SCHEMA_KEY: &str = "ARROW:schema";

/// The scheme this version writes and checks.
pub const SCHEME: &str = "crc32/2";

/// How every record's JSON starts (`scheme` is its first field), so that a
/// record is recognised under a damaged key.
pub const RECORD_START: &str = "{\"scheme\":\"crc";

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

fn hex(crc: u32) -> String {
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

/// Running checksums of the columns of a table, batch by batch.
#[derive(Debug, Clone)]
pub struct Sums {
    columns: Vec<(String, DataType, crc32fast::Hasher)>,
    rows: u64,
}

impl Sums {
    /// For the columns of `schema` whose type is summed (numbers,
    /// booleans, text, binary); others are left out of the record.
    pub fn new(schema: &Schema) -> Sums {
        Sums {
            columns: schema
                .fields()
                .iter()
                .filter(|f| summed(f.data_type()))
                .map(|f| {
                    (
                        f.name().clone(),
                        f.data_type().clone(),
                        crc32fast::Hasher::new(),
                    )
                })
                .collect(),
            rows: 0,
        }
    }

    /// For the `expected` columns of a record (a reader's projection).
    fn expecting(expected: &BTreeMap<String, ColumnSum>, read: &[String]) -> Sums {
        Sums {
            columns: read
                .iter()
                .filter(|c| expected.contains_key(*c))
                .map(|c| (c.clone(), DataType::Null, crc32fast::Hasher::new()))
                .collect(),
            rows: 0,
        }
    }

    /// Adds a batch.
    pub fn update(&mut self, batch: &RecordBatch) {
        self.rows += batch.num_rows() as u64;
        for (name, data_type, h) in &mut self.columns {
            if let Some(col) = batch.column_by_name(name) {
                if *data_type == DataType::Null {
                    *data_type = col.data_type().clone();
                }
                if !hash_array(h, col.as_ref()) {
                    // A type that is not summed (a reader got another type
                    // than written): poison the sum so it cannot match.
                    h.update(b"unsummed type");
                }
            }
        }
    }

    /// The record of a finished table.
    pub fn record(&self, writer: &str, metadata: &BTreeMap<String, String>) -> Record {
        let mut record = Record {
            scheme: SCHEME.into(),
            writer: writer.into(),
            rows: self.rows,
            metadata: metadata_crc(metadata),
            columns: self
                .columns
                .iter()
                .map(|(name, t, h)| {
                    (
                        name.clone(),
                        ColumnSum {
                            data_type: t.to_string(),
                            crc32: hex(h.clone().finalize()),
                        },
                    )
                })
                .collect(),
            record: String::new(),
        };
        record.record = record.own_crc();
        record
    }

    /// The first column (in the order read) whose values or type differ
    /// from `expected`.
    pub fn mismatch(&self, expected: &BTreeMap<String, ColumnSum>) -> Option<String> {
        self.columns.iter().find_map(|(name, t, h)| {
            let want = expected.get(name)?;
            let got = ColumnSum {
                data_type: t.to_string(),
                crc32: hex(h.clone().finalize()),
            };
            (got != *want).then(|| name.clone())
        })
    }

    /// The rows summed so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }
}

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

fn summed(t: &DataType) -> bool {
    t.is_primitive()
        || matches!(
            t,
            DataType::Boolean
                | DataType::Utf8
                | DataType::LargeUtf8
                | DataType::Binary
                | DataType::LargeBinary
        )
}

const NULL_MARK: &[u8] = b"\xffNULL\xff";

/// Feeds the values of `a` to `h`; false for a type that is not summed.
fn hash_array(h: &mut crc32fast::Hasher, a: &dyn Array) -> bool {
    let t = a.data_type();
    if t.is_primitive() {
        let Some(width) = t.primitive_width() else {
            return false;
        };
        let data = a.to_data();
        let Some(buffer) = data.buffers().first() else {
            return false;
        };
        let bytes = buffer.as_slice();
        let (start, end) = (data.offset() * width, (data.offset() + data.len()) * width);
        let Some(values) = bytes.get(start..end) else {
            return false;
        };
        if a.null_count() == 0 {
            h.update(values);
        } else {
            for (i, v) in values.chunks_exact(width).enumerate() {
                h.update(if a.is_valid(i) { v } else { NULL_MARK });
            }
        }
        return true;
    }
    let text = |h: &mut crc32fast::Hasher, valid: bool, bytes: &[u8]| {
        if valid {
            h.update(&(bytes.len() as u64).to_le_bytes());
            h.update(bytes);
        } else {
            h.update(NULL_MARK);
        }
    };
    match t {
        DataType::Boolean => {
            let b = a.as_boolean();
            for i in 0..b.len() {
                h.update(&[if b.is_valid(i) { b.value(i) as u8 } else { 2 }]);
            }
        }
        DataType::Utf8 => {
            let s = a.as_string::<i32>();
            (0..s.len()).for_each(|i| text(h, s.is_valid(i), s.value(i).as_bytes()));
        }
        DataType::LargeUtf8 => {
            let s = a.as_string::<i64>();
            (0..s.len()).for_each(|i| text(h, s.is_valid(i), s.value(i).as_bytes()));
        }
        DataType::Binary => {
            let s = a.as_binary::<i32>();
            (0..s.len()).for_each(|i| text(h, s.is_valid(i), s.value(i)));
        }
        DataType::LargeBinary => {
            let s = a.as_binary::<i64>();
            (0..s.len()).for_each(|i| text(h, s.is_valid(i), s.value(i)));
        }
        _ => return false,
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use arrow_array::{ArrayRef, Float64Array, StringArray, UInt32Array};
    use arrow_schema::Field;
    use std::sync::Arc;

    fn batch(x: Vec<Option<f64>>, g: Vec<u32>, s: Vec<Option<&str>>) -> RecordBatch {
        let schema = Arc::new(Schema::new(vec![
            Field::new("x", DataType::Float64, true),
            Field::new("g", DataType::UInt32, false),
            Field::new("s", DataType::Utf8, true),
        ]));
        let cols: Vec<ArrayRef> = vec![
            Arc::new(Float64Array::from(x)),
            Arc::new(UInt32Array::from(g)),
            Arc::new(StringArray::from(s)),
        ];
        RecordBatch::try_new(schema, cols).unwrap()
    }

    /// The sums do not depend on how rows are cut into batches (or on a
    /// batch being a slice), and any changed value changes them.
    #[test]
    fn sums_follow_values_not_batches() {
        let whole = batch(
            vec![Some(1.0), None, Some(3.0), Some(4.0)],
            vec![1, 2, 3, 4],
            vec![Some("a"), Some("bc"), None, Some("")],
        );
        let mut one = Sums::new(&whole.schema());
        one.update(&whole);
        let mut two = Sums::new(&whole.schema());
        two.update(&whole.slice(0, 1));
        two.update(&whole.slice(1, 3));
        let meta = BTreeMap::new();
        assert_eq!(one.record("w", &meta), two.record("w", &meta));
        assert_eq!(one.rows(), 4);
        for changed in [
            batch(
                vec![Some(1.0), Some(0.0), Some(3.0), Some(4.0)],
                vec![1, 2, 3, 4],
                vec![Some("a"), Some("bc"), None, Some("")],
            ),
            batch(
                vec![Some(1.0), None, Some(3.0), Some(4.0)],
                vec![1, 2, 3, 5],
                vec![Some("a"), Some("bc"), None, Some("")],
            ),
            batch(
                vec![Some(1.0), None, Some(3.0), Some(4.0)],
                vec![1, 2, 3, 4],
                vec![Some("ab"), Some("c"), None, Some("")],
            ),
        ] {
            let mut s = Sums::new(&changed.schema());
            s.update(&changed);
            assert!(s.mismatch(&one.record("w", &meta).columns).is_some());
        }
    }

    #[test]
    fn records_start_as_recognised() {
        let r = Sums::new(&Schema::empty()).record("w", &BTreeMap::new());
        assert!(serde_json::to_string(&r).unwrap().starts_with(RECORD_START));
    }

    #[test]
    fn the_metadata_sum_skips_itself_and_the_arrow_schema() {
        let mut m: BTreeMap<String, String> = [("chain.run".to_owned(), "{}".to_owned())].into();
        let base = metadata_crc(&m);
        m.insert(CHECKSUM_KEY.into(), "x".into());
        m.insert(ARROW_SCHEMA_KEY.into(), "y".into());
        assert_eq!(metadata_crc(&m), base);
        m.insert("chain.run".into(), "{ }".into());
        assert_ne!(metadata_crc(&m), base);
    }

    /// The record covers its own description: an edit of any byte of its
    /// JSON (the scheme, the writer, a column's name or type, a sum) is an
    /// error, never a record that is skipped or checks less.
    #[test]
    fn the_record_covers_itself() {
        let b = batch(vec![Some(1.0)], vec![7], vec![Some("a")]);
        let mut sums = Sums::new(&b.schema());
        sums.update(&b);
        let meta: BTreeMap<String, String> = [("chain.run".to_owned(), "{}".to_owned())].into();
        let record = sums.record("parquet-rs version 60.2.0", &meta);
        let raw = serde_json::to_string(&record).unwrap();
        let created_by = "parquet-rs version 60.2.0";
        assert_eq!(
            Record::checked(&raw, created_by, 1, &meta),
            Ok(record.clone())
        );
        let mut accepted = Vec::new();
        for at in 0..raw.len() {
            for bit in 0..7 {
                let mut bytes = raw.clone().into_bytes();
                bytes[at] ^= 1 << bit;
                let Ok(text) = String::from_utf8(bytes) else {
                    continue;
                };
                if let Ok(r) = Record::checked(&text, created_by, 1, &meta)
                    && r != record
                {
                    accepted.push(text);
                }
            }
        }
        assert!(accepted.is_empty(), "accepted changed: {accepted:?}");
        let old_scheme = raw.replace(SCHEME, "crc32/1");
        let err = Record::checked(&old_scheme, created_by, 1, &meta).unwrap_err();
        assert!(err.contains("scheme `crc32/1`"), "{err}");
        // Another writer kept the record: checked all the same, and named.
        assert_eq!(Record::checked(&raw, "pyarrow", 1, &meta), Ok(record));
        let err = Record::checked(&raw, "pyarrow", 2, &meta).unwrap_err();
        assert!(err.contains("rewritten by `pyarrow`"), "{err}");
    }

    /// A real table with a velocity changed and, beside it, one edit of the
    /// record's description (its scheme, its writer, a column's name): every
    /// pair is refused (an edited scheme must not switch the check off).
    #[test]
    fn a_changed_value_cannot_hide_behind_an_edited_record() {
        use crate::{OutputTarget, TableReader, writer_properties};
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.parquet");
        let schema = Arc::new(Schema::new(vec![Field::new(
            "v_mm_per_us",
            DataType::Float64,
            false,
        )]));
        let mut w = crate::TableWriter::create(
            &OutputTarget::File(path.clone()),
            schema.clone(),
            writer_properties(16),
        )
        .unwrap();
        let v = 0.123_456_789_012_345_f64;
        let col: ArrayRef = Arc::new(Float64Array::from(vec![v]));
        w.write(&RecordBatch::try_new(schema, vec![col]).unwrap())
            .unwrap();
        w.finish(vec![]).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let find = |needle: &[u8]| {
            bytes
                .windows(needle.len())
                .position(|w| w == needle)
                .unwrap_or_else(|| panic!("{:?} not in the file", String::from_utf8_lossy(needle)))
        };
        // Every copy of the value (the page's, and any statistics').
        let value_at: Vec<usize> = bytes
            .windows(8)
            .enumerate()
            .filter(|(_, w)| *w == v.to_le_bytes())
            .map(|(i, _)| i)
            .collect();
        assert!(!value_at.is_empty());
        let edits: [(&[u8], usize); 3] = [
            (b"\"scheme\":\"crc32/2", 16),
            (b"\"writer\":\"parquet-rs", 19),
            (b"\"v_mm_per_us\":{", 2),
        ];
        let damaged = dir.path().join("d.parquet");
        for (needle, offset) in edits {
            let mut b = bytes.clone();
            // The first copy is the footer's key-value entry (the embedded
            // schema holds the record in base64).
            b[find(needle) + offset] ^= 0x08;
            for &at in &value_at {
                b[at] ^= 0x01;
            }
            std::fs::write(&damaged, &b).unwrap();
            let read = TableReader::open(damaged.to_str().unwrap())
                .and_then(|r| r.load(&["v_mm_per_us"], &[]));
            let what = String::from_utf8_lossy(needle);
            match read {
                Ok(got) => panic!("{what}: read {:?}", got.columns),
                Err(e) => assert!(e.to_string().contains("checksum"), "{what}: {e}"),
            }
        }
    }
}
