//! The running CRC-32 of each column's decoded values ([`Sums`]), batch by
//! batch: a writer turns them into a [`Record`], a reader compares them
//! with the record it found. Which types are summed, and how their values
//! (nulls included) are fed to the hash, is here.

use std::collections::BTreeMap;

use arrow_array::{Array, RecordBatch, cast::AsArray};
use arrow_schema::{DataType, Schema};

use super::SCHEME;
use super::record::{ColumnSum, Record, hex, metadata_crc};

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
    pub(super) fn expecting(expected: &BTreeMap<String, ColumnSum>, read: &[String]) -> Sums {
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
