//! `spectrum`: the DCT-II of v² of one grain over a time range, member by
//! member, on a frequency axis in Hz, with the components below a cut
//! removed (Fig. 10). Rows are sorted by component, then member.
//!
//! X_k = Σ_{n=0}^{L−1} s_n cos(π k (2n+1) / (2L)), s_n = v_g(t_n)², computed
//! with `rustdct` (no normalisation factor). Component k oscillates at
//! f_k = k / (2LΔt): in Hz, f_k = k·10⁶ / (2LΔt_us).

use chain_io::Frame;
use chain_io::tables::spectrum::{Results, Row, Rows};
use serde_json::json;

use crate::analysis::{Context, MemberInfo, MemberState, Needs, PerMember, TimeRange};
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

/// The spectrum of one grain, member by member.
pub type Spectrum = PerMember<SpectrumMember>;

/// One member's share of [`Spectrum`].
#[derive(Debug, Clone)]
pub struct SpectrumMember {
    input: String,
    member: u32,
    grain: u32,
    range: TimeRange,
    cut_hz: f64,
    /// Samples one member may hold: [`MAX_SAMPLES`] shared by the members.
    cap: usize,
    members: usize,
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
        let members = ctx.member_count().max(1);
        let proto = SpectrumMember {
            input: ctx.input.clone(),
            member: 0,
            grain,
            range,
            cut_hz,
            cap: MAX_SAMPLES / members,
            members,
            s: Vec::new(),
            t_first: 0.0,
            t_prev: 0.0,
            dt: None,
        };
        Ok(PerMember::from_proto(proto, Some(ctx)))
    }
}

/// One member's transform, ready to be written.
struct Transformed {
    x: Vec<f64>,
    len: usize,
    dt: f64,
    results: Results,
}

impl SpectrumMember {
    /// The DCT of the member's signal and its results (rows not written).
    fn transform(&mut self) -> Result<Transformed> {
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
            if frequency_hz(k, len, dt) < self.cut_hz {
                continue;
            }
            if peak.is_none_or(|(_, p)| xk.abs() > p) {
                peak = Some((k, xk.abs()));
            }
        }
        let results = Results {
            grain: self.grain,
            from_us: self.range.from_us,
            to_us: self.range.to_us,
            samples: len as u64,
            dt_us: dt,
            cut_hz: self.cut_hz,
            resolution_hz: frequency_hz(1, len, dt),
            peak_k: peak.map(|p| p.0 as u32),
            peak_frequency_hz: peak.map(|p| frequency_hz(p.0, len, dt)),
        };
        Ok(Transformed {
            x,
            len,
            dt,
            results,
        })
    }
}

impl MemberState for SpectrumMember {
    type Rows = Rows;
    type Results = Results;
    type Pooled = ();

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
    fn for_member(&self, _slot: usize, member: u32, _info: Option<&MemberInfo>) -> Result<Self> {
        Ok(SpectrumMember {
            member,
            ..self.clone()
        })
    }
    fn push(&mut self, frame: &Frame<'_>, _rows: &mut Rows) -> Result<()> {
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
        if self.s.len() >= self.cap {
            return Err(Error::input(
                &self.input,
                if self.members > 1 {
                    format!(
                        "more than {} samples per member in the range (the {} members share \
                         {MAX_SAMPLES}); choose a shorter one with --from-us/--to-us",
                        self.cap, self.members
                    )
                } else {
                    format!(
                        "more than {MAX_SAMPLES} samples in the range; choose a shorter one with --from-us/--to-us"
                    )
                },
            ));
        }
        self.t_prev = t;
        let v = frame.v_mm_per_us[self.grain as usize - 1];
        self.s.push(v * v);
        Ok(())
    }
    fn finish(&mut self, rows: &mut Rows) -> Result<Results> {
        let mut r = Self::finish_all(std::slice::from_mut(self), rows)?;
        Ok(r.pop().expect("one member"))
    }
    /// Component by component, every member's row (the members share the
    /// samples, so their frequencies and cut agree).
    fn finish_all(states: &mut [Self], rows: &mut Rows) -> Result<Vec<Results>> {
        let done = states
            .iter_mut()
            .map(|s| s.transform())
            .collect::<Result<Vec<_>>>()?;
        let Some(first) = done.first() else {
            return Ok(Vec::new());
        };
        let (len, dt) = (first.len, first.dt);
        if let Some(other) = done.iter().find(|d| d.len != len || d.dt != dt) {
            return Err(Error::input(
                &states[0].input,
                format!(
                    "the members' spectra differ in length ({len} and {} samples): they must share the samples",
                    other.len
                ),
            ));
        }
        let cut = states[0].cut_hz;
        for k in 0..len {
            let f = frequency_hz(k, len, dt);
            if f < cut {
                continue;
            }
            for (s, d) in states.iter().zip(&done) {
                let xk = d.x[k];
                rows.push(Row {
                    k: k as u32,
                    frequency_hz: f,
                    member: s.member,
                    dct_mm2_per_us2: xk,
                    power: xk * xk,
                });
            }
        }
        Ok(done.into_iter().map(|d| d.results).collect())
    }
}
