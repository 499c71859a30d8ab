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
//! * **Reading numbers.** [`TableReader::read_f64`] and
//!   [`TableReader::load`] read numeric (and text) columns with a stated
//!   null policy ([`NullPolicy`]); [`TableReader::carried_metadata`] carries
//!   the provenance forward.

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

use crate::error::{Error, Result};
use crate::provenance::{RUN_KEY, RunRecord, STAGES_KEY, StageRecord};
use crate::sink::{Output, OutputTarget};
use crate::source::{Input, open_input};

/// The key under which Parquet files keep their Arrow schema.
pub const ARROW_SCHEMA_KEY: &str = "ARROW:schema";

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

/// A Parquet table being written to a file (atomically) or stdout (spooled).
pub struct TableWriter {
    writer: ArrowWriter<Sink>,
    schema: SchemaRef,
    name: PathBuf,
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
            writer,
            schema,
            name,
        })
    }

    pub fn write(&mut self, batch: &RecordBatch) -> Result<()> {
        self.writer
            .write(batch)
            .map_err(|e| Error::parquet(&self.name, e))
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

    /// Adds the key-value metadata (to the footer and to the embedded Arrow
    /// schema), writes the footer, and commits: renames the file into place,
    /// or copies the spool to stdout.
    pub fn finish(mut self, metadata: Vec<(String, String)>) -> Result<()> {
        let metadata: Vec<(String, String)> = metadata
            .into_iter()
            .filter(|(k, _)| k != ARROW_SCHEMA_KEY)
            .collect();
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

/// A numeric column as f64 values, nulls handled by `policy`.
pub fn column_f64(
    arr: &ArrayRef,
    path: &std::path::Path,
    column: &str,
    policy: NullPolicy,
) -> Result<Vec<f64>> {
    if arr.null_count() > 0 && policy == NullPolicy::Refuse {
        return Err(Error::Column {
            path: path.into(),
            column: column.into(),
            problem: "has null values".into(),
        });
    }
    if let DataType::Float64 = arr.data_type()
        && arr.null_count() == 0
    {
        return Ok(arr.as_primitive::<types::Float64Type>().values().to_vec());
    }
    match column_values(arr.as_ref()) {
        Some(Values::Num(v)) => Ok(v.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect()),
        _ => Err(Error::Column {
            path: path.into(),
            column: column.into(),
            problem: format!("has type {}, expected a number", arr.data_type()),
        }),
    }
}

thread_local! {
    /// How deep this thread is in [`guarded`] calls (their panics print nothing).
    static GUARDED: std::cell::Cell<u32> = const { std::cell::Cell::new(0) };
}

/// Runs a call into the parquet crate, which asserts (panics) on some
/// corrupt files ("Decoder for dict should have been set", a column chunk
/// outside the file): a panic becomes an error naming the file, and prints
/// nothing (a panic hook, installed once, stays silent inside `guarded` and
/// hands every other panic to the hook before it).
fn guarded<T>(name: &std::path::Path, f: impl FnOnce() -> Result<T>) -> Result<T> {
    static QUIET_HOOK: std::sync::Once = std::sync::Once::new();
    QUIET_HOOK.call_once(|| {
        let before = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if GUARDED.with(|g| g.get()) == 0 {
                before(info);
            }
        }));
    });
    GUARDED.with(|g| g.set(g.get() + 1));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    GUARDED.with(|g| g.set(g.get() - 1));
    result.unwrap_or_else(|panic| {
        let why = panic
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| panic.downcast_ref::<&str>().copied())
            .unwrap_or("a corrupt file");
        Err(Error::Invalid {
            path: name.to_path_buf(),
            problem: format!(
                "not a readable Parquet file (the Parquet reader gave up: {})",
                crate::error::clip(why)
            ),
        })
    })
}

/// Every column chunk the footer describes lies inside the file: the
/// parquet crate asserts it (and panics) when it reads the chunk, so a
/// corrupt footer is refused here, as an error naming the file.
fn check_chunks(
    meta: &parquet::file::metadata::ParquetMetaData,
    file_len: u64,
    name: &std::path::Path,
) -> Result<()> {
    for (g, group) in meta.row_groups().iter().enumerate() {
        for (c, col) in group.columns().iter().enumerate() {
            let start = col
                .dictionary_page_offset()
                .unwrap_or_else(|| col.data_page_offset());
            let len = col.compressed_size();
            let inside = start >= 0
                && len >= 0
                && (start as u64)
                    .checked_add(len as u64)
                    .is_some_and(|end| end <= file_len);
            if !inside {
                return Err(Error::Invalid {
                    path: name.to_path_buf(),
                    problem: format!(
                        "not a readable Parquet file (row group {g}, column {c}: its data at \
                         bytes {start}+{len} lies outside the file's {file_len} bytes)"
                    ),
                });
            }
        }
    }
    Ok(())
}

/// A Parquet table opened for reading, its key-value metadata at hand.
pub struct TableReader {
    builder: ParquetRecordBatchReaderBuilder<std::fs::File>,
    name: PathBuf,
    metadata: BTreeMap<String, String>,
}

impl TableReader {
    /// Opens a file, or `-` for standard input, and reads its footer.
    pub fn open(arg: &str) -> Result<Self> {
        let Input { file, name } = open_input(arg)?;
        let file_len = file.metadata().map(|m| m.len()).unwrap_or(u64::MAX);
        let builder = guarded(&name, || {
            ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| Error::parquet(&name, e))
        })?;
        check_chunks(builder.metadata(), file_len, &name)?;
        let metadata = builder
            .metadata()
            .file_metadata()
            .key_value_metadata()
            .map(|kvs| {
                kvs.iter()
                    .filter_map(|kv| kv.value.as_ref().map(|v| (kv.key.clone(), v.clone())))
                    .collect()
            })
            .unwrap_or_default();
        Ok(TableReader {
            builder,
            name,
            metadata,
        })
    }

    /// The name used in messages (`-` for standard input).
    pub fn name(&self) -> &PathBuf {
        &self.name
    }

    /// The footer's key-value metadata (including `ARROW:schema`).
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
            // serde quotes the value it refused, however long.
            problem: if problem.chars().count() > 200 {
                crate::error::clip(&problem)
            } else {
                problem
            },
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
                    crate::error::clip(&e.to_string())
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
                    problem: format!("not valid JSON ({})", crate::error::clip(&e.to_string())),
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
                problem: format!(
                    "missing (expected {expected}); the file has: {}",
                    self.schema()
                        .fields()
                        .iter()
                        .map(|f| f.name().as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            })
    }

    /// Reads only `columns`, in batches of about `batch_rows` rows. The
    /// batches hold the columns in the file's order. A file that makes the
    /// parquet crate panic reads as an error ([`guarded`]).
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
        let (builder, name) = (self.builder, &self.name);
        let reader = guarded(name, || {
            builder
                .with_projection(mask)
                .with_batch_size(batch_rows.max(1))
                .build()
                .map_err(|e| Error::parquet(name, e))
        })?;
        Ok(Batches {
            reader,
            name: self.name,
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
        for batch in self.batches(columns, 1 << 16)? {
            let batch = batch?;
            let mut cols = Vec::with_capacity(columns.len());
            for c in columns {
                let arr = batch.column_by_name(c).ok_or_else(|| Error::Column {
                    path: path.clone(),
                    column: (*c).into(),
                    problem: "missing from a record batch".into(),
                })?;
                cols.push(column_f64(arr, &path, c, policy)?);
            }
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
            rows += batch.num_rows();
            for c in &wanted {
                let col = batch.column_by_name(c).ok_or_else(|| Error::Column {
                    path: name.clone(),
                    column: (*c).to_owned(),
                    problem: "missing from a record batch".into(),
                })?;
                let values = column_values(col.as_ref()).expect("types checked above");
                match (columns.get_mut(*c), values) {
                    (None, v) => {
                        columns.insert((*c).to_owned(), v);
                    }
                    (Some(Values::Num(all)), Values::Num(v)) => all.extend(v),
                    (Some(Values::Text(all)), Values::Text(v)) => all.extend(v),
                    _ => unreachable!("a column keeps its type across batches"),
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

/// Record batches of a [`TableReader`], errors naming the file.
pub struct Batches {
    reader: ParquetRecordBatchReader,
    name: PathBuf,
}

impl Iterator for Batches {
    type Item = Result<RecordBatch>;
    fn next(&mut self) -> Option<Self::Item> {
        let (reader, name) = (&mut self.reader, &self.name);
        let next = guarded(name, || Ok(reader.next()));
        match next {
            Err(e) => Some(Err(e)),
            Ok(next) => next.map(|r| {
                r.map_err(|e| Error::Invalid {
                    path: name.clone(),
                    problem: format!(
                        "cannot decode Parquet data ({}); is the file truncated?",
                        crate::error::reason(&e)
                    ),
                })
            }),
        }
    }
}

/// Shorthand for a shared schema.
pub fn schema_ref(schema: arrow_schema::Schema) -> SchemaRef {
    Arc::new(schema)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_of_the_parquet_reader_is_an_error() {
        let p = std::path::Path::new("t.parquet");
        let e = guarded(p, || -> Result<()> {
            panic!("Decoder for dict should have been set")
        })
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("t.parquet: not a readable Parquet file"),
            "{e}"
        );
        assert!(e.contains("Decoder for dict"), "{e}");
        assert_eq!(guarded(p, || Ok(3)).unwrap(), 3);
        assert!(GUARDED.with(|g| g.get()) == 0);
    }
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
            err.to_string().contains("column `y`: has null values"),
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
}
