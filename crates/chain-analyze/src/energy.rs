//! `energy`: per sample K, V (walls included), E, the relative energy error
//! and K/E. Over a long run the time average of K/E must come out as 5/9,
//! the virial share for a potential of degree 5/2.

use chain_io::tables::energy::{Results, Row, Rows};
use chain_io::{Frame, RowBuffer};
use chain_physics::Chain;
use chain_physics::equilibrium::VIRIAL_KINETIC_FRACTION;
use serde_json::json;

use crate::analysis::{Analysis, Context, Needs, RefEnergy};
use crate::error::Result;

/// Energy bookkeeping over a trajectory.
pub struct Energy {
    chain: Chain,
    input: String,
    e_ref: RefEnergy,
    reported: Option<f64>,
    keep_rows: bool,
    rows: Rows,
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
            keep_rows: true,
            rows: Rows::default(),
            samples: 0,
            sum_fraction: 0.0,
            max_abs_err: 0.0,
        }
    }

    /// Results only, no table rows (for `summary`).
    pub fn without_rows(mut self) -> Self {
        self.keep_rows = false;
        self
    }
}

impl Analysis for Energy {
    type Results = Results;

    fn name(&self) -> &'static str {
        "energy"
    }
    fn needs(&self) -> Needs {
        Needs { x: true, v: true }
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
        if self.keep_rows {
            self.rows.push(Row {
                t_us: frame.t_us,
                kinetic_mg_mm2_per_us2: k,
                potential_mg_mm2_per_us2: v,
                total_mg_mm2_per_us2: e,
                rel_energy_error: err,
                kinetic_fraction: frac,
            });
        }
        Ok(())
    }

    fn rows(&mut self) -> &mut dyn RowBuffer {
        &mut self.rows
    }

    fn finish(&mut self) -> Result<Results> {
        Ok(Results {
            samples: self.samples,
            e_ref_mg_mm2_per_us2: self.e_ref.value(),
            max_abs_rel_energy_error: self.max_abs_err,
            reported_max_rel_energy_error: self.reported,
            mean_kinetic_fraction: (self.samples > 0)
                .then(|| self.sum_fraction / self.samples as f64),
            virial_kinetic_fraction: VIRIAL_KINETIC_FRACTION,
        })
    }
}
