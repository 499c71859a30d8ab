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
//! ([`RunRecord::check`]).
//!
//! Every column is decoded and checked even where the caller reads one
//! (a reader of `v` alone decodes `x` too), so that no file passes with a
//! bad value in a column nobody read. What that costs is measured by
//! `examples/read_throughput.rs`; the figures are in docs/benchmarks.md.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::{Array, ArrayRef, Float64Array, RecordBatch, UInt32Array};
use arrow_schema::{DataType, Field, Schema, SchemaRef};

use crate::error::{Error, Result};
use crate::provenance::RunRecord;
use crate::sink::OutputTarget;
use crate::table::{TableReader, TableWriter, writer_properties};

/// The time column, µs.
pub const T_US: &str = "t_us";
/// The ensemble member column (files of K > 1 members).
pub const MEMBER: &str = "member";
/// The grain column, 1..=N.
pub const GRAIN: &str = "grain";
/// The displacement column, mm.
pub const X_MM: &str = "x_mm";
/// The velocity column, mm/µs.
pub const V_MM_PER_US: &str = "v_mm_per_us";
/// The energy dissipated so far, mg·mm²/µs² (a damped run).
pub const DISSIPATED: &str = "dissipated_mg_mm2_per_us2";
/// The work the drives have done so far, mg·mm²/µs² (a driven run).
pub const DRIVE_WORK: &str = "drive_work_mg_mm2_per_us2";
/// The left wall's position, mm (a driven left wall).
pub const WALL_LEFT_X_MM: &str = "wall_left_x_mm";
/// The right wall's position, mm (a driven right wall).
pub const WALL_RIGHT_X_MM: &str = "wall_right_x_mm";

/// The per-frame columns, in the order they follow `v_mm_per_us`.
pub const FRAME_SCALARS: [&str; 4] = [DISSIPATED, DRIVE_WORK, WALL_LEFT_X_MM, WALL_RIGHT_X_MM];

/// A frame's values beyond x and v, the same on every grain row of it
/// (`None` where the file has no such column).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FrameScalars {
    /// W_dissipated, ≥ 0.
    pub dissipated: Option<f64>,
    /// W_drive.
    pub drive_work: Option<f64>,
    /// The left wall's position (mm).
    pub wall_left_x_mm: Option<f64>,
    /// The right wall's position (mm).
    pub wall_right_x_mm: Option<f64>,
}

impl FrameScalars {
    /// In [`FRAME_SCALARS`] order.
    pub fn values(&self) -> [Option<f64>; 4] {
        [
            self.dissipated,
            self.drive_work,
            self.wall_left_x_mm,
            self.wall_right_x_mm,
        ]
    }

    /// [x_L, x_R]: a driven wall where the frame has it, the other at
    /// `rest` (where the run record puts it).
    pub fn walls_or(&self, rest: [f64; 2]) -> [f64; 2] {
        [
            self.wall_left_x_mm.unwrap_or(rest[0]),
            self.wall_right_x_mm.unwrap_or(rest[1]),
        ]
    }

    fn from_values(v: [Option<f64>; 4]) -> FrameScalars {
        FrameScalars {
            dissipated: v[0],
            drive_work: v[1],
            wall_left_x_mm: v[2],
            wall_right_x_mm: v[3],
        }
    }

    /// Which columns these values fill.
    pub fn columns(&self) -> FrameColumns {
        FrameColumns(self.values().map(|v| v.is_some()))
    }
}

/// Which of the [`FrameScalars`] a trajectory has as columns, in
/// [`FRAME_SCALARS`] order.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FrameColumns(pub [bool; 4]);

impl FrameColumns {
    /// None of them: the paper's trajectories.
    pub const NONE: FrameColumns = FrameColumns([false; 4]);

    /// What a trajectory of the run `run` carries: the energy dissipated
    /// when it damps a contact, the drives' work when it has drives, and a
    /// wall's position when a drive moves that wall.
    pub fn of(run: &RunRecord) -> FrameColumns {
        let n = run.grain_count as usize;
        let moved = |slot: usize| {
            run.drives
                .iter()
                .any(|d| d.slot(n, run.walls_present()) == Ok(slot))
        };
        FrameColumns([
            run.contacts.iter().any(|c| c.damping.is_some()),
            !run.drives.is_empty(),
            moved(0),
            moved(n + 1),
        ])
    }

    /// The present columns' names.
    pub fn names(self) -> Vec<&'static str> {
        FRAME_SCALARS
            .iter()
            .zip(self.0)
            .filter_map(|(name, on)| on.then_some(*name))
            .collect()
    }
}

/// The columns of a one-member trajectory, in order, with their Arrow types.
pub const COLUMNS: [(&str, DataType); 4] = [
    (T_US, DataType::Float64),
    (GRAIN, DataType::UInt32),
    (X_MM, DataType::Float64),
    (V_MM_PER_US, DataType::Float64),
];

/// The columns of an ensemble trajectory: `member` after `t_us`.
pub const ENSEMBLE_COLUMNS: [(&str, DataType); 5] = [
    (T_US, DataType::Float64),
    (MEMBER, DataType::UInt32),
    (GRAIN, DataType::UInt32),
    (X_MM, DataType::Float64),
    (V_MM_PER_US, DataType::Float64),
];

/// The Arrow schema of a one-member trajectory.
pub fn trajectory_schema() -> SchemaRef {
    schema_of(&COLUMNS)
}

/// The Arrow schema of an ensemble trajectory.
pub fn ensemble_trajectory_schema() -> SchemaRef {
    schema_of(&ENSEMBLE_COLUMNS)
}

fn schema_of(columns: &[(&str, DataType)]) -> SchemaRef {
    Arc::new(Schema::new(
        columns
            .iter()
            .map(|(name, ty)| Field::new(*name, ty.clone(), false))
            .collect::<Vec<_>>(),
    ))
}

/// `schema` with the per-frame columns `columns` after the others.
fn with_scalars(schema: SchemaRef, columns: FrameColumns) -> SchemaRef {
    let mut fields: Vec<Field> = schema.fields().iter().map(|f| f.as_ref().clone()).collect();
    for name in columns.names() {
        fields.push(Field::new(name, DataType::Float64, false));
    }
    Arc::new(Schema::new(fields))
}

/// About this many rows per row group (rounded to whole sample times).
const ROW_GROUP_ROWS: usize = 1 << 20;
/// About this many rows per record batch handed to the Parquet writer.
const BATCH_ROWS: usize = 1 << 16;

/// Streams samples of an N-grain chain (or of an ensemble of them) into a
/// trajectory table. Memory is bounded by one batch, whatever the length
/// of the run.
pub struct TrajectoryWriter {
    table: TableWriter,
    grains: usize,
    /// The members of an ensemble file (`None`: no member column).
    members: Option<Vec<u32>>,
    rows_per_batch: usize,
    t: Vec<f64>,
    member: Vec<u32>,
    grain: Vec<u32>,
    x: Vec<f64>,
    v: Vec<f64>,
    /// The per-frame columns' values, in [`FRAME_SCALARS`] order (`None`
    /// for a column the file does not have).
    scalars: [Option<Vec<f64>>; 4],
    schema: SchemaRef,
    frames: u64,
}

impl TrajectoryWriter {
    /// A one-member trajectory (no `member` column).
    pub fn create(target: &OutputTarget, grains: usize) -> Result<Self> {
        Self::with_members(target, grains, None, FrameColumns::NONE)
    }

    /// A trajectory of `members` (`None`: one member, no `member` column),
    /// with the per-frame columns `columns` (frames then go through
    /// [`TrajectoryWriter::push_frame`] with their values).
    pub fn create_with(
        target: &OutputTarget,
        grains: usize,
        members: Option<Vec<u32>>,
        columns: FrameColumns,
    ) -> Result<Self> {
        if let Some(ids) = &members {
            assert!(!ids.is_empty(), "an ensemble has at least one member");
        }
        Self::with_members(target, grains, members, columns)
    }

    /// An ensemble trajectory of the listed members, written in this order
    /// at every sample time.
    pub fn create_ensemble(
        target: &OutputTarget,
        grains: usize,
        members: Vec<u32>,
    ) -> Result<Self> {
        assert!(!members.is_empty(), "an ensemble has at least one member");
        Self::with_members(target, grains, Some(members), FrameColumns::NONE)
    }

    fn with_members(
        target: &OutputTarget,
        grains: usize,
        members: Option<Vec<u32>>,
        columns: FrameColumns,
    ) -> Result<Self> {
        assert!(grains > 0, "a chain has at least one grain");
        let (schema, k) = match &members {
            None => (trajectory_schema(), 1),
            Some(ids) => (ensemble_trajectory_schema(), ids.len()),
        };
        let schema = with_scalars(schema, columns);
        let rows_per_sample = grains * k;
        let samples_per_group = (ROW_GROUP_ROWS / rows_per_sample).max(1);
        // What the encoding costs decides how fast an ensemble runs: the
        // writer thread shares the CPUs with the kernel's. Measured on a
        // 32-member N = 38 file (6·10⁶ rows), side by side on a loaded
        // machine, in writer CPU time per row: parquet-rs 96–102 ns with
        // dictionaries and statistics, 46–53 ns as set here, and the whole
        // TrajectoryWriter 100 → 60 ns, for a file 5 % larger.
        // * No dictionaries: x and v are all distinct, so a dictionary
        //   only costs hashing before the writer gives up on it; t, member
        //   and grain would compress to almost nothing with one, but
        //   hashing every value was a third of the writer's time, and
        //   plain with snappy (which the runs of equal values suit) keeps
        //   them at a few percent of the file.
        // * x and v uncompressed: snappy saved 0.7 % of them.
        // * No statistics for x and v: a min/max per page of chaotic
        //   displacements serves no reader, and cost a tenth. t keeps its
        //   statistics, so a reader can skip row groups by time.
        // * Mini-batches of 8192 values (parquet-rs's default 1024 checks
        //   the page size 8 times as often).
        let plain = |b: parquet::file::properties::WriterPropertiesBuilder, column: &str| {
            b.set_column_compression(column.into(), parquet::basic::Compression::UNCOMPRESSED)
                .set_column_statistics_enabled(
                    column.into(),
                    parquet::file::properties::EnabledStatistics::None,
                )
        };
        let props = plain(
            plain(
                writer_properties(samples_per_group * rows_per_sample)
                    .into_builder()
                    .set_dictionary_enabled(false)
                    .set_write_batch_size(8192),
                X_MM,
            ),
            V_MM_PER_US,
        )
        .build();
        let table = TableWriter::create(target, schema.clone(), props)?;
        let rows_per_batch = (BATCH_ROWS / grains).max(1) * grains;
        Ok(TrajectoryWriter {
            table,
            grains,
            members,
            rows_per_batch,
            t: Vec::with_capacity(rows_per_batch),
            member: Vec::new(),
            grain: Vec::with_capacity(rows_per_batch),
            x: Vec::with_capacity(rows_per_batch),
            v: Vec::with_capacity(rows_per_batch),
            scalars: columns
                .0
                .map(|on| on.then(|| Vec::with_capacity(rows_per_batch))),
            schema,
            frames: 0,
        })
    }

    /// Appends one sample of a one-member trajectory: the displacements and
    /// velocities of grains 1..=N.
    pub fn push(&mut self, t_us: f64, x: &[f64], v: &[f64]) -> Result<()> {
        debug_assert!(self.members.is_none(), "ensemble files take push_member");
        self.push_frame(t_us, 0, x, v, FrameScalars::default())
    }

    /// Appends member `member`'s state at `t_us`. The caller pushes the
    /// members in the listed order at every sample time.
    pub fn push_member(&mut self, t_us: f64, member: u32, x: &[f64], v: &[f64]) -> Result<()> {
        debug_assert!(self.members.is_some(), "one-member files take push");
        self.push_frame(t_us, member, x, v, FrameScalars::default())
    }

    /// Appends one member's frame (`member` is ignored in a one-member
    /// file), with its per-frame values for the columns the file has.
    ///
    /// # Panics
    /// When `scalars` gives a value for a column the file lacks or lacks
    /// one for a column it has.
    pub fn push_frame(
        &mut self,
        t_us: f64,
        member: u32,
        x: &[f64],
        v: &[f64],
        scalars: FrameScalars,
    ) -> Result<()> {
        debug_assert_eq!(x.len(), self.grains);
        debug_assert_eq!(v.len(), self.grains);
        for (column, value) in self.scalars.iter_mut().zip(scalars.values()) {
            match (column, value) {
                (Some(column), Some(w)) => column.extend(std::iter::repeat_n(w, self.grains)),
                (None, None) => {}
                _ => panic!("a frame's values go with the file's per-frame columns"),
            }
        }
        self.t.extend(std::iter::repeat_n(t_us, self.grains));
        if self.members.is_some() {
            self.member.extend(std::iter::repeat_n(member, self.grains));
        }
        self.grain.extend(1..=self.grains as u32);
        self.x.extend_from_slice(x);
        self.v.extend_from_slice(v);
        self.frames += 1;
        if self.t.len() >= self.rows_per_batch {
            self.flush_batch()?;
        }
        Ok(())
    }

    /// Member frames (member-samples) pushed so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    fn flush_batch(&mut self) -> Result<()> {
        if self.t.is_empty() {
            return Ok(());
        }
        let mut columns: Vec<ArrayRef> =
            vec![Arc::new(Float64Array::from(std::mem::take(&mut self.t)))];
        if self.members.is_some() {
            columns.push(Arc::new(UInt32Array::from(std::mem::take(
                &mut self.member,
            ))));
        }
        columns.push(Arc::new(UInt32Array::from(std::mem::take(&mut self.grain))));
        columns.push(Arc::new(Float64Array::from(std::mem::take(&mut self.x))));
        columns.push(Arc::new(Float64Array::from(std::mem::take(&mut self.v))));
        for w in self.scalars.iter_mut().flatten() {
            columns.push(Arc::new(Float64Array::from(std::mem::take(w))));
            w.reserve(self.rows_per_batch);
        }
        let batch =
            RecordBatch::try_new(self.schema.clone(), columns).expect("columns match schema");
        self.table.write(&batch)?;
        let cap = self.rows_per_batch;
        self.t.reserve(cap);
        if self.members.is_some() {
            self.member.reserve(cap);
        }
        self.grain.reserve(cap);
        self.x.reserve(cap);
        self.v.reserve(cap);
        Ok(())
    }

    /// Writes what is buffered, the metadata and the footer, and commits.
    pub fn finish(mut self, metadata: Vec<(String, String)>) -> Result<()> {
        self.flush_batch()?;
        self.table.finish(metadata)
    }
}

/// One member's state at one sample time, lent by
/// [`TrajectoryReader::for_each_frame`].
#[derive(Debug, Clone, Copy)]
pub struct Frame<'a> {
    /// 0-based sample index (the same for every member of one time).
    pub index: u64,
    /// The sample time, µs.
    pub t_us: f64,
    /// The member (0 in a one-member file).
    pub member: u32,
    /// Position of the member in the file's member list (0..K).
    pub slot: usize,
    /// Displacements of grains 1..=N (mm).
    pub x_mm: &'a [f64],
    /// Velocities of grains 1..=N (mm/µs).
    pub v_mm_per_us: &'a [f64],
    /// The frame's per-frame values (the energy dissipated, the drives'
    /// work, the driven walls' positions) where the file has them.
    pub scalars: FrameScalars,
}

/// Reads a trajectory frame by frame (one member at one sample time),
/// checking the contract as it goes: the columns with their types, the
/// `chain.run` record, rows in order (grains 1..=N of one member at one
/// time; the listed members in order; times increasing) and finite values.
pub struct TrajectoryReader {
    table: TableReader,
    run: RunRecord,
    /// The members in file order; `[0]` without a member column.
    members: Vec<u32>,
    has_member_column: bool,
    /// The per-frame columns the file has (those its record asks for).
    scalars: FrameColumns,
    /// The sample index of the file's first sample: 0, except for a part
    /// of a checkpointed run ([`TrajectoryReader::open_part`]).
    first_sample: u64,
}

impl TrajectoryReader {
    /// Opens a file, or `-` for standard input.
    pub fn open(arg: &str) -> Result<Self> {
        Self::open_from(arg, None)
    }

    /// Opens one part of a checkpointed run, whose samples start at
    /// `first_sample` of the run its record describes: the times are
    /// checked on the record's grid from there, the count is the part's
    /// own, and E(0) is checked only in the part that holds sample 0.
    pub fn open_part(arg: &str, first_sample: u64) -> Result<Self> {
        Self::open_from(arg, Some(first_sample))
    }

    fn open_from(arg: &str, part_from: Option<u64>) -> Result<Self> {
        let table = TableReader::open(arg)?;
        let has_member_column = table.schema().field_with_name(MEMBER).is_ok();
        let columns: &[(&str, DataType)] = if has_member_column {
            &ENSEMBLE_COLUMNS
        } else {
            &COLUMNS
        };
        for (name, ty) in columns {
            table.require_column(name, ty)?;
        }
        let run = table.run_record()?;
        let scalars = FrameColumns::of(&run);
        check_frame_columns(&table, scalars)?;
        let members = members_of(&table, &run, has_member_column)?;
        check_row_count(&table, &run, members.len(), part_from.is_none())?;
        Ok(TrajectoryReader {
            table,
            run,
            members,
            has_member_column,
            scalars,
            first_sample: part_from.unwrap_or(0),
        })
    }

    /// The run record (`chain.run`).
    pub fn run(&self) -> &RunRecord {
        &self.run
    }

    /// The table underneath.
    pub fn table(&self) -> &TableReader {
        &self.table
    }

    /// The name used in messages (`-` for standard input).
    pub fn name(&self) -> &PathBuf {
        self.table.name()
    }

    /// The number of grains, N.
    pub fn grains(&self) -> usize {
        self.run.grain_count as usize
    }

    /// The members in file order (`[0]` for a one-member file).
    pub fn members(&self) -> &[u32] {
        &self.members
    }

    /// Whether the file is an ensemble trajectory (has a member column).
    pub fn is_ensemble(&self) -> bool {
        self.has_member_column
    }

    /// Number of sample times in the file (rows / (N·K)).
    pub fn samples(&self) -> u64 {
        self.table.num_rows() / (self.grains() as u64 * self.members.len() as u64)
    }

    /// Calls `f` for every frame in file order. `need_x` / `need_v` choose
    /// what the frames lend: pass `false` for a column the caller does not
    /// need (its slice is then empty). Both are decoded and checked either
    /// way.
    pub fn for_each_frame<F>(self, need_x: bool, need_v: bool, mut f: F) -> Result<()>
    where
        F: FnMut(Frame<'_>) -> Result<()>,
    {
        let n = self.grains();
        let name = self.table.name().clone();
        // Every column is decoded, whatever the caller needs: the contract
        // (every x and v finite) holds for the whole file or it is refused.
        let mut columns = vec![T_US, GRAIN, X_MM, V_MM_PER_US];
        if self.has_member_column {
            columns.push(MEMBER);
        }
        columns.extend(self.scalars.names());
        let order = Order::new(
            &self.run,
            self.members.clone(),
            name.clone(),
            self.first_sample,
        );
        let batch_rows = (BATCH_ROWS / n).max(1) * n;
        let batches = self.table.batches(&columns, batch_rows)?;
        let mut cursor = FrameCursor {
            n,
            name,
            order,
            carry: FrameBuffer::new(n),
            carry_w: FrameScalars::default(),
            row: 0,
            need_x,
            need_v,
        };
        for batch in batches {
            let batch = batch?;
            let c = BatchColumns::decode(
                &batch,
                &cursor.name,
                cursor.row,
                self.has_member_column,
                self.scalars,
            )?;
            let start = cursor.finish_carried(&c, &mut f)?;
            let start = cursor.whole_frames(&c, start, self.scalars, &mut f)?;
            cursor.carry_rest(&c, start)?;
        }
        cursor.finish()
    }
}

/// Requires the per-frame columns the run record asks for (`scalars`) as
/// f64 and refuses those it does not, saying why.
fn check_frame_columns(table: &TableReader, scalars: FrameColumns) -> Result<()> {
    let why = [
        "damps no contact",
        "has no drives",
        "drives no left wall",
        "drives no right wall",
    ];
    for ((name, wanted), why) in FRAME_SCALARS.iter().zip(scalars.0).zip(why) {
        if wanted {
            table.require_column(name, &DataType::Float64)?;
        } else if table.schema().field_with_name(name).is_ok() {
            return Err(Error::Column {
                path: table.name().clone(),
                column: (*name).into(),
                problem: format!("present, but chain.run {why}"),
            });
        }
    }
    Ok(())
}

/// The members in file order: the record's ensemble where the file has a
/// member column, `[0]` where it has neither; one without the other is
/// refused.
fn members_of(table: &TableReader, run: &RunRecord, has_member_column: bool) -> Result<Vec<u32>> {
    match (&run.ensemble, has_member_column) {
        (Some(e), true) => Ok(e.member_ids()),
        (None, false) => Ok(vec![0]),
        (None, true) => Err(Error::Metadata {
            path: table.name().clone(),
            key: crate::provenance::RUN_KEY.into(),
            problem: "the file has a member column but chain.run lists no ensemble".into(),
        }),
        (Some(_), false) => Err(Error::Column {
            path: table.name().clone(),
            column: MEMBER.into(),
            problem: "missing, but chain.run describes an ensemble".into(),
        }),
    }
}

/// Refuses a file of no rows, or of rows that are not whole samples of
/// `members` × N; for a whole run (`whole`), also a sample count other than
/// the one the record states.
fn check_row_count(
    table: &TableReader,
    run: &RunRecord,
    members: usize,
    whole: bool,
) -> Result<()> {
    let rows_per_sample = run.grain_count as u64 * members as u64;
    let rows = table.num_rows();
    if rows == 0 {
        return Err(Error::Invalid {
            path: table.name().clone(),
            problem: "the trajectory has no samples (0 rows)".into(),
        });
    }
    if !rows.is_multiple_of(rows_per_sample) {
        return Err(Error::Invalid {
            path: table.name().clone(),
            problem: format!(
                "{rows} rows is not a whole number of samples of {members} members × {} grains; \
                 is the file truncated?",
                run.grain_count
            ),
        });
    }
    let samples = rows / rows_per_sample;
    if whole && samples != run.summary.samples {
        return Err(Error::Invalid {
            path: table.name().clone(),
            problem: format!(
                "holds {samples} samples of {members} members × {} grains, but \
                 chain.run.summary.samples records {}; is the file truncated?",
                run.grain_count, run.summary.samples
            ),
        });
    }
    Ok(())
}

/// One batch's columns, decoded: x, v and the per-frame values checked
/// finite ([`finite_column`]), t, grain and member free of nulls.
struct BatchColumns<'b> {
    t: &'b [f64],
    g: &'b [u32],
    /// The member column, where the file has one.
    m: Option<&'b [u32]>,
    x: &'b [f64],
    v: &'b [f64],
    /// The per-frame columns, in [`FRAME_SCALARS`] order, where present.
    w: [Option<&'b [f64]>; 4],
}

impl<'b> BatchColumns<'b> {
    /// The columns of `batch`, whose first row is file row `row`.
    fn decode(
        batch: &'b RecordBatch,
        name: &Path,
        row: u64,
        members: bool,
        scalars: FrameColumns,
    ) -> Result<Self> {
        let t = f64_column(batch, T_US, name)?.values();
        let g = u32_column(batch, GRAIN, name)?.values();
        let m = if members {
            Some(&u32_column(batch, MEMBER, name)?.values()[..])
        } else {
            None
        };
        let x = finite_column(batch, X_MM, name, row)?;
        let v = finite_column(batch, V_MM_PER_US, name, row)?;
        let mut w: [Option<&[f64]>; 4] = [None; 4];
        for ((w, name_of), on) in w.iter_mut().zip(FRAME_SCALARS).zip(scalars.0) {
            if on {
                *w = Some(finite_column(batch, name_of, name, row)?);
            }
        }
        Ok(BatchColumns { t, g, m, x, v, w })
    }

    /// The member of row `i` (0 without a member column).
    fn member_at(&self, i: usize) -> u32 {
        self.m.map_or(0, |m| m[i])
    }
}

/// Where [`TrajectoryReader::for_each_frame`] stands: the file rows read,
/// the frame order checked so far, and the frame that straddles two
/// batches (another writer may choose batch sizes that are not multiples
/// of N), carried until its last row arrives.
struct FrameCursor {
    /// N, the rows of one frame.
    n: usize,
    name: PathBuf,
    order: Order,
    carry: FrameBuffer,
    /// The carried frame's per-frame values, once a row gave them.
    carry_w: FrameScalars,
    /// File rows read so far.
    row: u64,
    need_x: bool,
    need_v: bool,
}

impl FrameCursor {
    /// Finishes the frame carried over from the previous batch with the
    /// first rows of `c`, handing it to `f` once whole; returns the row of
    /// `c` after them.
    fn finish_carried<F>(&mut self, c: &BatchColumns<'_>, f: &mut F) -> Result<usize>
    where
        F: FnMut(Frame<'_>) -> Result<()>,
    {
        let n = self.n;
        let mut start = 0usize;
        while self.carry.len > 0 && start < c.t.len() {
            self.carry_row(c, start)?;
            start += 1;
            if self.carry.len == n {
                let carry = &self.carry;
                let (index, slot) = self.order.next(
                    carry.t,
                    carry.member,
                    &carry.x,
                    &carry.v,
                    self.row - n as u64,
                )?;
                f(Frame {
                    index,
                    t_us: carry.t,
                    member: carry.member,
                    slot,
                    x_mm: if self.need_x { &carry.x } else { &[] },
                    v_mm_per_us: if self.need_v { &carry.v } else { &[] },
                    scalars: std::mem::take(&mut self.carry_w),
                })?;
                self.carry.len = 0;
            }
        }
        Ok(start)
    }

    /// Hands `f` every whole frame of `c` from row `start` on, lent from
    /// the batch without a copy; returns the row of `c` after them.
    fn whole_frames<F>(
        &mut self,
        c: &BatchColumns<'_>,
        mut start: usize,
        scalars: FrameColumns,
        f: &mut F,
    ) -> Result<usize>
    where
        F: FnMut(Frame<'_>) -> Result<()>,
    {
        let (n, row, name) = (self.n, &mut self.row, &self.name);
        while start + n <= c.t.len() {
            let (t0, m0) = (c.t[start], c.member_at(start));
            for k in 0..n {
                if c.g[start + k] as usize != k + 1
                    || c.t[start + k] != t0
                    || c.member_at(start + k) != m0
                {
                    return Err(out_of_order(
                        name,
                        *row + k as u64,
                        n,
                        c.g[start + k],
                        k + 1,
                    ));
                }
            }
            let (xs, vs) = (&c.x[start..start + n], &c.v[start..start + n]);
            let mut frame_w = FrameScalars::default();
            if scalars != FrameColumns::NONE {
                for k in 0..n {
                    frame_w = same_in_frame(frame_w, &c.w, start + k, *row + k as u64, name)?;
                }
            }
            let (index, slot) = self.order.next(t0, m0, xs, vs, *row)?;
            f(Frame {
                index,
                t_us: t0,
                member: m0,
                slot,
                x_mm: if self.need_x { xs } else { &[] },
                v_mm_per_us: if self.need_v { vs } else { &[] },
                scalars: frame_w,
            })?;
            start += n;
            *row += n as u64;
        }
        Ok(start)
    }

    /// Carries the rows of `c` from `start` on: the start of a frame that
    /// goes on in the next batch.
    fn carry_rest(&mut self, c: &BatchColumns<'_>, start: usize) -> Result<()> {
        for i in start..c.t.len() {
            self.carry_row(c, i)?;
        }
        Ok(())
    }

    /// Adds row `i` of `c` to the carried frame, checking its place and
    /// its per-frame values.
    fn carry_row(&mut self, c: &BatchColumns<'_>, i: usize) -> Result<()> {
        self.carry.push_row(
            c.t[i],
            c.member_at(i),
            c.g[i],
            c.x[i],
            c.v[i],
            self.row,
            &self.name,
        )?;
        self.carry_w = same_in_frame(self.carry_w, &c.w, i, self.row, &self.name)?;
        self.row += 1;
        Ok(())
    }

    /// Refuses a file that ends inside a frame, then checks the frame
    /// order's end ([`Order::finish`]).
    fn finish(self) -> Result<()> {
        if self.carry.len != 0 {
            return Err(Error::Invalid {
                path: self.name,
                problem: format!(
                    "the last frame has {} of {} grains; is the file truncated?",
                    self.carry.len, self.n
                ),
            });
        }
        self.order.finish()
    }
}

/// The expected sequence of (time, member) frames, checked against the
/// run record: sample `i` at `i × sample_every_us` (within rounding), the
/// listed members in order, and each member's first sample holding the
/// initial energy the record states.
struct Order {
    members: Vec<u32>,
    slot: usize,
    index: u64,
    t: f64,
    sample_every_us: f64,
    /// The chain and each slot's recorded E(0), when some E(0) is recorded
    /// (> 0; a record of 0 states none).
    energy: Option<(chain_physics::Chain, Vec<f64>)>,
    name: PathBuf,
}

/// How far a sample time may be from its place on the record's grid, and
/// a recomputed E(0) from the recorded one, relative: rounding, nothing
/// more (chain-sim writes both exactly).
const GRID_TOLERANCE: f64 = 1e-9;
/// The tool that writes trajectories (`chain.run.tool.name`).
const SIMULATOR: &str = "chain-sim";
const ENERGY_TOLERANCE: f64 = 1e-9;

impl Order {
    /// The checks of a file whose first sample is sample `first_sample`.
    fn new(run: &RunRecord, members: Vec<u32>, name: PathBuf, first_sample: u64) -> Order {
        let recorded: Vec<f64> = match &run.ensemble {
            Some(e) => e
                .per_member
                .iter()
                .map(|m| m.initial_energy_mg_mm2_per_us2)
                .collect(),
            None => vec![run.initial_energy.total_mg_mm2_per_us2],
        };
        // chain-sim records E(0) as the K + V of each member's first
        // sample; a hand-built record (`RunRecord::synthetic`) may state
        // any reference energy.
        let energy =
            (first_sample == 0 && run.tool.name == SIMULATOR && recorded.iter().any(|&e| e > 0.0))
                .then(|| (run.chain(), recorded));
        Order {
            members,
            slot: 0,
            index: first_sample,
            t: f64::NEG_INFINITY,
            sample_every_us: run.sample_every_us,
            energy,
            name,
        }
    }

    /// Checks the next frame's time, member and (at the first sample) its
    /// energy; returns its sample index and member slot.
    fn next(
        &mut self,
        t: f64,
        member: u32,
        x: &[f64],
        v: &[f64],
        row: u64,
    ) -> Result<(u64, usize)> {
        let expected = self.members[self.slot];
        if member != expected {
            return Err(Error::Row {
                path: self.name.clone(),
                row,
                problem: format!(
                    "member {member} where member {expected} was expected (rows must be sorted by \
                     time, then member, every sample holding each of the {} members)",
                    self.members.len()
                ),
            });
        }
        if self.slot == 0 {
            if !t.is_finite() || t <= self.t {
                return Err(Error::Row {
                    path: self.name.clone(),
                    row,
                    problem: format!(
                        "t_us = {t} does not increase on the previous sample ({})",
                        self.t
                    ),
                });
            }
            let on_grid = self.index as f64 * self.sample_every_us;
            if (t - on_grid).abs() > GRID_TOLERANCE * on_grid.max(self.sample_every_us) {
                return Err(Error::Row {
                    path: self.name.clone(),
                    row,
                    problem: format!(
                        "t_us = {t} at sample {}, expected {on_grid} (sample × \
                         chain.run.sample_every_us = {})",
                        self.index, self.sample_every_us
                    ),
                });
            }
            self.t = t;
        } else if t != self.t {
            return Err(Error::Row {
                path: self.name.clone(),
                row,
                problem: format!(
                    "member {member} at t_us = {t}, but the sample's first member is at {}: the \
                     members have different samples",
                    self.t
                ),
            });
        }
        if self.index == 0
            && let Some((chain, recorded)) = &self.energy
        {
            let e0 = recorded[self.slot];
            let e = chain.energy(x, v);
            let off = (e - e0).abs();
            if e0 > 0.0 && (off.is_nan() || off > ENERGY_TOLERANCE * e0) {
                return Err(Error::Row {
                    path: self.name.clone(),
                    row,
                    problem: format!(
                        "member {member}'s first sample has K + V = {e}, but chain.run records an \
                         initial energy of {e0}"
                    ),
                });
            }
        }
        let out = (self.index, self.slot);
        self.slot += 1;
        if self.slot == self.members.len() {
            self.slot = 0;
            self.index += 1;
        }
        Ok(out)
    }

    fn finish(self) -> Result<()> {
        if self.slot != 0 {
            return Err(Error::Invalid {
                path: self.name,
                problem: format!(
                    "the last sample holds {} of the {} members; is the file truncated?",
                    self.slot,
                    self.members.len()
                ),
            });
        }
        Ok(())
    }
}

fn f64_column<'b>(batch: &'b RecordBatch, column: &str, name: &Path) -> Result<&'b Float64Array> {
    typed_column(batch, column, name, "expected f64")
}

fn u32_column<'b>(batch: &'b RecordBatch, column: &str, name: &Path) -> Result<&'b UInt32Array> {
    typed_column(batch, column, name, "expected u32")
}

/// A column of one Arrow type with no nulls, or an error naming it.
fn typed_column<'b, A: Array + 'static>(
    batch: &'b RecordBatch,
    column: &str,
    name: &Path,
    expected: &str,
) -> Result<&'b A> {
    let problem = |what: &str| Error::Column {
        path: name.to_path_buf(),
        column: column.into(),
        problem: what.into(),
    };
    let arr = batch
        .column_by_name(column)
        .and_then(|c| c.as_any().downcast_ref::<A>())
        .ok_or_else(|| problem(expected))?;
    if arr.null_count() > 0 {
        return Err(problem("has null values"));
    }
    Ok(arr)
}

/// An f64 column whose values are all finite (a NaN or ±inf position or
/// velocity is refused, naming its row: no analysis may take a blown-up
/// state for a quiet one).
fn finite_column<'b>(
    batch: &'b RecordBatch,
    column: &str,
    name: &Path,
    first_row: u64,
) -> Result<&'b [f64]> {
    let values = f64_column(batch, column, name)?.values();
    if !values.iter().all(|v| v.is_finite())
        && let Some(i) = values.iter().position(|v| !v.is_finite())
    {
        return Err(Error::Row {
            path: name.to_path_buf(),
            row: first_row + i as u64,
            problem: format!(
                "{column} = {}: positions and velocities must be finite",
                values[i]
            ),
        });
    }
    Ok(values)
}

fn out_of_order(name: &Path, row: u64, n: usize, found: u32, expected: usize) -> Error {
    Error::Row {
        path: name.to_path_buf(),
        row,
        problem: format!(
            "expected grain {expected} of {n} of the same member at the same t_us as the frame's \
             first row, found grain {found} (rows must be sorted by time, then member, then grain)"
        ),
    }
}

/// The frame's per-frame values with row `at` of the batch's columns `w`
/// (file row `row`), checked: each the same on every grain row of a
/// frame, the energy dissipated ≥ 0.
fn same_in_frame(
    frame: FrameScalars,
    w: &[Option<&[f64]>; 4],
    at: usize,
    row: u64,
    name: &Path,
) -> Result<FrameScalars> {
    let mut out = frame.values();
    for (k, (slot, column)) in out.iter_mut().zip(w).enumerate() {
        let Some(column) = column else { continue };
        let value = column[at];
        if (k == 0 && value < 0.0) || slot.is_some_and(|f| f != value) {
            return Err(Error::Row {
                path: name.to_path_buf(),
                row,
                problem: format!(
                    "{} = {value}: must be {}the same on every grain of a frame{}",
                    FRAME_SCALARS[k],
                    if k == 0 { "≥ 0 and " } else { "" },
                    slot.map_or_else(String::new, |f| format!(" ({f} above)"))
                ),
            });
        }
        *slot = Some(value);
    }
    Ok(FrameScalars::from_values(out))
}

struct FrameBuffer {
    n: usize,
    len: usize,
    t: f64,
    member: u32,
    x: Vec<f64>,
    v: Vec<f64>,
}

impl FrameBuffer {
    fn new(n: usize) -> Self {
        FrameBuffer {
            n,
            len: 0,
            t: 0.0,
            member: 0,
            x: vec![0.0; n],
            v: vec![0.0; n],
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn push_row(
        &mut self,
        t: f64,
        member: u32,
        g: u32,
        x: f64,
        v: f64,
        row: u64,
        name: &Path,
    ) -> Result<()> {
        if self.len == 0 {
            self.t = t;
            self.member = member;
        }
        if g as usize != self.len + 1 || t != self.t || member != self.member {
            return Err(out_of_order(name, row, self.n, g, self.len + 1));
        }
        self.x[self.len] = x;
        self.v[self.len] = v;
        self.len += 1;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::provenance::DampingRecord;

    /// A two-grain record, damped on contact 1 when `damped`.
    fn record(damped: bool, samples: u64) -> RunRecord {
        let mut run = RunRecord::synthetic(&[1.0, 1.0], &[1.0, 1.0, 1.0], 1.0);
        run.summary.samples = samples;
        if damped {
            run.contacts[1].damping = Some(DampingRecord {
                model: "viscous".into(),
                gamma: 0.5,
                clamp: true,
                restitution: None,
                impact_speed_mm_per_us: None,
            });
        }
        run
    }

    /// Writes frames of (t, W) with the dissipation column when `column`.
    fn write(path: &Path, run: &RunRecord, column: bool, frames: &[(f64, f64)]) {
        let mut w = TrajectoryWriter::create_with(
            &OutputTarget::File(path.into()),
            2,
            None,
            FrameColumns([column, false, false, false]),
        )
        .unwrap();
        for &(t, d) in frames {
            let scalars = FrameScalars {
                dissipated: column.then_some(d),
                ..FrameScalars::default()
            };
            w.push_frame(t, 0, &[0.0, 0.0], &[0.0, 0.0], scalars)
                .unwrap();
        }
        w.finish(vec![run.to_metadata()]).unwrap();
    }

    fn read(path: &Path) -> Result<Vec<Option<f64>>> {
        let mut out = Vec::new();
        TrajectoryReader::open(path.to_str().unwrap())?.for_each_frame(true, true, |f| {
            out.push(f.scalars.dissipated);
            Ok(())
        })?;
        Ok(out)
    }

    #[test]
    fn a_damped_runs_frames_lend_the_energy_dissipated() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.parquet");
        write(
            &path,
            &record(true, 3),
            true,
            &[(0.0, 0.0), (1.0, 0.5), (2.0, 0.75)],
        );
        assert_eq!(read(&path).unwrap(), vec![Some(0.0), Some(0.5), Some(0.75)]);
        write(&path, &record(false, 2), false, &[(0.0, 0.0), (1.0, 0.0)]);
        assert_eq!(read(&path).unwrap(), vec![None, None]);
    }

    #[test]
    fn the_dissipation_column_goes_with_a_damped_record_and_is_never_negative() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.parquet");
        write(&path, &record(true, 2), false, &[(0.0, 0.0), (1.0, 0.0)]);
        let err = read(&path).unwrap_err().to_string();
        assert!(err.contains(DISSIPATED), "{err}");
        write(&path, &record(false, 2), true, &[(0.0, 0.0), (1.0, 0.5)]);
        let err = read(&path).unwrap_err().to_string();
        assert!(err.contains("damps no contact"), "{err}");
        write(&path, &record(true, 2), true, &[(0.0, 0.0), (1.0, -0.5)]);
        let err = read(&path).unwrap_err().to_string();
        assert!(err.contains("must be ≥ 0"), "{err}");
    }
}
