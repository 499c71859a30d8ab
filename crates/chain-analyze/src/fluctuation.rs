//! `fluctuation`: σ_K of Eq. (5) over consecutive windows of τ, with ⟨K⟩_v
//! the virial value 5/9·E_ref (not the window mean), and κ(t_M) of Eq. (6),
//! the running mean of σ_K (Fig. 5).
//!
//! Window m holds the samples with t_m ≤ t < t_m + τ, t_m = t_0 + (m−1)τ;
//! a window is complete once a sample at or past its end arrives, or, for
//! the last one, when its last sample is within one sample interval of its
//! end; a last window shorter than that is dropped.

use std::sync::Arc;

use arrow_array::{Float64Array, RecordBatch, UInt64Array};
use arrow_schema::{DataType, SchemaRef};
use chain_io::Frame;
use serde_json::json;

use crate::analysis::{Analysis, Context, Needs, RefEnergy, batch, schema};
use crate::error::{Error, Result};
use crate::physics::{Chain, VIRIAL_KINETIC_FRACTION};

pub const COLUMNS: [&str; 6] = [
    "window",
    "t_start_us",
    "t_end_us",
    "samples",
    "sigma_k",
    "kappa",
];

pub struct Fluctuation {
    chain: Chain,
    input: String,
    tau_us: f64,
    e_ref: RefEnergy,
    needs_x: bool,
    rows: bool,
    schema: SchemaRef,
    t0: Option<f64>,
    /// Index (0-based) of the window being filled.
    current: u64,
    n: u64,
    sum_sq: f64,
    k_virial: f64,
    windows: u64,
    sum_sigma: f64,
    last_kappa: Option<f64>,
    last_t: f64,
    sample_every_us: f64,
    window: Vec<u64>,
    start: Vec<f64>,
    end: Vec<f64>,
    count: Vec<u64>,
    sigma: Vec<f64>,
    kappa: Vec<f64>,
}

impl Fluctuation {
    pub fn new(ctx: &Context, tau_us: f64) -> Result<Fluctuation> {
        if !(tau_us.is_finite() && tau_us > 0.0) {
            return Err(Error::option(
                "--tau-us",
                format!("{tau_us}: expected a positive number of µs"),
            ));
        }
        Ok(Fluctuation {
            chain: ctx.chain.clone(),
            input: ctx.input.clone(),
            tau_us,
            e_ref: RefEnergy::new(ctx),
            needs_x: ctx.needs_first_sample_energy(),
            rows: true,
            schema: schema(&[
                (COLUMNS[0], DataType::UInt64),
                (COLUMNS[1], DataType::Float64),
                (COLUMNS[2], DataType::Float64),
                (COLUMNS[3], DataType::UInt64),
                (COLUMNS[4], DataType::Float64),
                (COLUMNS[5], DataType::Float64),
            ]),
            t0: None,
            current: 0,
            n: 0,
            sum_sq: 0.0,
            k_virial: 0.0,
            windows: 0,
            sum_sigma: 0.0,
            last_kappa: None,
            last_t: f64::NEG_INFINITY,
            sample_every_us: ctx.sample_every_us,
            window: Vec::new(),
            start: Vec::new(),
            end: Vec::new(),
            count: Vec::new(),
            sigma: Vec::new(),
            kappa: Vec::new(),
        })
    }

    pub fn without_rows(mut self) -> Self {
        self.rows = false;
        self
    }

    fn close_window(&mut self) {
        if self.n == 0 {
            return;
        }
        let t0 = self.t0.unwrap_or(0.0);
        let sigma = (self.sum_sq / self.n as f64).sqrt() / self.k_virial;
        self.windows += 1;
        self.sum_sigma += sigma;
        let kappa = self.sum_sigma / self.windows as f64;
        self.last_kappa = Some(kappa);
        if self.rows {
            self.window.push(self.current + 1);
            self.start.push(t0 + self.current as f64 * self.tau_us);
            self.end.push(t0 + (self.current + 1) as f64 * self.tau_us);
            self.count.push(self.n);
            self.sigma.push(sigma);
            self.kappa.push(kappa);
        }
        self.n = 0;
        self.sum_sq = 0.0;
    }
}

impl Analysis for Fluctuation {
    fn name(&self) -> &'static str {
        "fluctuation"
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
        json!({"tau_us": self.tau_us})
    }
    fn push(&mut self, frame: &Frame<'_>) -> Result<()> {
        let e = self.e_ref.get(&self.chain, frame, &self.input)?;
        self.k_virial = VIRIAL_KINETIC_FRACTION * e;
        let t0 = *self.t0.get_or_insert(frame.t_us);
        // Rounding margin so that t = t_0 + mτ opens window m+1 exactly.
        let idx = ((frame.t_us - t0) / self.tau_us + 1e-9).floor() as u64;
        if idx != self.current {
            // A sample at or past the end: the current window is complete.
            self.close_window();
            self.current = idx;
        }
        let d = self.chain.kinetic(frame.v_mm_per_us) - self.k_virial;
        self.sum_sq += d * d;
        self.n += 1;
        self.last_t = frame.t_us;
        Ok(())
    }
    fn buffered_rows(&self) -> usize {
        self.window.len()
    }
    fn take_batch(&mut self) -> Option<RecordBatch> {
        if self.window.is_empty() {
            return None;
        }
        Some(batch(
            &self.schema,
            vec![
                Arc::new(UInt64Array::from(std::mem::take(&mut self.window))),
                Arc::new(Float64Array::from(std::mem::take(&mut self.start))),
                Arc::new(Float64Array::from(std::mem::take(&mut self.end))),
                Arc::new(UInt64Array::from(std::mem::take(&mut self.count))),
                Arc::new(Float64Array::from(std::mem::take(&mut self.sigma))),
                Arc::new(Float64Array::from(std::mem::take(&mut self.kappa))),
            ],
        ))
    }
    fn finish(&mut self) -> Result<serde_json::Value> {
        // The open window counts if its samples reach its end (the next
        // sample would open the following window); else it is dropped.
        if let Some(t0) = self.t0 {
            let end = t0 + (self.current + 1) as f64 * self.tau_us;
            let dt = self.sample_every_us.max(0.0);
            if self.n > 0 && dt > 0.0 && self.last_t + dt >= end - 1e-9 * (1.0 + end.abs()) {
                self.close_window();
            }
        }
        Ok(json!({
            "tau_us": self.tau_us,
            "windows": self.windows,
            "k_virial_mg_mm2_per_us2": self.e_ref.value().map(|e| VIRIAL_KINETIC_FRACTION * e),
            "kappa_final": self.last_kappa,
        }))
    }
}
