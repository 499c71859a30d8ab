//! `fluctuation`: σ_K of Eq. (5) over consecutive windows of τ, with ⟨K⟩_v
//! the virial value 5/9·E_ref (not the window mean), and κ(t_M) of Eq. (6),
//! the running mean of σ_K (Fig. 5), for every member; an ensemble also
//! pools σ_K over every window of every member.
//!
//! Window m holds the samples with t_m ≤ t < t_m + τ, t_m = t_0 + (m−1)τ;
//! a window is complete once a sample at or past its end arrives, or, for
//! the last one, when its last sample is within one sample interval of its
//! end; a last window shorter than that is dropped.

use chain_io::Frame;
use chain_io::tables::fluctuation::{Pooled, Results, Row, Rows};
use chain_physics::Chain;
use chain_physics::equilibrium::{VIRIAL_KINETIC_FRACTION, kappa_eq};
use serde_json::json;

use crate::analysis::{Context, MemberInfo, MemberState, Needs, PerMember, RefEnergy};
use crate::energy::info;
use crate::error::{Error, Result};

/// σ_K and κ member by member.
pub type Fluctuation = PerMember<FluctuationMember>;

/// One member's share of [`Fluctuation`].
#[derive(Debug, Clone)]
pub struct FluctuationMember {
    chain: Chain,
    input: String,
    member: u32,
    tau_us: f64,
    e_ref: RefEnergy,
    needs_x: bool,
    keep_rows: bool,
    t0: Option<f64>,
    /// Index (0-based) of the window being filled.
    current: u64,
    n: u64,
    sum_sq: f64,
    k_virial: f64,
    windows: u64,
    sum_sigma: f64,
    /// Σ σ_K² over the complete windows (for the pooled RMS).
    sum_sigma_sq: f64,
    last_kappa: Option<f64>,
    last_t: f64,
    sample_every_us: f64,
    /// The late part: windows starting at or after `late_from_us`.
    late_fraction: f64,
    late_from_us: f64,
    late_windows: u64,
    late_sum: f64,
    late_sum_sq: f64,
    kappa_eq: f64,
}

/// The default late part of `fluctuation`: the last half of the run.
pub const LATE_FRACTION: f64 = 0.5;

impl Fluctuation {
    /// σ_K over windows of `tau_us` µs and κ of `ctx`'s chain, the late
    /// part the last [`LATE_FRACTION`] of the run.
    pub fn new(ctx: &Context, tau_us: f64) -> Result<Fluctuation> {
        Ok(PerMember::from_proto(
            FluctuationMember::new(ctx, tau_us)?,
            Some(ctx),
        ))
    }

    /// Results only, no table rows (for `summary`).
    pub fn without_rows(mut self) -> Self {
        self.proto_mut().keep_rows = false;
        self
    }

    /// The late part of the mean and RMS of σ_K: windows starting in the
    /// last `fraction` of the run's span (default [`LATE_FRACTION`]).
    pub fn late_fraction(mut self, ctx: &Context, fraction: f64) -> Result<Self> {
        if !(fraction > 0.0 && fraction <= 1.0) {
            return Err(Error::option(
                "--late-fraction",
                format!("{fraction}: expected a number in (0, 1]"),
            ));
        }
        let p = self.proto_mut();
        p.late_fraction = fraction;
        p.late_from_us = ctx.t_last_us - fraction * (ctx.t_last_us - ctx.t_first_us);
        Ok(self)
    }
}

impl FluctuationMember {
    /// The prototype: the options, no member yet.
    pub fn new(ctx: &Context, tau_us: f64) -> Result<FluctuationMember> {
        if !(tau_us.is_finite() && tau_us > 0.0) {
            return Err(Error::option(
                "--tau-us",
                format!("{tau_us}: expected a positive number of µs"),
            ));
        }
        Ok(FluctuationMember {
            chain: ctx.chain.clone(),
            input: ctx.input.clone(),
            member: 0,
            tau_us,
            e_ref: RefEnergy::new(None),
            needs_x: ctx.needs_first_sample_energy(),
            keep_rows: true,
            t0: None,
            current: 0,
            n: 0,
            sum_sq: 0.0,
            k_virial: 0.0,
            windows: 0,
            sum_sigma: 0.0,
            sum_sigma_sq: 0.0,
            last_kappa: None,
            last_t: f64::NEG_INFINITY,
            sample_every_us: ctx.sample_every_us,
            late_fraction: LATE_FRACTION,
            late_from_us: ctx.t_last_us - LATE_FRACTION * (ctx.t_last_us - ctx.t_first_us),
            late_windows: 0,
            late_sum: 0.0,
            late_sum_sq: 0.0,
            kappa_eq: kappa_eq(ctx.chain.len() as u32),
        })
    }

    /// Results only, no table rows.
    pub fn without_rows(mut self) -> Self {
        self.keep_rows = false;
        self
    }

    fn close_window(&mut self, rows: &mut Rows) {
        if self.n == 0 {
            return;
        }
        let t0 = self.t0.unwrap_or(0.0);
        let sigma = (self.sum_sq / self.n as f64).sqrt() / self.k_virial;
        self.windows += 1;
        self.sum_sigma += sigma;
        self.sum_sigma_sq += sigma * sigma;
        let kappa = self.sum_sigma / self.windows as f64;
        self.last_kappa = Some(kappa);
        let t_start = t0 + self.current as f64 * self.tau_us;
        if t_start >= self.late_from_us - 1e-9 * (1.0 + self.late_from_us.abs()) {
            self.late_windows += 1;
            self.late_sum += sigma;
            self.late_sum_sq += sigma * sigma;
        }
        if self.keep_rows {
            rows.push(Row {
                window: self.current + 1,
                t_start_us: t_start,
                t_end_us: t0 + (self.current + 1) as f64 * self.tau_us,
                member: self.member,
                samples: self.n,
                sigma_k: sigma,
                kappa,
            });
        }
        self.n = 0;
        self.sum_sq = 0.0;
    }

    /// σ_K pooled over every window of every member of `states`.
    pub fn pooled_of<'a>(states: impl Iterator<Item = &'a FluctuationMember>) -> Pooled {
        let (mut members, mut windows, mut sum_sq) = (0u32, 0u64, 0.0f64);
        for s in states {
            members += 1;
            windows += s.windows;
            sum_sq += s.sum_sigma_sq;
        }
        Pooled {
            members,
            windows,
            sigma_k_rms: (windows > 0).then(|| (sum_sq / windows as f64).sqrt()),
        }
    }
}

impl MemberState for FluctuationMember {
    type Rows = Rows;
    type Results = Results;
    type Pooled = Pooled;

    fn name(&self) -> &'static str {
        "fluctuation"
    }
    fn needs(&self) -> Needs {
        Needs {
            x: self.needs_x,
            v: true,
        }
    }
    /// It reads K alone (and E_ref, recorded or the first sample's K + V).
    fn reads_energy_series(&self) -> bool {
        true
    }
    fn parameters(&self) -> serde_json::Value {
        json!({"tau_us": self.tau_us})
    }
    fn for_member(&self, _slot: usize, member: u32, i: Option<&MemberInfo>) -> Result<Self> {
        let i = info(&self.input, member, i)?;
        Ok(FluctuationMember {
            member,
            e_ref: RefEnergy::new(i.recorded_energy),
            ..self.clone()
        })
    }
    fn push(&mut self, frame: &Frame<'_>, rows: &mut Rows) -> Result<()> {
        let e = self.e_ref.get(&self.chain, frame, &self.input)?;
        self.k_virial = VIRIAL_KINETIC_FRACTION * e;
        let t0 = *self.t0.get_or_insert(frame.t_us);
        // Rounding margin so that t = t_0 + mτ opens window m+1 exactly.
        let idx = ((frame.t_us - t0) / self.tau_us + 1e-9).floor() as u64;
        if idx != self.current {
            // A sample at or past the end: the current window is complete.
            self.close_window(rows);
            self.current = idx;
        }
        let d = frame.kinetic(&self.chain) - self.k_virial;
        self.sum_sq += d * d;
        self.n += 1;
        self.last_t = frame.t_us;
        Ok(())
    }
    fn finish(&mut self, rows: &mut Rows) -> Result<Results> {
        // The open window counts if its samples reach its end (the next
        // sample would open the following window); else it is dropped.
        if let Some(t0) = self.t0 {
            let end = t0 + (self.current + 1) as f64 * self.tau_us;
            let dt = self.sample_every_us.max(0.0);
            if self.n > 0 && dt > 0.0 && self.last_t + dt >= end - 1e-9 * (1.0 + end.abs()) {
                self.close_window(rows);
            }
        }
        Ok(Results {
            tau_us: self.tau_us,
            windows: self.windows,
            k_virial_mg_mm2_per_us2: self.e_ref.value().map(|e| VIRIAL_KINETIC_FRACTION * e),
            kappa_final: self.last_kappa,
            kappa_eq: self.kappa_eq,
            late_fraction: self.late_fraction,
            late_from_us: self.t0.map(|_| self.late_from_us),
            late_windows: self.late_windows,
            sigma_k_mean_late: (self.late_windows > 0)
                .then(|| self.late_sum / self.late_windows as f64),
            sigma_k_rms_late: (self.late_windows > 0)
                .then(|| (self.late_sum_sq / self.late_windows as f64).sqrt()),
        })
    }
    fn pooled(states: &[Self]) -> Option<Pooled> {
        Some(Self::pooled_of(states.iter()))
    }
}
