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
//!   Where stdout is an empty regular file instead, the table is written
//!   into it directly and the file emptied again unless the table completes
//!   (a killed process leaves it without the footer, which every reader
//!   refuses); a regular file on stdin is read in place ([`open_input`]).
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
//!
//! The writer is in `writer.rs`, the reader in `reader.rs`, a column's
//! values and their policies in `values.rs`, and what damaged input must
//! not do to the reader in `damage.rs`; what consumers use is re-exported
//! at the crate's root (`chain_io::TableReader`, …).

mod damage;
mod reader;
mod values;
mod writer;

pub use crate::checksum::ARROW_SCHEMA_KEY;
pub use reader::{Batches, Loaded, TableReader};
pub use values::{NullPolicy, Values};
pub use writer::{TableWriter, carry_metadata, derived_properties, writer_properties};

/// The Arrow-schema key pandas (≥ 2.1) reads into `DataFrame.attrs`.
pub const PANDAS_ATTRS_KEY: &str = "PANDAS_ATTRS";

#[cfg(test)]
mod tests;
