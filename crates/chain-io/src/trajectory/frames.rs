//! Record batches to frames: each batch's columns decoded and checked
//! (types, no nulls, finite values), its rows grouped into frames of
//! grains 1..=N, and the frame that straddles two batches carried to the
//! next, each frame's per-frame values the same on all its rows.

use std::path::{Path, PathBuf};

use arrow_array::{Array, Float64Array, RecordBatch, UInt32Array};

use super::order::Order;
use super::reader::Frame;
use super::{FRAME_SCALARS, FrameColumns, FrameScalars, GRAIN, MEMBER, T_US, V_MM_PER_US, X_MM};
use crate::error::{Error, Result};

/// One batch's columns, decoded: x, v and the per-frame values checked
/// finite ([`finite_column`]), t, grain and member free of nulls.
pub(super) struct BatchColumns<'b> {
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
    pub(super) fn decode(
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
///
/// [`TrajectoryReader::for_each_frame`]: super::TrajectoryReader::for_each_frame
pub(super) struct FrameCursor {
    /// N, the rows of one frame.
    pub(super) n: usize,
    pub(super) name: PathBuf,
    pub(super) order: Order,
    pub(super) carry: FrameBuffer,
    /// The carried frame's per-frame values, once a row gave them.
    pub(super) carry_w: FrameScalars,
    /// File rows read so far.
    pub(super) row: u64,
    pub(super) need_x: bool,
    pub(super) need_v: bool,
}

impl FrameCursor {
    /// Finishes the frame carried over from the previous batch with the
    /// first rows of `c`, handing it to `f` once whole; returns the row of
    /// `c` after them.
    pub(super) fn finish_carried<F>(&mut self, c: &BatchColumns<'_>, f: &mut F) -> Result<usize>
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
                    |chain| chain.energy(&carry.x, &carry.v),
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
                    energies: None,
                })?;
                self.carry.len = 0;
            }
        }
        Ok(start)
    }

    /// Hands `f` every whole frame of `c` from row `start` on, lent from
    /// the batch without a copy; returns the row of `c` after them.
    pub(super) fn whole_frames<F>(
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
            let (index, slot) = self
                .order
                .next(t0, m0, |chain| chain.energy(xs, vs), *row)?;
            f(Frame {
                index,
                t_us: t0,
                member: m0,
                slot,
                x_mm: if self.need_x { xs } else { &[] },
                v_mm_per_us: if self.need_v { vs } else { &[] },
                scalars: frame_w,
                energies: None,
            })?;
            start += n;
            *row += n as u64;
        }
        Ok(start)
    }

    /// Carries the rows of `c` from `start` on: the start of a frame that
    /// goes on in the next batch.
    pub(super) fn carry_rest(&mut self, c: &BatchColumns<'_>, start: usize) -> Result<()> {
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
    pub(super) fn finish(self) -> Result<()> {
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

pub(super) fn f64_column<'b>(
    batch: &'b RecordBatch,
    column: &str,
    name: &Path,
) -> Result<&'b Float64Array> {
    typed_column(batch, column, name, "expected f64")
}

pub(super) fn u32_column<'b>(
    batch: &'b RecordBatch,
    column: &str,
    name: &Path,
) -> Result<&'b UInt32Array> {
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

/// An f64 column whose values are all finite (a NaN or ±inf position,
/// velocity, per-frame value or energy is refused, naming its column and
/// row: no analysis may take a blown-up state for a quiet one).
pub(super) fn finite_column<'b>(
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
                "{column} = {}: every value of a trajectory must be finite",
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

pub(super) struct FrameBuffer {
    n: usize,
    len: usize,
    t: f64,
    member: u32,
    x: Vec<f64>,
    v: Vec<f64>,
}

impl FrameBuffer {
    pub(super) fn new(n: usize) -> Self {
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
