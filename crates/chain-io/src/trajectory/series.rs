//! The energy series: a trajectory reduced to each member's kinetic and
//! potential energy at every sample, one row per sample time and member
//! instead of one per grain (`chain-sim run --energies-only`). An
//! analysis that reads only K (and E_ref), such as `fluctuation`, reads
//! it as it reads the whole trajectory, to the same bits: the writer
//! computes K and V from the very x and v the trajectory would hold, with
//! the functions the analyses call ([`Chain::kinetic`], [`Chain::potential`]
//! of the chain the record describes).
//!
//! | column | type | meaning |
//! |---|---|---|
//! | `t_us` | f64 | sample time, µs |
//! | `member` | u32 | ensemble member, 0-based (only in ensemble files) |
//! | `kinetic_mg_mm2_per_us2` | f64 | K = Σ m_i v_i²/2, summed left to right |
//! | `potential_mg_mm2_per_us2` | f64 | V of the contacts, walls where they are, and gravity |
//!
//! The file carries the same `chain.run` record as the trajectory, and
//! the reader checks it as strictly: the order of times and members, the
//! sample grid and count, finite values, and K + V of each member's first
//! sample against its recorded E(0). A damped or driven run has none:
//! its energy balance needs the per-frame work, which this table lacks.

use std::sync::Arc;

use arrow_array::{ArrayRef, Float64Array, RecordBatch, UInt32Array};
use arrow_schema::{DataType, SchemaRef};
use chain_physics::Chain;

use super::frames::{f64_column, finite_column, u32_column};
use super::order::Order;
use super::schema::schema_of;
use super::{BATCH_ROWS, Frame, FrameColumns, FrameScalars, GRAIN, MEMBER, T_US};
use crate::error::{Error, Result};
use crate::sink::OutputTarget;
use crate::table::{TableReader, TableWriter, writer_properties};

/// The kinetic-energy column, mg·mm²/µs².
pub const KINETIC: &str = "kinetic_mg_mm2_per_us2";
/// The potential-energy column, mg·mm²/µs².
pub const POTENTIAL: &str = "potential_mg_mm2_per_us2";

/// One member's energies at one sample, lent by the reader of an energy
/// series in [`Frame::energies`](super::Frame::energies).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Energies {
    /// K, mg·mm²/µs².
    pub kinetic: f64,
    /// V, mg·mm²/µs².
    pub potential: f64,
}

impl Energies {
    /// K and V of a member at `x`, `v`, as the analyses compute them.
    pub fn of(chain: &Chain, x: &[f64], v: &[f64]) -> Energies {
        Energies {
            kinetic: chain.kinetic(v),
            potential: chain.potential(x),
        }
    }

    /// E = K + V, summed as [`Chain::energy`] sums it.
    pub fn total(&self) -> f64 {
        self.kinetic + self.potential
    }
}

/// The columns of a one-member energy series.
pub const SERIES_COLUMNS: [(&str, DataType); 3] = [
    (T_US, DataType::Float64),
    (KINETIC, DataType::Float64),
    (POTENTIAL, DataType::Float64),
];

/// The columns of an ensemble's energy series: `member` after `t_us`.
pub const ENSEMBLE_SERIES_COLUMNS: [(&str, DataType); 4] = [
    (T_US, DataType::Float64),
    (MEMBER, DataType::UInt32),
    (KINETIC, DataType::Float64),
    (POTENTIAL, DataType::Float64),
];

/// The Arrow schema of an energy series, with a member column when
/// `ensemble`.
pub fn energy_series_schema(ensemble: bool) -> SchemaRef {
    schema_of(if ensemble {
        &ENSEMBLE_SERIES_COLUMNS
    } else {
        &SERIES_COLUMNS
    })
}

/// Streams each member's K and V, sample by sample, into an energy series:
/// the columns [`SERIES_COLUMNS`], or [`ENSEMBLE_SERIES_COLUMNS`] for an
/// ensemble (docs/data-contract.md, "The energy series"), read back by
/// [`TrajectoryReader`](super::TrajectoryReader).
pub struct EnergySeriesWriter {
    table: TableWriter,
    schema: SchemaRef,
    ensemble: bool,
    t: Vec<f64>,
    member: Vec<u32>,
    kinetic: Vec<f64>,
    potential: Vec<f64>,
}

impl EnergySeriesWriter {
    /// A series of one member (`ensemble` false: no member column) or of an
    /// ensemble's members.
    pub fn create(target: &OutputTarget, ensemble: bool) -> Result<Self> {
        let schema = energy_series_schema(ensemble);
        let table = TableWriter::create(target, schema.clone(), writer_properties(1 << 20))?;
        Ok(EnergySeriesWriter {
            table,
            schema,
            ensemble,
            t: Vec::with_capacity(BATCH_ROWS),
            member: Vec::new(),
            kinetic: Vec::with_capacity(BATCH_ROWS),
            potential: Vec::with_capacity(BATCH_ROWS),
        })
    }

    /// Appends member `member`'s energies at `t_us` (`member` is ignored in
    /// a one-member file). The caller pushes the members in the listed
    /// order at every sample time.
    pub fn push(&mut self, t_us: f64, member: u32, e: Energies) -> Result<()> {
        self.t.push(t_us);
        if self.ensemble {
            self.member.push(member);
        }
        self.kinetic.push(e.kinetic);
        self.potential.push(e.potential);
        if self.t.len() >= BATCH_ROWS {
            self.flush()?;
        }
        Ok(())
    }

    fn flush(&mut self) -> Result<()> {
        if self.t.is_empty() {
            return Ok(());
        }
        let take = |v: &mut Vec<f64>| -> ArrayRef {
            Arc::new(Float64Array::from(std::mem::replace(
                v,
                Vec::with_capacity(BATCH_ROWS),
            )))
        };
        let mut columns = vec![take(&mut self.t)];
        if self.ensemble {
            columns.push(Arc::new(UInt32Array::from(std::mem::take(
                &mut self.member,
            ))));
        }
        columns.push(take(&mut self.kinetic));
        columns.push(take(&mut self.potential));
        let batch =
            RecordBatch::try_new(self.schema.clone(), columns).expect("columns match schema");
        self.table.write(&batch)
    }

    /// Writes what is buffered, the metadata and the footer, and commits.
    pub fn finish(mut self, metadata: Vec<(String, String)>) -> Result<()> {
        self.flush()?;
        self.table.finish(metadata)
    }
}

/// Refuses an energy series of a run whose energy balance needs per-frame
/// columns (a damped or driven one), and one with a grain column.
pub(super) fn check_record(table: &TableReader, scalars: FrameColumns) -> Result<()> {
    if scalars != FrameColumns::NONE {
        return Err(Error::Invalid {
            path: table.name().clone(),
            problem: "an energy series of a damped or driven run: its balance needs the work \
                      per frame, which the series lacks (write the trajectory instead)"
                .into(),
        });
    }
    if table.schema().field_with_name(GRAIN).is_ok() {
        return Err(Error::Column {
            path: table.name().clone(),
            column: GRAIN.into(),
            problem: format!(
                "present beside {KINETIC}: a file is a trajectory or an energy series"
            ),
        });
    }
    Ok(())
}

/// Calls `f` for every frame of the energy series `table` in file order,
/// checking each against `order` (K + V of a first sample against the
/// recorded E(0)) and its energies finite.
pub(super) fn for_each_frame<F>(
    table: TableReader,
    mut order: Order,
    has_member_column: bool,
    mut f: F,
) -> Result<()>
where
    F: FnMut(Frame<'_>) -> Result<()>,
{
    let name = table.name().clone();
    let mut columns = vec![T_US, KINETIC, POTENTIAL];
    if has_member_column {
        columns.push(MEMBER);
    }
    let mut row = 0u64;
    for batch in table.batches(&columns, BATCH_ROWS)? {
        let batch = batch?;
        let t = f64_column(&batch, T_US, &name)?.values();
        let m = if has_member_column {
            Some(&u32_column(&batch, MEMBER, &name)?.values()[..])
        } else {
            None
        };
        let k = finite_column(&batch, KINETIC, &name, row)?;
        let v = finite_column(&batch, POTENTIAL, &name, row)?;
        for i in 0..t.len() {
            let e = Energies {
                kinetic: k[i],
                potential: v[i],
            };
            let member = m.map_or(0, |m| m[i]);
            let (index, slot) = order.next(t[i], member, |_| e.total(), row)?;
            f(Frame {
                index,
                t_us: t[i],
                member,
                slot,
                x_mm: &[],
                v_mm_per_us: &[],
                scalars: FrameScalars::default(),
                energies: Some(e),
            })?;
            row += 1;
        }
    }
    order.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::provenance::{DampingRecord, RunRecord, ToolInfo};
    use crate::trajectory::TrajectoryReader;
    use std::path::Path;

    /// Two grains of 1 mg between walls of a = 1, sampled every 1 µs.
    fn record(samples: u64) -> RunRecord {
        let mut run = RunRecord::synthetic(&[1.0, 1.0], &[1.0, 1.0, 1.0], 1.0);
        run.summary.samples = samples;
        run
    }

    fn write(path: &Path, run: &RunRecord, rows: &[(f64, f64, f64)]) {
        let mut w = EnergySeriesWriter::create(&OutputTarget::File(path.into()), false).unwrap();
        for &(t, kinetic, potential) in rows {
            w.push(t, 0, Energies { kinetic, potential }).unwrap();
        }
        w.finish(vec![run.to_metadata()]).unwrap();
    }

    fn read(path: &Path) -> Result<Vec<(u64, f64, Energies)>> {
        let reader = TrajectoryReader::open(path.to_str().unwrap())?;
        assert!(reader.is_energy_series());
        let mut out = Vec::new();
        reader.for_each_frame(true, true, |f| {
            assert!(f.x_mm.is_empty() && f.v_mm_per_us.is_empty());
            out.push((f.index, f.t_us, f.energies.expect("a series lends K and V")));
            Ok(())
        })?;
        Ok(out)
    }

    #[test]
    fn a_series_reads_back_frame_by_frame_with_its_energies() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("e.parquet");
        write(
            &path,
            &record(3),
            &[(0.0, 1.0, 0.0), (1.0, 0.25, 0.75), (2.0, 0.5, 0.5)],
        );
        let frames = read(&path).unwrap();
        assert_eq!(frames.len(), 3);
        assert_eq!(frames[1].0, 1);
        assert_eq!(frames[1].1, 1.0);
        assert_eq!(
            frames[1].2,
            Energies {
                kinetic: 0.25,
                potential: 0.75
            }
        );
        assert_eq!(
            TrajectoryReader::open(path.to_str().unwrap())
                .unwrap()
                .samples(),
            3
        );
    }

    #[test]
    fn a_frame_of_a_series_gives_its_own_k_and_e_not_the_chains_of_empty_grains() {
        let run = record(1);
        let chain = run.chain();
        let e = Energies {
            kinetic: 0.25,
            potential: 0.5,
        };
        let frame = Frame {
            index: 0,
            t_us: 0.0,
            member: 0,
            slot: 0,
            x_mm: &[],
            v_mm_per_us: &[],
            scalars: FrameScalars::default(),
            energies: Some(e),
        };
        assert_eq!((frame.kinetic(&chain), frame.energy(&chain)), (0.25, 0.75));
        // A trajectory's frame: the chain's sums of its x and v, the same
        // functions the series' writer calls.
        let (x, v) = ([-0.5, 0.25], [0.5, -1.0]);
        let frame = Frame {
            x_mm: &x,
            v_mm_per_us: &v,
            energies: None,
            ..frame
        };
        let of = Energies::of(&chain, &x, &v);
        assert_eq!(frame.kinetic(&chain), of.kinetic);
        assert_eq!(frame.energy(&chain), of.total());
        assert_eq!(of.kinetic, 0.5 * 0.25 + 0.5 * 1.0);
    }

    #[test]
    fn a_series_is_checked_as_strictly_as_a_trajectory() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("e.parquet");
        let err = |run: &RunRecord, rows: &[(f64, f64, f64)]| {
            write(&path, run, rows);
            read(&path).unwrap_err().to_string()
        };
        // The count the record states.
        let e = err(&record(3), &[(0.0, 1.0, 0.0), (1.0, 1.0, 0.0)]);
        assert!(e.contains("holds 2 samples of 1 members, but"), "{e}");
        // Times on the grid.
        let e = err(&record(2), &[(0.0, 1.0, 0.0), (1.5, 1.0, 0.0)]);
        assert!(e.contains("t_us = 1.5 at sample 1, expected 1"), "{e}");
        // Finite energies, the row named.
        let e = err(&record(2), &[(0.0, 1.0, 0.0), (1.0, f64::NAN, 0.0)]);
        assert!(e.contains("row 1") && e.contains(KINETIC), "{e}");
        // chain-sim's record: the first sample's K + V is E(0).
        let mut run = record(2);
        run.tool = ToolInfo::new("chain-sim", "0");
        run.initial_energy.kinetic_mg_mm2_per_us2 = 0.5;
        run.initial_energy.potential_mg_mm2_per_us2 = 0.5;
        run.initial_energy.total_mg_mm2_per_us2 = 1.0;
        write(&path, &run, &[(0.0, 0.5, 0.5), (1.0, 1.0, 0.0)]);
        assert_eq!(read(&path).unwrap().len(), 2);
        let e = err(&run, &[(0.0, 0.5, 0.25), (1.0, 1.0, 0.0)]);
        assert!(
            e.contains("K + V = 0.75") && e.contains("initial energy of 1"),
            "{e}"
        );
        // No series of a damped run: its balance needs the work per frame.
        let mut run = record(1);
        run.contacts[1].damping = Some(DampingRecord {
            model: "viscous".into(),
            gamma: 0.5,
            clamp: true,
            restitution: None,
            impact_speed_mm_per_us: None,
        });
        let e = err(&run, &[(0.0, 1.0, 0.0)]);
        assert!(e.contains("damped or driven"), "{e}");
    }
}
