//! The checksum's own tests: sums follow values, not batches; the record
//! covers itself; a changed value cannot hide behind an edited record.

use std::collections::BTreeMap;

use arrow_array::RecordBatch;
use arrow_schema::{DataType, Schema};

use super::record::metadata_crc;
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
