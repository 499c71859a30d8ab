//! `spectrum`: the DCT-II of v² of one grain over a time range, member by
//! member, on a frequency axis in Hz, with the components below a cut
//! removed (Fig. 10). Rows are sorted by component, then member.
//!
//! X_k = Σ_{n=0}^{L−1} s_n cos(π k (2n+1) / (2L)), s_n = v_g(t_n)², computed
//! with `rustdct` (no normalisation factor). Component k oscillates at
//! f_k = k / (2LΔt): in Hz, f_k = k·10⁶ / (2LΔt_us).

use chain_io::Frame;
use chain_io::tables::spectrum::{Band, Results, Row, Rows};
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

/// The default band threshold: a fraction of the largest smoothed power.
pub const BAND_FRACTION: f64 = 0.2;
/// The default width of the smoothing of the power, Hz.
pub const SMOOTH_HZ: f64 = 200.0;

/// The bands of a power spectrum: `power[j]` at frequency `f0 + j·df`, smoothed
/// by a centred moving average of `window` components (fewer at the edges);
/// a band is a maximal run of components whose smoothed power exceeds
/// `fraction` × the largest smoothed power, at least `window` components
/// wide (a narrower run only grazes the threshold: the smoothing does not
/// resolve it; these are counted, not returned). Each band's
/// `power_fraction` is its share of the sum of the (unsmoothed) `power`.
pub fn bands(power: &[f64], f0: f64, df: f64, window: usize, fraction: f64) -> (Vec<Band>, u64) {
    let n = power.len();
    if n == 0 {
        return (Vec::new(), 0);
    }
    let half = window.max(1) / 2;
    let mut prefix = Vec::with_capacity(n + 1);
    prefix.push(0.0);
    for p in power {
        prefix.push(prefix.last().unwrap() + p);
    }
    let smooth: Vec<f64> = (0..n)
        .map(|j| {
            let (lo, hi) = (j.saturating_sub(half), (j + half + 1).min(n));
            (prefix[hi] - prefix[lo]) / (hi - lo) as f64
        })
        .collect();
    let total = prefix[n];
    let top = smooth.iter().copied().fold(0.0, f64::max);
    // Not a finite positive spectrum (a NaN or infinite speed): no bands.
    if !(top > 0.0 && top.is_finite() && total > 0.0 && total.is_finite()) {
        return (Vec::new(), 0);
    }
    let mut narrow = 0;
    let threshold = fraction * top;
    let mut out = Vec::new();
    let mut j = 0;
    while j < n {
        // A NaN is never above, so the scan always moves on.
        if smooth[j].is_nan() || smooth[j] <= threshold {
            j += 1;
            continue;
        }
        let start = j;
        let mut peak = j;
        while j < n && smooth[j] > threshold {
            if smooth[j] > smooth[peak] {
                peak = j;
            }
            j += 1;
        }
        if j - start < window {
            narrow += 1;
            continue;
        }
        let sum: f64 = power[start..j].iter().sum();
        out.push(Band {
            lo_hz: f0 + start as f64 * df,
            hi_hz: f0 + (j - 1) as f64 * df,
            peak_hz: f0 + peak as f64 * df,
            power_fraction: sum / total,
        });
    }
    (out, narrow)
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
    band_fraction: f64,
    smooth_hz: f64,
    /// Samples one member may hold: [`MAX_SAMPLES`] shared by the members.
    cap: usize,
    members: usize,
    s: Vec<f64>,
    t_first: f64,
    t_prev: f64,
    dt: Option<f64>,
}

impl Spectrum {
    /// The DCT-II of v² of `grain` (1-based) over `range`, components
    /// below `cut_hz` removed.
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
            band_fraction: BAND_FRACTION,
            smooth_hz: SMOOTH_HZ,
            cap: MAX_SAMPLES / members,
            members,
            s: Vec::new(),
            t_first: 0.0,
            t_prev: 0.0,
            dt: None,
        };
        Ok(PerMember::from_proto(proto, Some(ctx)))
    }

    /// The band threshold (a fraction of the largest smoothed power, in
    /// (0, 1)) and the smoothing width in Hz (≥ 0; below one component's
    /// width, no smoothing).
    pub fn bands(mut self, fraction: f64, smooth_hz: f64) -> Result<Spectrum> {
        if !(fraction > 0.0 && fraction < 1.0) {
            return Err(Error::option(
                "--band-fraction",
                format!("{fraction}: expected a number in (0, 1)"),
            ));
        }
        if !(smooth_hz.is_finite() && smooth_hz >= 0.0) {
            return Err(Error::option(
                "--smooth-hz",
                format!("{smooth_hz}: expected a width ≥ 0 in Hz"),
            ));
        }
        let p = self.proto_mut();
        p.band_fraction = fraction;
        p.smooth_hz = smooth_hz;
        Ok(self)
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
        let resolution = frequency_hz(1, len, dt);
        let first = (0..len).find(|&k| frequency_hz(k, len, dt) >= self.cut_hz);
        let (found, narrow) = first.map_or_else(
            || (Vec::new(), 0),
            |k0| {
                let power: Vec<f64> = x[k0..].iter().map(|v| v * v).collect();
                let window = (self.smooth_hz / resolution).round().max(1.0) as usize;
                bands(
                    &power,
                    frequency_hz(k0, len, dt),
                    resolution,
                    window,
                    self.band_fraction,
                )
            },
        );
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
            resolution_hz: resolution,
            peak_k: peak.map(|p| p.0 as u32),
            peak_frequency_hz: peak.map(|p| frequency_hz(p.0, len, dt)),
            band_fraction: self.band_fraction,
            smooth_hz: self.smooth_hz,
            bands: found,
            narrow_bands: narrow,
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
               "cut_hz": self.cut_hz, "band_fraction": self.band_fraction,
               "smooth_hz": self.smooth_hz, "signal": "v^2", "transform": "DCT-II, unnormalised"})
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Two boxes of power on a floor: two bands with their edges and
    /// shares, exact; smoothing widens a band by half a window each side.
    #[test]
    fn bands_of_boxes() {
        let mut p = vec![0.01; 100];
        p[10..15].iter_mut().for_each(|v| *v = 1.0);
        p[60..62].iter_mut().for_each(|v| *v = 0.5);
        let total: f64 = p.iter().sum();
        let (b, narrow) = bands(&p, 200.0, 10.0, 1, 0.2);
        assert_eq!(narrow, 0);
        assert_eq!(b.len(), 2, "{b:?}");
        assert_eq!(
            (b[0].lo_hz, b[0].hi_hz, b[0].peak_hz),
            (300.0, 340.0, 300.0)
        );
        assert_eq!((b[1].lo_hz, b[1].hi_hz), (800.0, 810.0));
        assert!((b[0].power_fraction - 5.0 / total).abs() < 1e-12);
        assert!((b[1].power_fraction - 1.0 / total).abs() < 1e-12);
        // A threshold above the second box's height leaves one band.
        assert_eq!(bands(&p, 200.0, 10.0, 1, 0.6).0.len(), 1);
        // A 3-component average: the first box's average exceeds 0.2 one
        // component further on each side (1/3 + 0.02/3 > 0.2).
        // The second box's run, 2 components, is narrower than the window:
        // left out and counted.
        let (s, narrow) = bands(&p, 200.0, 10.0, 3, 0.2);
        assert_eq!((s.len(), narrow), (1, 1));
        assert_eq!((s[0].lo_hz, s[0].hi_hz), (290.0, 350.0));
        assert_eq!(s[0].peak_hz, 310.0);
        assert!(bands(&[], 0.0, 1.0, 1, 0.5).0.is_empty());
        assert!(bands(&[0.0; 4], 0.0, 1.0, 1, 0.5).0.is_empty());
        // Non-finite power (a fuzzed speed) gives no bands and ends.
        assert!(
            bands(&[1.0, f64::INFINITY, 1.0], 0.0, 1.0, 3, 0.5)
                .0
                .is_empty()
        );
        assert!(bands(&[1.0, f64::NAN, 1.0], 0.0, 1.0, 1, 0.5).0.is_empty());
    }
}
