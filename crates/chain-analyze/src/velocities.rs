//! `velocities`: the distribution of grain velocities over a time range
//! (default the last 10 % of the run) as a normalised histogram, and
//! ⟨Σ m v²/2⟩ over the range (Fig. 6).
//!
//! Different masses: with [`Scale::Mass`] every velocity is mapped to
//! u_i = v_i·sqrt(m_i/m_ref), m_ref the mean grain mass. At temperature T each
//! v_i is Gaussian with variance k_BT/m_i, so each u_i has variance
//! k_BT/m_ref: one Maxwell–Boltzmann curve fits the whole chain, and
//! k_BT = m_ref·⟨u²⟩. For equal masses u = v exactly.
//!
//! Memory: the values of the range are kept (8 bytes each) so the bins can
//! span exactly ±max|u|; past [`MAX_KEPT`] values the span is frozen at 1.25
//! times the largest |u| seen so far, later values are binned directly and
//! those outside are counted in the result's `outside`. `--v-max` fixes the
//! span from the start (nothing is kept).

use chain_io::tables::velocities::{Results, Row, Rows};
use chain_io::{Frame, RowBuffer};
use chain_physics::Chain;
use serde_json::json;

pub use chain_io::tables::velocities::Scale;

use crate::analysis::{Analysis, Context, Needs, TimeRange};
use crate::error::{Error, Result};

/// Values kept in memory before the bin span is frozen (128 MiB).
pub const MAX_KEPT: usize = 1 << 24;

pub struct Velocities {
    input: String,
    chain: Chain,
    range: TimeRange,
    bins: usize,
    scale: Scale,
    v_max_opt: Option<f64>,
    factor: Vec<f64>,
    mass_ref: f64,
    rows: Rows,
    kept: Vec<f64>,
    keep_limit: usize,
    span: Option<f64>,
    counts: Vec<u64>,
    outside: u64,
    max_abs: f64,
    samples: u64,
    values: u64,
    sum_k: f64,
    sum_u2: f64,
}

impl Velocities {
    pub fn new(
        ctx: &Context,
        range: TimeRange,
        bins: usize,
        scale: Scale,
        v_max: Option<f64>,
    ) -> Result<Velocities> {
        if bins == 0 {
            return Err(Error::option("--bins", "0: expected 1 or more"));
        }
        if let Some(v) = v_max
            && !(v.is_finite() && v > 0.0)
        {
            return Err(Error::option(
                "--v-max",
                format!("{v}: expected a positive speed in mm/µs"),
            ));
        }
        let chain = &ctx.chain;
        let mass_ref = chain.mean_mass();
        let factor = chain
            .masses()
            .iter()
            .map(|m| match scale {
                Scale::Mass => (m / mass_ref).sqrt(),
                Scale::None => 1.0,
            })
            .collect();
        Ok(Velocities {
            input: ctx.input.clone(),
            chain: chain.clone(),
            range,
            bins,
            scale,
            v_max_opt: v_max,
            factor,
            mass_ref,
            rows: Rows::default(),
            kept: Vec::new(),
            keep_limit: MAX_KEPT,
            span: v_max,
            counts: vec![0; bins],
            outside: 0,
            max_abs: 0.0,
            samples: 0,
            values: 0,
            sum_k: 0.0,
            sum_u2: 0.0,
        })
    }

    /// Keep at most `limit` values before freezing the span (default
    /// [`MAX_KEPT`]).
    pub fn with_keep_limit(mut self, limit: usize) -> Self {
        self.keep_limit = limit.max(1);
        self
    }

    #[inline]
    fn bin(&mut self, u: f64, span: f64) {
        let w = 2.0 * span / self.bins as f64;
        let i = ((u + span) / w).floor();
        if i >= 0.0 && u <= span {
            let i = (i as usize).min(self.bins - 1);
            self.counts[i] += 1;
        } else {
            self.outside += 1;
        }
    }
}

impl Analysis for Velocities {
    type Results = Results;

    fn name(&self) -> &'static str {
        "velocities"
    }
    fn needs(&self) -> Needs {
        Needs { x: false, v: true }
    }
    fn parameters(&self) -> serde_json::Value {
        json!({"from_us": self.range.from_us, "to_us": self.range.to_us, "bins": self.bins,
               "scale": self.scale, "v_max_mm_per_us": self.v_max_opt})
    }
    fn push(&mut self, frame: &Frame<'_>) -> Result<()> {
        if !self.range.contains(frame.t_us) {
            return Ok(());
        }
        self.samples += 1;
        for i in 0..frame.v_mm_per_us.len() {
            let u = frame.v_mm_per_us[i] * self.factor[i];
            self.sum_u2 += u * u;
            self.max_abs = self.max_abs.max(u.abs());
            match self.span {
                Some(s) => self.bin(u, s),
                None => self.kept.push(u),
            }
        }
        self.values += frame.v_mm_per_us.len() as u64;
        self.sum_k += self.chain.kinetic(frame.v_mm_per_us);
        if self.span.is_none() && self.kept.len() >= self.keep_limit {
            let s = 1.25 * self.max_abs.max(f64::MIN_POSITIVE);
            self.span = Some(s);
            for u in std::mem::take(&mut self.kept) {
                self.bin(u, s);
            }
        }
        Ok(())
    }
    fn rows(&mut self) -> &mut dyn RowBuffer {
        &mut self.rows
    }
    fn finish(&mut self) -> Result<Results> {
        if self.samples == 0 {
            return Err(Error::input(
                &self.input,
                format!(
                    "no sample between {} and {} µs",
                    self.range.from_us, self.range.to_us
                ),
            ));
        }
        let span = match self.span {
            Some(s) => s,
            None => {
                // All speeds 0 still need a positive span.
                let s = if self.max_abs > 0.0 {
                    self.max_abs
                } else {
                    1.0
                };
                for u in std::mem::take(&mut self.kept) {
                    self.bin(u, s);
                }
                s
            }
        };
        let w = 2.0 * span / self.bins as f64;
        let total = self.values as f64;
        let mean_k = self.sum_k / self.samples as f64;
        for (i, &count) in self.counts.iter().enumerate() {
            self.rows.push(Row {
                bin: i as u32,
                v_lo_mm_per_us: -span + i as f64 * w,
                v_hi_mm_per_us: -span + (i + 1) as f64 * w,
                v_mid_mm_per_us: -span + (i as f64 + 0.5) * w,
                count,
                density_per_mm_per_us: count as f64 / (total * w),
                mass_ref_mg: self.mass_ref,
                mean_kinetic_mg_mm2_per_us2: mean_k,
            });
        }
        Ok(Results {
            from_us: self.range.from_us,
            to_us: self.range.to_us,
            samples: self.samples,
            values: self.values,
            outside: self.outside,
            span_mm_per_us: span,
            scale: self.scale,
            mass_ref_mg: self.mass_ref,
            mean_kinetic_mg_mm2_per_us2: mean_k,
            mean_u2_mm2_per_us2: self.sum_u2 / total,
        })
    }
}
