//! The later kicks: velocity changes given to every member at a sample
//! (the state is synchronised there), and the energy checks' reference
//! moved by the energy they gave.

use super::Simulation;
use super::checks::energy_scale;
use crate::chain::{Chain, Plan};

impl Simulation {
    /// The next sample at which later kicks act, after this one.
    pub(super) fn next_kick_sample(&self) -> Option<u64> {
        self.later_kicks
            .iter()
            .map(|&(s, _, _)| s)
            .find(|&s| s > self.sample)
    }

    /// Gives every member the later kicks of this sample (the state is
    /// synchronised here), and adds the change of each one's total energy
    /// to what its energy checks compare with; false when none acts here.
    pub(super) fn kick_at_this_sample(&mut self) -> bool {
        let kicks: Vec<(usize, f64)> = self
            .later_kicks
            .iter()
            .filter(|&&(s, _, _)| s == self.sample)
            .map(|&(_, grain, dv)| (grain, dv))
            .collect();
        if kicks.is_empty() {
            return false;
        }
        let n = self.chain.len();
        let (mut x, mut v) = (vec![0.0; n], vec![0.0; n]);
        let mut before = Vec::new();
        self.engine.total_energies(&mut before);
        for slot in 0..self.members.len() {
            self.engine.x_of(slot, &mut x);
            self.engine.v_of(slot, &mut v);
            for &(grain, dv) in &kicks {
                v[grain] += dv;
            }
            let impulse = self.engine.wall_impulse(slot);
            self.engine.restore(slot, &x, &v, impulse);
        }
        let mut after = Vec::new();
        self.engine.total_energies(&mut after);
        for (slot, (b, a)) in before.iter().zip(&after).enumerate() {
            self.injected[slot] += a - b;
        }
        self.rebase_energy_checks();
        true
    }

    /// The energy checks' reference and scale from E(0) and `injected`.
    pub(super) fn rebase_energy_checks(&mut self) {
        for (slot, e) in self.initial.iter().enumerate() {
            let reference = e.total_mg_mm2_per_us2 + self.injected[slot];
            self.reference[slot] = reference;
            self.scale[slot] = energy_scale(reference, self.rest_energy).max(self.driven_scale);
        }
    }
}

/// The later kicks of `chain` as (sample, grain 0-based, Δv) in time
/// order, each at a sample time of `plan`'s grid (`Chain::from_config`
/// checked it). A kick past the run's end is kept and never reached: it
/// acts in a continuation of the run (`chain-sim continue`).
pub(super) fn later_kick_samples(chain: &Chain, plan: &Plan) -> Vec<(u64, usize, f64)> {
    chain
        .later_kicks
        .iter()
        .map(|kick| {
            let sample = (kick.at_us / plan.sample_every_us).round() as u64;
            (sample, kick.grain as usize - 1, kick.v_mm_per_us)
        })
        .collect()
}
