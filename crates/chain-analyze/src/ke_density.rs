//! `ke-density`: per sample and grain the kinetic energy m_i v_i²/2 divided
//! by a normalising energy (Figs. 1, 2 and 9).

use std::sync::Arc;

use arrow_array::{Float64Array, RecordBatch, UInt32Array};
use arrow_schema::{DataType, SchemaRef};
use chain_io::Frame;
use serde::Serialize;
use serde_json::json;

use crate::analysis::{Analysis, Context, Needs, RefEnergy, batch, schema};
use crate::error::{Error, Result};
use crate::physics::Chain;

pub const COLUMNS: [&str; 4] = ["t_us", "grain", "kinetic_mg_mm2_per_us2", "ke_norm"];

/// What the kinetic energies are divided by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Normalize {
    /// The reference total energy E_ref (Figs. 1, 2).
    Total,
    /// The energy of the initial kicks (Fig. 9).
    Kick,
}

pub struct KeDensity {
    chain: Chain,
    input: String,
    normalize: Normalize,
    stride: u64,
    e_ref: RefEnergy,
    kick_energy: f64,
    needs_x: bool,
    schema: SchemaRef,
    t: Vec<f64>,
    grain: Vec<u32>,
    ke: Vec<f64>,
    norm: Vec<f64>,
    used: Option<f64>,
}

impl KeDensity {
    pub fn new(ctx: &Context, normalize: Normalize, stride: u64) -> Result<KeDensity> {
        if stride == 0 {
            return Err(Error::option("--stride", "0: expected 1 or more"));
        }
        if normalize == Normalize::Kick
            && ctx.kick_energy.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
        {
            return Err(Error::input(
                &ctx.input,
                "--normalize kick: the run record lists no kick (chain.run.kicks is empty)",
            ));
        }
        Ok(KeDensity {
            chain: ctx.chain.clone(),
            input: ctx.input.clone(),
            normalize,
            stride,
            e_ref: RefEnergy::new(ctx),
            kick_energy: ctx.kick_energy,
            needs_x: normalize == Normalize::Total && ctx.needs_first_sample_energy(),
            schema: schema(&[
                (COLUMNS[0], DataType::Float64),
                (COLUMNS[1], DataType::UInt32),
                (COLUMNS[2], DataType::Float64),
                (COLUMNS[3], DataType::Float64),
            ]),
            t: Vec::new(),
            grain: Vec::new(),
            ke: Vec::new(),
            norm: Vec::new(),
            used: None,
        })
    }
}

impl Analysis for KeDensity {
    fn name(&self) -> &'static str {
        "ke-density"
    }
    fn needs(&self) -> Needs {
        Needs {
            x: self.needs_x,
            v: true,
        }
    }
    fn schema(&self) -> SchemaRef {
        self.schema.clone()
    }
    fn parameters(&self) -> serde_json::Value {
        json!({"normalize": self.normalize, "stride": self.stride})
    }
    fn push(&mut self, frame: &Frame<'_>) -> Result<()> {
        let e = match self.normalize {
            Normalize::Total => self.e_ref.get(&self.chain, frame, &self.input)?,
            Normalize::Kick => self.kick_energy,
        };
        self.used = Some(e);
        if !frame.index.is_multiple_of(self.stride) {
            return Ok(());
        }
        let inv = 1.0 / e;
        for (i, (m, v)) in self.chain.mass_mg.iter().zip(frame.v_mm_per_us).enumerate() {
            let k = 0.5 * m * v * v;
            self.t.push(frame.t_us);
            self.grain.push(i as u32 + 1);
            self.ke.push(k);
            self.norm.push(k * inv);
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
                Arc::new(UInt32Array::from(std::mem::take(&mut self.grain))),
                Arc::new(Float64Array::from(std::mem::take(&mut self.ke))),
                Arc::new(Float64Array::from(std::mem::take(&mut self.norm))),
            ],
        ))
    }
    fn finish(&mut self) -> Result<serde_json::Value> {
        Ok(json!({
            "normalize": self.normalize,
            "normalizing_energy_mg_mm2_per_us2": self.used,
        }))
    }
}
