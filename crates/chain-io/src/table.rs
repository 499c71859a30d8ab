//! Generic Parquet tables with provenance: the writer every stage uses, and
//! the reader that checks columns and metadata before any work starts.
//!
//! * **Writer settings.** [`writer_properties`] (snappy, row groups of a
//!   size the caller picks) and [`derived_properties`] (the same without
//!   dictionaries, for tables of distinct floats).
//! * **Metadata every reader sees.** The key-value metadata goes into the
//!   Parquet footer *and* into the Arrow schema embedded in it
//!   (`ARROW:schema`): polars and DuckDB read the former, pyarrow the
//!   latter, and pandas finds it in `df.attrs` (the schema's
//!   `PANDAS_ATTRS` entry: the parsed values as one JSON object).
//! * **Pipes end whole.** A table written to `-` is spooled to an anonymous
//!   temporary file (gone on any exit) and copied to stdout only once it is
//!   complete, so a failing stage never leaves half a table in a pipe.
//! * **Reading numbers.** [`TableReader::read_f64`],
//!   [`TableReader::for_each_f64_batch`] and [`TableReader::load`] read
//!   numeric (and text) columns with a stated null policy ([`NullPolicy`]).
//!   The policy for values: **a NaN or an infinity in a column read as
//!   numbers is an error** naming the file, the column and the row (a
//!   missing value is a null, never a NaN; only [`NullPolicy::AsNan`] turns
//!   nulls into NaN for the caller). [`TableReader::require_rows`] refuses
//!   an empty table where a stage needs rows.
//! * **Damage is seen.** Every table carries a checksum of its decoded
//!   columns and its metadata ([`crate::checksum`]); the reader checks the
//!   metadata when the file opens and the columns it reads when it has read
//!   them, and the footer's row count against its row groups.
//! * **Carried forward.** [`TableReader::carried_metadata`] carries the
//!   provenance (not the checksum) to a derived table.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{self, Seek, Write};
use std::path::PathBuf;
use std::sync::Arc;

use arrow_array::{Array, ArrayRef, RecordBatch, cast::AsArray, types};
use arrow_schema::{DataType, SchemaRef};
use parquet::arrow::arrow_reader::{ParquetRecordBatchReader, ParquetRecordBatchReaderBuilder};
use parquet::arrow::arrow_writer::ArrowWriterOptions;
use parquet::arrow::{ArrowWriter, ProjectionMask, encode_arrow_schema};
use parquet::basic::Compression;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;

pub use crate::checksum::ARROW_SCHEMA_KEY;
use crate::checksum::{CHECKSUM_KEY, RECORD_START, Record, Sums, Verifier};
use crate::error::{Error, Result, clip};
use crate::provenance::{RUN_KEY, RunRecord, STAGES_KEY, StageRecord};
use crate::sink::{Output, OutputTarget};
use crate::source::{Input, open_input};

/// The Arrow-schema key pandas (≥ 2.1) reads into `DataFrame.attrs`.
pub const PANDAS_ATTRS_KEY: &str = "PANDAS_ATTRS";

/// The metadata as one JSON object for pandas' `df.attrs`: each value
/// parsed when it is JSON (so `df.attrs["chain.run"]["grain_count"]`
/// works), else kept as a string.
fn pandas_attrs(metadata: &[(String, String)]) -> String {
    let map: serde_json::Map<String, serde_json::Value> = metadata
        .iter()
        .map(|(k, v)| {
            let value =
                serde_json::from_str(v).unwrap_or_else(|_| serde_json::Value::String(v.clone()));
            (k.clone(), value)
        })
        .collect();
    serde_json::Value::Object(map).to_string()
}

/// Writer properties the toolkit uses unless a stage needs others:
/// snappy (fast, and what every Parquet reader has), and a row-group size
/// the caller picks so groups can hold whole sample times.
pub fn writer_properties(max_row_group_rows: usize) -> WriterProperties {
    WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_max_row_group_row_count(Some(max_row_group_rows.max(1)))
        .build()
}

/// Properties of derived tables (analyses, sweeps): as
/// [`writer_properties`] with row groups of 2²⁰ rows, but no dictionary
/// encoding: derived columns are almost all distinct floats, and trying a
/// dictionary for them costs more than the analysis itself.
pub fn derived_properties() -> WriterProperties {
    WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_dictionary_enabled(false)
        .set_max_row_group_row_count(Some(1 << 20))
        .build()
}

/// Where the Parquet bytes go: the target itself, or a spool for stdout.
enum Sink {
    Output(Output),
    Spool(File),
}

impl Write for Sink {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self {
            Sink::Output(o) => o.write(buf),
            Sink::Spool(f) => f.write(buf),
        }
    }
    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        match self {
            Sink::Output(o) => o.write_all(buf),
            Sink::Spool(f) => f.write_all(buf),
        }
    }
    fn flush(&mut self) -> io::Result<()> {
        match self {
            Sink::Output(o) => o.flush(),
            Sink::Spool(f) => f.flush(),
        }
    }
}

/// A Parquet table being written to a file (atomically) or stdout (spooled),
/// with the checksum of what it holds ([`crate::checksum`]).
pub struct TableWriter {
    writer: ArrowWriter<Sink>,
    schema: SchemaRef,
    name: PathBuf,
    sums: Sums,
    created_by: String,
}

impl TableWriter {
    /// Opens `target` for a table of `schema`. A file target is checked (its
    /// folder exists) and its temporary created here, before any work.
    pub fn create(
        target: &OutputTarget,
        schema: SchemaRef,
        props: WriterProperties,
    ) -> Result<Self> {
        let name = target.display_name();
        let created_by = props.created_by().to_owned();
        let sink = match target {
            OutputTarget::Stdout => {
                Sink::Spool(tempfile::tempfile().map_err(|e| Error::io("-", e))?)
            }
            OutputTarget::File(_) => Sink::Output(target.open()?),
        };
        // The Arrow schema is written at the end, with the metadata in it.
        let options = ArrowWriterOptions::new()
            .with_properties(props)
            .with_skip_arrow_metadata(true);
        let writer = ArrowWriter::try_new_with_options(sink, schema.clone(), options)
            .map_err(|e| Error::parquet(&name, e))?;
        Ok(TableWriter {
            sums: Sums::new(&schema),
            writer,
            schema,
            name,
            created_by,
        })
    }

    pub fn write(&mut self, batch: &RecordBatch) -> Result<()> {
        self.writer
            .write(batch)
            .map_err(|e| Error::parquet(&self.name, e))?;
        self.sums.update(batch);
        Ok(())
    }

    /// Rows written so far (flushed or buffered).
    pub fn rows_written(&self) -> u64 {
        let flushed: i64 = self
            .writer
            .flushed_row_groups()
            .iter()
            .map(|g| g.num_rows())
            .sum();
        flushed.max(0) as u64 + self.writer.in_progress_rows() as u64
    }

    /// Adds the key-value metadata and the checksum record (to the footer
    /// and to the embedded Arrow schema), writes the footer, and commits:
    /// renames the file into place, or copies the spool to stdout.
    pub fn finish(mut self, metadata: Vec<(String, String)>) -> Result<()> {
        let metadata: Vec<(String, String)> = metadata
            .into_iter()
            .filter(|(k, _)| k != ARROW_SCHEMA_KEY && k != CHECKSUM_KEY)
            .collect();
        // The record covers the other entries (not the embedded schema,
        // which holds the record too: every key is in both places).
        let as_read: BTreeMap<String, String> = metadata.iter().cloned().collect();
        let record = self.sums.record(&self.created_by, &as_read);
        let mut metadata = metadata;
        metadata.push((
            CHECKSUM_KEY.to_owned(),
            serde_json::to_string(&record).expect("a checksum record serialises"),
        ));
        let mut schema_meta: std::collections::HashMap<String, String> =
            metadata.iter().cloned().collect();
        schema_meta.insert(PANDAS_ATTRS_KEY.to_owned(), pandas_attrs(&metadata));
        let with_meta = self.schema.as_ref().clone().with_metadata(schema_meta);
        for (key, value) in metadata {
            self.writer
                .append_key_value_metadata(KeyValue::new(key, value));
        }
        self.writer.append_key_value_metadata(KeyValue::new(
            ARROW_SCHEMA_KEY.to_owned(),
            encode_arrow_schema(&with_meta),
        ));
        let sink = self
            .writer
            .into_inner()
            .map_err(|e| Error::parquet(&self.name, e))?;
        match sink {
            Sink::Output(out) => out.commit(),
            Sink::Spool(mut file) => {
                file.rewind().map_err(|e| Error::io("-", e))?;
                let stdout = io::stdout();
                let mut lock = stdout.lock();
                io::copy(&mut file, &mut lock)
                    .and_then(|_| lock.flush())
                    .map_err(|e| Error::io("-", e))?;
                Ok(())
            }
        }
    }
}

/// What to do with a null in a numeric column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NullPolicy {
    /// A null is an error naming the file and column.
    Refuse,
    /// A null reads as NaN (sweep tables leave failed fits null).
    AsNan,
}

/// A column's values, read as numbers or as text (booleans as `true` /
/// `false`); `None` is a null.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    Num(Vec<Option<f64>>),
    Text(Vec<Option<String>>),
}

impl Values {
    pub fn len(&self) -> usize {
        match self {
            Values::Num(v) => v.len(),
            Values::Text(v) => v.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The value of row `i` as text (numbers as Rust prints them:
    /// 19.0 → `19`); `None` for a null.
    pub fn text(&self, i: usize) -> Option<String> {
        match self {
            Values::Num(v) => v[i].map(|x| x.to_string()),
            Values::Text(v) => v[i].clone(),
        }
    }

    /// The value of row `i` as a number (`None` for a null or text).
    pub fn number(&self, i: usize) -> Option<f64> {
        match self {
            Values::Num(v) => v[i],
            Values::Text(_) => None,
        }
    }
}

/// Whether a column of this type reads as numbers.
pub fn is_numeric(t: &DataType) -> bool {
    matches!(
        t,
        DataType::Float64
            | DataType::Float32
            | DataType::Int8
            | DataType::Int16
            | DataType::Int32
            | DataType::Int64
            | DataType::UInt8
            | DataType::UInt16
            | DataType::UInt32
            | DataType::UInt64
    )
}

/// Whether a column of this type reads as text.
pub fn is_textual(t: &DataType) -> bool {
    matches!(t, DataType::Utf8 | DataType::LargeUtf8 | DataType::Boolean)
}

/// A numeric or text column's values (`None` for other types).
pub fn column_values(col: &dyn Array) -> Option<Values> {
    macro_rules! prim {
        ($t:ty) => {{
            let a = col.as_primitive::<$t>();
            Values::Num(
                (0..a.len())
                    .map(|i| (!a.is_null(i)).then(|| a.value(i) as f64))
                    .collect(),
            )
        }};
    }
    let text = |get: &dyn Fn(usize) -> String| {
        Values::Text(
            (0..col.len())
                .map(|i| (!col.is_null(i)).then(|| get(i)))
                .collect(),
        )
    };
    Some(match col.data_type() {
        DataType::Float64 => prim!(types::Float64Type),
        DataType::Float32 => prim!(types::Float32Type),
        DataType::Int8 => prim!(types::Int8Type),
        DataType::Int16 => prim!(types::Int16Type),
        DataType::Int32 => prim!(types::Int32Type),
        DataType::Int64 => prim!(types::Int64Type),
        DataType::UInt8 => prim!(types::UInt8Type),
        DataType::UInt16 => prim!(types::UInt16Type),
        DataType::UInt32 => prim!(types::UInt32Type),
        DataType::UInt64 => prim!(types::UInt64Type),
        DataType::Utf8 => {
            let a = col.as_string::<i32>();
            text(&|i| a.value(i).to_owned())
        }
        DataType::LargeUtf8 => {
            let a = col.as_string::<i64>();
            text(&|i| a.value(i).to_owned())
        }
        DataType::Boolean => {
            let a = col.as_boolean();
            text(&|i| a.value(i).to_string())
        }
        _ => return None,
    })
}

/// A numeric column as f64 values, nulls handled by `policy`; a NaN or an
/// infinity is an error naming the row (`first_row` is the row of the
/// column's first value in the file).
pub fn column_f64(
    arr: &ArrayRef,
    path: &std::path::Path,
    column: &str,
    policy: NullPolicy,
    first_row: u64,
) -> Result<Vec<f64>> {
    if arr.null_count() > 0 && policy == NullPolicy::Refuse {
        let row = (0..arr.len()).find(|&i| arr.is_null(i)).unwrap_or(0);
        return Err(Error::Column {
            path: path.into(),
            column: column.into(),
            problem: format!("row {}: null, expected a number", first_row + row as u64),
        });
    }
    if let DataType::Float64 = arr.data_type()
        && arr.null_count() == 0
    {
        let values = arr.as_primitive::<types::Float64Type>().values();
        if let Some(i) = values.iter().position(|x| !x.is_finite()) {
            return Err(not_finite(path, column, first_row + i as u64, values[i]));
        }
        return Ok(values.to_vec());
    }
    match column_values(arr.as_ref()) {
        Some(Values::Num(v)) => {
            finite(&v, path, column, first_row)?;
            // Only a null (NullPolicy::AsNan) reads as NaN.
            Ok(v.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect())
        }
        _ => Err(Error::Column {
            path: path.into(),
            column: column.into(),
            problem: format!("has type {}, expected a number", arr.data_type()),
        }),
    }
}

/// The policy for numbers read: NaN and ±inf are refused, naming the row.
fn finite(v: &[Option<f64>], path: &std::path::Path, column: &str, first_row: u64) -> Result<()> {
    match v.iter().position(|x| x.is_some_and(|x| !x.is_finite())) {
        Some(i) => Err(not_finite(
            path,
            column,
            first_row + i as u64,
            v[i].unwrap_or_default(),
        )),
        None => Ok(()),
    }
}

fn not_finite(path: &std::path::Path, column: &str, row: u64, x: f64) -> Error {
    Error::Column {
        path: path.into(),
        column: column.into(),
        problem: format!("row {row}: {x} is not a finite number"),
    }
}

/// A Parquet table opened for reading, its key-value metadata at hand.
pub struct TableReader {
    builder: ParquetRecordBatchReaderBuilder<std::fs::File>,
    name: PathBuf,
    metadata: BTreeMap<String, String>,
    /// The checksum record, when the file has one that applies.
    checksum: Option<Record>,
}

impl TableReader {
    /// Opens a file, or `-` for standard input, and reads its footer.
    pub fn open(arg: &str) -> Result<Self> {
        let Input { file, name } = open_input(arg)?;
        let file_len = file
            .metadata()
            .map(|m| m.len())
            .map_err(|e| Error::io(&name, e))?;
        let builder = contained(&name, || ParquetRecordBatchReaderBuilder::try_new(file))?
            .map_err(|e| Error::parquet(&name, e))?;
        let mut metadata: BTreeMap<String, String> = builder
            .metadata()
            .file_metadata()
            .key_value_metadata()
            .map(|kvs| {
                kvs.iter()
                    .filter_map(|kv| kv.value.as_ref().map(|v| (kv.key.clone(), v.clone())))
                    .collect()
            })
            .unwrap_or_default();
        check_layout(&name, builder.metadata(), file_len)?;
        let file = builder.metadata().file_metadata();
        let grouped: i64 = builder
            .metadata()
            .row_groups()
            .iter()
            .map(|g| g.num_rows())
            .sum();
        if file.num_rows() != grouped || file.num_rows() < 0 {
            return Err(Error::Invalid {
                path: name,
                problem: format!(
                    "the footer counts {} rows but its row groups {grouped}; the file is damaged",
                    file.num_rows()
                ),
            });
        }
        let created_by = file.created_by().unwrap_or_default().to_owned();
        let rows = file.num_rows() as u64;
        // The record is known by its content too: a damaged key is no
        // way around the check.
        if let Some(key) = metadata
            .iter()
            .find(|(k, v)| *k != CHECKSUM_KEY && v.starts_with(RECORD_START))
            .map(|(k, _)| k.clone())
        {
            return Err(Error::Metadata {
                path: name,
                key: clip(&key),
                problem: "holds a checksum record under another key: the file is damaged".into(),
            });
        }
        let checksum = match metadata.remove(CHECKSUM_KEY) {
            None => None,
            Some(raw) => checked_record(&name, &raw, &created_by, rows, &metadata)?,
        };
        Ok(TableReader {
            builder,
            name,
            metadata,
            checksum,
        })
    }

    /// Whether the file carries a checksum that its reads are verified
    /// against ([`crate::checksum`]).
    pub fn is_checksummed(&self) -> bool {
        self.checksum.is_some()
    }

    /// An error naming the file unless it has at least one row: for a
    /// stage that needs rows (`what` says what they are).
    pub fn require_rows(&self, what: &str) -> Result<()> {
        if self.num_rows() == 0 {
            return Err(Error::Invalid {
                path: self.name.clone(),
                problem: format!("has no rows; expected {what}"),
            });
        }
        Ok(())
    }

    /// The name used in messages (`-` for standard input).
    pub fn name(&self) -> &PathBuf {
        &self.name
    }

    /// The footer's key-value metadata (including `ARROW:schema`, without
    /// the checksum record).
    pub fn metadata(&self) -> &BTreeMap<String, String> {
        &self.metadata
    }

    pub fn schema(&self) -> &SchemaRef {
        self.builder.schema()
    }

    pub fn num_rows(&self) -> u64 {
        self.builder.metadata().file_metadata().num_rows().max(0) as u64
    }

    /// The simulator's run record; an error naming the file if it is absent
    /// or not the expected JSON.
    pub fn run_record(&self) -> Result<RunRecord> {
        let raw = self.metadata.get(RUN_KEY).ok_or_else(|| Error::Metadata {
            path: self.name.clone(),
            key: RUN_KEY.into(),
            problem: "missing: not written by chain-sim or a stage after it".into(),
        })?;
        RunRecord::from_json(raw).map_err(|problem| Error::Metadata {
            path: self.name.clone(),
            key: RUN_KEY.into(),
            problem: clip(&problem),
        })
    }

    /// The stages recorded after the simulator (empty for a trajectory).
    pub fn stages(&self) -> Result<Vec<StageRecord>> {
        match self.metadata.get(STAGES_KEY) {
            None => Ok(Vec::new()),
            Some(raw) => serde_json::from_str(raw).map_err(|e| Error::Metadata {
                path: self.name.clone(),
                key: STAGES_KEY.into(),
                problem: format!(
                    "not a JSON array of stage records ({})",
                    clip(&e.to_string())
                ),
            }),
        }
    }

    /// A JSON metadata value by key (`None` when absent); an error naming
    /// the key when it is not JSON.
    pub fn metadata_json(&self, key: &str) -> Result<Option<serde_json::Value>> {
        match self.metadata.get(key) {
            None => Ok(None),
            Some(raw) => serde_json::from_str(raw)
                .map(Some)
                .map_err(|e| Error::Metadata {
                    path: self.name.clone(),
                    key: key.into(),
                    problem: format!("not valid JSON ({})", clip(&e.to_string())),
                }),
        }
    }

    /// The metadata a derived file carries: everything read, with `stage`
    /// appended to `chain.stages`.
    pub fn carried_metadata(&self, stage: StageRecord) -> Result<Vec<(String, String)>> {
        carry_metadata(&self.metadata, self.stages()?, stage)
    }

    /// Checks that `column` exists with type `expected`.
    pub fn require_column(&self, column: &str, expected: &DataType) -> Result<()> {
        let field = self.find(column, &expected.to_string())?;
        if field.data_type() != expected {
            return Err(Error::Column {
                path: self.name.clone(),
                column: column.into(),
                problem: format!("has type {}, expected {expected}", field.data_type()),
            });
        }
        Ok(())
    }

    /// Checks that every one of `columns` exists with a numeric type.
    pub fn require_numeric(&self, columns: &[&str]) -> Result<()> {
        for c in columns {
            let field = self.find(c, "a number")?;
            if !is_numeric(field.data_type()) {
                return Err(Error::Column {
                    path: self.name.clone(),
                    column: (*c).into(),
                    problem: format!("has type {}, expected a number", field.data_type()),
                });
            }
        }
        Ok(())
    }

    fn find(&self, column: &str, expected: &str) -> Result<&arrow_schema::Field> {
        self.schema()
            .field_with_name(column)
            .map_err(|_| Error::Column {
                path: self.name.clone(),
                column: column.into(),
                problem: crate::tables::missing_column(
                    &self.metadata,
                    expected,
                    &self
                        .schema()
                        .fields()
                        .iter()
                        .map(|f| f.name().as_str())
                        .collect::<Vec<_>>(),
                ),
            })
    }

    /// Reads only `columns`, in batches of about `batch_rows` rows. The
    /// batches hold the columns in the file's order.
    pub fn batches(self, columns: &[&str], batch_rows: usize) -> Result<Batches> {
        let schema = self.builder.schema().clone();
        let mut indices = Vec::with_capacity(columns.len());
        for c in columns {
            let idx = schema.index_of(c).map_err(|_| Error::Column {
                path: self.name.clone(),
                column: (*c).into(),
                problem: "missing".into(),
            })?;
            indices.push(idx);
        }
        let mask = ProjectionMask::roots(self.builder.parquet_schema(), indices);
        let read: Vec<String> = columns.iter().map(|c| (*c).to_owned()).collect();
        let verifier = self.checksum.as_ref().map(|r| Verifier::new(r, &read));
        let reader = self
            .builder
            .with_projection(mask)
            .with_batch_size(batch_rows.max(1))
            .build()
            .map_err(|e| Error::parquet(&self.name, e))?;
        Ok(Batches {
            reader: Some(reader),
            name: self.name,
            verifier,
        })
    }

    /// Streams numeric `columns` batch by batch as f64 vectors, in the
    /// order asked for.
    pub fn for_each_f64_batch(
        self,
        columns: &[&str],
        policy: NullPolicy,
        mut f: impl FnMut(&[Vec<f64>]) -> Result<()>,
    ) -> Result<()> {
        self.require_numeric(columns)?;
        let path = self.name.clone();
        let mut row = 0u64;
        for batch in self.batches(columns, 1 << 16)? {
            let batch = batch?;
            let mut cols = Vec::with_capacity(columns.len());
            for c in columns {
                let arr = batch.column_by_name(c).ok_or_else(|| Error::Column {
                    path: path.clone(),
                    column: (*c).into(),
                    problem: "missing from a record batch".into(),
                })?;
                cols.push(column_f64(arr, &path, c, policy, row)?);
            }
            row += batch.num_rows() as u64;
            f(&cols)?;
        }
        Ok(())
    }

    /// Whole numeric `columns` as f64 vectors, in the order asked for.
    pub fn read_f64(self, columns: &[&str], policy: NullPolicy) -> Result<Vec<Vec<f64>>> {
        let mut out = vec![Vec::new(); columns.len()];
        self.for_each_f64_batch(columns, policy, |cols| {
            for (o, c) in out.iter_mut().zip(cols) {
                o.extend_from_slice(c);
            }
            Ok(())
        })?;
        Ok(out)
    }

    /// Reads the `required` columns (numbers, text or booleans; duplicates
    /// are fine) and those of `optional` that exist, nulls kept as `None`.
    /// A missing required column or an unsupported type is an error naming
    /// the file, the column and the columns it does have.
    pub fn load(self, required: &[&str], optional: &[&str]) -> Result<Loaded> {
        let mut wanted: Vec<&str> = Vec::new();
        for c in required {
            if !wanted.contains(c) {
                wanted.push(c);
            }
        }
        for c in optional {
            if !wanted.contains(c) && self.schema().field_with_name(c).is_ok() {
                wanted.push(c);
            }
        }
        for c in &wanted {
            let field = self.find(c, "a number, a string or a boolean")?;
            if !(is_numeric(field.data_type()) || is_textual(field.data_type())) {
                return Err(Error::Column {
                    path: self.name.clone(),
                    column: (*c).to_owned(),
                    problem: format!(
                        "has type {}, expected a number, a string or a boolean",
                        field.data_type()
                    ),
                });
            }
        }
        let name = self.name.clone();
        let metadata = self.metadata.clone();
        let mut columns: BTreeMap<String, Values> = BTreeMap::new();
        let mut rows = 0usize;
        for batch in self.batches(&wanted, 1 << 16)? {
            let batch = batch?;
            let first_row = rows as u64;
            rows += batch.num_rows();
            for c in &wanted {
                let col = batch.column_by_name(c).ok_or_else(|| Error::Column {
                    path: name.clone(),
                    column: (*c).to_owned(),
                    problem: "missing from a record batch".into(),
                })?;
                let values = column_values(col.as_ref()).ok_or_else(|| Error::Column {
                    path: name.clone(),
                    column: (*c).to_owned(),
                    problem: format!(
                        "has type {}, expected a number, a string or a boolean",
                        col.data_type()
                    ),
                })?;
                if let Values::Num(v) = &values {
                    finite(v, &name, c, first_row)?;
                }
                match (columns.get_mut(*c), values) {
                    (None, v) => {
                        columns.insert((*c).to_owned(), v);
                    }
                    (Some(Values::Num(all)), Values::Num(v)) => all.extend(v),
                    (Some(Values::Text(all)), Values::Text(v)) => all.extend(v),
                    _ => {
                        return Err(Error::Column {
                            path: name.clone(),
                            column: (*c).to_owned(),
                            problem: "changes type between record batches".into(),
                        });
                    }
                }
            }
        }
        for c in &wanted {
            columns
                .entry((*c).to_owned())
                .or_insert_with(|| Values::Num(Vec::new()));
        }
        Ok(Loaded {
            name,
            metadata,
            rows,
            columns,
        })
    }
}

/// The columns of one table, read whole ([`TableReader::load`]).
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The input's name for messages.
    pub name: PathBuf,
    pub metadata: BTreeMap<String, String>,
    pub rows: usize,
    pub columns: BTreeMap<String, Values>,
}

impl Loaded {
    /// A column read by [`TableReader::load`].
    pub fn column(&self, name: &str) -> Option<&Values> {
        self.columns.get(name)
    }

    /// The first non-null number of a column, if it was read.
    pub fn first_number(&self, column: &str) -> Option<f64> {
        match self.columns.get(column)? {
            Values::Num(v) => v.iter().flatten().next().copied(),
            Values::Text(_) => None,
        }
    }
}

/// `metadata` as a derived file carries it: every key but the stages and the
/// embedded Arrow schema, then `stages` with `stage` appended.
pub fn carry_metadata(
    metadata: &BTreeMap<String, String>,
    mut stages: Vec<StageRecord>,
    stage: StageRecord,
) -> Result<Vec<(String, String)>> {
    stages.push(stage);
    let mut out: Vec<(String, String)> = metadata
        .iter()
        .filter(|(k, _)| k.as_str() != STAGES_KEY && k.as_str() != ARROW_SCHEMA_KEY)
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    out.push((
        STAGES_KEY.into(),
        serde_json::to_string(&stages).expect("stage records serialise"),
    ));
    Ok(out)
}

/// Record batches of a [`TableReader`], errors naming the file. When the
/// file has a checksum, the last batch is followed by an error if what was
/// read does not match it.
pub struct Batches {
    /// `None` once the decoder failed.
    reader: Option<ParquetRecordBatchReader>,
    name: PathBuf,
    verifier: Option<Verifier>,
}

impl Iterator for Batches {
    type Item = Result<RecordBatch>;
    fn next(&mut self) -> Option<Self::Item> {
        let reader = self.reader.as_mut()?;
        let next = match contained(&self.name, || reader.next()) {
            Ok(next) => next,
            Err(e) => {
                // The decoder's state is unknown after a panic: stop here.
                self.reader = None;
                self.verifier = None;
                return Some(Err(e));
            }
        };
        match next {
            Some(Ok(batch)) => {
                if let Some(v) = &mut self.verifier {
                    v.sums.update(&batch);
                }
                Some(Ok(batch))
            }
            Some(Err(e)) => {
                self.verifier = None;
                self.reader = None;
                Some(Err(Error::Invalid {
                    path: self.name.clone(),
                    problem: format!(
                        "cannot decode Parquet data ({}); is the file truncated or damaged?",
                        clip(&e.to_string())
                    ),
                }))
            }
            None => {
                let v = self.verifier.take()?;
                let damaged = |what: String| Error::Invalid {
                    path: self.name.clone(),
                    problem: format!(
                        "{what} does not match the file's checksum (chain.checksum): the file changed after it was written"
                    ),
                };
                if v.sums.rows() != v.rows {
                    return Some(Err(damaged(format!(
                        "the number of rows read ({})",
                        v.sums.rows()
                    ))));
                }
                v.sums
                    .mismatch(&v.expected)
                    .map(|c| Err(damaged(format!("column `{}`", clip(&c)))))
            }
        }
    }
}

thread_local! {
    /// Whether this thread runs the Parquet decoder under [`contained`].
    static CONTAINED: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Runs `f` (the parquet crate's footer parser or decoder) so that a panic
/// in it, which damaged input can trigger (a missing dictionary, an
/// impossible length), becomes an error naming the file instead of ending
/// the process; its message is kept off stderr.
fn contained<T>(name: &std::path::Path, f: impl FnOnce() -> T) -> Result<T> {
    static HOOK: std::sync::Once = std::sync::Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !CONTAINED.with(|c| c.get()) {
                previous(info);
            }
        }));
    });
    let was = CONTAINED.with(|c| c.replace(true));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    CONTAINED.with(|c| c.set(was));
    result.map_err(|panic| {
        let msg = panic
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| panic.downcast_ref::<&str>().map(|s| (*s).to_owned()))
            .unwrap_or_default();
        Error::Invalid {
            path: name.to_path_buf(),
            problem: format!(
                "cannot decode Parquet data ({}); the file is damaged",
                clip(&msg)
            ),
        }
    })
}

/// Checks the footer's layout before anything is decoded: every column
/// chunk inside the file and every count non-negative (the parquet crate
/// panics on a negative offset or size instead of failing).
fn check_layout(
    name: &std::path::Path,
    meta: &parquet::file::metadata::ParquetMetaData,
    file_len: u64,
) -> Result<()> {
    let damaged = |what: String| Error::Invalid {
        path: name.to_path_buf(),
        problem: format!("{what}; the file is damaged"),
    };
    for (g, group) in meta.row_groups().iter().enumerate() {
        if group.num_rows() < 0 {
            return Err(damaged(format!(
                "row group {g} counts {} rows",
                group.num_rows()
            )));
        }
        for (c, col) in group.columns().iter().enumerate() {
            let start = col
                .dictionary_page_offset()
                .unwrap_or(col.data_page_offset());
            let inside = start >= 4
                && col.data_page_offset() >= start
                && col.compressed_size() >= 0
                && col.num_values() >= 0
                && (start as u64)
                    .checked_add(col.compressed_size() as u64)
                    .is_some_and(|end| end <= file_len);
            if !inside {
                return Err(damaged(format!(
                    "column chunk {c} of row group {g} lies outside the file"
                )));
            }
        }
    }
    Ok(())
}

/// The checksum record of a file, checked against its metadata and row
/// count ([`Record::checked`]).
fn checked_record(
    name: &std::path::Path,
    raw: &str,
    created_by: &str,
    rows: u64,
    metadata: &BTreeMap<String, String>,
) -> Result<Option<Record>> {
    Record::checked(raw, created_by, rows, metadata)
        .map(Some)
        .map_err(|problem| Error::Metadata {
            path: name.to_path_buf(),
            key: CHECKSUM_KEY.into(),
            problem,
        })
}

/// Shorthand for a shared schema.
pub fn schema_ref(schema: arrow_schema::Schema) -> SchemaRef {
    Arc::new(schema)
}

#[cfg(test)]
mod tests {
    use super::*;
    use arrow_array::Float64Array;
    use arrow_schema::{Field, Schema};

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

    /// The key-value metadata is in the footer and in the embedded Arrow
    /// schema, the one pyarrow reads.
    #[test]
    fn metadata_reaches_the_arrow_schema() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.parquet");
        one_column_table(&path);
        let r = TableReader::open(path.to_str().unwrap()).unwrap();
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
        let meta = parquet::file::reader::SerializedFileReader::new(File::open(&written).unwrap())
            .unwrap();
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
        let path = dir.path().join("t.parquet");
        one_column_table(&path);
        let r = TableReader::open(path.to_str().unwrap()).unwrap();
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
}
