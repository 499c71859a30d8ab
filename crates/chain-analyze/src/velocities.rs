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
//! Ensembles: by default one histogram pools every member's values (its
//! rows carry `member` = [`POOLED`], its result `pooled_members` = K);
//! [`Velocities::per_member`] makes one histogram per member instead, rows
//! sorted by bin, then member, all on one span (the largest |u| of every
//! member, so that the bins line up for the ensemble reduction; with
//! `--v-max` each member's histogram is the one its run alone gives).
//!
//! Memory: the values of the range are kept (8 bytes each, all members
//! together) so the bins can span exactly ±max|u|; past [`MAX_KEPT`] values
//! the span is frozen at 1.25 times the largest |u| seen so far, later
//! values are binned directly and those outside are counted in the result's
//! `outside`. `--v-max` fixes the span from the start (nothing is kept).

use chain_io::tables::velocities::{POOLED, Results, Row, Rows, Stored};
use chain_io::tables::{AnyResults, EnsembleResults};
use chain_io::{Frame, RowBuffer};
use chain_physics::Chain;
use serde_json::json;

pub use chain_io::tables::velocities::Scale;

use crate::analysis::{Analysis, Context, Needs, TimeRange};
use crate::error::{Error, Result};

/// Values kept in memory before the bin span is frozen (128 MiB).
pub const MAX_KEPT: usize = 1 << 24;

/// The most bins a histogram may have (8 MiB of counts per member): far
/// finer than any sample resolves, and a bound on what a typo can ask for.
pub const MAX_BINS: usize = 1 << 20;

/// Whether ±`span` in `bins` bins gives finite edges and densities: a bin
/// width of at least the smallest normal f64 (so 1/width, the most a
/// density can be, is finite) and 2·span finite.
fn span_is_usable(span: f64, bins: usize) -> bool {
    let w = 2.0 * span / bins as f64;
    span.is_finite() && w.is_finite() && w >= f64::MIN_POSITIVE
}

/// One member's histogram and sums.
#[derive(Debug, Clone)]
struct Member {
    member: u32,
    kept: Vec<f64>,
    counts: Vec<u64>,
    outside: u64,
    samples: u64,
    values: u64,
    sum_k: f64,
    sum_u2: f64,
}

impl Member {
    #[inline]
    fn bin(&mut self, u: f64, span: f64, bins: usize) {
        let w = 2.0 * span / bins as f64;
        let i = ((u + span) / w).floor();
        if i >= 0.0 && u <= span {
            let i = (i as usize).min(bins - 1);
            self.counts[i] += 1;
        } else {
            self.outside += 1;
        }
    }

    fn bin_kept(&mut self, span: f64, bins: usize) {
        for u in std::mem::take(&mut self.kept) {
            self.bin(u, span, bins);
        }
    }
}

/// The velocity histogram: every grain's (scaled) velocity at every
/// sample of the range, binned once the range is over; the members pooled
/// into one histogram unless [`Velocities::per_member`].
pub struct Velocities {
    input: String,
    chain: Chain,
    range: TimeRange,
    bins: usize,
    scale: Scale,
    v_max_opt: Option<f64>,
    per_member: bool,
    factor: Vec<f64>,
    mass_ref: f64,
    rows: Rows,
    keep_limit: usize,
    kept: usize,
    span: Option<f64>,
    max_abs: f64,
    members: Vec<Member>,
}

impl Velocities {
    /// `bins` bins of `scale`d velocities over `range`, spanning ±`v_max`
    /// (default: the largest |u| in the range).
    pub fn new(
        ctx: &Context,
        range: TimeRange,
        bins: usize,
        scale: Scale,
        v_max: Option<f64>,
    ) -> Result<Velocities> {
        if !(1..=MAX_BINS).contains(&bins) {
            return Err(Error::option(
                "--bins",
                format!("{bins}: expected 1 to {MAX_BINS}"),
            ));
        }
        if let Some(v) = v_max
            && !(v.is_finite() && v > 0.0 && span_is_usable(v, bins))
        {
            return Err(Error::option(
                "--v-max",
                format!(
                    "{v:e}: expected a positive speed in mm/µs whose {bins} bins have a finite \
                     width of at least {:e}",
                    f64::MIN_POSITIVE
                ),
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
            per_member: false,
            factor,
            mass_ref,
            rows: Rows::default(),
            keep_limit: MAX_KEPT,
            kept: 0,
            span: v_max,
            max_abs: 0.0,
            members: Vec::new(),
        })
    }

    /// Keep at most `limit` values before freezing the span (default
    /// `MAX_KEPT`, 2²⁴).
    pub fn with_keep_limit(mut self, limit: usize) -> Self {
        self.keep_limit = limit.max(1);
        self
    }

    /// One histogram per member of an ensemble instead of one pooled
    /// histogram (no effect on one member).
    pub fn per_member(mut self, yes: bool) -> Self {
        self.per_member = yes;
        self
    }

    fn member_at(&mut self, frame: &Frame<'_>) -> Result<&mut Member> {
        let slot = frame.slot;
        if slot == self.members.len() {
            self.members.push(Member {
                member: frame.member,
                kept: Vec::new(),
                counts: vec![0; self.bins],
                outside: 0,
                samples: 0,
                values: 0,
                sum_k: 0.0,
                sum_u2: 0.0,
            });
        } else if slot > self.members.len() {
            return Err(Error::input(
                &self.input,
                format!(
                    "a frame of member slot {slot} came before slot {}: frames must come in \
                     (time, member) order",
                    self.members.len()
                ),
            ));
        }
        Ok(&mut self.members[slot])
    }

    /// The rows of one histogram of `counts` over `total` values.
    #[allow(clippy::too_many_arguments)]
    fn histogram_row(
        &self,
        i: usize,
        span: f64,
        member: u32,
        count: u64,
        total: u64,
        mean_k: f64,
    ) -> Row {
        let w = 2.0 * span / self.bins as f64;
        Row {
            bin: i as u32,
            v_lo_mm_per_us: -span + i as f64 * w,
            v_hi_mm_per_us: -span + (i + 1) as f64 * w,
            v_mid_mm_per_us: -span + (i as f64 + 0.5) * w,
            member,
            count,
            density_per_mm_per_us: count as f64 / (total as f64 * w),
            mass_ref_mg: self.mass_ref,
            mean_kinetic_mg_mm2_per_us2: mean_k,
        }
    }

    fn results(&self, m: &Member, span: f64) -> Results {
        Results {
            from_us: self.range.from_us,
            to_us: self.range.to_us,
            samples: m.samples,
            values: m.values,
            outside: m.outside,
            span_mm_per_us: span,
            scale: self.scale,
            mass_ref_mg: self.mass_ref,
            mean_kinetic_mg_mm2_per_us2: m.sum_k / m.samples as f64,
            mean_u2_mm2_per_us2: m.sum_u2 / m.values as f64,
            pooled_members: None,
        }
    }
}

impl Analysis for Velocities {
    type Results = Stored;

    fn name(&self) -> &'static str {
        "velocities"
    }
    fn needs(&self) -> Needs {
        Needs { x: false, v: true }
    }
    fn parameters(&self) -> serde_json::Value {
        let mut p = json!({"from_us": self.range.from_us, "to_us": self.range.to_us,
                           "bins": self.bins, "scale": self.scale,
                           "v_max_mm_per_us": self.v_max_opt});
        if self.per_member {
            p["per_member"] = json!(true);
        }
        p
    }
    fn push(&mut self, frame: &Frame<'_>) -> Result<()> {
        if !self.range.contains(frame.t_us) {
            return Ok(());
        }
        let span = self.span;
        let bins = self.bins;
        let kinetic = self.chain.kinetic(frame.v_mm_per_us);
        let n = frame.v_mm_per_us.len();
        let mut max_abs = self.max_abs;
        let factor = std::mem::take(&mut self.factor);
        let m = self.member_at(frame)?;
        m.samples += 1;
        for (v, f) in frame.v_mm_per_us.iter().zip(&factor) {
            let u = v * f;
            m.sum_u2 += u * u;
            max_abs = max_abs.max(u.abs());
            match span {
                Some(s) => m.bin(u, s, bins),
                None => m.kept.push(u),
            }
        }
        m.values += n as u64;
        m.sum_k += kinetic;
        self.factor = factor;
        self.max_abs = max_abs;
        if span.is_none() {
            self.kept += n;
            if self.kept >= self.keep_limit {
                let s = 1.25 * self.max_abs.max(f64::MIN_POSITIVE);
                self.span = Some(s);
                for m in &mut self.members {
                    m.bin_kept(s, bins);
                }
                self.kept = 0;
            }
        }
        Ok(())
    }
    fn rows(&mut self) -> &mut dyn RowBuffer {
        &mut self.rows
    }
    fn finish(&mut self) -> Result<Stored> {
        if self.members.iter().all(|m| m.samples == 0) {
            return Err(Error::input(
                &self.input,
                format!(
                    "no sample between {} and {} µs",
                    self.range.from_us, self.range.to_us
                ),
            ));
        }
        let span = self.final_span()?;
        let members = std::mem::take(&mut self.members);
        let mut rows = std::mem::take(&mut self.rows);
        let out = if members.len() == 1 {
            let m = &members[0];
            let mean_k = m.sum_k / m.samples as f64;
            for (i, &count) in m.counts.iter().enumerate() {
                rows.push(self.histogram_row(i, span, m.member, count, m.values, mean_k));
            }
            AnyResults::One(self.results(m, span))
        } else if self.per_member {
            self.per_member_histograms(&members, span, &mut rows)?
        } else {
            self.pooled_histogram(&members, span, &mut rows)
        };
        self.rows = rows;
        Ok(out)
    }
}

/// The final histograms, once the range is over.
impl Velocities {
    /// The histogram's half-width: `--v-max`, or the largest |u| seen (the
    /// values kept so far binned now); an error if its bins are too narrow.
    fn final_span(&mut self) -> Result<f64> {
        let span = match self.span {
            Some(s) => s,
            None => {
                // All speeds 0 still need a positive span.
                let s = if self.max_abs > 0.0 {
                    self.max_abs
                } else {
                    1.0
                };
                let bins = self.bins;
                for m in &mut self.members {
                    m.bin_kept(s, bins);
                }
                s
            }
        };
        if !span_is_usable(span, self.bins) {
            return Err(Error::input(
                &self.input,
                format!(
                    "the velocities span ±{span:e} mm/µs: {} bins over it do not have a finite \
                     width of at least {:e}; fix the span with --v-max",
                    self.bins,
                    f64::MIN_POSITIVE
                ),
            ));
        }
        Ok(span)
    }

    /// One histogram per member (`--per-member`), rows by bin then member,
    /// into `rows`; the ensemble result.
    fn per_member_histograms(
        &self,
        members: &[Member],
        span: f64,
        rows: &mut Rows,
    ) -> Result<Stored> {
        let means: Vec<f64> = members.iter().map(|m| m.sum_k / m.samples as f64).collect();
        for i in 0..self.bins {
            for (m, &mean_k) in members.iter().zip(&means) {
                rows.push(self.histogram_row(i, span, m.member, m.counts[i], m.values, mean_k));
            }
        }
        let each = members
            .iter()
            .map(|m| (m.member, self.results(m, span)))
            .collect();
        Ok(AnyResults::Ensemble(
            EnsembleResults::of(each, None).map_err(|p| Error::input(&self.input, p))?,
        ))
    }

    /// One histogram of every member's values, into `rows`; its result
    /// names how many members it pools.
    fn pooled_histogram(&self, members: &[Member], span: f64, rows: &mut Rows) -> Stored {
        let mut all = members[0].clone();
        all.member = POOLED;
        for m in &members[1..] {
            for (a, c) in all.counts.iter_mut().zip(&m.counts) {
                *a += c;
            }
            all.outside += m.outside;
            all.samples += m.samples;
            all.values += m.values;
            all.sum_k += m.sum_k;
            all.sum_u2 += m.sum_u2;
        }
        let mean_k = all.sum_k / all.samples as f64;
        for (i, &count) in all.counts.iter().enumerate() {
            rows.push(self.histogram_row(i, span, POOLED, count, all.values, mean_k));
        }
        let mut r = self.results(&all, span);
        r.pooled_members = Some(members.len() as u32);
        AnyResults::One(r)
    }
}
