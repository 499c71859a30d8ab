//! `vmax`: per sample the largest speed max_i |v_i| and the grain holding it
//! (Fig. 3; the input of the erfc fit of Eq. (4)).

use std::sync::Arc;

use arrow_array::{Float64Array, RecordBatch, UInt32Array};
use arrow_schema::{DataType, SchemaRef};
use chain_io::Frame;
use serde_json::json;

use crate::analysis::{Analysis, Needs, batch, schema};
use crate::error::Result;

pub const COLUMNS: [&str; 3] = ["t_us", "vmax_mm_per_us", "grain"];

/// The fastest grain of every sample.
pub struct Vmax {
    schema: SchemaRef,
    t: Vec<f64>,
    vmax: Vec<f64>,
    grain: Vec<u32>,
}

impl Default for Vmax {
    fn default() -> Self {
        Self::new()
    }
}

impl Vmax {
    pub fn new() -> Vmax {
        Vmax {
            schema: schema(&[
                (COLUMNS[0], DataType::Float64),
                (COLUMNS[1], DataType::Float64),
                (COLUMNS[2], DataType::UInt32),
            ]),
            t: Vec::new(),
            vmax: Vec::new(),
            grain: Vec::new(),
        }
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
    fn name(&self) -> &'static str {
        "vmax"
    }
    fn needs(&self) -> Needs {
        Needs { x: false, v: true }
    }
    fn schema(&self) -> SchemaRef {
        self.schema.clone()
    }
    fn parameters(&self) -> serde_json::Value {
        json!({})
    }
    fn push(&mut self, frame: &Frame<'_>) -> Result<()> {
        let (s, g) = fastest(frame.v_mm_per_us);
        self.t.push(frame.t_us);
        self.vmax.push(s);
        self.grain.push(g);
        Ok(())
    }
    fn buffered_rows(&self) -> usize {
        self.t.len()
    }
    fn take_batch(&mut self) -> Option<RecordBatch> {
        if self.t.is_empty() {
            return None;
        }
        Some(batch(
            &self.schema,
            vec![
                Arc::new(Float64Array::from(std::mem::take(&mut self.t))),
                Arc::new(Float64Array::from(std::mem::take(&mut self.vmax))),
                Arc::new(UInt32Array::from(std::mem::take(&mut self.grain))),
            ],
        ))
    }
    fn finish(&mut self) -> Result<serde_json::Value> {
        Ok(json!({}))
    }
}
