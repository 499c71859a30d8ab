//! [`TrajectoryReader`]: opens a trajectory, checks its columns, members
//! and row count against its `chain.run` record, and lends it frame by
//! frame ([`Frame`]).

use std::path::PathBuf;

use arrow_schema::DataType;

use super::frames::{BatchColumns, FrameBuffer, FrameCursor};
use super::order::Order;
use super::series::{self, ENSEMBLE_SERIES_COLUMNS, Energies, KINETIC, SERIES_COLUMNS};
use super::{
    BATCH_ROWS, COLUMNS, ENSEMBLE_COLUMNS, FRAME_SCALARS, FrameColumns, FrameScalars, GRAIN,
    MEMBER, T_US, V_MM_PER_US, X_MM,
};
use crate::error::{Error, Result};
use crate::provenance::RunRecord;
use crate::table::TableReader;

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
    /// K and V, where the file is an energy series (then `x_mm` and
    /// `v_mm_per_us` are empty: the file has no grains).
    pub energies: Option<Energies>,
}

impl Frame<'_> {
    /// K: the series' value, or Σ m v²/2 of the velocities by `chain`.
    #[inline]
    pub fn kinetic(&self, chain: &chain_physics::Chain) -> f64 {
        match self.energies {
            Some(e) => e.kinetic,
            None => chain.kinetic(self.v_mm_per_us),
        }
    }

    /// K + V: the series' values summed, or `chain`'s energy of x and v.
    #[inline]
    pub fn energy(&self, chain: &chain_physics::Chain) -> f64 {
        match self.energies {
            Some(e) => e.total(),
            None => chain.energy(self.x_mm, self.v_mm_per_us),
        }
    }
}

/// Reads a trajectory frame by frame (one member at one sample time),
/// checking the contract as it goes: the columns with their types, the
/// `chain.run` record, rows in order (grains 1..=N of one member at one
/// time; the listed members in order; times increasing) and finite values.
/// An energy series (`series`) is read the same way, its frames lending K
/// and V instead of x and v.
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
    /// Whether the file is an energy series (a row per member and sample).
    series: bool,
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
        let series = table.schema().field_with_name(KINETIC).is_ok();
        let columns: &[(&str, DataType)] = match (series, has_member_column) {
            (false, true) => &ENSEMBLE_COLUMNS,
            (false, false) => &COLUMNS,
            (true, true) => &ENSEMBLE_SERIES_COLUMNS,
            (true, false) => &SERIES_COLUMNS,
        };
        for (name, ty) in columns {
            table.require_column(name, ty)?;
        }
        let run = table.run_record()?;
        let scalars = FrameColumns::of(&run);
        if series {
            series::check_record(&table, scalars)?;
        } else {
            check_frame_columns(&table, scalars)?;
        }
        let members = members_of(&table, &run, has_member_column)?;
        let rows_per_frame = if series { 1 } else { run.grain_count as u64 };
        check_row_count(
            &table,
            &run,
            rows_per_frame,
            members.len(),
            part_from.is_none(),
        )?;
        Ok(TrajectoryReader {
            table,
            run,
            members,
            has_member_column,
            scalars,
            first_sample: part_from.unwrap_or(0),
            series,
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

    /// Whether the file is an energy series: K and V per member and
    /// sample, no grains (see [`EnergySeriesWriter`](super::EnergySeriesWriter)).
    pub fn is_energy_series(&self) -> bool {
        self.series
    }

    /// Refuses an energy series for `what`, a reader of the grains'
    /// positions or velocities, in one line.
    pub fn require_grains(&self, what: &str) -> Result<()> {
        if !self.series {
            return Ok(());
        }
        Err(Error::Invalid {
            path: self.name().clone(),
            problem: format!("an energy series, not a trajectory: {what} reads the grains"),
        })
    }

    /// Number of sample times in the file (rows / (N·K), or rows / K for
    /// an energy series).
    pub fn samples(&self) -> u64 {
        let rows_per_frame = if self.series { 1 } else { self.grains() as u64 };
        self.table.num_rows() / (rows_per_frame * self.members.len() as u64)
    }

    /// Calls `f` for every frame in file order. `need_x` / `need_v` choose
    /// what the frames lend: pass `false` for a column the caller does not
    /// need (its slice is then empty). Both are decoded and checked either
    /// way. The frames of an energy series lend K and V
    /// ([`Frame::energies`]) and no x or v, whatever is asked.
    pub fn for_each_frame<F>(self, need_x: bool, need_v: bool, mut f: F) -> Result<()>
    where
        F: FnMut(Frame<'_>) -> Result<()>,
    {
        let name = self.table.name().clone();
        if self.series {
            let order = Order::new(&self.run, self.members.clone(), name, self.first_sample);
            return series::for_each_frame(self.table, order, self.has_member_column, f);
        }
        let n = self.grains();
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
/// `members` × `rows_per_frame` (N, or 1 for an energy series); for a
/// whole run (`whole`), also a sample count other than the one the record
/// states.
fn check_row_count(
    table: &TableReader,
    run: &RunRecord,
    rows_per_frame: u64,
    members: usize,
    whole: bool,
) -> Result<()> {
    let rows_per_sample = rows_per_frame * members as u64;
    let per = if rows_per_frame == 1 {
        String::new()
    } else {
        format!(" × {} grains", run.grain_count)
    };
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
                "{rows} rows is not a whole number of samples of {members} members{per}; is the \
                 file truncated?"
            ),
        });
    }
    let samples = rows / rows_per_sample;
    if whole && samples != run.summary.samples {
        return Err(Error::Invalid {
            path: table.name().clone(),
            problem: format!(
                "holds {samples} samples of {members} members{per}, but \
                 chain.run.summary.samples records {}; is the file truncated?",
                run.summary.samples
            ),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::provenance::DampingRecord;
    use crate::sink::OutputTarget;
    use crate::trajectory::{DISSIPATED, TrajectoryWriter};
    use std::path::Path;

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
