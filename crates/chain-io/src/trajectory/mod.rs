//! The trajectory table written by `chain-sim`: one row per sample time,
//! member and grain, sorted by time, then member, then grain, in row groups
//! of whole sample times.
//!
//! | column        | type | meaning                                                  |
//! |---------------|------|----------------------------------------------------------|
//! | `t_us`        | f64  | sample time, µs                                          |
//! | `member`      | u32  | ensemble member, 0-based (only in ensemble trajectories) |
//! | `grain`       | u32  | grain index, 1-based, left to right                      |
//! | `x_mm`        | f64  | displacement from the barely-touching rest, mm           |
//! | `v_mm_per_us` | f64  | velocity, mm/µs (+ is towards the right wall)            |
//! | `dissipated_mg_mm2_per_us2` | f64 | energy the damping took out since t = 0 (damped runs only) |
//! | `drive_work_mg_mm2_per_us2` | f64 | work the drives did on the chain since t = 0 (driven runs only) |
//! | `wall_left_x_mm` | f64 | the left wall's displacement (runs that drive it only) |
//! | `wall_right_x_mm` | f64 | the right wall's displacement (runs that drive it only) |
//!
//! The last four are per frame, the same on every grain row of a frame
//! ([`FrameScalars`]), and each is there exactly when the run record says
//! so ([`FrameColumns::of`]): `dissipated_mg_mm2_per_us2` when it damps
//! some contact (`chain.run.contacts[].damping`), the drive's work when
//! it has `drives`, a wall's position when a drive moves that wall. So
//! E(t) + W_dissipated(t) − W_drive(t) = E₀ can be checked sample by
//! sample.
//!
//! A file without the `member` column is one member, member 0: every file
//! written before ensembles existed stays valid. An ensemble file lists its
//! members in `chain.run.ensemble`; each sample time holds every listed
//! member in that order, each with grains 1..N.
//!
//! The reader checks the data against its `chain.run` record, whether or
//! not the file carries a checksum (a file rewritten by another program
//! has none), and refuses, naming the row or sample:
//!
//! * rows out of this order, a member missing from a sample, a frame or a
//!   sample cut short;
//! * a count of samples other than `chain.run.summary.samples`;
//! * a sample time off the record's grid: sample `i` is at
//!   `i × sample_every_us`, within rounding;
//! * a position or velocity that is not finite, in every row, whether the
//!   caller reads that column or not;
//! * in a record by chain-sim, a member whose first sample's K + V is not
//!   the initial energy the record states (when it states one, > 0).
//!
//! The record's own values are checked when it is parsed
//! ([`RunRecord::check`](crate::RunRecord::check)).
//!
//! Every column is decoded and checked even where the caller reads one
//! (a reader of `v` alone decodes `x` too), so that no file passes with a
//! bad value in a column nobody read. What that costs is measured by
//! `examples/read_throughput.rs`; the figures are in docs/benchmarks.md.
//!
//! A run may instead be written as an energy series, each member's K and
//! V at every sample and no grains (`series`, `chain-sim run
//! --energies-only`); the same reader reads it, its frames lending K and V.
//!
//! The module is split by job: `schema` names the columns and builds the
//! Arrow schemas, `writer` streams samples into a file, `reader` opens one
//! and checks it against its record, `frames` turns record batches into
//! frames, checking every row, `order` checks the sequence of frames
//! against the run record, and `series` writes and reads energy series.
//! Every public item is re-exported here.

mod frames;
mod order;
mod reader;
mod schema;
mod series;
mod writer;

pub use reader::{Frame, TrajectoryReader};
pub use schema::{
    COLUMNS, DISSIPATED, DRIVE_WORK, ENSEMBLE_COLUMNS, FRAME_SCALARS, FrameColumns, FrameScalars,
    GRAIN, MEMBER, T_US, V_MM_PER_US, WALL_LEFT_X_MM, WALL_RIGHT_X_MM, X_MM,
    ensemble_trajectory_schema, trajectory_schema,
};
pub use series::{
    ENSEMBLE_SERIES_COLUMNS, Energies, EnergySeriesWriter, KINETIC, POTENTIAL, SERIES_COLUMNS,
    energy_series_schema,
};
pub use writer::TrajectoryWriter;

/// About this many rows per record batch handed to the Parquet writer.
const BATCH_ROWS: usize = 1 << 16;
