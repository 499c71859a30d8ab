//! The energy checks: when they happen ([`CheckSchedule`]), what a
//! member's error is measured against ([`energy_scale`]) and how the
//! worst error is kept ([`record_energies`]).

use super::{ENERGY_CHECK_MAX_STEPS, ENERGY_CHECK_MIN_STEPS, Simulation};

/// One sample interval's steps in blocks of at most
/// [`ENERGY_CHECK_MAX_STEPS`], and the energy checks between them: after
/// every full block, and at the sample's end once
/// [`ENERGY_CHECK_MIN_STEPS`] steps have passed since the last check (and
/// at the last sample). Every engine, and every thread of one, follows
/// it, so members are checked at the same steps however they ran.
#[derive(Debug, Clone, Copy)]
pub(super) struct CheckSchedule {
    steps_per_sample: u64,
    steps_since_check: u64,
    checks: u64,
}

pub(super) enum Step {
    Advance(u64),
    CheckEnergy,
}

impl CheckSchedule {
    pub(super) fn sample(&mut self, last: bool, mut act: impl FnMut(Step)) {
        let check = |s: &mut CheckSchedule, act: &mut dyn FnMut(Step)| {
            act(Step::CheckEnergy);
            s.checks += 1;
            s.steps_since_check = 0;
        };
        let mut remaining = self.steps_per_sample;
        while remaining > 0 {
            let steps = remaining.min(ENERGY_CHECK_MAX_STEPS);
            act(Step::Advance(steps));
            remaining -= steps;
            self.steps_since_check += steps;
            if steps == ENERGY_CHECK_MAX_STEPS {
                check(self, &mut act);
            }
        }
        if self.steps_since_check >= ENERGY_CHECK_MIN_STEPS || last {
            check(self, &mut act);
        }
    }
}

/// What a member's energy error is measured against: E₀ − E_rest, the
/// energy above the rest state the run started from (E₀ itself without a
/// static load, E_rest = 0); for a run at rest (E₀ = E_rest) |E_rest|,
/// the energy stored in the static load.
pub fn energy_scale(e0: f64, rest: f64) -> f64 {
    let above = e0 - rest;
    if above > 0.0 { above } else { rest.abs() }
}

/// Keeps each member's largest |E − E₀|/scale in `worst`, from its
/// conserved total now in `energies` (E, plus what the damping took out),
/// its reference `reference` (E(0), plus what the later kicks so far gave)
/// and its [`energy_scale`] in `scale` (the slices for the same members,
/// in order); a NaN (a blown-up state) registers as the worst error.
pub(super) fn record_energies(
    worst: &mut [f64],
    reference: &[f64],
    scale: &[f64],
    energies: &[f64],
) {
    for (((worst, &e0), &s), &e) in worst.iter_mut().zip(reference).zip(scale).zip(energies) {
        if s > 0.0 {
            let rel = ((e - e0) / s).abs();
            if rel.is_nan() || rel > *worst {
                *worst = if rel.is_nan() { f64::INFINITY } else { rel };
            }
        }
    }
}

impl Simulation {
    pub(super) fn schedule(&self) -> CheckSchedule {
        CheckSchedule {
            steps_per_sample: self.plan.steps_per_sample,
            steps_since_check: self.steps_since_check,
            checks: self.energy_checks,
        }
    }

    pub(super) fn adopt(&mut self, schedule: CheckSchedule) {
        self.steps_since_check = schedule.steps_since_check;
        self.energy_checks = schedule.checks;
    }
}
