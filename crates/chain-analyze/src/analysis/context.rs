//! What the analyses know of a run before its first sample: the
//! [`Context`] (chain, reference energies, time span, members) from the run
//! record, and [`RefEnergy`], one member's E_ref resolved on its first
//! frame where the record has none.

use chain_io::{Frame, RunRecord};
use chain_physics::Chain;

use crate::error::{Error, Result};

/// What the run record says of one member of the file (for a run without
/// an ensemble: member 0, from `chain.run.initial_energy` and `summary`;
/// for an ensemble: `chain.run.ensemble.per_member`).
#[derive(Debug, Clone, PartialEq)]
pub struct MemberInfo {
    /// The member's number as the simulator gave it (0 for a single run).
    pub member: u32,
    /// The member's simulated E(0) if recorded (> 0), else `None`: then its
    /// first sample's K + V is its reference energy.
    pub recorded_energy: Option<f64>,
    /// The kinetic energy the initial state puts in: the kicks' Σ m v²/2,
    /// times (1 + ε) for a perturbed member m ≥ 1 (the perturbation adds
    /// exactly ε × the kick energy, orthogonal to the kick).
    pub kick_energy: f64,
    /// The simulator's max |E − E(0)|/E(0) of this member.
    pub reported_max_rel_energy_error: f64,
    /// The simulator's exact (left, right) wall impulses of this member.
    pub reported_impulse: (f64, f64),
}

/// What the analyses know about a run before reading any sample.
#[derive(Debug, Clone)]
pub struct Context {
    /// The input's name for messages (`-` for stdin).
    pub input: String,
    /// The chain of the run record: masses, contact laws, walls, drives.
    pub chain: Chain,
    /// The first member's E(0) if recorded (> 0), else `None` (see
    /// [`MemberInfo::recorded_energy`]).
    pub recorded_energy: Option<f64>,
    /// Energy of the initial kicks, Σ m_g v_g²/2 (0 if there are none).
    pub kick_energy: f64,
    /// First sample time of the run, µs (0 by the contract).
    pub t_first_us: f64,
    /// Last sample time of the run, µs.
    pub t_last_us: f64,
    /// The interval between samples, µs (0 when the record has none).
    pub sample_every_us: f64,
    /// Samples in the file, per member.
    pub samples: u64,
    /// The members of the file, in file order (their slots).
    pub members: Vec<MemberInfo>,
    /// The times of the kicks after the start (`chain.run.later_kicks`),
    /// in order: sample times, where the chain's energy changes.
    pub later_kick_times_us: Vec<f64>,
}

impl Context {
    /// Refuses a chain with power-law contacts, damping, gravity or moved
    /// walls for an analysis that applies the plain Hertz law itself
    /// (`what` names it): it would be silently wrong.
    pub fn require_hertz(&self, what: &str) -> crate::error::Result<()> {
        self.require_plain(what)?;
        if self.chain.is_hertz() {
            return Ok(());
        }
        let p = (0..=self.chain.len())
            .map(|k| self.chain.law(k).exponent)
            .find(|&p| p != chain_physics::power_law::HERTZ_EXPONENT)
            .unwrap_or(f64::NAN);
        Err(crate::error::Error::input(
            &self.input,
            format!("{what} assumes Hertz contacts (p = 3/2); this run has contacts with p = {p}"),
        ))
    }

    /// An error naming `what` when the run has damping, gravity or walls
    /// moved in by a static load, which the analysis does not model.
    pub fn require_plain(&self, what: &str) -> crate::error::Result<()> {
        if self.chain.is_plain() {
            return Ok(());
        }
        Err(crate::error::Error::input(
            &self.input,
            format!(
                "{what} does not model this run's {}",
                self.chain.beyond_plain()
            ),
        ))
    }

    /// From a run record and the number of samples in the file. The time
    /// span is `[0, (samples − 1)·sample_every_us]` (the contract: samples at
    /// every multiple of `sample_every_us` from 0, the last at or before
    /// `t_end_us`); a record without a sample interval gets `[0, t_end_us]`.
    pub fn new(input: &str, run: &RunRecord, samples: u64) -> Context {
        let chain = run.chain();
        let kick_energy: f64 = run
            .kicks
            .iter()
            .filter_map(|k| {
                let i = k.grain as usize;
                (1..=chain.len())
                    .contains(&i)
                    .then(|| 0.5 * chain.masses()[i - 1] * k.v_mm_per_us * k.v_mm_per_us)
            })
            .sum();
        let recorded = |e0: f64| (e0.is_finite() && e0 > 0.0).then_some(e0);
        let members = match &run.ensemble {
            None => vec![MemberInfo {
                member: 0,
                recorded_energy: recorded(run.initial_energy.total_mg_mm2_per_us2),
                kick_energy,
                reported_max_rel_energy_error: run.summary.max_rel_energy_error,
                reported_impulse: (
                    run.summary.wall_impulse_left_mg_mm_per_us,
                    run.summary.wall_impulse_right_mg_mm_per_us,
                ),
            }],
            Some(e) => e
                .per_member
                .iter()
                .map(|m| MemberInfo {
                    member: m.member,
                    recorded_energy: recorded(m.initial_energy_mg_mm2_per_us2),
                    kick_energy: if m.member == 0 {
                        kick_energy
                    } else {
                        kick_energy * (1.0 + e.perturbation)
                    },
                    reported_max_rel_energy_error: m.max_rel_energy_error,
                    reported_impulse: (
                        m.wall_impulse_left_mg_mm_per_us,
                        m.wall_impulse_right_mg_mm_per_us,
                    ),
                })
                .collect(),
        };
        let t_last_us = if run.sample_every_us > 0.0 && samples > 0 {
            (samples - 1) as f64 * run.sample_every_us
        } else {
            run.t_end_us
        };
        Context {
            input: input.to_owned(),
            chain,
            recorded_energy: members[0].recorded_energy,
            kick_energy,
            t_first_us: 0.0,
            t_last_us,
            sample_every_us: run.sample_every_us,
            samples,
            members,
            later_kick_times_us: run.later_kicks.iter().map(|k| k.at_us).collect(),
        }
    }

    /// Whether some member's reference energy must be computed from its
    /// first sample (which then needs `x` as well as `v`).
    pub fn needs_first_sample_energy(&self) -> bool {
        self.members.iter().any(|m| m.recorded_energy.is_none())
    }

    /// Members in the file (K).
    pub fn member_count(&self) -> usize {
        self.members.len()
    }
}

/// The reference energy E_ref of one member: its recorded E(0), or K + V of
/// its first sample. Resolved on the first frame.
#[derive(Debug, Clone, Copy)]
pub struct RefEnergy {
    value: Option<f64>,
    /// Whether E = 0 at the first sample is a chain at rest until a later
    /// kick, rather than an error.
    rest_ok: bool,
}

impl RefEnergy {
    /// `recorded`: the member's [`MemberInfo::recorded_energy`].
    pub fn new(recorded: Option<f64>) -> Self {
        RefEnergy {
            value: recorded,
            rest_ok: false,
        }
    }

    /// As [`RefEnergy::new`], taking E = 0 at the first sample when
    /// `rest_ok` (a chain at rest until a later kick).
    pub fn allowing_rest(mut self, rest_ok: bool) -> Self {
        self.rest_ok = rest_ok;
        self
    }

    /// E_ref, computing it from `frame` if not yet known.
    #[inline]
    pub fn get(&mut self, chain: &Chain, frame: &Frame<'_>, input: &str) -> Result<f64> {
        if let Some(e) = self.value {
            return Ok(e);
        }
        if frame.energies.is_none() && (frame.x_mm.is_empty() || frame.v_mm_per_us.is_empty()) {
            return Err(Error::input(
                input,
                "no recorded initial energy and the first sample was read without positions",
            ));
        }
        let e = frame.energy(chain);
        // A chain driven from rest starts with E = 0.
        let at_rest = e == 0.0 && (self.rest_ok || !chain.drives().is_empty());
        if !(e.is_finite() && (e > 0.0 || at_rest)) {
            return Err(Error::input(
                input,
                format!(
                    "the reference energy (first sample's K + V) is {e}; expected a positive number"
                ),
            ));
        }
        self.value = Some(e);
        Ok(e)
    }

    pub fn value(&self) -> Option<f64> {
        self.value
    }
}
