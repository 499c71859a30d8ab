//! `contacts`: per sample the number of closed (δ > 0) grain–grain and
//! grain–wall contacts, and their mean and spread over a time range
//! (default the last 10 %) (Fig. 7a, c).

use std::sync::Arc;

use arrow_array::{Float64Array, RecordBatch, UInt32Array};
use arrow_schema::{DataType, SchemaRef};
use chain_io::Frame;
use serde_json::json;

use crate::analysis::{Analysis, Context, Needs, TimeRange, batch, schema};
use crate::error::{Error, Result};
use crate::physics::Chain;

pub const COLUMNS: [&str; 3] = ["t_us", "grain_grain", "grain_wall"];

/// Mean and population standard deviation of a stream of numbers.
#[derive(Debug, Clone, Copy, Default)]
pub struct Moments {
    n: u64,
    sum: f64,
    sum_sq: f64,
}

impl Moments {
    #[inline]
    pub fn add(&mut self, x: f64) {
        self.n += 1;
        self.sum += x;
        self.sum_sq += x * x;
    }
    pub fn count(&self) -> u64 {
        self.n
    }
    pub fn mean(&self) -> Option<f64> {
        (self.n > 0).then(|| self.sum / self.n as f64)
    }
    pub fn std(&self) -> Option<f64> {
        let m = self.mean()?;
        Some((self.sum_sq / self.n as f64 - m * m).max(0.0).sqrt())
    }
}

pub struct Contacts {
    chain: Chain,
    input: String,
    range: TimeRange,
    rows: bool,
    schema: SchemaRef,
    t: Vec<f64>,
    gg: Vec<u32>,
    gw: Vec<u32>,
    gg_m: Moments,
    gw_m: Moments,
}

impl Contacts {
    pub fn new(ctx: &Context, range: TimeRange) -> Contacts {
        Contacts {
            chain: ctx.chain.clone(),
            input: ctx.input.clone(),
            range,
            rows: true,
            schema: schema(&[
                (COLUMNS[0], DataType::Float64),
                (COLUMNS[1], DataType::UInt32),
                (COLUMNS[2], DataType::UInt32),
            ]),
            t: Vec::new(),
            gg: Vec::new(),
            gw: Vec::new(),
            gg_m: Moments::default(),
            gw_m: Moments::default(),
        }
    }

    pub fn without_rows(mut self) -> Self {
        self.rows = false;
        self
    }
}

impl Analysis for Contacts {
    fn name(&self) -> &'static str {
        "contacts"
    }
    fn needs(&self) -> Needs {
        Needs { x: true, v: false }
    }
    fn schema(&self) -> SchemaRef {
        self.schema.clone()
    }
    fn parameters(&self) -> serde_json::Value {
        json!({"from_us": self.range.from_us, "to_us": self.range.to_us})
    }
    fn push(&mut self, frame: &Frame<'_>) -> Result<()> {
        let c = self.chain.contacts(frame.x_mm);
        if self.range.contains(frame.t_us) {
            self.gg_m.add(c.grain_grain as f64);
            self.gw_m.add(c.grain_wall as f64);
        }
        if self.rows {
            self.t.push(frame.t_us);
            self.gg.push(c.grain_grain);
            self.gw.push(c.grain_wall);
        }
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
                Arc::new(UInt32Array::from(std::mem::take(&mut self.gg))),
                Arc::new(UInt32Array::from(std::mem::take(&mut self.gw))),
            ],
        ))
    }
    fn finish(&mut self) -> Result<serde_json::Value> {
        if self.gg_m.count() == 0 {
            return Err(Error::input(
                &self.input,
                format!(
                    "no sample between {} and {} µs",
                    self.range.from_us, self.range.to_us
                ),
            ));
        }
        Ok(json!({
            "from_us": self.range.from_us,
            "to_us": self.range.to_us,
            "samples": self.gg_m.count(),
            "grain_grain_mean": self.gg_m.mean(),
            "grain_grain_std": self.gg_m.std(),
            "grain_wall_mean": self.gw_m.mean(),
            "grain_wall_std": self.gw_m.std(),
        }))
    }
}
