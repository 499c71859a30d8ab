//! `spectrum`: the DCT-II of v² of one grain over a time range, on a
//! frequency axis in Hz, with the components below a cut removed (Fig. 10).
//!
//! X_k = Σ_{n=0}^{L−1} s_n cos(π k (2n+1) / (2L)), s_n = v_g(t_n)², computed
//! with `rustdct` (no normalisation factor). Component k oscillates at
//! f_k = k / (2LΔt): in Hz, f_k = k·10⁶ / (2LΔt_us).

use chain_io::tables::spectrum::{Results, Row, Rows};
use chain_io::{Frame, RowBuffer};
use serde_json::json;

use crate::analysis::{Analysis, Context, Needs, TimeRange};
use crate::error::{Error, Result};

/// Most samples one spectrum may hold (2²³ = 8 388 608: 64 MiB of f64, and
/// about 4 times that in FFT buffers, so the whole stays well under 1 GB).
pub const MAX_SAMPLES: usize = 1 << 23;

/// The DCT-II of `signal` (no normalisation): X_k = Σ s_n cos(πk(2n+1)/(2L)).
pub fn dct2(signal: &[f64]) -> Vec<f64> {
    let mut buf = signal.to_vec();
    if buf.is_empty() {
        return buf;
    }
    let mut planner = rustdct::DctPlanner::new();
    planner.plan_dct2(buf.len()).process_dct2(&mut buf);
    buf
}

/// Frequency in Hz of DCT-II component `k` of `len` samples `dt_us` apart.
pub fn frequency_hz(k: usize, len: usize, dt_us: f64) -> f64 {
    k as f64 * 1e6 / (2.0 * len as f64 * dt_us)
}

pub struct Spectrum {
    input: String,
    grain: u32,
    range: TimeRange,
    cut_hz: f64,
    rows: Rows,
    s: Vec<f64>,
    t_first: f64,
    t_prev: f64,
    dt: Option<f64>,
}

impl Spectrum {
    pub fn new(ctx: &Context, grain: u32, range: TimeRange, cut_hz: f64) -> Result<Spectrum> {
        if grain == 0 || grain as usize > ctx.chain.len() {
            return Err(Error::input(
                &ctx.input,
                format!(
                    "--grain {grain} is out of range: the chain has grains 1 to {}",
                    ctx.chain.len()
                ),
            ));
        }
        if !(cut_hz.is_finite() && cut_hz >= 0.0) {
            return Err(Error::option(
                "--cut-hz",
                format!("{cut_hz}: expected a frequency ≥ 0 in Hz"),
            ));
        }
        Ok(Spectrum {
            input: ctx.input.clone(),
            grain,
            range,
            cut_hz,
            rows: Rows::default(),
            s: Vec::new(),
            t_first: 0.0,
            t_prev: 0.0,
            dt: None,
        })
    }
}

impl Analysis for Spectrum {
    type Results = Results;

    fn name(&self) -> &'static str {
        "spectrum"
    }
    fn needs(&self) -> Needs {
        Needs { x: false, v: true }
    }
    fn parameters(&self) -> serde_json::Value {
        json!({"grain": self.grain, "from_us": self.range.from_us, "to_us": self.range.to_us,
               "cut_hz": self.cut_hz, "signal": "v^2", "transform": "DCT-II, unnormalised"})
    }
    fn push(&mut self, frame: &Frame<'_>) -> Result<()> {
        let t = frame.t_us;
        if !self.range.contains(t) {
            return Ok(());
        }
        match (self.s.len(), self.dt) {
            (0, _) => self.t_first = t,
            (1, _) => self.dt = Some(t - self.t_prev),
            (_, Some(dt)) if ((t - self.t_prev) - dt).abs() > 1e-6 * dt => {
                return Err(Error::input(
                    &self.input,
                    format!(
                        "sample at t = {t} µs is {} µs after the previous one, expected {dt} µs: the spectrum needs uniform samples",
                        t - self.t_prev
                    ),
                ));
            }
            _ => {}
        }
        if self.s.len() >= MAX_SAMPLES {
            return Err(Error::input(
                &self.input,
                format!(
                    "more than {MAX_SAMPLES} samples in the range; choose a shorter one with --from-us/--to-us"
                ),
            ));
        }
        self.t_prev = t;
        let v = frame.v_mm_per_us[self.grain as usize - 1];
        self.s.push(v * v);
        Ok(())
    }
    fn rows(&mut self) -> &mut dyn RowBuffer {
        &mut self.rows
    }
    fn finish(&mut self) -> Result<Results> {
        let len = self.s.len();
        if self.dt.is_none() || len < 2 {
            return Err(Error::input(
                &self.input,
                format!(
                    "{len} sample(s) between {} and {} µs; a spectrum needs at least 2",
                    self.range.from_us, self.range.to_us
                ),
            ));
        }
        // The mean spacing from first to last (uniform, checked above).
        let dt = (self.t_prev - self.t_first) / (len - 1) as f64;
        let x = dct2(&std::mem::take(&mut self.s));
        let mut peak: Option<(usize, f64)> = None;
        for (k, &xk) in x.iter().enumerate() {
            let f = frequency_hz(k, len, dt);
            if f < self.cut_hz {
                continue;
            }
            if peak.is_none_or(|(_, p)| xk.abs() > p) {
                peak = Some((k, xk.abs()));
            }
            self.rows.push(Row {
                k: k as u32,
                frequency_hz: f,
                dct_mm2_per_us2: xk,
                power: xk * xk,
            });
        }
        Ok(Results {
            grain: self.grain,
            from_us: self.range.from_us,
            to_us: self.range.to_us,
            samples: len as u64,
            dt_us: dt,
            cut_hz: self.cut_hz,
            resolution_hz: frequency_hz(1, len, dt),
            peak_k: peak.map(|p| p.0 as u32),
            peak_frequency_hz: peak.map(|p| frequency_hz(p.0, len, dt)),
        })
    }
}
