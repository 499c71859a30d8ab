use std::fs::File;
use std::sync::Arc;

use arrow_array::{ArrayRef, Float64Array, RecordBatch};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;

use super::*;
use crate::OutputTarget;
use crate::checksum::CHECKSUM_KEY;

fn one_column_table(path: &std::path::Path) {
    let schema = Arc::new(Schema::new(vec![Field::new("y", DataType::Float64, true)]));
    let mut w = TableWriter::create(
        &OutputTarget::File(path.to_path_buf()),
        schema.clone(),
        writer_properties(16),
    )
    .unwrap();
    let col: ArrayRef = Arc::new(Float64Array::from(vec![Some(1.0), None, Some(3.0)]));
    w.write(&RecordBatch::try_new(schema, vec![col]).unwrap())
        .unwrap();
    w.finish(vec![("chain.test".into(), "{\"k\": 1}".into())])
        .unwrap();
}

/// [`one_column_table`] written in `dir` as `t.parquet`, and its reader.
fn one_column_opened(dir: &std::path::Path) -> (std::path::PathBuf, TableReader) {
    let path = dir.join("t.parquet");
    one_column_table(&path);
    let r = TableReader::open(path.to_str().unwrap()).unwrap();
    (path, r)
}

/// The key-value metadata is in the footer and in the embedded Arrow
/// schema, the one pyarrow reads.
#[test]
fn metadata_reaches_the_arrow_schema() {
    let dir = tempfile::tempdir().unwrap();
    let (_, r) = one_column_opened(dir.path());
    assert_eq!(r.metadata()["chain.test"], "{\"k\": 1}");
    assert_eq!(r.schema().metadata()["chain.test"], "{\"k\": 1}");
    assert!(r.metadata().contains_key(ARROW_SCHEMA_KEY));
}

#[test]
fn null_policy_is_applied() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.parquet");
    one_column_table(&path);
    let open = || TableReader::open(path.to_str().unwrap()).unwrap();
    let err = open().read_f64(&["y"], NullPolicy::Refuse).unwrap_err();
    assert!(
        err.to_string()
            .contains("column `y`: row 1: null, expected a number"),
        "{err}"
    );
    let y = open().read_f64(&["y"], NullPolicy::AsNan).unwrap();
    assert_eq!(y[0][0], 1.0);
    assert!(y[0][1].is_nan());
    let loaded = open().load(&["y"], &["absent"]).unwrap();
    assert_eq!(loaded.rows, 3);
    assert_eq!(loaded.first_number("y"), Some(1.0));
    assert_eq!(
        loaded.column("y"),
        Some(&Values::Num(vec![Some(1.0), None, Some(3.0)]))
    );
    let err = open().load(&["nope"], &[]).unwrap_err();
    assert!(err.to_string().contains("the file has: y"), "{err}");
}

fn table_of(path: &std::path::Path, columns: Vec<(&str, ArrayRef)>) {
    let schema = Arc::new(Schema::new(
        columns
            .iter()
            .map(|(n, a)| Field::new(*n, a.data_type().clone(), true))
            .collect::<Vec<_>>(),
    ));
    let cols = columns.into_iter().map(|(_, a)| a).collect();
    let mut w = TableWriter::create(
        &OutputTarget::File(path.to_path_buf()),
        schema.clone(),
        writer_properties(2),
    )
    .unwrap();
    w.write(&RecordBatch::try_new(schema, cols).unwrap())
        .unwrap();
    w.finish(vec![]).unwrap();
}

/// NaN and ±inf are errors naming the file, the column and the row in
/// every reader of numbers; a null under AsNan is still NaN.
#[test]
fn non_finite_numbers_are_refused_with_their_row() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.parquet");
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let y: ArrayRef = Arc::new(Float64Array::from(vec![1.0, 2.0, 3.0, bad]));
        let z: ArrayRef = Arc::new(arrow_array::Float32Array::from(vec![
            Some(1.0),
            None,
            Some(bad as f32),
            Some(0.0),
        ]));
        table_of(&path, vec![("y", y), ("z", z)]);
        let open = || TableReader::open(path.to_str().unwrap()).unwrap();
        let errors = [
            open().read_f64(&["y"], NullPolicy::Refuse).unwrap_err(),
            open()
                .for_each_f64_batch(&["y"], NullPolicy::AsNan, |_| Ok(()))
                .unwrap_err(),
            open().load(&["y"], &[]).unwrap_err(),
        ];
        for err in errors {
            let err = err.to_string();
            assert!(err.contains("t.parquet: column `y`: row 3: "), "{err}");
            assert!(err.contains("is not a finite number"), "{err}");
        }
        let err = open().read_f64(&["z"], NullPolicy::AsNan).unwrap_err();
        assert!(err.to_string().contains("column `z`: row 2: "), "{err}");
        let err = open().load(&["z"], &[]).unwrap_err();
        assert!(err.to_string().contains("column `z`: row 2: "), "{err}");
    }
}

#[test]
fn an_empty_table_is_refused_where_rows_are_needed() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.parquet");
    table_of(
        &path,
        vec![("y", Arc::new(Float64Array::from(Vec::<f64>::new())))],
    );
    let r = TableReader::open(path.to_str().unwrap()).unwrap();
    let err = r.require_rows("one row per sample").unwrap_err();
    assert!(
        err.to_string()
            .ends_with("t.parquet: has no rows; expected one row per sample"),
        "{err}"
    );
}

/// Every codec the parquet crate has opens (pyarrow, polars (zstd),
/// DuckDB and Spark write them); the toolkit itself writes snappy.
#[test]
fn every_codec_reads() {
    use parquet::basic::{BrotliLevel, GzipLevel, ZstdLevel};
    let dir = tempfile::tempdir().unwrap();
    let codecs = [
        Compression::UNCOMPRESSED,
        Compression::SNAPPY,
        Compression::GZIP(GzipLevel::default()),
        Compression::LZ4,
        Compression::LZ4_RAW,
        Compression::ZSTD(ZstdLevel::default()),
        Compression::BROTLI(BrotliLevel::default()),
    ];
    let values: Vec<f64> = (0..1000).map(|i| (i as f64 * 0.37).sin()).collect();
    for codec in codecs {
        let path = dir.path().join(format!("{codec:?}.parquet"));
        let schema = Arc::new(Schema::new(vec![Field::new("y", DataType::Float64, false)]));
        let file = File::create(&path).unwrap();
        let props = WriterProperties::builder().set_compression(codec).build();
        let mut w = ArrowWriter::try_new(file, schema.clone(), Some(props)).unwrap();
        let col: ArrayRef = Arc::new(Float64Array::from(values.clone()));
        w.write(&RecordBatch::try_new(schema, vec![col]).unwrap())
            .unwrap();
        w.close().unwrap();
        let r = TableReader::open(path.to_str().unwrap()).unwrap();
        let got = r.read_f64(&["y"], NullPolicy::Refuse);
        assert_eq!(got.unwrap_or_else(|e| panic!("{codec:?}: {e}"))[0], values);
    }
    let written = dir.path().join("ours.parquet");
    one_column_table(&written);
    let meta =
        parquet::file::reader::SerializedFileReader::new(File::open(&written).unwrap()).unwrap();
    use parquet::file::reader::FileReader;
    assert_eq!(
        meta.metadata().row_group(0).column(0).compression(),
        Compression::SNAPPY
    );
}

/// The checksum: a table reads back verified; a changed value, row
/// count or metadata entry is refused; a file without one reads.
#[test]
fn damage_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (path, r) = one_column_opened(dir.path());
    assert!(r.is_checksummed());
    assert!(!r.metadata().contains_key(CHECKSUM_KEY));
    r.read_f64(&["y"], NullPolicy::AsNan).unwrap();
    // Change one byte in every place; count what is accepted changed.
    let bytes = std::fs::read(&path).unwrap();
    let reference = TableReader::open(path.to_str().unwrap()).unwrap();
    let mut want_meta = reference.metadata().clone();
    want_meta.remove(ARROW_SCHEMA_KEY);
    let want = reference.load(&["y"], &[]).unwrap().columns;
    let mut accepted_changed = Vec::new();
    let mut metadata_lost = Vec::new();
    let damaged = dir.path().join("d.parquet");
    for at in 0..bytes.len() {
        for bit in [0u8, 3, 7] {
            let mut b = bytes.clone();
            b[at] ^= 1 << bit;
            std::fs::write(&damaged, &b).unwrap();
            let Ok(r) = TableReader::open(damaged.to_str().unwrap()) else {
                continue;
            };
            let mut meta = r.metadata().clone();
            // The embedded schema repeats the metadata for pyarrow; the
            // readers here take types from it (compared by the column
            // sums) and the metadata from the footer.
            meta.remove(ARROW_SCHEMA_KEY);
            let Ok(got) = r.load(&["y"], &[]) else {
                continue;
            };
            if meta.is_empty() && got.columns == want {
                // A flip in a thrift field header that drops the whole
                // key-value list: the values read are the same, and a
                // stage that needs `chain.run` refuses the file.
                metadata_lost.push((at, bit));
            } else if got.columns != want || meta != want_meta {
                accepted_changed.push((at, bit));
            }
        }
    }
    assert!(metadata_lost.len() <= 3, "metadata lost: {metadata_lost:?}");
    assert!(
        accepted_changed.is_empty(),
        "accepted with changed data: {accepted_changed:?}"
    );
}
