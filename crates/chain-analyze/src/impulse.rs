//! `impulse`: per sample and member the force of each wall on its end grain and the
//! cumulative impulse I(t) = ∫F dt (trapezoid rule over the samples); over a
//! time range (default the last 10 %) the mean force, the least-squares
//! slope of I(t), and the mean overlap parameter
//! ⟨δ^{3/2}⟩ = |F_avg|/(5/2·a) = D_w·|F_avg|/√R (Figs. 7b, d and 8).
//!
//! Signs follow the simulator's `summary.wall_impulse_*`: the left wall
//! pushes right (F ≥ 0), the right wall pushes left (F ≤ 0).

use chain_io::Frame;
use chain_io::tables::impulse::{Results, Row, Rows};
use chain_physics::{Chain, Side, hertz};
use serde_json::json;

use crate::analysis::{Context, MemberInfo, MemberState, Needs, PerMember, TimeRange};
use crate::energy::info;
use crate::error::{Error, Result};

/// Trapezoid integral and least-squares line of one wall over the range.
#[derive(Debug, Clone, Copy, Default)]
struct WallSums {
    /// Cumulative impulse from the first sample.
    impulse: f64,
    prev_f: f64,
    /// Integral of F over the range (trapezoid between range samples).
    range_integral: f64,
    range_prev_f: f64,
    // Sums for the slope of I(t) over the range, t shifted by the range start.
    st: f64,
    si: f64,
    stt: f64,
    sti: f64,
}

/// Wall forces and impulses member by member.
pub type Impulse = PerMember<ImpulseMember>;

/// One member's share of [`Impulse`].
#[derive(Debug, Clone)]
pub struct ImpulseMember {
    chain: Chain,
    input: String,
    member: u32,
    range: TimeRange,
    reported: (f64, f64),
    keep_rows: bool,
    prev_t: Option<f64>,
    range_first_t: Option<f64>,
    range_prev_t: f64,
    range_n: u64,
    left: WallSums,
    right: WallSums,
}

impl Impulse {
    /// Each member's reported (left, right) wall impulses from its record.
    pub fn new(ctx: &Context, range: TimeRange) -> Impulse {
        PerMember::from_proto(ImpulseMember::new(ctx, range), Some(ctx))
    }

    /// Results only, no table rows (for `summary`).
    pub fn without_rows(mut self) -> Self {
        self.proto_mut().keep_rows = false;
        self
    }
}

impl ImpulseMember {
    /// The prototype: the options, no member yet.
    pub fn new(ctx: &Context, range: TimeRange) -> ImpulseMember {
        ImpulseMember {
            chain: ctx.chain.clone(),
            input: ctx.input.clone(),
            member: 0,
            range,
            reported: (0.0, 0.0),
            keep_rows: true,
            prev_t: None,
            range_first_t: None,
            range_prev_t: 0.0,
            range_n: 0,
            left: WallSums::default(),
            right: WallSums::default(),
        }
    }

    /// Results only, no table rows.
    pub fn without_rows(mut self) -> Self {
        self.keep_rows = false;
        self
    }
}

impl MemberState for ImpulseMember {
    type Rows = Rows;
    type Results = Results;
    type Pooled = ();

    fn name(&self) -> &'static str {
        "impulse"
    }
    fn needs(&self) -> Needs {
        Needs { x: true, v: false }
    }
    fn parameters(&self) -> serde_json::Value {
        json!({"from_us": self.range.from_us, "to_us": self.range.to_us, "integration": "trapezoid"})
    }
    fn for_member(&self, _slot: usize, member: u32, i: Option<&MemberInfo>) -> Result<Self> {
        let i = info(&self.input, member, i)?;
        Ok(ImpulseMember {
            member,
            reported: i.reported_impulse,
            ..self.clone()
        })
    }
    fn run_ended(&mut self, info: &MemberInfo) {
        self.reported = info.reported_impulse;
    }
    fn push(&mut self, frame: &Frame<'_>, rows: &mut Rows) -> Result<()> {
        let t = frame.t_us;
        let (fl, fr) = self.chain.wall_forces(frame.x_mm);
        if let Some(pt) = self.prev_t {
            let h = 0.5 * (t - pt);
            self.left.impulse += h * (self.left.prev_f + fl);
            self.right.impulse += h * (self.right.prev_f + fr);
        }
        self.left.prev_f = fl;
        self.right.prev_f = fr;
        self.prev_t = Some(t);
        if self.range.contains(t) {
            let t_first = *self.range_first_t.get_or_insert(t);
            if self.range_n > 0 {
                let h = 0.5 * (t - self.range_prev_t);
                self.left.range_integral += h * (self.left.range_prev_f + fl);
                self.right.range_integral += h * (self.right.range_prev_f + fr);
            }
            self.range_prev_t = t;
            self.range_n += 1;
            let s = t - t_first;
            for (side, f) in [(&mut self.left, fl), (&mut self.right, fr)] {
                side.range_prev_f = f;
                side.st += s;
                side.si += side.impulse;
                side.stt += s * s;
                side.sti += s * side.impulse;
            }
        }
        if self.keep_rows {
            rows.push(Row {
                t_us: t,
                member: self.member,
                force_left_mg_mm_per_us2: fl,
                force_right_mg_mm_per_us2: fr,
                impulse_left_mg_mm_per_us: self.left.impulse,
                impulse_right_mg_mm_per_us: self.right.impulse,
            });
        }
        Ok(())
    }
    fn finish(&mut self, _rows: &mut Rows) -> Result<Results> {
        if self.range_n < 2 {
            return Err(Error::input(
                &self.input,
                format!(
                    "{} sample(s) between {} and {} µs; a mean force needs at least 2",
                    self.range_n, self.range.from_us, self.range.to_us
                ),
            ));
        }
        let duration = self.range_prev_t - self.range_first_t.unwrap_or(0.0);
        let n = self.range_n as f64;
        let slope = |s: &WallSums| {
            let d = n * s.stt - s.st * s.st;
            (d > 0.0).then(|| (n * s.sti - s.st * s.si) / d)
        };
        let fl = self.left.range_integral / duration;
        let fr = self.right.range_integral / duration;
        // ⟨δ^{3/2}⟩ from F = (5/2)a·δ^{3/2}; undefined at a free end (a = 0).
        let delta = |f: f64, wall: Side| {
            let a = self.chain.prefactors()[self.chain.contact_of(wall)];
            (a > 0.0).then(|| f.abs() / hertz::force_coefficient(a))
        };
        Ok(Results {
            from_us: self.range.from_us,
            to_us: self.range.to_us,
            samples: self.range_n,
            mean_force_left_mg_mm_per_us2: fl,
            mean_force_right_mg_mm_per_us2: fr,
            impulse_slope_left_mg_mm_per_us2: slope(&self.left),
            impulse_slope_right_mg_mm_per_us2: slope(&self.right),
            delta32_left_mm3_2: delta(fl, Side::Left),
            delta32_right_mm3_2: delta(fr, Side::Right),
            impulse_total_left_mg_mm_per_us: self.left.impulse,
            impulse_total_right_mg_mm_per_us: self.right.impulse,
            reported_impulse_left_mg_mm_per_us: self.reported.0,
            reported_impulse_right_mg_mm_per_us: self.reported.1,
        })
    }
}
