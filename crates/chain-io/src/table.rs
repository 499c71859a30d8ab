//! Generic Parquet tables with provenance: the writer every stage uses, and
//! the reader that checks columns and metadata before any work starts.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;

use arrow_array::RecordBatch;
use arrow_schema::{DataType, SchemaRef};
use parquet::arrow::ArrowWriter;
use parquet::arrow::ProjectionMask;
use parquet::arrow::arrow_reader::{ParquetRecordBatchReader, ParquetRecordBatchReaderBuilder};
use parquet::basic::Compression;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;

use crate::error::{Error, Result};
use crate::provenance::{RUN_KEY, RunRecord, STAGES_KEY, StageRecord};
use crate::sink::{Output, OutputTarget};
use crate::source::{Input, open_input};

/// Writer properties the toolkit uses unless a stage needs others:
/// snappy (fast, and what every Parquet reader has), and a row-group size
/// the caller picks so groups can hold whole sample times.
pub fn writer_properties(max_row_group_rows: usize) -> WriterProperties {
    WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_max_row_group_row_count(Some(max_row_group_rows.max(1)))
        .build()
}

/// A Parquet table being written to a file (atomically) or stdout.
pub struct TableWriter {
    writer: ArrowWriter<Output>,
    name: PathBuf,
}

impl TableWriter {
    pub fn create(
        target: &OutputTarget,
        schema: SchemaRef,
        props: WriterProperties,
    ) -> Result<Self> {
        let name = target.display_name();
        let out = target.open()?;
        let writer =
            ArrowWriter::try_new(out, schema, Some(props)).map_err(|e| Error::parquet(&name, e))?;
        Ok(TableWriter { writer, name })
    }

    pub fn write(&mut self, batch: &RecordBatch) -> Result<()> {
        self.writer
            .write(batch)
            .map_err(|e| Error::parquet(&self.name, e))
    }

    /// Adds the key-value metadata, writes the footer, and commits the file.
    pub fn finish(mut self, metadata: Vec<(String, String)>) -> Result<()> {
        for (key, value) in metadata {
            self.writer
                .append_key_value_metadata(KeyValue::new(key, value));
        }
        let out = self
            .writer
            .into_inner()
            .map_err(|e| Error::parquet(&self.name, e))?;
        out.commit()
    }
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
        let builder =
            ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| Error::parquet(&name, e))?;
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
        serde_json::from_str(raw).map_err(|e| Error::Metadata {
            path: self.name.clone(),
            key: RUN_KEY.into(),
            problem: format!("not a valid run record ({e})"),
        })
    }

    /// The stages recorded after the simulator (empty for a trajectory).
    pub fn stages(&self) -> Result<Vec<StageRecord>> {
        match self.metadata.get(STAGES_KEY) {
            None => Ok(Vec::new()),
            Some(raw) => serde_json::from_str(raw).map_err(|e| Error::Metadata {
                path: self.name.clone(),
                key: STAGES_KEY.into(),
                problem: format!("not a JSON array of stage records ({e})"),
            }),
        }
    }

    /// The metadata a derived file carries: everything read, with `stage`
    /// appended to `chain.stages`.
    pub fn carried_metadata(&self, stage: StageRecord) -> Result<Vec<(String, String)>> {
        let mut stages = self.stages()?;
        stages.push(stage);
        let mut out: Vec<(String, String)> = self
            .metadata
            .iter()
            .filter(|(k, _)| k.as_str() != STAGES_KEY && k.as_str() != "ARROW:schema")
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        out.push((
            STAGES_KEY.into(),
            serde_json::to_string(&stages).expect("stage records serialise"),
        ));
        Ok(out)
    }

    /// Checks that `column` exists with type `expected`.
    pub fn require_column(&self, column: &str, expected: &DataType) -> Result<()> {
        let field = self
            .schema()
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
            })?;
        if field.data_type() != expected {
            return Err(Error::Column {
                path: self.name.clone(),
                column: column.into(),
                problem: format!("has type {}, expected {expected}", field.data_type()),
            });
        }
        Ok(())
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
        let reader = self
            .builder
            .with_projection(mask)
            .with_batch_size(batch_rows.max(1))
            .build()
            .map_err(|e| Error::parquet(&self.name, e))?;
        Ok(Batches {
            reader,
            name: self.name,
        })
    }
}

/// Record batches of a [`TableReader`], errors naming the file.
pub struct Batches {
    reader: ParquetRecordBatchReader,
    name: PathBuf,
}

impl Iterator for Batches {
    type Item = Result<RecordBatch>;
    fn next(&mut self) -> Option<Self::Item> {
        self.reader.next().map(|r| {
            r.map_err(|e| Error::Invalid {
                path: self.name.clone(),
                problem: format!("cannot decode Parquet data ({e}); is the file truncated?"),
            })
        })
    }
}

/// Shorthand for a shared schema.
pub fn schema_ref(schema: arrow_schema::Schema) -> SchemaRef {
    Arc::new(schema)
}
