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
//! * [`table`]: generic Parquet tables with that metadata, for derived data:
//!   writer settings, stdout spooling, numeric columns with a null policy.
//! * [`spec`] and [`tables`]: typed table contracts, one declaration per
//!   table that its producer writes and its consumers read.
//! * [`sink`] and [`source`]: `-` for stdout/stdin, and outputs that appear
//!   only when complete (temporary name, then rename); [`cleanup`]: no
//!   temporary survives an error, a signal or (at the next run) a kill -9.
//! * [`guard`]: no output may be an input; every tool checks before work.
//! * [`numfmt`]: every number a tool prints or a figure shows.
//! * [`checksum`]: every table records a checksum of its decoded columns
//!   and metadata; every reader verifies it, so a damaged file is an error.
//!
//! `docs/data-contract.md` in the repository is the prose version.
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

mod checksum;
mod cleanup;
pub mod cli;
pub mod drives;
mod error;
pub mod guard;
pub mod numfmt;
pub mod pick;
pub mod provenance;
pub mod runs;
mod sink;
mod source;
mod spec;
pub mod table;
pub mod tables;
pub mod trajectory;

// The table contracts' generated code names these.
#[doc(hidden)]
pub use arrow_array;

pub use drives::DriveRecord;
pub use error::{Error, Result, clip};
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
    Loaded, NullPolicy, TableReader, TableWriter, Values, carry_metadata, derived_properties,
    writer_properties,
};
pub use trajectory::{
    Frame, FrameColumns, FrameScalars, TrajectoryReader, TrajectoryWriter, trajectory_schema,
};
