//! Splitting runs into shards of members, so that no job step outlasts a
//! time limit (a cluster's, `max_step_hours`): each shard is `chain-sim run
//! … --only-members A-B` (bit-identical to those members' rows of the whole
//! run), its own make target and job step; member 0 is always in the first.
//!
//! Shards are sized at a speed known without running anything — the one
//! given (`--ns-per-grain-step`) or the documented speed of each shard's
//! engine on the kernel ([`crate::cost`]) — so the same sweep always splits
//! the same way and its file names are stable; a calibrated speed only
//! changes the estimate. The lanes engine integrates members in groups of
//! [`LANES`] (on the AVX-512 kernel a smaller one costs as much per step;
//! the others price units of 4, [`crate::cost::slots`]), so a shard holds
//! a multiple of 8 members, or one member (the single-chain kernels) when
//! even 8 would outlast the limit. The shards are as even as that allows.

use super::{Part, RunSpec, Sweep};
use crate::cost::LANES;
use crate::error::SimError;

/// How runs are split.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sizing {
    /// The longest a step may run, in hours (`None`: runs are not split).
    pub max_step_hours: Option<f64>,
    /// The ns per (member-)grain-step shards are sized at; `None`: the
    /// documented speed of each shard's engine on the kernel.
    pub ns_per_grain_step: Option<f64>,
    /// The kernel the runs use (the exact one is slower).
    pub exact: bool,
}

impl Sizing {
    /// The seconds `part` is sized at.
    pub fn seconds(&self, part: &Part) -> f64 {
        let c = part.cost(self.exact);
        match self.ns_per_grain_step {
            Some(ns) => c.at(ns).seconds,
            None => c.seconds,
        }
    }

    /// Whether `part` outlasts the limit at the sizing speed.
    pub fn over(&self, part: &Part) -> bool {
        self.max_step_hours
            .is_some_and(|h| self.seconds(part) > h * 3600.0)
    }

    /// The speed the shards are sized at, in words.
    pub fn speed(&self) -> String {
        match self.ns_per_grain_step {
            Some(ns) => format!("{} ns per grain-step (given)", super::number(ns)),
            None => format!(
                "the documented speed of each shard's engine on the {} kernel (src/cost/)",
                if self.exact { "exact" } else { "fastest" }
            ),
        }
    }
}

/// The most parts (runs and member shards) one sweep may be split into:
/// as many as it may have runs ([`super::MAX_RUNS`]). A time limit per step
/// that would split it further (`--max-step-hours 0.001` over a large
/// sweep) is refused before a part is made.
pub(crate) const MAX_PARTS: u64 = super::MAX_RUNS as u64;

/// The members per shard of `run` (`None`: it is not split): the largest
/// multiple of 8 below K that fits the limit, else one member, then made
/// as even as that allows.
fn shard_size(run: &RunSpec, sizing: &Sizing) -> Option<u64> {
    let k = run.member_count();
    if k == 1 || !sizing.over(&run.whole()) {
        return None;
    }
    let fits = |size: u64| {
        !sizing.over(&Part {
            run,
            shard: Some((0, size - 1)),
        })
    };
    let lanes = LANES as u64;
    // The largest multiple of 8 below K that fits, else one member: a
    // larger shard costs more, so the groups that fit are the first ones.
    let (mut lo, mut hi) = (0, (k - 1) / lanes);
    while lo < hi {
        let mid = (lo + hi).div_ceil(2);
        if fits(mid * lanes) {
            lo = mid;
        } else {
            hi = mid - 1;
        }
    }
    let largest = if lo == 0 { 1 } else { lo * lanes };
    let shards = k.div_ceil(largest);
    Some(if largest == 1 {
        1
    } else {
        (k.div_ceil(shards).div_ceil(lanes) * lanes).min(largest)
    })
}

/// How many parts `run` is made of (1, or its shards), without making them.
pub fn count(run: &RunSpec, sizing: &Sizing) -> u64 {
    shard_size(run, sizing).map_or(1, |size| run.member_count().div_ceil(size))
}

/// The parts of `run`: the whole run, or its shards when it outlasts the
/// limit.
pub fn split<'a>(run: &'a RunSpec, sizing: &Sizing) -> Vec<Part<'a>> {
    let Some(size) = shard_size(run, sizing) else {
        return vec![run.whole()];
    };
    let k = run.member_count();
    (0..k)
        .step_by(size as usize)
        .map(|first| Part {
            run,
            shard: Some((first, (first + size).min(k) - 1)),
        })
        .collect()
}

/// Every part of the sweep, in order: each run, or its shards; refused,
/// before any is made, past `MAX_PARTS` (as many as `MAX_RUNS`).
pub fn parts<'a>(sweep: &'a Sweep, sizing: &Sizing) -> Result<Vec<Part<'a>>, SimError> {
    let mut total: u64 = 0;
    for r in &sweep.runs {
        from_member_zero(sweep, r, sizing)?;
        total = total.saturating_add(count(r, sizing));
        if total > MAX_PARTS {
            return Err(SimError::Config {
                path: chain_io::clip(&sweep.source),
                field: String::new(),
                problem: format!(
                    "a limit of {} per step makes more than {MAX_PARTS} parts (runs and shards): raise the limit (--max-step-hours) or split the sweep",
                    crate::cost::duration(sizing.max_step_hours.unwrap_or(0.0) * 3600.0)
                ),
            });
        }
    }
    Ok(sweep.runs.iter().flat_map(|r| split(r, sizing)).collect())
}

/// Refuses a run whose `lyapunov` analysis could not succeed: it measures
/// every member's distance from member 0, so it needs an ensemble, and a
/// shard without member 0 would fail.
fn from_member_zero(sweep: &Sweep, r: &RunSpec, sizing: &Sizing) -> Result<(), SimError> {
    if !r.analyses.iter().any(|a| a.analysis == "lyapunov") {
        return Ok(());
    }
    let problem = if r.member_count() < 2 {
        "lyapunov measures members' distances from member 0: give `members` (at least 2)"
    } else if count(r, sizing) > 1 {
        "lyapunov measures from member 0, and the run would be split into shards of members \
         that lack it: raise the limit per step or shorten t_end_us"
    } else {
        return Ok(());
    };
    Err(SimError::Config {
        path: chain_io::clip(&sweep.source),
        field: format!("groups[{}]", r.group - 1),
        problem: format!("run {}: {problem}", r.id),
    })
}
