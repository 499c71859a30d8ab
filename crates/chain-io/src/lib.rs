//! The data contract of the chain toolkit.
//!
//! Every stage (`chain-sim`, `chain-analyze`, `chain-fit`, `chain-report`)
//! talks to the next through files defined here:
//!
//! * [`trajectory`]: the simulator's tidy table, one row per sample and
//!   grain (`t_us`, `grain`, `x_mm`, `v_mm_per_us`), written with
//!   [`TrajectoryWriter`] and read sample by sample with
//!   [`TrajectoryReader`].
//! * [`provenance`]: the JSON carried in Parquet key-value metadata, the
//!   simulator's [`RunRecord`] under `chain.run` and the later stages under
//!   `chain.stages`, so that any file explains itself.
//! * [`TableWriter`] and [`TableReader`]: generic Parquet tables with that
//!   metadata, for derived data: writer settings ([`writer_properties`]),
//!   stdout spooling, numeric columns with a null policy ([`NullPolicy`]).
//! * [`table_contract!`] and [`tables`]: typed table contracts
//!   ([`TableSpec`]), one declaration per table that its producer writes
//!   and its consumers read.
//! * [`OutputTarget`] and [`open_input`]: `-` for stdout/stdin, and outputs
//!   that appear only when complete (temporary name, then rename); no
//!   temporary survives an error, a signal or (at the next run) a kill -9.
//! * [`guard`]: no output may be an input; every tool checks before work.
//! * [`numfmt`]: every number a tool prints or a figure shows.
//! * [`cli`]: how the four binaries run and end: one form for mistakes,
//!   one for errors, stdout that may be a closed pipe.
//! * [`allocator`]: freed memory kept for the next batch rather than
//!   handed back to the system and faulted in again (`cli::main` sets it).
//! * [`pick`]: one number picked out of an input's provenance
//!   (`chain-fit collect`, `chain-report`'s points).
//! * [`drives`]: prescribed motions of walls and grains, as a config gives
//!   them and `chain.run` records them.
//! * `chain.checksum`: every table records a checksum of its decoded
//!   columns and metadata; every reader verifies it, so a damaged file is
//!   an error.
//!
//! The modules behind the items at the root (`table`, `spec`, `sink`,
//! `source`, `cleanup`, `checksum`, `runs`, `error`) are private, each
//! with a module doc of its own; the public modules are those whose names
//! read better as namespaces (each says why where it is declared). `docs/data-contract.md` in the repository is the prose
//! version.
//!
//! # Example
//!
//! Write a two-sample trajectory of a single grain and read it back:
//!
//! ```
//! use chain_io::{OutputTarget, RunRecord, TrajectoryReader, TrajectoryWriter};
//!
//! let dir = tempfile::tempdir()?;
//! let path = dir.path().join("one-grain.parquet");
//! // One grain of 10 mg between two walls with prefactor a = 2.
//! let mut run = RunRecord::synthetic(&[10.0], &[2.0, 2.0], 1.0);
//! // The reader checks the file against its record: two samples.
//! run.summary.samples = 2;
//!
//! let mut writer = TrajectoryWriter::create(&OutputTarget::File(path.clone()), 1)?;
//! writer.push(0.0, &[0.0], &[0.5])?;
//! writer.push(1.0, &[0.5], &[0.5])?;
//! writer.finish(vec![run.to_metadata()])?;
//!
//! let reader = TrajectoryReader::open(path.to_str().unwrap())?;
//! let chain = reader.run().chain();
//! let mut energies = Vec::new();
//! reader.for_each_frame(true, true, |frame| {
//!     energies.push(chain.energy(frame.x_mm, frame.v_mm_per_us));
//!     Ok(())
//! })?;
//! // K = 10·0.25/2; at x = 0.5 the right wall is compressed: V = 2·0.5^2.5.
//! assert_eq!(energies, vec![1.25, 1.25 + 2.0 * 0.5f64.powf(2.5)]);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

// pub: called as `allocator::keep_freed_memory` by every binary's start.
pub mod allocator;
mod checksum;
mod cleanup;
// pub: the ending every binary shares (`cli::main`, `cli::Failure`,
// `cli::line`, `cli::warn`): names that say what they do only beside `cli`.
pub mod cli;
// pub: the drives' records and their resolution (`drives::resolve`,
// `drives::MotionRecord`, `drives::MAX_POLY_TERMS`), read as the drives'
// (chain-sim's config links its field to this page); `DriveRecord`, which
// the run record holds, is also at the root.
pub mod drives;
mod error;
// pub: `guard::check(inputs, outputs)`, the one check every tool makes
// before work; `check` alone would not say what it checks.
pub mod guard;
// pub: every number a tool prints or a figure shows
// (`numfmt::short_number`, `numfmt::compact`, `numfmt::pow10`): generic
// names that read as formats only beside `numfmt`.
pub mod numfmt;
// pub: one value of a table's provenance, named on a command line
// (`pick::Source`, `pick::ValueSpec`); `Source` at the root would read as
// an input file, which `open_input` is.
pub mod pick;
// pub: its page is the reference for the key-value metadata (`chain.run`,
// `chain.stages`); every record is also at the root, and the compaction
// helpers (`provenance::compact_grains`, `compact_contacts`) and
// `provenance::MAX_KICK_MM_PER_US` read as the record's.
pub mod provenance;
mod runs;
mod sink;
mod source;
mod spec;
mod table;
// pub: one module per table contract (`tables::vmax::col::…`,
// `tables::vmax::Results`, `tables::ALL`), each checked against
// docs/analyses.md: the table's name is the namespace of its columns.
pub mod tables;
// pub: its page is the reference for the trajectory table (columns, order,
// what the reader checks), and its column names read as the trajectory's
// (`trajectory::X_MM`, `trajectory::FRAME_SCALARS`); the reader, the
// writer and the schema are also at the root.
pub mod trajectory;

// The table contracts' generated code names these.
#[doc(hidden)]
pub use arrow_array;

pub use drives::DriveRecord;
pub use error::{ECHO_LIMIT, Error, Result, clip};
pub use provenance::{
    ANALYSIS_RESULT_KEY, ClockRecord, ContactKind, ContactRecord, DampingRecord, EnergyRecord,
    EngineRecord, EnsembleRecord, GrainRecord, KickRecord, LaterKickRecord, MaterialRecord,
    MemberRecord, PrecompressionRecord, RUN_KEY, RunRecord, RunSummary, STAGES_KEY, StageRecord,
    TimeStepRecord, ToolInfo, WallRecord, WallsRecord,
};
pub use sink::{Output, OutputTarget};
pub use source::{Input, open_input};
pub use spec::{ColumnSpec, ColumnType, ColumnValue, RowBuffer, TableSpec};
pub use table::{
    ARROW_SCHEMA_KEY, Batches, Loaded, NullPolicy, TableReader, TableWriter, Values,
    carry_metadata, derived_properties, writer_properties,
};
pub use trajectory::{
    Energies, EnergySeriesWriter, Frame, FrameColumns, FrameScalars, TrajectoryReader,
    TrajectoryWriter, trajectory_schema,
};
