//! `vmax`: per sample the largest speed max_i |v_i| and the grain holding it
//! (Fig. 3; the input of the erfc fit of Eq. (4)).

use chain_io::tables::vmax::{Results, Row, Rows};
use chain_io::{Frame, RowBuffer};
use serde_json::json;

use crate::analysis::{Analysis, Needs};
use crate::error::Result;

/// The fastest grain of every sample.
#[derive(Default)]
pub struct Vmax {
    rows: Rows,
}

impl Vmax {
    pub fn new() -> Vmax {
        Vmax::default()
    }
}

/// max_i |v_i| and its 1-based grain (the lowest index on a tie).
#[inline]
pub fn fastest(v: &[f64]) -> (f64, u32) {
    let mut best = -1.0f64;
    let mut at = 0usize;
    // Branch-free selects: the fastest grain jumps around unpredictably.
    for (i, v) in v.iter().enumerate() {
        let s = v.abs();
        let gt = s > best;
        best = if gt { s } else { best };
        at = if gt { i } else { at };
    }
    (best, at as u32 + 1)
}

impl Analysis for Vmax {
    type Results = Results;

    fn name(&self) -> &'static str {
        "vmax"
    }
    fn needs(&self) -> Needs {
        Needs { x: false, v: true }
    }
    fn parameters(&self) -> serde_json::Value {
        json!({})
    }
    fn push(&mut self, frame: &Frame<'_>) -> Result<()> {
        let (vmax_mm_per_us, grain) = fastest(frame.v_mm_per_us);
        self.rows.push(Row {
            t_us: frame.t_us,
            vmax_mm_per_us,
            grain,
        });
        Ok(())
    }
    fn rows(&mut self) -> &mut dyn RowBuffer {
        &mut self.rows
    }
    fn finish(&mut self) -> Result<Results> {
        Ok(Results {})
    }
}
