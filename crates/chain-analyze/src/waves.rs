//! `waves`: the leading solitary wave of a kicked chain — where it is, how
//! fast it runs and how large it is, sample by sample and member by member
//! — and its speed and amplitude over its first pass, set beside
//! Nesterenko's solitary wave.
//!
//! A kick on grain 1 of a Hertz chain at rest turns within a few grains
//! into a solitary wave about five grains wide that runs right at a speed
//! V_s ∝ v_m^{1/5} set by its own amplitude v_m (Nesterenko, *Dynamics of
//! Heterogeneous Materials*, Springer 2001, ch. 1). Per sample:
//!
//! * the leading peak: the right-most grain whose velocity is a local
//!   maximum and at least `threshold` × the largest velocity of the sample;
//! * its position below the grain spacing: the vertex of the parabola
//!   through the velocities of the grain and its two neighbours
//!   ([`vertex`]), mapped onto the grains' rest centres in mm;
//! * its speed over a trailing window of `window_us`, and its amplitude
//!   (the vertex value).
//!
//! The results come from the grains, not from the track: every grain's
//! largest velocity during the first pass (until the peak reaches grain
//! N − margin/2) and its time, each refined by a parabola through the three
//! samples around it. A steady wave reaches every grain with the same
//! history shifted in time, so the grains' rest centres against their peak
//! times lie on a line of slope V_s (time of flight, free of the bias the
//! sub-grain interpolation of the track has within a grain spacing), and
//! the grains' peaks are v_m. [`nesterenko_speed`] gives the continuum
//! speed at v_m for a chain of identical Hertz grains.

use chain_io::Frame;
use chain_io::tables::waves::{Results, Row, Rows};
use chain_physics::power_law::HERTZ_EXPONENT;
use serde_json::json;
use std::collections::VecDeque;

use crate::analysis::{Context, MemberInfo, MemberState, Needs, PerMember};
use crate::error::{Error, Result};

/// The default share of the largest velocity a leading peak must reach.
pub const THRESHOLD: f64 = 0.5;
/// The default trailing window of the speed column, µs (about 3.5 grain
/// spacings of the paper's steel wave).
pub const WINDOW_US: f64 = 100.0;
/// The default grains left out at each end: the wave forms within a few
/// grains of the kick and is reflected at the far end.
pub const MARGIN: u32 = 10;

/// Nesterenko's solitary wave speed, mm/µs, of a chain of identical grains
/// of mass `mass_mg` and centre spacing `spacing_mm` (2R) whose contacts
/// push with F = A δ^{3/2} (`force_coefficient` A = (5/2) a), at the
/// wave's largest particle velocity `v_m`:
///
/// ```text
/// V_s = (16/25)^{1/5} c^{4/5} v_m^{1/5},   c² = A d^{5/2} / m.
/// ```
///
/// Source: Nesterenko, *Dynamics of Heterogeneous Materials* (Springer,
/// 2001), §1.2. The long-wavelength equation of the chain,
/// u_tt = −c² ∂_x[(−u_x)^{3/2} + (d²/10)(−u_x)^{1/4} ∂_x²(−u_x)^{5/4}],
/// has the solitary wave ξ = −u_x = ξ_m cos⁴(√10 (x − V_s t)/(5d)) with
/// V_s = (2/√5) c ξ_m^{1/4}; for a wave of fixed shape the particle
/// velocity is u_t = V_s ξ, so v_m = V_s ξ_m, and eliminating ξ_m gives
/// the line above. For identical spheres of Young's modulus E, Poisson
/// ratio ν and density ρ, c² = 2E/(πρ(1 − ν²)): 4.1621 mm/µs for
/// stainless steel. In grain spacings per µs V_s/d = (16/25)^{1/5}
/// (A/m)^{2/5} v_m^{1/5}, which depends on the chain only through A/m.
///
/// ```
/// use chain_analyze::nesterenko_speed;
/// use chain_physics::{elastic, hertz};
///
/// // Stainless steel, R = 6 mm: c² = 2E/(πρ(1 − ν²)).
/// let (e, nu, rho, r) = (193.0, 0.305, 7.82, 6.0);
/// let d = 3.0 * (1.0 - nu * nu) / (2.0 * e);
/// let a = hertz::prefactor(d, hertz::effective_radius(r, r));
/// let m = rho * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
/// let c = (2.0 * e / (std::f64::consts::PI * rho * (1.0 - nu * nu))).sqrt();
/// // The amplitude of the wave the paper's kick (9.899e-5 mm/µs) makes.
/// let v_m = 6.7475e-5;
/// let v = nesterenko_speed(hertz::force_coefficient(a), m, 2.0 * r, v_m);
/// let by_c = (16.0f64 / 25.0).powf(0.2) * c.powf(0.8) * v_m.powf(0.2);
/// assert!((v / by_c - 1.0).abs() < 1e-14);
/// assert!((v - 0.41929).abs() < 1e-5); // mm/µs
/// ```
pub fn nesterenko_speed(force_coefficient: f64, mass_mg: f64, spacing_mm: f64, v_m: f64) -> f64 {
    let c2 = force_coefficient * spacing_mm.powf(2.5) / mass_mg;
    (16.0f64 / 25.0).powf(0.2) * c2.powf(0.4) * v_m.powf(0.2)
}

/// The vertex (offset, value) of the parabola through (−1, `a`), (0, `b`),
/// (1, `c`), the offset clamped to [−½, ½] (the middle point is the
/// largest); (0, b) when the three are on a line.
#[inline]
pub fn vertex(a: f64, b: f64, c: f64) -> (f64, f64) {
    let curvature = a - 2.0 * b + c;
    if curvature >= 0.0 {
        return (0.0, b);
    }
    let offset = (0.5 * (a - c) / curvature).clamp(-0.5, 0.5);
    (offset, b - 0.25 * (a - c) * offset)
}

/// The leading peak of `v`: the right-most local maximum (≥ both
/// neighbours, an end counting its one) with v_i ≥ `threshold` · max v,
/// as (1-based grain, position in grains, amplitude); `None` when no grain
/// moves right.
pub fn leading_peak(v: &[f64], threshold: f64) -> Option<(u32, f64, f64)> {
    let top = v.iter().copied().fold(0.0f64, f64::max);
    if top <= 0.0 {
        return None;
    }
    let n = v.len();
    let floor = threshold * top;
    let i = (0..n).rev().find(|&i| {
        v[i] >= floor && (i == 0 || v[i] >= v[i - 1]) && (i + 1 == n || v[i] >= v[i + 1])
    })?;
    if i == 0 || i + 1 == n {
        return Some((i as u32 + 1, (i + 1) as f64, v[i]));
    }
    let (offset, value) = vertex(v[i - 1], v[i], v[i + 1]);
    Some((i as u32 + 1, (i + 1) as f64 + offset, value))
}

/// The options of `waves`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// A peak leads only if its velocity is at least this share of the
    /// sample's largest.
    pub threshold: f64,
    /// The trailing window of the speed column, µs.
    pub window_us: f64,
    /// Grains left out of the first-pass fit at each end.
    pub margin: u32,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            threshold: THRESHOLD,
            window_us: WINDOW_US,
            margin: MARGIN,
        }
    }
}

/// The leading wave of every member.
pub type Waves = PerMember<WavesMember>;

/// One member's share of [`Waves`].
#[derive(Debug, Clone)]
pub struct WavesMember {
    member: u32,
    opts: Options,
    /// Rest centres of the grains, mm from the left wall.
    centres: Vec<f64>,
    nesterenko: Option<Nesterenko>,
    /// (t, position_mm) within the trailing window.
    track: VecDeque<(f64, f64)>,
    /// Velocities two samples and one sample back, and their times.
    back2: Vec<f64>,
    back1: Vec<f64>,
    t_back: [f64; 2],
    samples: u64,
    /// Each grain's largest velocity in the first pass and its time.
    peak: Vec<f64>,
    peak_t: Vec<f64>,
    first_pass_end: Option<f64>,
}

/// What [`nesterenko_speed`] needs of a chain of identical grains.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Nesterenko {
    force_coefficient: f64,
    mass_mg: f64,
    spacing_mm: f64,
}

/// The chain's rest centres from its grains' radii: grain 1 touches the
/// left wall, each touches the next.
pub fn rest_centres(radii: &[f64]) -> Vec<f64> {
    let mut edge = 0.0;
    radii
        .iter()
        .map(|r| {
            let c = edge + r;
            edge += 2.0 * r;
            c
        })
        .collect()
}

/// The grains' radii from a run record, 1..N.
pub fn radii(run: &chain_io::RunRecord) -> Vec<f64> {
    (1..=run.grain_count)
        .map(|i| run.grain(i).map_or(f64::NAN, |g| g.radius_mm))
        .collect()
}

/// Identical grains, plain, with one Hertz law between grains: what
/// Nesterenko's solution describes.
fn nesterenko_of(ctx: &Context, radii: &[f64]) -> Option<Nesterenko> {
    let chain = &ctx.chain;
    let n = chain.len();
    let m = chain.masses()[0];
    let law = chain.law(1.min(n - 1));
    let same = |x: f64, y: f64| (x - y).abs() <= 1e-12 * y.abs();
    let identical = n >= 2
        && chain.is_plain()
        && chain.masses().iter().all(|&x| same(x, m))
        && radii.iter().all(|&r| same(r, radii[0]))
        && (1..n).all(|k| {
            let l = chain.law(k);
            l.exponent == HERTZ_EXPONENT && same(l.stiffness, law.stiffness)
        });
    identical.then(|| Nesterenko {
        force_coefficient: law.stiffness,
        mass_mg: m,
        spacing_mm: 2.0 * radii[0],
    })
}

impl Waves {
    /// The analysis of `ctx`'s chain of grains of `radii` (1..N, mm).
    pub fn new(ctx: &Context, radii: &[f64], opts: Options) -> Result<Waves> {
        let n = ctx.chain.len();
        if !(opts.threshold > 0.0 && opts.threshold <= 1.0) {
            return Err(Error::option(
                "--threshold",
                format!("{}: expected a number in (0, 1]", opts.threshold),
            ));
        }
        if !(opts.window_us.is_finite() && opts.window_us > 0.0) {
            return Err(Error::option(
                "--window-us",
                format!("{}: expected a time > 0 in µs", opts.window_us),
            ));
        }
        if n < 2 * opts.margin as usize + 2 {
            return Err(Error::input(
                &ctx.input,
                format!(
                    "--margin {}: the chain has {n} grains, fewer than 2 × margin + 2",
                    opts.margin
                ),
            ));
        }
        if radii.len() != n || !radii.iter().all(|r| r.is_finite() && *r > 0.0) {
            return Err(Error::input(
                &ctx.input,
                format!("the run record gives no positive radius for each of its {n} grains"),
            ));
        }
        let proto = WavesMember {
            member: 0,
            opts,
            centres: rest_centres(radii),
            nesterenko: nesterenko_of(ctx, radii),
            track: VecDeque::new(),
            back2: Vec::new(),
            back1: Vec::new(),
            t_back: [f64::NAN; 2],
            samples: 0,
            peak: vec![f64::NEG_INFINITY; n],
            peak_t: vec![f64::NAN; n],
            first_pass_end: None,
        };
        Ok(PerMember::from_proto(proto, Some(ctx)))
    }
}

impl WavesMember {
    /// Position in mm of a position in grains, between the rest centres.
    fn to_mm(&self, g: f64) -> f64 {
        let n = self.centres.len();
        let i = (g.floor() as usize).clamp(1, n);
        let frac = g - i as f64;
        if i == n {
            return self.centres[n - 1];
        }
        self.centres[i - 1] + frac * (self.centres[i] - self.centres[i - 1])
    }

    /// Grain peaks of the sample before `v` (its neighbours in time known).
    fn refine_peaks(&mut self, v: &[f64]) {
        let dt = self.t_back[1] - self.t_back[0];
        for (i, &c) in v.iter().enumerate() {
            let (a, b) = (self.back2[i], self.back1[i]);
            if b > self.peak[i] && b >= a && b >= c {
                let (offset, value) = vertex(a, b, c);
                self.peak[i] = value;
                self.peak_t[i] = self.t_back[1] + offset * dt;
            }
        }
    }

    /// The first-pass fit (time of flight) over grains 1 + margin ..= N − margin.
    fn fit(&self, r: &mut Results) {
        let n = self.centres.len();
        let lo = self.opts.margin as usize;
        let grains = lo..n - lo;
        r.fit_grains = grains.len() as u32;
        if self.first_pass_end.is_none() || grains.clone().any(|i| !self.peak_t[i].is_finite()) {
            return;
        }
        let k = grains.len() as f64;
        let t_mean = grains.clone().map(|i| self.peak_t[i]).sum::<f64>() / k;
        let x_mean = grains.clone().map(|i| self.centres[i]).sum::<f64>() / k;
        let (mut stt, mut stx) = (0.0, 0.0);
        for i in grains.clone() {
            let dt = self.peak_t[i] - t_mean;
            stt += dt * dt;
            stx += dt * (self.centres[i] - x_mean);
        }
        let v_m = grains.clone().map(|i| self.peak[i]).sum::<f64>() / k;
        let var = grains
            .clone()
            .map(|i| (self.peak[i] - v_m).powi(2))
            .sum::<f64>()
            / k;
        let speed = (stt > 0.0).then(|| stx / stt);
        r.fit_from_us = Some(self.peak_t[grains.start]);
        r.fit_to_us = Some(self.peak_t[grains.end - 1]);
        r.speed_mm_per_us = speed;
        r.amplitude_mm_per_us = Some(v_m);
        r.amplitude_rel_std = Some(var.sqrt() / v_m);
        if let Some(c) = self.nesterenko.filter(|_| v_m > 0.0) {
            let v = nesterenko_speed(c.force_coefficient, c.mass_mg, c.spacing_mm, v_m);
            r.nesterenko_speed_mm_per_us = Some(v);
            r.speed_over_nesterenko = speed.map(|s| s / v);
        }
    }
}

impl MemberState for WavesMember {
    type Rows = Rows;
    type Results = Results;
    type Pooled = ();

    fn name(&self) -> &'static str {
        "waves"
    }
    fn needs(&self) -> Needs {
        Needs { x: false, v: true }
    }
    fn parameters(&self) -> serde_json::Value {
        json!({
            "threshold": self.opts.threshold,
            "window_us": self.opts.window_us,
            "margin": self.opts.margin,
        })
    }
    fn for_member(&self, _slot: usize, member: u32, _info: Option<&MemberInfo>) -> Result<Self> {
        Ok(WavesMember {
            member,
            ..self.clone()
        })
    }
    fn push(&mut self, frame: &Frame<'_>, rows: &mut Rows) -> Result<()> {
        let v = frame.v_mm_per_us;
        let t = frame.t_us;
        let (grain, position_grain, amplitude) =
            leading_peak(v, self.opts.threshold).map_or((0, 0.0, 0.0), |(g, p, a)| (g, p, a));
        let position_mm = if grain == 0 {
            0.0
        } else {
            self.to_mm(position_grain)
        };
        while self
            .track
            .front()
            .is_some_and(|&(t0, _)| t0 < t - self.opts.window_us * (1.0 + 1e-12))
        {
            self.track.pop_front();
        }
        let speed = match self.track.front() {
            Some(&(t0, x0)) if t > t0 => (position_mm - x0) / (t - t0),
            _ => 0.0,
        };
        self.track.push_back((t, position_mm));
        rows.push(Row {
            t_us: t,
            member: self.member,
            grain,
            position_grain,
            position_mm,
            speed_mm_per_us: speed,
            amplitude_mm_per_us: amplitude,
        });
        if self.first_pass_end.is_none() {
            if self.samples >= 2 {
                self.refine_peaks(v);
            }
            let n = self.centres.len() as f64;
            if position_grain >= n - 0.5 * self.opts.margin as f64 {
                self.first_pass_end = Some(t);
            }
            std::mem::swap(&mut self.back2, &mut self.back1);
            self.back1.clear();
            self.back1.extend_from_slice(v);
            self.t_back = [self.t_back[1], t];
        }
        self.samples += 1;
        Ok(())
    }
    fn finish(&mut self, _rows: &mut Rows) -> Result<Results> {
        let mut r = Results {
            threshold: self.opts.threshold,
            window_us: self.opts.window_us,
            margin_grains: self.opts.margin,
            first_pass_complete: self.first_pass_end.is_some(),
            first_pass_end_us: self.first_pass_end,
            fit_grains: 0,
            fit_from_us: None,
            fit_to_us: None,
            speed_mm_per_us: None,
            amplitude_mm_per_us: None,
            amplitude_rel_std: None,
            nesterenko_speed_mm_per_us: None,
            speed_over_nesterenko: None,
        };
        self.fit(&mut r);
        Ok(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A parabola's vertex is found exactly.
    #[test]
    fn vertex_of_a_parabola() {
        let f = |x: f64| 3.0 - 2.0 * (x - 0.3) * (x - 0.3);
        let (o, v) = vertex(f(-1.0), f(0.0), f(1.0));
        assert!(
            (o - 0.3).abs() < 1e-15 && (v - 3.0).abs() < 1e-15,
            "{o} {v}"
        );
        assert_eq!(vertex(1.0, 1.0, 1.0), (0.0, 1.0));
    }

    /// The right-most qualifying peak leads; a small one ahead does not.
    #[test]
    fn the_leading_peak_is_the_right_most_large_one() {
        let v = [0.0, 1.0, 3.0, 1.0, 0.0, 2.0, 2.5, 2.0, 0.0, 0.2, 0.0];
        let (g, p, a) = leading_peak(&v, 0.5).unwrap();
        assert_eq!(g, 7);
        assert!((p - 7.0).abs() < 1e-15 && (a - 2.5).abs() < 1e-15);
        assert_eq!(leading_peak(&[0.0, -1.0], 0.5), None);
        assert_eq!(leading_peak(&[1.0, 0.0, 0.0], 0.5), Some((1, 1.0, 1.0)));
    }

    #[test]
    fn rest_centres_of_touching_grains() {
        assert_eq!(rest_centres(&[1.0, 2.0, 1.0]), [1.0, 4.0, 7.0]);
    }
}
