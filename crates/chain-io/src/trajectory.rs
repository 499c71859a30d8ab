//! The trajectory table written by `chain-sim`: one row per sample time and
//! grain, sorted by time then grain, row groups of whole sample times.
//!
//! | column        | type | meaning                                         |
//! |---------------|------|-------------------------------------------------|
//! | `t_us`        | f64  | sample time, µs                                 |
//! | `grain`       | u32  | grain index, 1-based, left to right             |
//! | `x_mm`        | f64  | displacement from the barely-touching rest, mm  |
//! | `v_mm_per_us` | f64  | velocity, mm/µs (+ is towards the right wall)   |

use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::{Array, ArrayRef, Float64Array, RecordBatch, UInt32Array};
use arrow_schema::{DataType, Field, Schema, SchemaRef};

use crate::error::{Error, Result};
use crate::provenance::RunRecord;
use crate::sink::OutputTarget;
use crate::table::{TableReader, TableWriter, writer_properties};

pub const T_US: &str = "t_us";
pub const GRAIN: &str = "grain";
pub const X_MM: &str = "x_mm";
pub const V_MM_PER_US: &str = "v_mm_per_us";

/// The columns of a trajectory, in order, with their Arrow types.
pub const COLUMNS: [(&str, DataType); 4] = [
    (T_US, DataType::Float64),
    (GRAIN, DataType::UInt32),
    (X_MM, DataType::Float64),
    (V_MM_PER_US, DataType::Float64),
];

/// The Arrow schema of a trajectory.
pub fn trajectory_schema() -> SchemaRef {
    Arc::new(Schema::new(
        COLUMNS
            .iter()
            .map(|(name, ty)| Field::new(*name, ty.clone(), false))
            .collect::<Vec<_>>(),
    ))
}

/// About this many rows per row group (rounded to whole sample times).
const ROW_GROUP_ROWS: usize = 1 << 20;
/// About this many rows per record batch handed to the Parquet writer.
const BATCH_ROWS: usize = 1 << 16;

/// Streams samples of an N-grain chain into a trajectory table. Memory is
/// bounded by one batch, whatever the length of the run.
pub struct TrajectoryWriter {
    table: TableWriter,
    grains: usize,
    frames_per_batch: usize,
    t: Vec<f64>,
    grain: Vec<u32>,
    x: Vec<f64>,
    v: Vec<f64>,
    schema: SchemaRef,
    frames: u64,
}

impl TrajectoryWriter {
    pub fn create(target: &OutputTarget, grains: usize) -> Result<Self> {
        assert!(grains > 0, "a chain has at least one grain");
        let schema = trajectory_schema();
        let frames_per_group = (ROW_GROUP_ROWS / grains).max(1);
        // Displacements and velocities are all distinct: a dictionary only
        // costs hashing before the writer gives up on it. Times repeat N
        // times and grains cycle, which dictionaries compress to almost
        // nothing.
        let props = writer_properties(frames_per_group * grains)
            .into_builder()
            .set_column_dictionary_enabled(X_MM.into(), false)
            .set_column_dictionary_enabled(V_MM_PER_US.into(), false)
            .build();
        let table = TableWriter::create(target, schema.clone(), props)?;
        let frames_per_batch = (BATCH_ROWS / grains).max(1);
        let cap = frames_per_batch * grains;
        Ok(TrajectoryWriter {
            table,
            grains,
            frames_per_batch,
            t: Vec::with_capacity(cap),
            grain: Vec::with_capacity(cap),
            x: Vec::with_capacity(cap),
            v: Vec::with_capacity(cap),
            schema,
            frames: 0,
        })
    }

    /// Appends one sample: the displacements and velocities of grains 1..=N.
    pub fn push(&mut self, t_us: f64, x: &[f64], v: &[f64]) -> Result<()> {
        debug_assert_eq!(x.len(), self.grains);
        debug_assert_eq!(v.len(), self.grains);
        self.t.extend(std::iter::repeat_n(t_us, self.grains));
        self.grain.extend(1..=self.grains as u32);
        self.x.extend_from_slice(x);
        self.v.extend_from_slice(v);
        self.frames += 1;
        if self.t.len() >= self.frames_per_batch * self.grains {
            self.flush_batch()?;
        }
        Ok(())
    }

    /// Number of samples pushed so far.
    pub fn samples(&self) -> u64 {
        self.frames
    }

    fn flush_batch(&mut self) -> Result<()> {
        if self.t.is_empty() {
            return Ok(());
        }
        let columns: Vec<ArrayRef> = vec![
            Arc::new(Float64Array::from(std::mem::take(&mut self.t))),
            Arc::new(UInt32Array::from(std::mem::take(&mut self.grain))),
            Arc::new(Float64Array::from(std::mem::take(&mut self.x))),
            Arc::new(Float64Array::from(std::mem::take(&mut self.v))),
        ];
        let batch =
            RecordBatch::try_new(self.schema.clone(), columns).expect("columns match schema");
        self.table.write(&batch)?;
        let cap = self.frames_per_batch * self.grains;
        self.t.reserve(cap);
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

/// One sample of the chain, lent by [`TrajectoryReader::for_each_frame`].
#[derive(Debug, Clone, Copy)]
pub struct Frame<'a> {
    /// 0-based position of this sample in the file.
    pub index: u64,
    pub t_us: f64,
    pub x_mm: &'a [f64],
    pub v_mm_per_us: &'a [f64],
}

/// Reads a trajectory sample by sample, checking the contract as it goes:
/// the four columns with their types, the `chain.run` record, and rows in
/// order (grains 1..=N at one time, times increasing).
pub struct TrajectoryReader {
    table: TableReader,
    run: RunRecord,
}

impl TrajectoryReader {
    /// Opens a file, or `-` for standard input.
    pub fn open(arg: &str) -> Result<Self> {
        let table = TableReader::open(arg)?;
        for (name, ty) in COLUMNS.iter() {
            table.require_column(name, ty)?;
        }
        let run = table.run_record()?;
        table.require_rows("one row per sample and grain")?;
        Ok(TrajectoryReader { table, run })
    }

    pub fn run(&self) -> &RunRecord {
        &self.run
    }

    pub fn table(&self) -> &TableReader {
        &self.table
    }

    pub fn name(&self) -> &PathBuf {
        self.table.name()
    }

    pub fn grains(&self) -> usize {
        self.run.grain_count as usize
    }

    /// Number of samples in the file (rows / N).
    pub fn samples(&self) -> u64 {
        self.table.num_rows() / self.grains() as u64
    }

    /// Calls `f` for every sample in order. `columns` chooses what is
    /// decoded: pass `false` for a column the caller does not need (its
    /// slice is then empty), which saves decoding time.
    pub fn for_each_frame<F>(self, need_x: bool, need_v: bool, mut f: F) -> Result<()>
    where
        F: FnMut(Frame<'_>) -> Result<()>,
    {
        let n = self.grains();
        let name = self.table.name().clone();
        let mut columns = vec![T_US, GRAIN];
        if need_x {
            columns.push(X_MM);
        }
        if need_v {
            columns.push(V_MM_PER_US);
        }
        let batch_rows = (BATCH_ROWS / n).max(1) * n;
        let batches = self.table.batches(&columns, batch_rows)?;
        // A sample can straddle two batches when another writer chose
        // batch sizes that are not multiples of N: carry the partial one.
        let mut carry = FrameBuffer::new(n);
        let mut row: u64 = 0;
        let mut index: u64 = 0;
        let mut last_t = f64::NEG_INFINITY;
        for batch in batches {
            let batch = batch?;
            let t = f64_column(&batch, T_US, &name)?;
            let g = batch
                .column_by_name(GRAIN)
                .and_then(|c| c.as_any().downcast_ref::<UInt32Array>())
                .ok_or_else(|| Error::Column {
                    path: name.to_path_buf(),
                    column: GRAIN.into(),
                    problem: "expected u32".into(),
                })?;
            if g.null_count() > 0 || t.null_count() > 0 {
                return Err(Error::Invalid {
                    path: name.to_path_buf(),
                    problem: "null values in t_us or grain".into(),
                });
            }
            let t = t.values();
            let g = g.values();
            let x = if need_x {
                f64_column(&batch, X_MM, &name)?.values().as_ref()
            } else {
                &[][..]
            };
            let v = if need_v {
                f64_column(&batch, V_MM_PER_US, &name)?.values().as_ref()
            } else {
                &[][..]
            };
            for (column, values) in [(X_MM, x), (V_MM_PER_US, v)] {
                if let Some(i) = values.iter().position(|a| !a.is_finite()) {
                    return Err(Error::Row {
                        path: name.to_path_buf(),
                        row: row + i as u64,
                        problem: format!("{column} = {} is not a finite number", values[i]),
                    });
                }
            }
            let len = t.len();
            let mut start = 0usize;
            // Finish a sample carried over from the previous batch.
            while carry.len > 0 && start < len {
                carry.push_row(t[start], g[start], x.get(start), v.get(start), row, &name)?;
                start += 1;
                row += 1;
                if carry.len == n {
                    check_time(carry.t, &mut last_t, row - n as u64, &name)?;
                    f(Frame {
                        index,
                        t_us: carry.t,
                        x_mm: if need_x { &carry.x } else { &[] },
                        v_mm_per_us: if need_v { &carry.v } else { &[] },
                    })?;
                    index += 1;
                    carry.len = 0;
                }
            }
            // Whole samples inside this batch: no copy.
            while start + n <= len {
                let t0 = t[start];
                for k in 0..n {
                    if g[start + k] as usize != k + 1 || t[start + k] != t0 {
                        return Err(out_of_order(&name, row + k as u64, n, g[start + k], k + 1));
                    }
                }
                check_time(t0, &mut last_t, row, &name)?;
                f(Frame {
                    index,
                    t_us: t0,
                    x_mm: if need_x { &x[start..start + n] } else { &[] },
                    v_mm_per_us: if need_v { &v[start..start + n] } else { &[] },
                })?;
                index += 1;
                start += n;
                row += n as u64;
            }
            // The start of a sample that goes on in the next batch.
            while start < len {
                carry.push_row(t[start], g[start], x.get(start), v.get(start), row, &name)?;
                start += 1;
                row += 1;
            }
        }
        if carry.len != 0 {
            return Err(Error::Invalid {
                path: name,
                problem: format!(
                    "the last sample has {} of {n} grains; is the file truncated?",
                    carry.len
                ),
            });
        }
        Ok(())
    }
}

fn f64_column<'b>(batch: &'b RecordBatch, column: &str, name: &Path) -> Result<&'b Float64Array> {
    let arr = batch
        .column_by_name(column)
        .and_then(|c| c.as_any().downcast_ref::<Float64Array>())
        .ok_or_else(|| Error::Column {
            path: name.to_path_buf(),
            column: column.into(),
            problem: "expected f64".into(),
        })?;
    if arr.null_count() > 0 {
        return Err(Error::Column {
            path: name.to_path_buf(),
            column: column.into(),
            problem: "has null values".into(),
        });
    }
    Ok(arr)
}

fn out_of_order(name: &Path, row: u64, n: usize, found: u32, expected: usize) -> Error {
    Error::Row {
        path: name.to_path_buf(),
        row,
        problem: format!(
            "expected grain {expected} of {n} at the same t_us as the sample's first row, found grain {found} (rows must be sorted by time, then grain)"
        ),
    }
}

fn check_time(t: f64, last: &mut f64, row: u64, name: &Path) -> Result<()> {
    if !t.is_finite() || t <= *last {
        return Err(Error::Row {
            path: name.to_path_buf(),
            row,
            problem: format!("t_us = {t} does not increase on the previous sample ({last})"),
        });
    }
    *last = t;
    Ok(())
}

struct FrameBuffer {
    n: usize,
    len: usize,
    t: f64,
    x: Vec<f64>,
    v: Vec<f64>,
}

impl FrameBuffer {
    fn new(n: usize) -> Self {
        FrameBuffer {
            n,
            len: 0,
            t: 0.0,
            x: vec![0.0; n],
            v: vec![0.0; n],
        }
    }

    fn push_row(
        &mut self,
        t: f64,
        g: u32,
        x: Option<&f64>,
        v: Option<&f64>,
        row: u64,
        name: &Path,
    ) -> Result<()> {
        if self.len == 0 {
            self.t = t;
        }
        if g as usize != self.len + 1 || t != self.t {
            return Err(out_of_order(name, row, self.n, g, self.len + 1));
        }
        if let Some(x) = x {
            self.x[self.len] = *x;
        }
        if let Some(v) = v {
            self.v[self.len] = *v;
        }
        self.len += 1;
        Ok(())
    }
}
