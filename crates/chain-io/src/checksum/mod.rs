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
//! The module is split by job: `record` is the record itself, its own
//! checksum and its checks against the footer and the metadata; `sums`
//! the running CRC-32 of each column's decoded values, which a writer
//! turns into a record and a reader compares with one; `verify` the
//! reader's side, taking the record out of a file's metadata and checking
//! the columns read against it.
//!
//! [`TableWriter`]: crate::TableWriter
//! [`TableReader`]: crate::TableReader
//! [`TableReader::batches`]: crate::TableReader::batches

mod record;
mod sums;
mod verify;

pub use record::Record;
pub use sums::Sums;
pub(crate) use verify::{Verifier, take_checked};

/// The key-value metadata key of the record.
pub const CHECKSUM_KEY: &str = "chain.checksum";

/// The key under which Parquet files keep their Arrow schema (which
/// repeats every other entry, so the metadata's checksum leaves it out).
pub const ARROW_SCHEMA_KEY: &str = "ARROW:schema";

/// The scheme this version writes and checks.
pub const SCHEME: &str = "crc32/2";

/// How every record's JSON starts (`scheme` is its first field), so that a
/// record is recognised under a damaged key.
pub const RECORD_START: &str = "{\"scheme\":\"crc";

#[cfg(test)]
mod tests;
