//! `contacts`: per sample the number of closed (δ > 0) grain–grain and
//! grain–wall contacts, and their mean and spread over a time range
//! (default the last 10 %) (Fig. 7a, c).

use chain_io::tables::contacts::{Results, Row, Rows};
use chain_io::{Frame, RowBuffer};
use chain_physics::Chain;
use serde_json::json;

use crate::analysis::{Analysis, Context, Needs, TimeRange};
use crate::error::{Error, Result};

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
    keep_rows: bool,
    rows: Rows,
    gg_m: Moments,
    gw_m: Moments,
}

impl Contacts {
    pub fn new(ctx: &Context, range: TimeRange) -> Contacts {
        Contacts {
            chain: ctx.chain.clone(),
            input: ctx.input.clone(),
            range,
            keep_rows: true,
            rows: Rows::default(),
            gg_m: Moments::default(),
            gw_m: Moments::default(),
        }
    }

    /// Results only, no table rows (for `summary`).
    pub fn without_rows(mut self) -> Self {
        self.keep_rows = false;
        self
    }
}

impl Analysis for Contacts {
    type Results = Results;

    fn name(&self) -> &'static str {
        "contacts"
    }
    fn needs(&self) -> Needs {
        Needs { x: true, v: false }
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
        if self.keep_rows {
            self.rows.push(Row {
                t_us: frame.t_us,
                grain_grain: c.grain_grain,
                grain_wall: c.grain_wall,
            });
        }
        Ok(())
    }
    fn rows(&mut self) -> &mut dyn RowBuffer {
        &mut self.rows
    }
    fn finish(&mut self) -> Result<Results> {
        let (Some(gg_mean), Some(gg_std), Some(gw_mean), Some(gw_std)) = (
            self.gg_m.mean(),
            self.gg_m.std(),
            self.gw_m.mean(),
            self.gw_m.std(),
        ) else {
            return Err(Error::input(
                &self.input,
                format!(
                    "no sample between {} and {} µs",
                    self.range.from_us, self.range.to_us
                ),
            ));
        };
        Ok(Results {
            from_us: self.range.from_us,
            to_us: self.range.to_us,
            samples: self.gg_m.count(),
            grain_grain_mean: gg_mean,
            grain_grain_std: gg_std,
            grain_wall_mean: gw_mean,
            grain_wall_std: gw_std,
        })
    }
}
