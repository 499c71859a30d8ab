//! `fluctuation`: σ_K of Eq. (5) over consecutive windows of τ, with ⟨K⟩_v
//! the virial value 5/9·E_ref (not the window mean), and κ(t_M) of Eq. (6),
//! the running mean of σ_K (Fig. 5).
//!
//! Window m holds the samples with t_m ≤ t < t_m + τ, t_m = t_0 + (m−1)τ;
//! a window is complete once a sample at or past its end arrives, or, for
//! the last one, when its last sample is within one sample interval of its
//! end; a last window shorter than that is dropped.

use chain_io::tables::fluctuation::{Results, Row, Rows};
use chain_io::{Frame, RowBuffer};
use chain_physics::Chain;
use chain_physics::equilibrium::VIRIAL_KINETIC_FRACTION;
use serde_json::json;

use crate::analysis::{Analysis, Context, Needs, RefEnergy};
use crate::error::{Error, Result};

pub struct Fluctuation {
    chain: Chain,
    input: String,
    tau_us: f64,
    e_ref: RefEnergy,
    needs_x: bool,
    keep_rows: bool,
    rows: Rows,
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
            keep_rows: true,
            rows: Rows::default(),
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
        })
    }

    /// Results only, no table rows (for `summary`).
    pub fn without_rows(mut self) -> Self {
        self.keep_rows = false;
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
        if self.keep_rows {
            self.rows.push(Row {
                window: self.current + 1,
                t_start_us: t0 + self.current as f64 * self.tau_us,
                t_end_us: t0 + (self.current + 1) as f64 * self.tau_us,
                samples: self.n,
                sigma_k: sigma,
                kappa,
            });
        }
        self.n = 0;
        self.sum_sq = 0.0;
    }
}

impl Analysis for Fluctuation {
    type Results = Results;

    fn name(&self) -> &'static str {
        "fluctuation"
    }
    fn needs(&self) -> Needs {
        Needs {
            x: self.needs_x,
            v: true,
        }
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
    fn rows(&mut self) -> &mut dyn RowBuffer {
        &mut self.rows
    }
    fn finish(&mut self) -> Result<Results> {
        // The open window counts if its samples reach its end (the next
        // sample would open the following window); else it is dropped.
        if let Some(t0) = self.t0 {
            let end = t0 + (self.current + 1) as f64 * self.tau_us;
            let dt = self.sample_every_us.max(0.0);
            if self.n > 0 && dt > 0.0 && self.last_t + dt >= end - 1e-9 * (1.0 + end.abs()) {
                self.close_window();
            }
        }
        Ok(Results {
            tau_us: self.tau_us,
            windows: self.windows,
            k_virial_mg_mm2_per_us2: self.e_ref.value().map(|e| VIRIAL_KINETIC_FRACTION * e),
            kappa_final: self.last_kappa,
        })
    }
}
