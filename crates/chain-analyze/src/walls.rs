//! `walls`: grain–wall contact episodes, one row each, for every member;
//! and the dwell of the initial solitary wave (ISW) at the far wall beside
//! the two-body Hertz contact time of the end grain on that wall.
//!
//! An episode at a wall is a maximal run of samples with the wall's overlap
//! δ > 0 (left: δ = −x_1, right: δ = x_N; `chain_physics::Chain`). Its start
//! and end are the zero crossings of δ, interpolated linearly between the
//! last sample outside and the first inside (and back): the time resolution
//! is the sample interval, and the interpolation makes the error much
//! smaller where the grain moves freely just outside the contact (δ is
//! linear there). The impulse is ∫F dt with F = 5/2·a·δ^{3/2}
//! (`chain_physics::hertz::force`, a the wall's prefactor from the run
//! record), by the trapezoid rule over the samples with F = 0 at the
//! interpolated ends. The speeds toward (away from) the wall are the
//! largest sampled or interpolated ones before (after) the sample of the
//! peak overlap.
//!
//! Rows are written at the end, sorted by wall, episode index, then
//! member, so that `chain-analyze ensemble` reduces the n-th episode at a
//! wall over the members (where every member has one).

use chain_io::Frame;
use chain_io::tables::walls::{OPEN_AT_END, OPEN_AT_START, Results, Row, Rows, Wall};
use chain_io::{KickRecord, RunRecord};
use chain_physics::{Chain, Side, hertz};
use serde_json::json;

use crate::analysis::{Context, MemberInfo, MemberState, Needs, PerMember};
use crate::error::Result;

/// Wall-contact episodes member by member.
pub type Walls = PerMember<WallsMember>;

/// The wall opposite the kicked end: the end nearer the grain of the
/// strongest kick is the kicked end (grain g with 2g < N + 1 is at the left;
/// for the middle grain, 2g = N + 1, the far wall is the one the kick
/// points to); `None` without a kick or at a free end.
pub fn far_wall(run: &RunRecord) -> Option<Wall> {
    far_wall_of(&run.kicks, &run.chain())
}

fn far_wall_of(kicks: &[KickRecord], chain: &Chain) -> Option<Wall> {
    let n = chain.len() as u64;
    let k = kicks
        .iter()
        .filter(|k| k.v_mm_per_us != 0.0)
        .max_by(|a, b| a.v_mm_per_us.abs().total_cmp(&b.v_mm_per_us.abs()))?;
    let g = k.grain as u64;
    let (wall, side) = match (2 * g).cmp(&(n + 1)) {
        std::cmp::Ordering::Less => (Wall::Right, Side::Right),
        std::cmp::Ordering::Greater => (Wall::Left, Side::Left),
        std::cmp::Ordering::Equal if k.v_mm_per_us > 0.0 => (Wall::Right, Side::Right),
        std::cmp::Ordering::Equal => (Wall::Left, Side::Left),
    };
    chain.has_wall(side).then_some(wall)
}

/// An episode in progress.
#[derive(Debug, Clone, Copy)]
struct Open {
    start: f64,
    peak: f64,
    impulse: f64,
    last_t: f64,
    last_f: f64,
    speed_in: f64,
    speed_out: f64,
    past_peak: bool,
    censored: u32,
}

/// One wall's state.
#[derive(Debug, Clone)]
struct WallState {
    /// 0 left, 1 right.
    index: u32,
    grain: u32,
    a: f64,
    mass: f64,
    open: Option<Open>,
    prev: Option<(f64, f64, f64)>,
    episodes: Vec<Row>,
    /// The (t, δ) of the first episode until δ falls below half its
    /// running maximum (the far wall only; `None` elsewhere).
    trace: Option<Vec<(f64, f64)>>,
    trace_done: bool,
    trace_max: f64,
}

/// Most (t, δ) points kept of the ISW's first pulse.
pub const MAX_TRACE: usize = 1 << 22;

/// The first pulse of an episode's overlap: its peak and where δ crosses
/// half of it, going up and coming down (linear between points).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pulse {
    pub peak: f64,
    pub rise_us: f64,
    pub fall_us: f64,
}

/// The first pulse of `trace` (time order, δ ≥ 0): the running maximum of δ
/// up to where δ first falls below half of it; `None` if it never does.
pub fn first_pulse(trace: &[(f64, f64)]) -> Option<Pulse> {
    let mut k = 0;
    let mut fall = None;
    for (i, &(_, d)) in trace.iter().enumerate() {
        if d > trace[k].1 {
            k = i;
        } else if d < 0.5 * trace[k].1 {
            fall = Some(i);
            break;
        }
    }
    let i = fall?;
    let (tp, p) = trace[k];
    let half = 0.5 * p;
    let cross = |a: (f64, f64), b: (f64, f64)| a.0 + (b.0 - a.0) * (half - a.1) / (b.1 - a.1);
    let j = trace[..k].iter().rposition(|&(_, d)| d < half);
    let rise_us = j.map_or(tp, |j| cross(trace[j], trace[j + 1]));
    Some(Pulse {
        peak: p,
        rise_us,
        fall_us: cross(trace[i - 1], trace[i]),
    })
}

impl WallState {
    fn new(index: u32, chain: &Chain) -> WallState {
        let side = if index == 0 { Side::Left } else { Side::Right };
        let n = chain.len();
        let k = chain.contact_of(side);
        WallState {
            index,
            grain: if index == 0 { 1 } else { n as u32 },
            a: chain.prefactors()[k],
            mass: chain.masses()[if index == 0 { 0 } else { n - 1 }],
            open: None,
            prev: None,
            episodes: Vec::new(),
            trace: None,
            trace_done: false,
            trace_max: 0.0,
        }
    }

    /// Records the first episode's (t, δ) while it lasts.
    fn record(&mut self, t: f64, d: f64) {
        let Some(tr) = &mut self.trace else { return };
        if self.trace_done || !self.episodes.is_empty() {
            return;
        }
        tr.push((t, d));
        self.trace_max = self.trace_max.max(d);
        if d < 0.5 * self.trace_max || tr.len() >= MAX_TRACE {
            self.trace_done = true;
        }
    }

    /// One sample: overlap δ and the grain's velocity toward the wall u (dδ/dt).
    fn push(&mut self, t: f64, d: f64, u: f64, member: u32) {
        if self.a <= 0.0 {
            return;
        }
        let f = hertz::force(self.a, d);
        if d > 0.0 {
            match (&mut self.open, self.prev) {
                (Some(o), _) => {
                    o.impulse += 0.5 * (t - o.last_t) * (o.last_f + f);
                    if d > o.peak {
                        o.peak = d;
                    } else {
                        o.past_peak = true;
                    }
                    if o.past_peak {
                        o.speed_out = o.speed_out.max(-u);
                    } else {
                        o.speed_in = o.speed_in.max(u);
                    }
                    o.last_t = t;
                    o.last_f = f;
                }
                (None, prev) => {
                    let (start, speed, censored) = match prev {
                        Some((tp, dp, up)) => {
                            let s = -dp / (d - dp);
                            (tp + s * (t - tp), up + s * (u - up), 0)
                        }
                        None => (t, u, OPEN_AT_START),
                    };
                    self.open = Some(Open {
                        start,
                        peak: d,
                        impulse: 0.5 * (t - start) * f,
                        last_t: t,
                        last_f: f,
                        speed_in: speed.max(u),
                        speed_out: (-u).max(0.0),
                        past_peak: false,
                        censored,
                    });
                    self.record(start, 0.0);
                }
            }
        } else if let (Some(o), Some((tp, dp, up))) = (self.open, self.prev) {
            let s = dp / (dp - d);
            let end = tp + s * (t - tp);
            let out = -(up + s * (u - up));
            let o = Open {
                impulse: o.impulse + 0.5 * (end - o.last_t) * o.last_f,
                speed_out: o.speed_out.max(out),
                ..o
            };
            self.record(end, 0.0);
            self.close(o, end, member);
        }
        if d > 0.0 {
            self.record(t, d);
        }
        self.prev = Some((t, d, u));
    }

    fn close(&mut self, o: Open, end: f64, member: u32) {
        self.open = None;
        let hertz_time_us = if o.speed_in > 0.0 {
            hertz::contact_time(hertz::reduced_mass_on_wall(self.mass), self.a, o.speed_in)
        } else {
            f64::NAN
        };
        self.episodes.push(Row {
            wall: self.index,
            episode: self.episodes.len() as u32 + 1,
            member,
            grain: self.grain,
            start_us: o.start,
            end_us: end,
            duration_us: end - o.start,
            peak_overlap_mm: o.peak,
            impulse_mg_mm_per_us: o.impulse,
            speed_in_mm_per_us: o.speed_in,
            speed_out_mm_per_us: o.speed_out,
            hertz_time_us,
            censored: o.censored,
        });
    }

    fn finish(&mut self, member: u32) {
        if let Some(o) = self.open {
            let end = o.last_t;
            self.close(
                Open {
                    censored: o.censored | OPEN_AT_END,
                    ..o
                },
                end,
                member,
            );
        }
    }
}

/// One member's share of [`Walls`].
#[derive(Debug, Clone)]
pub struct WallsMember {
    member: u32,
    far_wall: Option<Wall>,
    sample_every_us: f64,
    samples: u64,
    walls: [WallState; 2],
}

impl Walls {
    /// The episodes of every member of `ctx`; `far_wall` from [`far_wall`].
    pub fn new(ctx: &Context, far_wall: Option<Wall>) -> Walls {
        let proto = WallsMember {
            member: 0,
            far_wall,
            sample_every_us: ctx.sample_every_us,
            samples: 0,
            walls: [WallState::new(0, &ctx.chain), WallState::new(1, &ctx.chain)],
        };
        let mut proto = proto;
        if let Some(w) = far_wall {
            proto.walls[if w == Wall::Left { 0 } else { 1 }].trace = Some(Vec::new());
        }
        PerMember::from_proto(proto, Some(ctx))
    }
}

impl WallsMember {
    fn results(&self) -> Results {
        let count = |w: usize| self.walls[w].episodes.len() as u64;
        let censored = self
            .walls
            .iter()
            .flat_map(|w| &w.episodes)
            .filter(|r| r.censored != 0)
            .count() as u64;
        let isw = self.far_wall.and_then(|w| {
            let i = if w == Wall::Left { 0 } else { 1 };
            self.walls[i].episodes.first()
        });
        let complete = isw.map(|r| r.censored & OPEN_AT_END == 0);
        let hertz = isw.and_then(|r| r.hertz_time_us.is_finite().then_some(r.hertz_time_us));
        let far = self
            .far_wall
            .map(|w| &self.walls[if w == Wall::Left { 0 } else { 1 }]);
        let pulse = far.and_then(|w| w.trace.as_deref()).and_then(first_pulse);
        let hertz_half = far.zip(isw).and_then(|(w, r)| {
            (r.speed_in_mm_per_us > 0.0).then(|| {
                hertz::overlap_width(
                    hertz::reduced_mass_on_wall(w.mass),
                    w.a,
                    r.speed_in_mm_per_us,
                    0.5,
                )
            })
        });
        let half = pulse.map(|p| p.fall_us - p.rise_us);
        Results {
            sample_interval_us: self.sample_every_us,
            samples: self.samples,
            episodes_left: count(0),
            episodes_right: count(1),
            censored,
            far_wall: self.far_wall,
            isw_start_us: isw.map(|r| r.start_us),
            isw_end_us: isw.map(|r| r.end_us),
            isw_dwell_us: isw.map(|r| r.duration_us),
            isw_complete: complete,
            isw_speed_in_mm_per_us: isw.map(|r| r.speed_in_mm_per_us),
            isw_peak_overlap_mm: isw.map(|r| r.peak_overlap_mm),
            isw_impulse_mg_mm_per_us: isw.map(|r| r.impulse_mg_mm_per_us),
            hertz_contact_time_us: hertz,
            isw_dwell_over_hertz: isw.zip(hertz).map(|(r, h)| r.duration_us / h),
            isw_pulse_peak_mm: pulse.map(|p| p.peak),
            isw_pulse_rise_us: pulse.map(|p| p.rise_us),
            isw_pulse_fall_us: pulse.map(|p| p.fall_us),
            isw_half_width_us: half,
            hertz_half_width_us: hertz_half,
            isw_half_width_over_hertz: half.zip(hertz_half).map(|(m, h)| m / h),
        }
    }
}

impl MemberState for WallsMember {
    type Rows = Rows;
    type Results = Results;
    type Pooled = ();

    fn name(&self) -> &'static str {
        "walls"
    }
    fn needs(&self) -> Needs {
        Needs { x: true, v: true }
    }
    fn parameters(&self) -> serde_json::Value {
        json!({"far_wall": self.far_wall, "interpolation": "linear zero crossing",
               "integration": "trapezoid", "resolution_us": self.sample_every_us})
    }
    fn for_member(&self, _slot: usize, member: u32, _info: Option<&MemberInfo>) -> Result<Self> {
        Ok(WallsMember {
            member,
            ..self.clone()
        })
    }
    fn push(&mut self, frame: &Frame<'_>, _rows: &mut Rows) -> Result<()> {
        let (x, v) = (frame.x_mm, frame.v_mm_per_us);
        let n = x.len();
        self.samples += 1;
        // Left: δ = −x_1, dδ/dt = −v_1; right: δ = x_N, dδ/dt = v_N.
        self.walls[0].push(frame.t_us, Chain::left_overlap(x), -v[0], self.member);
        self.walls[1].push(frame.t_us, Chain::right_overlap(x), v[n - 1], self.member);
        Ok(())
    }
    fn finish(&mut self, rows: &mut Rows) -> Result<Results> {
        let mut r = Self::finish_all(std::slice::from_mut(self), rows)?;
        Ok(r.pop().expect("one member"))
    }
    /// Wall by wall, episode by episode, every member's row.
    fn finish_all(states: &mut [Self], rows: &mut Rows) -> Result<Vec<Results>> {
        for s in states.iter_mut() {
            let m = s.member;
            s.walls.iter_mut().for_each(|w| w.finish(m));
        }
        for w in 0..2 {
            let most = states
                .iter()
                .map(|s| s.walls[w].episodes.len())
                .max()
                .unwrap_or(0);
            for e in 0..most {
                for s in states.iter() {
                    if let Some(row) = s.walls[w].episodes.get(e) {
                        rows.push(*row);
                    }
                }
            }
        }
        Ok(states.iter().map(|s| s.results()).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_far_wall_is_opposite_the_strongest_kick() {
        let chain = Chain::new(vec![1.0; 4], vec![1.0; 5]);
        let kick = |grain, v| KickRecord {
            grain,
            v_mm_per_us: v,
        };
        assert_eq!(far_wall_of(&[kick(1, 1.0)], &chain), Some(Wall::Right));
        assert_eq!(far_wall_of(&[kick(4, -1.0)], &chain), Some(Wall::Left));
        assert_eq!(
            far_wall_of(&[kick(1, 0.1), kick(4, -1.0)], &chain),
            Some(Wall::Left)
        );
        assert_eq!(far_wall_of(&[], &chain), None);
        let free_right = Chain::new(vec![1.0; 4], vec![1.0, 1.0, 1.0, 1.0, 0.0]);
        assert_eq!(far_wall_of(&[kick(1, 1.0)], &free_right), None);
        let odd = Chain::new(vec![1.0; 3], vec![1.0; 4]);
        assert_eq!(far_wall_of(&[kick(2, 1.0)], &odd), Some(Wall::Right));
        assert_eq!(far_wall_of(&[kick(2, -1.0)], &odd), Some(Wall::Left));
    }

    /// A grain moving freely into a wall and out: δ linear outside, so the
    /// interpolated ends are exact; a triangle of F gives the trapezoid.
    #[test]
    fn episodes_from_hand_built_overlaps() {
        let chain = Chain::new(vec![2.0], vec![0.0, 1.0]);
        let mut w = WallState::new(1, &chain);
        // δ: −0.5, 0.5, 1.0, 0.5, −0.5 at t = 0..4, dδ/dt = 1, 0.5, 0, −0.5, −1.
        for (t, d, u) in [
            (0.0, -0.5, 1.0),
            (1.0, 0.5, 0.5),
            (2.0, 1.0, 0.0),
            (3.0, 0.5, -0.5),
            (4.0, -0.5, -1.0),
        ] {
            w.push(t, d, u, 7);
        }
        w.finish(7);
        assert_eq!(w.episodes.len(), 1);
        let r = w.episodes[0];
        assert_eq!((r.start_us, r.end_us, r.duration_us), (0.5, 3.5, 3.0));
        assert_eq!((r.member, r.grain, r.wall, r.censored), (7, 1, 1, 0));
        assert_eq!(r.peak_overlap_mm, 1.0);
        let f = |d: f64| hertz::force(1.0, d);
        let want = 0.5 * 0.5 * f(0.5)
            + 0.5 * (f(0.5) + f(1.0))
            + 0.5 * (f(1.0) + f(0.5))
            + 0.5 * 0.5 * f(0.5);
        assert!((r.impulse_mg_mm_per_us - want).abs() < 1e-15);
        // Interpolated at the crossings: 0.75 in, 0.75 out.
        assert_eq!((r.speed_in_mm_per_us, r.speed_out_mm_per_us), (0.75, 0.75));
        assert_eq!(
            r.hertz_time_us,
            hertz::contact_time(2.0, 1.0, 0.75),
            "the wall's a and the grain's mass"
        );
    }

    #[test]
    fn the_first_pulse_of_a_trace() {
        // Up to 4, down to 1.5 (< 2): the pulse ends there.
        let tr = [
            (0.0, 0.0),
            (1.0, 1.0),
            (2.0, 3.0),
            (3.0, 4.0),
            (4.0, 3.0),
            (5.0, 1.5),
            (6.0, 9.0),
        ];
        let p = first_pulse(&tr).unwrap();
        assert_eq!(p.peak, 4.0);
        assert_eq!(p.rise_us, 1.5);
        assert_eq!(p.fall_us, 4.0 + 1.0 / 1.5);
        // Never below half: no pulse.
        assert_eq!(first_pulse(&tr[..5]), None);
        assert_eq!(first_pulse(&[]), None);
    }

    #[test]
    fn episodes_cut_by_the_file_are_flagged() {
        let chain = Chain::new(vec![1.0], vec![1.0, 0.0]);
        let mut w = WallState::new(0, &chain);
        w.push(0.0, 0.2, 0.0, 0);
        w.push(1.0, -0.2, -0.4, 0);
        w.push(2.0, 0.2, 0.4, 0);
        w.finish(0);
        let c: Vec<u32> = w.episodes.iter().map(|r| r.censored).collect();
        assert_eq!(c, [OPEN_AT_START, OPEN_AT_END]);
        assert_eq!(w.episodes[0].start_us, 0.0);
        assert_eq!(w.episodes[0].end_us, 0.5);
        assert_eq!(w.episodes[1].episode, 2);
        assert_eq!(w.episodes[1].end_us, 2.0);
        // A free end has no episodes.
        let mut free = WallState::new(1, &chain);
        free.push(0.0, 1.0, 1.0, 0);
        free.finish(0);
        assert!(free.episodes.is_empty());
    }
}
