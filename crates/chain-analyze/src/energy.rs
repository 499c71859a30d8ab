//! `energy`: per sample K, V (walls included), E, the relative energy error
//! and K/E. Over a long run the time average of K/E must come out as 5/9,
//! the virial share for a potential of degree 5/2.

use std::sync::Arc;

use arrow_array::{Float64Array, RecordBatch};
use arrow_schema::{DataType, SchemaRef};
use chain_io::Frame;
use serde_json::json;

use crate::analysis::{Analysis, Context, Needs, RefEnergy, batch, schema};
use crate::error::Result;
use crate::physics::{Chain, VIRIAL_KINETIC_FRACTION};

pub const COLUMNS: [&str; 6] = [
    "t_us",
    "kinetic_mg_mm2_per_us2",
    "potential_mg_mm2_per_us2",
    "total_mg_mm2_per_us2",
    "rel_energy_error",
    "kinetic_fraction",
];

/// Energy bookkeeping over a trajectory.
pub struct Energy {
    chain: Chain,
    input: String,
    e_ref: RefEnergy,
    reported: Option<f64>,
    rows: bool,
    schema: SchemaRef,
    cols: [Vec<f64>; 6],
    samples: u64,
    sum_fraction: f64,
    max_abs_err: f64,
}

impl Energy {
    /// `reported`: the simulator's `summary.max_rel_energy_error`.
    pub fn new(ctx: &Context, reported: Option<f64>) -> Energy {
        Energy {
            chain: ctx.chain.clone(),
            input: ctx.input.clone(),
            e_ref: RefEnergy::new(ctx),
            reported,
            rows: true,
            schema: schema(&COLUMNS.map(|c| (c, DataType::Float64))),
            cols: Default::default(),
            samples: 0,
            sum_fraction: 0.0,
            max_abs_err: 0.0,
        }
    }

    /// Results only, no table rows (for `summary`).
    pub fn without_rows(mut self) -> Self {
        self.rows = false;
        self
    }
}

impl Analysis for Energy {
    fn name(&self) -> &'static str {
        "energy"
    }
    fn needs(&self) -> Needs {
        Needs { x: true, v: true }
    }
    fn schema(&self) -> SchemaRef {
        self.schema.clone()
    }
    fn parameters(&self) -> serde_json::Value {
        json!({})
    }

    fn push(&mut self, frame: &Frame<'_>) -> Result<()> {
        let e0 = self.e_ref.get(&self.chain, frame, &self.input)?;
        let k = self.chain.kinetic(frame.v_mm_per_us);
        let v = self.chain.potential(frame.x_mm);
        let e = k + v;
        let err = (e - e0) / e0;
        let frac = k / e;
        self.samples += 1;
        self.sum_fraction += frac;
        self.max_abs_err = self.max_abs_err.max(err.abs());
        if self.rows {
            for (c, val) in self.cols.iter_mut().zip([frame.t_us, k, v, e, err, frac]) {
                c.push(val);
            }
        }
        Ok(())
    }

    fn buffered_rows(&self) -> usize {
        self.cols[0].len()
    }

    fn take_batch(&mut self) -> Option<RecordBatch> {
        if self.cols[0].is_empty() {
            return None;
        }
        let cols = self
            .cols
            .iter_mut()
            .map(|c| Arc::new(Float64Array::from(std::mem::take(c))) as _)
            .collect();
        Some(batch(&self.schema, cols))
    }

    fn finish(&mut self) -> Result<serde_json::Value> {
        Ok(json!({
            "samples": self.samples,
            "e_ref_mg_mm2_per_us2": self.e_ref.value(),
            "max_abs_rel_energy_error": self.max_abs_err,
            "reported_max_rel_energy_error": self.reported,
            "mean_kinetic_fraction": if self.samples > 0 { Some(self.sum_fraction / self.samples as f64) } else { None },
            "virial_kinetic_fraction": VIRIAL_KINETIC_FRACTION,
        }))
    }
}
