//! `ergodicity`: the energy metric of Thirumalai and Mountain, member by
//! member, and (for an ensemble) each grain's time-averaged energy deep in
//! the run against the ensemble average over the members.
//!
//! Grain energies ([`grain_energies`]): e_i = m_i v_i²/2 plus half the
//! potential of each grain–grain contact it is in, plus the whole potential
//! of its wall contact (the wall holds no energy), so Σ_i e_i = E = K + V
//! exactly (up to rounding). With ē_i(t) the mean of e_i over the samples
//! from t₀ (the first sample at or after `--from-us`) to t,
//! Ω(t) = (1/N) Σ_i (ē_i(t) − ⟨ē(t)⟩)², ⟨·⟩ the mean over grains. The rows
//! hold Ω/E_ref² (dimensionless) and Ω(t₀)/Ω(t); an ergodic system has
//! Ω(t₀)/Ω(t) growing linearly in t (its slope the rate of self-averaging),
//! fitted here by least squares over the last `--fit-fraction` of
//! [t₀, t_end].
//!
//! Time against ensemble (K ≥ 2 members): T_i, the members' mean of grain
//! i's time average over the last `--late-fraction` of the run, against
//! A_i, the ensemble average of e_i over the members at `--snapshots`
//! instants spread evenly over that part (the last at the last sample),
//! averaged over the instants; z_i = (T_i − A_i) / √(se_T² + se_A²), se_T
//! the standard error of T_i over the members, se_A that of A_i over the
//! K × S member-instants. One instant (`--snapshots 1`) is the textbook
//! ensemble average, but a grain's energy at one instant is broadly
//! (nearly exponentially) distributed, and a few members estimate neither
//! its mean nor its spread well.
//!
//! `--energy kinetic` uses e_i = m_i v_i²/2 alone: equipartition makes its
//! mean the same for every grain at equilibrium, whatever the masses and the
//! walls, while the total energy's share of the contacts differs at the
//! ends (a wall contact's potential is all the end grain's).
//!
//! Verdict `ergodic` only if the members' mean ratio grows linearly
//! (slope above 0, R² ≥ `--min-r2`, the fit over the same part) and
//! max_i |z_i| ≤ `--max-z`; otherwise `not shown`, with the reason (one
//! member: no ensemble to compare with). Each member's own fit is in its
//! result.
//!
//! Its parts: the grain energies ([`grain_energies`], `energies`), the
//! small statistics of the metric (`stats`: the online line fit, the
//! spread over grains, mean and standard error), the comparison of time
//! and ensemble averages and the verdict (`compare`); the running state of
//! each member is here.

use chain_io::Frame;
use chain_io::tables::ergodicity::{Pooled, Results, Row, Rows};
use chain_physics::Chain;
use serde_json::json;

use crate::analysis::{Context, MemberInfo, MemberState, Needs, PerMember, RefEnergy};
use crate::energy::info;
use crate::error::{Error, Result};

mod compare;
mod energies;
mod stats;
#[cfg(test)]
mod tests;

use compare::{compare, verdict};
pub use energies::grain_energies;
use stats::{LineFit, spread};

/// The default share of [t₀, t_end] the ratio is fitted over: the last half.
pub const FIT_FRACTION: f64 = 0.5;
/// The default late part of the run, where time and ensemble averages meet.
pub const LATE_FRACTION: f64 = 0.2;
/// The default smallest R² of a line that "grows linearly".
pub const MIN_R2: f64 = 0.9;
/// The default largest |z| of a grain for the verdict `ergodic`.
pub const MAX_Z: f64 = 3.5;
/// The default number of instants of the ensemble average.
pub const SNAPSHOTS: u32 = 10;

/// Which energy of a grain the metric averages.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum GrainEnergy {
    /// Kinetic, half of each grain–grain contact's potential, all of the
    /// wall contact's: Σ e_i = E.
    Total,
    /// m_i v_i²/2 alone.
    Kinetic,
}

/// The options of the analysis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// The start of the time averages t₀, µs.
    pub from_us: f64,
    /// Fit Ω(t₀)/Ω(t) over the last this share of [t₀, t_end].
    pub fit_fraction: f64,
    /// Compare time and ensemble averages over the last this share of the run.
    pub late_fraction: f64,
    /// The smallest R² of the line for "grows linearly".
    pub min_r2: f64,
    /// The largest |time average − ensemble average|, in standard errors.
    pub max_z: f64,
    /// Instants of the ensemble average, spread evenly over the late part.
    pub snapshots: u32,
    /// The grain energy averaged.
    pub energy: GrainEnergy,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            from_us: 0.0,
            fit_fraction: FIT_FRACTION,
            late_fraction: LATE_FRACTION,
            min_r2: MIN_R2,
            max_z: MAX_Z,
            snapshots: SNAPSHOTS,
            energy: GrainEnergy::Total,
        }
    }
}

/// The metric member by member.
pub type Ergodicity = PerMember<ErgodicityMember>;

/// One member's share of [`Ergodicity`].
#[derive(Debug, Clone)]
pub struct ErgodicityMember {
    chain: Chain,
    input: String,
    member: u32,
    opts: Options,
    e_ref: RefEnergy,
    fit_from_us: f64,
    late_from_us: f64,
    e: Vec<f64>,
    sums: Vec<f64>,
    count: u64,
    t0: Option<f64>,
    omega0: f64,
    omega: f64,
    fit: LineFit,
    fit_first: Option<f64>,
    late: Vec<f64>,
    late_n: u64,
    /// e at each snapshot instant (S × N), and the instants.
    snaps: Vec<f64>,
    snap_times: Vec<f64>,
    /// The instants asked for.
    snap_at: Vec<f64>,
    /// This sample's (t, ratio) in the fit range, for the ensemble fit.
    fresh: Option<(f64, f64)>,
    /// The fit of the members' mean ratio (kept in slot 0).
    ens_fit: LineFit,
}

/// Refuses options out of their ranges, and a `--from-us` outside the run.
fn check(ctx: &Context, opts: &Options) -> Result<()> {
    for (name, f) in [
        ("--fit-fraction", opts.fit_fraction),
        ("--late-fraction", opts.late_fraction),
    ] {
        if !(f > 0.0 && f <= 1.0) {
            return Err(Error::option(
                name,
                format!("{f}: expected a number in (0, 1]"),
            ));
        }
    }
    if !(opts.min_r2 >= 0.0 && opts.min_r2 <= 1.0) {
        return Err(Error::option(
            "--min-r2",
            format!("{}: expected a number in [0, 1]", opts.min_r2),
        ));
    }
    if opts.snapshots == 0 || opts.snapshots > 10_000 {
        return Err(Error::option(
            "--snapshots",
            format!("{}: expected 1 to 10000", opts.snapshots),
        ));
    }
    if !(opts.max_z.is_finite() && opts.max_z > 0.0) {
        return Err(Error::option(
            "--max-z",
            format!("{}: expected a positive number", opts.max_z),
        ));
    }
    let (t_first, t_last) = (ctx.t_first_us, ctx.t_last_us);
    let eps = 1e-9 * (1.0 + t_last.abs());
    if !(opts.from_us.is_finite() && opts.from_us >= t_first - eps && opts.from_us <= t_last + eps)
    {
        return Err(Error::input(
            &ctx.input,
            format!(
                "--from-us {} is outside the run, which has samples from {t_first} to {t_last} µs",
                opts.from_us
            ),
        ));
    }
    Ok(())
}

impl Ergodicity {
    /// The metric of `ctx`'s chain with `opts`, checked against the run.
    pub fn new(ctx: &Context, opts: Options) -> Result<Ergodicity> {
        check(ctx, &opts)?;
        let (t_first, t_last) = (ctx.t_first_us, ctx.t_last_us);
        let from = opts.from_us.max(t_first);
        let n = ctx.chain.len();
        let proto = ErgodicityMember {
            chain: ctx.chain.clone(),
            input: ctx.input.clone(),
            member: 0,
            opts,
            e_ref: RefEnergy::new(None),
            fit_from_us: t_last - opts.fit_fraction * (t_last - from),
            late_from_us: t_last - opts.late_fraction * (t_last - t_first),
            e: vec![0.0; n],
            sums: vec![0.0; n],
            count: 0,
            t0: None,
            omega0: 0.0,
            omega: 0.0,
            fit: LineFit::default(),
            fit_first: None,
            late: vec![0.0; n],
            late_n: 0,
            snaps: Vec::new(),
            snap_times: Vec::new(),
            snap_at: {
                let late = t_last - opts.late_fraction * (t_last - t_first);
                let k = opts.snapshots as f64;
                (1..=opts.snapshots)
                    .map(|j| late + j as f64 / k * (t_last - late))
                    .collect()
            },
            fresh: None,
            ens_fit: LineFit::default(),
        };
        Ok(PerMember::from_proto(proto, Some(ctx)))
    }
}

impl ErgodicityMember {
    /// This sample's energy of every grain, as `--energy` asks, into `e`.
    fn fill_energies(&mut self, frame: &Frame<'_>) {
        match self.opts.energy {
            GrainEnergy::Total => {
                grain_energies(&self.chain, frame.x_mm, frame.v_mm_per_us, &mut self.e)
            }
            GrainEnergy::Kinetic => {
                for ((e, m), v) in self
                    .e
                    .iter_mut()
                    .zip(self.chain.masses())
                    .zip(frame.v_mm_per_us)
                {
                    *e = 0.5 * m * v * v;
                }
            }
        }
    }

    fn results(&self) -> Results {
        let line = self.fit.line();
        let ratio_linear = line.is_some_and(|(s, _, r2)| s > 0.0 && r2 >= self.opts.min_r2);
        let defined = self.count > 0;
        Results {
            from_us: self.t0,
            samples: self.count,
            omega_first: defined.then_some(self.omega0),
            omega_final: defined.then_some(self.omega),
            ratio_final: defined.then(|| self.omega0 / self.omega),
            fit_fraction: self.opts.fit_fraction,
            fit_from_us: self.fit_first,
            fit_samples: self.fit.n,
            ratio_slope_per_us: line.map(|l| l.0),
            ratio_intercept: line.map(|l| l.1),
            ratio_r2: line.map(|l| l.2),
            ratio_linear,
            min_r2: self.opts.min_r2,
            late_fraction: self.opts.late_fraction,
            late_from_us: self.late_from_us,
            max_z: self.opts.max_z,
            snapshots: self.opts.snapshots,
            energy: match self.opts.energy {
                GrainEnergy::Total => "total".into(),
                GrainEnergy::Kinetic => "kinetic".into(),
            },
            verdict: String::new(),
            reason: String::new(),
        }
    }
}

impl MemberState for ErgodicityMember {
    type Rows = Rows;
    type Results = Results;
    type Pooled = Pooled;
    const ENDS_SAMPLES: bool = true;

    fn name(&self) -> &'static str {
        "ergodicity"
    }
    fn needs(&self) -> Needs {
        Needs { x: true, v: true }
    }
    fn parameters(&self) -> serde_json::Value {
        json!({"from_us": self.opts.from_us, "fit_fraction": self.opts.fit_fraction,
               "late_fraction": self.opts.late_fraction, "min_r2": self.opts.min_r2,
               "max_z": self.opts.max_z, "snapshots": self.opts.snapshots,
               "energy": self.opts.energy, "wall_energy": "to the end grain"})
    }
    fn for_member(&self, _slot: usize, member: u32, i: Option<&MemberInfo>) -> Result<Self> {
        let i = info(&self.input, member, i)?;
        Ok(ErgodicityMember {
            member,
            e_ref: RefEnergy::new(i.recorded_energy),
            ..self.clone()
        })
    }
    fn push(&mut self, frame: &Frame<'_>, rows: &mut Rows) -> Result<()> {
        let e_ref = self.e_ref.get(&self.chain, frame, &self.input)?;
        let t = frame.t_us;
        let eps = 1e-9 * (1.0 + t.abs());
        let in_range = t >= self.opts.from_us - eps;
        let in_late = t >= self.late_from_us - eps;
        if !(in_range || in_late) {
            return Ok(());
        }
        self.fill_energies(frame);
        if in_late {
            for (l, e) in self.late.iter_mut().zip(&self.e) {
                *l += e;
            }
            self.late_n += 1;
        }
        // The next snapshot: the first sample at or after its instant.
        if let Some(&at) = self.snap_at.get(self.snap_times.len())
            && t >= at - eps
        {
            self.snaps.extend_from_slice(&self.e);
            self.snap_times.push(t);
        }
        if !in_range {
            return Ok(());
        }
        for (s, e) in self.sums.iter_mut().zip(&self.e) {
            *s += e;
        }
        self.count += 1;
        let k = self.count as f64;
        let omega = spread(self.sums.iter().map(|s| s / k)) / (e_ref * e_ref);
        if self.t0.is_none() {
            if omega.is_nan() || omega <= 0.0 {
                return Err(Error::input(
                    &self.input,
                    format!(
                        "member {}: Ω(t₀) = {omega} at t₀ = {t} µs (every grain has the same \
                         energy there): no ratio Ω(t₀)/Ω(t); choose another --from-us",
                        self.member
                    ),
                ));
            }
            self.t0 = Some(t);
            self.omega0 = omega;
        }
        self.omega = omega;
        let ratio = self.omega0 / omega;
        if t >= self.fit_from_us - eps {
            self.fit_first.get_or_insert(t);
            self.fit.push(t - self.fit_from_us, ratio);
            self.fresh = Some((t, ratio));
        }
        rows.push(Row {
            t_us: t,
            member: self.member,
            omega,
            omega_ratio: ratio,
        });
        Ok(())
    }
    fn finish(&mut self, rows: &mut Rows) -> Result<Results> {
        let mut r = Self::finish_all(std::slice::from_mut(self), rows)?;
        Ok(r.pop().expect("one member"))
    }
    fn finish_all(states: &mut [Self], _rows: &mut Rows) -> Result<Vec<Results>> {
        if let Some(s) = states.iter().find(|s| s.count == 0) {
            return Err(Error::input(
                &s.input,
                format!(
                    "member {}: no sample at or after --from-us {} µs",
                    s.member, s.opts.from_us
                ),
            ));
        }
        let mut results: Vec<Results> = states
            .iter()
            .map(|s| {
                let mut r = s.results();
                // The fit's intercept is in t shifted by fit_from_us.
                if let (Some(b), Some(c)) = (r.ratio_slope_per_us, r.ratio_intercept) {
                    r.ratio_intercept = Some(c - b * s.fit_from_us);
                }
                r
            })
            .collect();
        let cmp = compare(states);
        let opts = states.first().map(|s| s.opts).unwrap_or_default();
        let (v, why) = verdict(&results, cmp.as_ref(), &opts);
        for r in &mut results {
            r.verdict = v.clone();
            r.reason = why.clone();
        }
        Ok(results)
    }
    fn pooled(states: &[Self]) -> Option<Pooled> {
        compare(states)
    }
    /// The members' mean ratio at this sample, into slot 0's ensemble fit
    /// (when every member has one at the same time).
    fn end_sample(states: &mut [Self], _rows: &mut Rows) {
        let Some((t, _)) = states.first().and_then(|s| s.fresh) else {
            return;
        };
        let mut sum = 0.0;
        let mut all = true;
        for s in states.iter_mut() {
            match s.fresh.take() {
                Some((ts, r)) if ts == t => sum += r,
                _ => all = false,
            }
        }
        if all {
            let k = states.len() as f64;
            let from = states[0].fit_from_us;
            states[0].ens_fit.push(t - from, sum / k);
        }
    }
}
