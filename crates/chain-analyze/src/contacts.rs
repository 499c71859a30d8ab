//! `contacts`: per sample and member the number of closed (δ > 0)
//! grain–grain and grain–wall contacts, and their mean and spread over a
//! time range (default the last 10 %) (Fig. 7a, c); an ensemble also pools
//! them over every sample of the range of every member.

use chain_io::Frame;
use chain_io::tables::contacts::{Pooled, Results, Row, Rows};
use chain_physics::Chain;
use serde_json::json;

use crate::analysis::{Context, MemberInfo, MemberState, Needs, PerMember, TimeRange};
use crate::error::{Error, Result};

/// Mean and population standard deviation of a stream of numbers.
#[derive(Debug, Clone, Copy, Default)]
pub struct Moments {
    n: u64,
    sum: f64,
    sum_sq: f64,
}

impl Moments {
    #[inline]
    pub fn add(&mut self, x: f64) {
        self.n += 1;
        self.sum += x;
        self.sum_sq += x * x;
    }
    /// Both streams together.
    pub fn merge(&mut self, other: &Moments) {
        self.n += other.n;
        self.sum += other.sum;
        self.sum_sq += other.sum_sq;
    }
    pub fn count(&self) -> u64 {
        self.n
    }
    pub fn mean(&self) -> Option<f64> {
        (self.n > 0).then(|| self.sum / self.n as f64)
    }
    pub fn std(&self) -> Option<f64> {
        let m = self.mean()?;
        Some((self.sum_sq / self.n as f64 - m * m).max(0.0).sqrt())
    }
}

/// Contact counts member by member.
pub type Contacts = PerMember<ContactsMember>;

/// One member's share of [`Contacts`].
#[derive(Debug, Clone)]
pub struct ContactsMember {
    chain: Chain,
    input: String,
    member: u32,
    range: TimeRange,
    keep_rows: bool,
    gg_m: Moments,
    gw_m: Moments,
}

impl Contacts {
    /// Contact counts and overlaps of `ctx`'s chain over `range`.
    pub fn new(ctx: &Context, range: TimeRange) -> Contacts {
        PerMember::from_proto(ContactsMember::new(ctx, range), Some(ctx))
    }

    /// Results only, no table rows (for `summary`).
    pub fn without_rows(mut self) -> Self {
        self.proto_mut().keep_rows = false;
        self
    }
}

impl ContactsMember {
    /// The prototype: the options, no member yet.
    pub fn new(ctx: &Context, range: TimeRange) -> ContactsMember {
        ContactsMember {
            chain: ctx.chain.clone(),
            input: ctx.input.clone(),
            member: 0,
            range,
            keep_rows: true,
            gg_m: Moments::default(),
            gw_m: Moments::default(),
        }
    }

    /// Results only, no table rows.
    pub fn without_rows(mut self) -> Self {
        self.keep_rows = false;
        self
    }

    fn results(&self, gg: &Moments, gw: &Moments) -> Result<Results> {
        let (Some(gg_mean), Some(gg_std), Some(gw_mean), Some(gw_std)) =
            (gg.mean(), gg.std(), gw.mean(), gw.std())
        else {
            return Err(Error::input(
                &self.input,
                format!(
                    "no sample between {} and {} µs",
                    self.range.from_us, self.range.to_us
                ),
            ));
        };
        Ok(Results {
            from_us: self.range.from_us,
            to_us: self.range.to_us,
            samples: gg.count(),
            grain_grain_mean: gg_mean,
            grain_grain_std: gg_std,
            grain_wall_mean: gw_mean,
            grain_wall_std: gw_std,
        })
    }

    /// The statistics over every sample of the range of every member of
    /// `states` (`None` without a sample or a state).
    pub fn pooled_of<'a>(mut states: impl Iterator<Item = &'a ContactsMember>) -> Option<Pooled> {
        let first = states.next()?;
        let (mut gg, mut gw) = (first.gg_m, first.gw_m);
        for s in states {
            gg.merge(&s.gg_m);
            gw.merge(&s.gw_m);
        }
        first.results(&gg, &gw).ok()
    }
}

impl MemberState for ContactsMember {
    type Rows = Rows;
    type Results = Results;
    type Pooled = Pooled;

    fn name(&self) -> &'static str {
        "contacts"
    }
    fn needs(&self) -> Needs {
        Needs { x: true, v: false }
    }
    fn parameters(&self) -> serde_json::Value {
        json!({"from_us": self.range.from_us, "to_us": self.range.to_us})
    }
    fn for_member(&self, _slot: usize, member: u32, _info: Option<&MemberInfo>) -> Result<Self> {
        Ok(ContactsMember {
            member,
            ..self.clone()
        })
    }
    fn push(&mut self, frame: &Frame<'_>, rows: &mut Rows) -> Result<()> {
        let c = self.chain.contacts(frame.x_mm);
        if self.range.contains(frame.t_us) {
            self.gg_m.add(c.grain_grain as f64);
            self.gw_m.add(c.grain_wall as f64);
        }
        if self.keep_rows {
            rows.push(Row {
                t_us: frame.t_us,
                member: self.member,
                grain_grain: c.grain_grain,
                grain_wall: c.grain_wall,
            });
        }
        Ok(())
    }
    fn finish(&mut self, _rows: &mut Rows) -> Result<Results> {
        self.results(&self.gg_m, &self.gw_m)
    }
    fn pooled(states: &[Self]) -> Option<Pooled> {
        Self::pooled_of(states.iter())
    }
}
