//! Reading a table: [`TableReader`] opens a file or stdin, checks its
//! footer and its checksum record, and reads columns whole, in batches or
//! as f64 vectors; the checksum of the columns read is verified at the end
//! of the read ([`Batches`]).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use arrow_array::RecordBatch;
use arrow_schema::{DataType, SchemaRef};
use parquet::arrow::ProjectionMask;
use parquet::arrow::arrow_reader::{ParquetRecordBatchReader, ParquetRecordBatchReaderBuilder};

use super::damage::{check_layout, contained};
use super::values::{
    NullPolicy, Values, column_f64, column_values, finite, is_numeric, is_textual,
};
use super::writer::carry_metadata;
use crate::checksum::{self, Record, Verifier};
use crate::error::{Error, Result, clip};
use crate::provenance::{RUN_KEY, RunRecord, STAGES_KEY, StageRecord};
use crate::source::{Input, open_input};

/// A Parquet table opened for reading, its key-value metadata at hand.
///
/// Numeric (and text) columns are read with a stated [`NullPolicy`]: a NaN
/// or an infinity in a column read as numbers is an error naming the file,
/// the column and the row (a missing value is a null, never a NaN; only
/// [`NullPolicy::AsNan`] turns nulls into NaN for the caller). The
/// checksum record (`chain.checksum`) is checked against the metadata and
/// the footer's row count when the file opens, and against the columns
/// read once they are all read, so a damaged file is an error.
///
/// [`NullPolicy`]: crate::NullPolicy
/// [`NullPolicy::AsNan`]: crate::NullPolicy::AsNan
pub struct TableReader {
    builder: ParquetRecordBatchReaderBuilder<std::fs::File>,
    name: PathBuf,
    metadata: BTreeMap<String, String>,
    /// The checksum record, when the file has one that applies.
    checksum: Option<Record>,
}

impl TableReader {
    /// Opens a file, or `-` for standard input, and reads its footer:
    /// its layout and its checksum record are checked here, before any
    /// work.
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
        let created_by = file.created_by().unwrap_or_default().to_owned();
        let rows = file.num_rows() as u64;
        let checksum = checksum::take_checked(&name, &mut metadata, &created_by, rows)?;
        Ok(TableReader {
            builder,
            name,
            metadata,
            checksum,
        })
    }

    /// Whether the file carries a checksum that its reads are verified
    /// against (the `chain.checksum` record, docs/data-contract.md).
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

    /// The Arrow schema of the file.
    pub fn schema(&self) -> &SchemaRef {
        self.builder.schema()
    }

    /// The footer's row count.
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
        let wanted = self.loadable(required, optional)?;
        let name = self.name.clone();
        let metadata = self.metadata.clone();
        let mut columns: BTreeMap<String, Values> = BTreeMap::new();
        let mut rows = 0usize;
        for batch in self.batches(&wanted, 1 << 16)? {
            let batch = batch?;
            let first_row = rows as u64;
            rows += batch.num_rows();
            for c in &wanted {
                let values = loaded_values(&batch, &name, c)?;
                if let Values::Num(v) = &values {
                    finite(v, &name, c, first_row)?;
                }
                append(&mut columns, &name, c, values)?;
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

    /// The columns [`TableReader::load`] reads: `required` and those of
    /// `optional` that exist, each once, each of a type it reads.
    fn loadable<'a>(&self, required: &[&'a str], optional: &[&'a str]) -> Result<Vec<&'a str>> {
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
                return Err(unloadable(&self.name, c, field.data_type()));
            }
        }
        Ok(wanted)
    }
}

/// Column `c` of a batch that [`TableReader::load`] reads, as values.
fn loaded_values(batch: &RecordBatch, name: &Path, c: &str) -> Result<Values> {
    let col = batch.column_by_name(c).ok_or_else(|| Error::Column {
        path: name.to_path_buf(),
        column: c.to_owned(),
        problem: "missing from a record batch".into(),
    })?;
    column_values(col.as_ref()).ok_or_else(|| unloadable(name, c, col.data_type()))
}

fn unloadable(name: &Path, c: &str, data_type: &DataType) -> Error {
    Error::Column {
        path: name.to_path_buf(),
        column: c.to_owned(),
        problem: format!("has type {data_type}, expected a number, a string or a boolean"),
    }
}

/// Appends one batch's `values` of column `c` to what was read before.
fn append(
    columns: &mut BTreeMap<String, Values>,
    name: &Path,
    c: &str,
    values: Values,
) -> Result<()> {
    match (columns.get_mut(c), values) {
        (None, v) => {
            columns.insert(c.to_owned(), v);
        }
        (Some(Values::Num(all)), Values::Num(v)) => all.extend(v),
        (Some(Values::Text(all)), Values::Text(v)) => all.extend(v),
        _ => {
            return Err(Error::Column {
                path: name.to_path_buf(),
                column: c.to_owned(),
                problem: "changes type between record batches".into(),
            });
        }
    }
    Ok(())
}

/// The columns of one table, read whole ([`TableReader::load`]).
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The input's name for messages.
    pub name: PathBuf,
    /// The footer's key-value metadata, as [`TableReader::metadata`].
    pub metadata: BTreeMap<String, String>,
    /// The number of rows read.
    pub rows: usize,
    /// The columns read, by name.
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
            None => self.verifier.take()?.mismatch(&self.name).map(Err),
        }
    }
}
