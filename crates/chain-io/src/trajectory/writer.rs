//! [`TrajectoryWriter`]: streams samples into a trajectory file in
//! batches of bounded size, with the Parquet settings that keep the
//! encoding cheap beside the simulator's kernels.

use std::sync::Arc;

use arrow_array::{ArrayRef, Float64Array, RecordBatch, UInt32Array};
use arrow_schema::SchemaRef;

use super::schema::with_scalars;
use super::{
    BATCH_ROWS, FrameColumns, FrameScalars, GRAIN, MEMBER, V_MM_PER_US, X_MM,
    ensemble_trajectory_schema, trajectory_schema,
};
use crate::error::Result;
use crate::sink::OutputTarget;
use crate::table::{TableWriter, writer_properties};

/// About this many rows per row group (rounded to whole sample times).
const ROW_GROUP_ROWS: usize = 1 << 20;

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
    /// The per-frame columns' values, in
    /// [`FRAME_SCALARS`](super::FRAME_SCALARS) order (`None` for a column
    /// the file does not have).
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
        //   statistics, so a reader can skip row groups by time. member
        //   and grain have none either: every row group holds all of them
        //   (1.3 % of a 32-member N = 38 run's time, perf on Zen 5).
        // * Mini-batches of 8192 values (parquet-rs's default 1024 checks
        //   the page size 8 times as often).
        type Builder = parquet::file::properties::WriterPropertiesBuilder;
        let no_statistics = |b: Builder, column: &str| {
            b.set_column_statistics_enabled(
                column.into(),
                parquet::file::properties::EnabledStatistics::None,
            )
        };
        let plain = |b: Builder, column: &str| {
            no_statistics(b, column)
                .set_column_compression(column.into(), parquet::basic::Compression::UNCOMPRESSED)
        };
        let mut props = writer_properties(samples_per_group * rows_per_sample)
            .into_builder()
            .set_dictionary_enabled(false)
            .set_write_batch_size(8192);
        props = plain(plain(props, X_MM), V_MM_PER_US);
        props = no_statistics(no_statistics(props, MEMBER), GRAIN);
        let props = props.build();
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
