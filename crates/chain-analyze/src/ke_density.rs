//! `ke-density`: per sample and grain the kinetic energy m_i v_i²/2 divided
//! by a normalising energy (Figs. 1, 2 and 9).

use chain_io::tables::ke_density::{Results, Row, Rows};
use chain_io::{Frame, RowBuffer};
use chain_physics::Chain;
use serde_json::json;

pub use chain_io::tables::ke_density::Normalize;

use crate::analysis::{Analysis, Context, Needs, RefEnergy};
use crate::error::{Error, Result};

pub struct KeDensity {
    chain: Chain,
    input: String,
    normalize: Normalize,
    stride: u64,
    e_ref: RefEnergy,
    kick_energy: f64,
    needs_x: bool,
    rows: Rows,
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
            rows: Rows::default(),
            used: None,
        })
    }
}

impl Analysis for KeDensity {
    type Results = Results;

    fn name(&self) -> &'static str {
        "ke-density"
    }
    fn needs(&self) -> Needs {
        Needs {
            x: self.needs_x,
            v: true,
        }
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
        for (i, (m, v)) in self
            .chain
            .masses()
            .iter()
            .zip(frame.v_mm_per_us)
            .enumerate()
        {
            let k = 0.5 * m * v * v;
            self.rows.push(Row {
                t_us: frame.t_us,
                grain: i as u32 + 1,
                kinetic_mg_mm2_per_us2: k,
                ke_norm: k * inv,
            });
        }
        Ok(())
    }
    fn rows(&mut self) -> &mut dyn RowBuffer {
        &mut self.rows
    }
    fn finish(&mut self) -> Result<Results> {
        Ok(Results {
            normalize: self.normalize,
            normalizing_energy_mg_mm2_per_us2: self.used,
        })
    }
}
