//! `transmission`: a pulse meeting an interface — how much of its energy
//! crosses, how much stays on the incident side and how much stays near
//! the interface — sample by sample and member by member.
//!
//! The energy is split over the grains exactly: grain i holds
//!
//! ```text
//! e_i = m_i v_i²/2 + ½ V_{i−1}(δ_{i−1}) + ½ V_i(δ_i),
//! ```
//!
//! contact i − 1 joining it to its left neighbour and contact i to its
//! right one, each contact's own potential (Hertz a δ^{5/2} or a power law
//! k δ^{p+1}/(p + 1): [`chain_physics::Chain::law`]); a wall's contact goes
//! wholly to its grain (the wall holds no energy). So Σ e_i = K + V, the
//! chain's energy, up to rounding. With the interface at contact k (between
//! grains k and k + 1) and W grains of near zone on either side:
//!
//! * E_left: grains 1 ..= k − W, the incident side;
//! * E_near: grains k − W + 1 ..= k + W, what the interface holds;
//! * E_right: grains k + W + 1 ..= N, what crossed.
//!
//! Energy leaves a zone only through the contacts at its edges (the walls
//! do no work), so E_right can change only while something crosses the
//! near zone's right edge. The fractions R = E_left/E_0 and T = E_right/E_0
//! (E_0 the energy at the first sample) are read at one sample: the last
//! before the transmitted front (a grain of e_i ≥ F·E_0) enters the far
//! wall's zone (its last max(W, 1) grains), or before a reflected front
//! enters the near wall's zone once the incident pulse has left it —
//! after that, energy coming back from a wall could reach the interface
//! again — or at `--at-us`.
//!
//! Physics (Nesterenko, *Dynamics of Heterogeneous Materials*, Springer
//! 2001, ch. 1): a solitary wave running from light grains into heavy ones
//! is partly reflected (the light grains bounce back); one running from
//! heavy grains into light ones is transmitted whole but breaks into a
//! train of solitary waves, the heavy grains pushing the light chain like
//! a slowing piston. Identical media on both sides reflect nothing.

use std::ops::Range;

use chain_io::tables::transmission::{AtFrom, InterfaceFrom, Results, Row, Rows};
use chain_io::{Frame, RunRecord};
use chain_physics::Chain;
use serde_json::json;

use crate::analysis::{Context, MemberInfo, MemberState, Needs, PerMember};
use crate::error::{Error, Result};

/// The default near zone, grains on either side of the interface contact.
/// The grains whose contacts are not those of either medium are k and
/// k + 1 (their common contact mixes the two); one more on each side holds
/// the contacts that join them to the media. A solitary wave is about five
/// grains wide, so 2 keeps the zone narrower than a pulse, which leaves it
/// within about one pulse transit.
pub const NEAR: u32 = 2;
/// The default share of E_0 at which a grain carries a pulse (its front,
/// or a peak that counts): a solitary wave's tail falls faster than
/// exponentially, so the front is a grain or two ahead of the peak, and a
/// pulse of ≥ 0.3 % of E_0 (its peak grain ≈ a third of it) is seen.
pub const FLOOR: f64 = 1e-3;

/// The options of `transmission`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// The interface contact k (1 ..= N − 1); `None`: found from the run.
    pub interface: Option<u32>,
    /// W, grains of near zone on either side.
    pub near: u32,
    /// F, the share of E_0 at which a grain carries a pulse.
    pub floor: f64,
    /// Read the fractions at the first sample at or after this time, µs.
    pub at_us: Option<f64>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            interface: None,
            near: NEAR,
            floor: FLOOR,
            at_us: None,
        }
    }
}

/// The potential of contact k (0 ..= N) of `chain` at displacements `x`,
/// both walls at 0: the chain's own law of that contact.
#[inline]
fn contact_potential(chain: &Chain, x: &[f64], k: usize) -> f64 {
    chain.potential_of_contact(k, Chain::overlap(x, k))
}

/// Every grain's energy e_i into `e` (cleared first): its kinetic energy
/// and half of each of its contacts' potential, a wall's contact wholly.
/// Σ e_i is `chain.energy(x, v)` up to rounding (walls at 0).
pub fn grain_energies(chain: &Chain, x: &[f64], v: &[f64], e: &mut Vec<f64>) {
    let n = chain.len();
    e.clear();
    e.extend(chain.masses().iter().zip(v).map(|(m, v)| 0.5 * m * v * v));
    for k in 0..=n {
        let p = contact_potential(chain, x, k);
        match k {
            0 => e[0] += p,
            k if k == n => e[n - 1] += p,
            k => {
                e[k - 1] += 0.5 * p;
                e[k] += 0.5 * p;
            }
        }
    }
}

/// Whether grains i and j (1-based) of `run` are the same: mass, radius
/// and material.
fn same_grains(run: &RunRecord, chain: &Chain, i: u32, j: u32) -> bool {
    match (run.grain(i), run.grain(j)) {
        (Some(a), Some(b)) => {
            a.mass_mg == b.mass_mg && a.radius_mm == b.radius_mm && a.material == b.material
        }
        _ => chain.masses()[i as usize - 1] == chain.masses()[j as usize - 1],
    }
}

/// "3, 7, 9, …": the first few of `ks`.
fn listed(ks: &[u32]) -> String {
    let mut s: Vec<String> = ks.iter().take(4).map(u32::to_string).collect();
    if ks.len() > 4 {
        s.push("…".into());
    }
    s.join(", ")
}

/// The interface of a run: the one contact k (1 ..= N − 1) whose grains k
/// and k + 1 differ (a law change beside it, on contacts k − 1 → k or
/// k → k + 1, is the same interface: contact k mixes the two media); or,
/// with identical grains, the one change of law between grain–grain
/// contacts k and k + 1 (the interface is contact k, the last of the first
/// law). Otherwise a problem asking for `--interface`.
pub fn find_interface(
    run: &RunRecord,
    chain: &Chain,
) -> std::result::Result<(u32, InterfaceFrom), String> {
    let n = chain.len() as u32;
    let grains: Vec<u32> = (1..n)
        .filter(|&k| !same_grains(run, chain, k, k + 1))
        .collect();
    let laws: Vec<u32> = (1..n.saturating_sub(1))
        .filter(|&k| chain.law(k as usize) != chain.law(k as usize + 1))
        .collect();
    let ask = "name one with --interface K (the contact after grain K)";
    match grains.as_slice() {
        [k] => {
            let others: Vec<u32> = laws
                .iter()
                .copied()
                .filter(|&j| j + 1 != *k && j != *k)
                .collect();
            if others.is_empty() {
                Ok((*k, InterfaceFrom::Grains))
            } else {
                Err(format!(
                    "several interfaces: the grains change at contact {k}, the contact law \
                     after contacts {}; {ask}",
                    listed(&others)
                ))
            }
        }
        [] => match laws.as_slice() {
            [k] => Ok((*k, InterfaceFrom::Laws)),
            [] => Err(format!(
                "no interface: every grain and every grain–grain contact law is the same; {ask}"
            )),
            _ => Err(format!(
                "several interfaces: the contact law changes after contacts {}; {ask}",
                listed(&laws)
            )),
        },
        _ => Err(format!(
            "several interfaces: the grains change at contacts {}; {ask}",
            listed(&grains)
        )),
    }
}

/// The zones as 0-based grain index ranges.
#[derive(Debug, Clone, PartialEq)]
struct Zones {
    left: Range<usize>,
    near: Range<usize>,
    right: Range<usize>,
    /// The near and the far wall's zones: max(W, 1) grains at each end.
    near_wall: Range<usize>,
    far_wall: Range<usize>,
}

impl Zones {
    fn new(n: usize, k: usize, w: usize) -> Zones {
        let (a, b) = (k.saturating_sub(w), (k + w).min(n));
        let wall = w.clamp(1, n);
        Zones {
            left: 0..a,
            near: a..b,
            right: b..n,
            near_wall: 0..wall,
            far_wall: n - wall..n,
        }
    }
}

/// Local maxima of u_i = `sign` · v_i > 0 over the grains `range`
/// (neighbours outside the range count; beyond the chain there are none)
/// at grains with e_i ≥ `floor`: pulses running the way `sign` says.
fn pulses(v: &[f64], e: &[f64], range: Range<usize>, sign: f64, floor: f64) -> u32 {
    let u = |i: usize| sign * v[i];
    range
        .filter(|&i| {
            let ui = u(i);
            ui > 0.0
                && e[i] >= floor
                && (i == 0 || ui > u(i - 1))
                && (i + 1 == v.len() || ui >= u(i + 1))
        })
        .count() as u32
}

/// The energies of one sample and the pulses in it.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Snapshot {
    t: f64,
    left: f64,
    near: f64,
    right: f64,
    reflected: u32,
    transmitted: u32,
}

/// The energy across the interface of every member.
pub type Transmission = PerMember<TransmissionMember>;

/// One member's share of [`Transmission`].
#[derive(Debug, Clone)]
pub struct TransmissionMember {
    chain: Chain,
    member: u32,
    opts: Options,
    interface: u32,
    from: InterfaceFrom,
    zones: Zones,
    input: String,
    e: Vec<f64>,
    e0: Option<f64>,
    initial_right: Option<f64>,
    /// The incident pulse has left the near wall's zone.
    left_armed: bool,
    prev: Option<Snapshot>,
    picked: Option<(Snapshot, AtFrom)>,
    samples: u64,
    max_partition: f64,
    max_energy: f64,
}

impl Transmission {
    /// The analysis of `ctx`'s chain, whose record is `run`.
    pub fn new(ctx: &Context, run: &RunRecord, opts: Options) -> Result<Transmission> {
        ctx.require_plain("transmission")?;
        if let Some(t) = ctx.later_kick_times_us.first() {
            return Err(Error::input(
                &ctx.input,
                format!(
                    "transmission follows the pulse of the kicks at t = 0, and this run kicks again at {t} µs"
                ),
            ));
        }
        let n = ctx.chain.len();
        if !(opts.floor > 0.0 && opts.floor < 1.0) {
            return Err(Error::option(
                "--floor",
                format!("{}: expected a number in (0, 1)", opts.floor),
            ));
        }
        if let Some(t) = opts.at_us {
            let eps = 1e-9 * (1.0 + ctx.t_last_us.abs());
            if !(t.is_finite() && t >= ctx.t_first_us - eps && t <= ctx.t_last_us + eps) {
                return Err(Error::option(
                    "--at-us",
                    format!(
                        "{t}: expected a time within the run, {} to {} µs",
                        ctx.t_first_us, ctx.t_last_us
                    ),
                ));
            }
        }
        if n < 2 {
            return Err(Error::input(
                &ctx.input,
                "transmission needs two grains or more (an interface between two)",
            ));
        }
        let (k, from) = match opts.interface {
            Some(k) if (1..n as u32).contains(&k) => (k, InterfaceFrom::Option),
            Some(k) => {
                return Err(Error::option(
                    "--interface",
                    format!("{k}: expected a grain–grain contact, 1 to {}", n - 1),
                ));
            }
            None => find_interface(run, &ctx.chain).map_err(|p| Error::input(&ctx.input, p))?,
        };
        let proto = TransmissionMember {
            chain: ctx.chain.clone(),
            member: 0,
            opts,
            interface: k,
            from,
            zones: Zones::new(n, k as usize, opts.near as usize),
            input: ctx.input.clone(),
            e: Vec::with_capacity(n),
            e0: None,
            initial_right: None,
            left_armed: false,
            prev: None,
            picked: None,
            samples: 0,
            max_partition: 0.0,
            max_energy: 0.0,
        };
        Ok(PerMember::from_proto(proto, Some(ctx)))
    }
}

impl TransmissionMember {
    /// The sample the fractions are read at, once it is known: `snap` the
    /// current one.
    fn pick(&mut self, snap: Snapshot) {
        if self.picked.is_some() {
            return;
        }
        if let Some(at) = self.opts.at_us {
            if snap.t >= at - 1e-9 * (1.0 + at.abs()) {
                self.picked = Some((snap, AtFrom::Option));
            }
            return;
        }
        let floor = self.opts.floor * self.e0.unwrap_or(0.0);
        let reaches = |r: &Range<usize>| self.e[r.clone()].iter().any(|&e| e >= floor);
        let near_wall = reaches(&self.zones.near_wall);
        if !near_wall {
            self.left_armed = true;
        }
        let why = if reaches(&self.zones.far_wall) {
            Some(AtFrom::FarWall)
        } else if self.left_armed && near_wall {
            Some(AtFrom::NearWall)
        } else {
            None
        };
        if let Some(why) = why {
            self.picked = Some((self.prev.unwrap_or(snap), why));
        }
    }
}

impl MemberState for TransmissionMember {
    type Rows = Rows;
    type Results = Results;
    type Pooled = ();

    fn name(&self) -> &'static str {
        "transmission"
    }
    fn needs(&self) -> Needs {
        Needs { x: true, v: true }
    }
    fn parameters(&self) -> serde_json::Value {
        json!({
            "interface": self.interface,
            "interface_from": self.from,
            "near": self.opts.near,
            "floor": self.opts.floor,
            "at_us": self.opts.at_us,
        })
    }
    fn for_member(&self, _slot: usize, member: u32, _info: Option<&MemberInfo>) -> Result<Self> {
        Ok(TransmissionMember {
            member,
            ..self.clone()
        })
    }

    fn push(&mut self, frame: &Frame<'_>, rows: &mut Rows) -> Result<()> {
        let (x, v) = (frame.x_mm, frame.v_mm_per_us);
        grain_energies(&self.chain, x, v, &mut self.e);
        let z = &self.zones;
        let sum_of = |r: &Range<usize>| self.e[r.clone()].iter().sum::<f64>();
        let (left, near, right) = (sum_of(&z.left), sum_of(&z.near), sum_of(&z.right));
        let sum = left + near + right;
        let total = self.chain.kinetic(v) + self.chain.potential(x);
        let e0 = *self.e0.get_or_insert(total);
        if !(e0.is_finite() && e0 > 0.0) {
            return Err(Error::input(
                &self.input,
                format!(
                    "member {}: the energy at the first sample is {e0}; transmission follows a \
                     pulse (E_0 > 0)",
                    self.member
                ),
            ));
        }
        self.initial_right.get_or_insert(right / e0);
        let floor = self.opts.floor * e0;
        let snap = Snapshot {
            t: frame.t_us,
            left,
            near,
            right,
            reflected: pulses(v, &self.e, z.left.clone(), -1.0, floor),
            transmitted: pulses(v, &self.e, z.right.clone(), 1.0, floor),
        };
        self.max_partition = self.max_partition.max((sum - total).abs() / e0);
        self.max_energy = self.max_energy.max((sum - e0).abs() / e0);
        rows.push(Row {
            t_us: frame.t_us,
            member: self.member,
            left_mg_mm2_per_us2: left,
            near_mg_mm2_per_us2: near,
            right_mg_mm2_per_us2: right,
            sum_mg_mm2_per_us2: sum,
            total_mg_mm2_per_us2: total,
            pulse_mg_mm2_per_us2: e0,
            left_fraction: left / e0,
            near_fraction: near / e0,
            right_fraction: right / e0,
        });
        self.pick(snap);
        self.prev = Some(snap);
        self.samples += 1;
        Ok(())
    }

    fn finish(&mut self, _rows: &mut Rows) -> Result<Results> {
        let at = self.picked.or_else(|| self.prev.map(|s| (s, AtFrom::End)));
        let e0 = self.e0;
        let frac = |f: fn(&Snapshot) -> f64| at.zip(e0).map(|((s, _), e0)| f(&s) / e0);
        Ok(Results {
            interface_contact: self.interface,
            interface_from: self.from,
            near_grains: self.opts.near,
            near_first_grain: self.zones.near.start as u32 + 1,
            near_last_grain: self.zones.near.end as u32,
            floor: self.opts.floor,
            samples: self.samples,
            pulse_mg_mm2_per_us2: e0,
            initial_right_fraction: self.initial_right,
            at_us: at.map(|(s, _)| s.t),
            at_from: at.map_or(AtFrom::End, |(_, why)| why),
            reflected_fraction: frac(|s| s.left),
            near_fraction: frac(|s| s.near),
            transmitted_fraction: frac(|s| s.right),
            reflected_pulses: at.map(|(s, _)| s.reflected),
            transmitted_pulses: at.map(|(s, _)| s.transmitted),
            max_abs_partition_error: self.max_partition,
            max_abs_energy_error: self.max_energy,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use chain_physics::power_law::Law;

    /// Σ e_i is K + V, walls' contacts included, for Hertz and power laws.
    #[test]
    fn grain_energies_sum_to_the_chain_energy() {
        let x = [-0.01, 0.02, 0.005, 0.03];
        let v = [0.1, -0.2, 0.3, 0.05];
        let hertz = Chain::new(vec![1.0, 2.0, 3.0, 4.0], vec![5.0, 6.0, 7.0, 8.0, 9.0]);
        let laws = (0..5)
            .map(|k| Law {
                exponent: 1.0 + 0.3 * k as f64,
                stiffness: 10.0 + k as f64,
            })
            .collect();
        let power = Chain::with_laws(vec![1.0, 2.0, 3.0, 4.0], laws);
        let mut e = Vec::new();
        for chain in [hertz, power] {
            grain_energies(&chain, &x, &v, &mut e);
            let total = chain.energy(&x, &v);
            let sum: f64 = e.iter().sum();
            assert!((sum - total).abs() <= 1e-15 * total, "{sum} {total}");
            // Grain 1 holds its kinetic energy, the left wall's contact
            // (δ_0 = 0.01) and half of contact 1 (δ_1 = −0.03: open).
            let wall = contact_potential(&chain, &x, 0);
            assert!(wall > 0.0);
            assert_eq!(e[0], 0.5 * 0.1 * 0.1 + wall);
        }
        // One grain: both walls' contacts are its own.
        let one = Chain::new(vec![2.0], vec![1.0, 1.0]);
        grain_energies(&one, &[0.5], &[1.0], &mut e);
        assert_eq!(e, [1.0 + 0.5f64.powf(2.5)]);
    }

    #[test]
    fn zones_split_the_chain() {
        let z = Zones::new(10, 5, 2);
        assert_eq!((z.left, z.near, z.right), (0..3, 3..7, 7..10));
        assert_eq!((z.near_wall, z.far_wall), (0..2, 8..10));
        let z = Zones::new(2, 1, 0);
        assert_eq!((z.left, z.near, z.right), (0..1, 1..1, 1..2));
        assert_eq!((z.near_wall, z.far_wall), (0..1, 1..2));
        let z = Zones::new(3, 1, 5);
        assert_eq!((z.left, z.near, z.right), (0..0, 0..3, 3..3));
    }

    /// Two pulses running right, one left; a peak below the floor does not
    /// count.
    #[test]
    fn pulses_are_local_maxima_above_the_floor() {
        let v = [0.0, -2.0, -1.0, 0.0, 1.0, 3.0, 1.0, 0.5, 2.0, 0.1];
        let e: Vec<f64> = v.iter().map(|v: &f64| v * v).collect();
        assert_eq!(pulses(&v, &e, 0..10, 1.0, 0.5), 2);
        assert_eq!(pulses(&v, &e, 0..10, -1.0, 0.5), 1);
        assert_eq!(pulses(&v, &e, 0..10, 1.0, 5.0), 1);
        assert_eq!(pulses(&v, &e, 6..10, 1.0, 0.5), 1);
    }
}
