//! Writing a table: the writer settings, the metadata every reader sees
//! (footer and embedded Arrow schema), atomic files, stdout spooled whole
//! (or, when it is an empty regular file, written in place and emptied
//! again unless the table completes), and the metadata a derived table
//! carries.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{self, Seek, Write};
use std::path::PathBuf;

use arrow_array::RecordBatch;
use arrow_schema::SchemaRef;
use parquet::arrow::arrow_writer::ArrowWriterOptions;
use parquet::arrow::{ArrowWriter, encode_arrow_schema};
use parquet::basic::Compression;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;

use super::PANDAS_ATTRS_KEY;
use crate::checksum::{ARROW_SCHEMA_KEY, CHECKSUM_KEY, Sums};
use crate::error::{Error, Result};
use crate::provenance::{STAGES_KEY, StageRecord};
use crate::sink::{Output, OutputTarget};
use crate::source::regular_file_at_start;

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

/// Where the Parquet bytes go: the target itself, a spool for stdout, or
/// stdout itself when it is an empty regular file.
enum Sink {
    Output(Output),
    Spool(File),
    InPlace(InPlace),
}

/// Standard output redirected to an empty regular file (`-o - > FILE`, or
/// an unlinked temporary a script hands over as a descriptor), written
/// directly: there is no pipe to leave half a table in, and a spool would
/// only copy the bytes once more. Unless [`TableWriter::finish`] completes
/// the table, the file is emptied again when the writer is dropped, so a
/// failing stage leaves nothing that reads as a table (a killed one leaves
/// bytes without the footer, which every reader refuses).
struct InPlace {
    file: File,
    complete: bool,
}

impl InPlace {
    /// Standard output as a file, when it is a regular file that is empty
    /// and at its start (so the table is the whole file); `None` for a
    /// pipe, a terminal, or a file that holds something already.
    fn stdout() -> Option<InPlace> {
        use std::os::fd::AsFd;
        let file = regular_file_at_start(io::stdout().as_fd())?;
        // Built only when it is to be used: dropped, it empties the file.
        if file.metadata().ok()?.len() == 0 {
            Some(InPlace {
                file,
                complete: false,
            })
        } else {
            None
        }
    }
}

impl Drop for InPlace {
    fn drop(&mut self) {
        if !self.complete {
            // Best effort: a table that failed leaves an empty file.
            let _ = self.file.set_len(0);
        }
    }
}

impl Write for Sink {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self {
            Sink::Output(o) => o.write(buf),
            Sink::Spool(f) => f.write(buf),
            Sink::InPlace(p) => p.file.write(buf),
        }
    }
    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        match self {
            Sink::Output(o) => o.write_all(buf),
            Sink::Spool(f) => f.write_all(buf),
            Sink::InPlace(p) => p.file.write_all(buf),
        }
    }
    fn flush(&mut self) -> io::Result<()> {
        match self {
            Sink::Output(o) => o.flush(),
            Sink::Spool(f) => f.flush(),
            Sink::InPlace(p) => p.file.flush(),
        }
    }
}

/// A Parquet table being written to a file (atomically) or stdout (spooled),
/// with the checksum of what it holds (`chain.checksum`).
///
/// The key-value metadata goes into the Parquet footer *and* into the
/// Arrow schema embedded in it (`ARROW:schema`): polars and DuckDB read the
/// former, pyarrow the latter, and pandas finds it in `df.attrs`. A table
/// written to `-` is spooled to an anonymous temporary file and copied to
/// stdout only once it is complete, so a failing stage never leaves half a
/// table in a pipe; where stdout is an empty regular file instead, the
/// table is written into it directly and emptied again unless it completes.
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
            OutputTarget::Stdout => match InPlace::stdout() {
                Some(in_place) => Sink::InPlace(in_place),
                None => Sink::Spool(tempfile::tempfile().map_err(|e| Error::io("-", e))?),
            },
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

    /// Writes a batch of rows (buffered; flushed a row group at a time).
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
    /// renames the file into place, copies the spool to stdout, or keeps
    /// what stdout's file holds.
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
            Sink::InPlace(mut in_place) => {
                in_place.file.flush().map_err(|e| Error::io("-", e))?;
                in_place.complete = true;
                Ok(())
            }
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
