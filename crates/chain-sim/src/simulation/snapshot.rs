//! The state a checkpoint saves beyond the config, and putting it back.

use super::{Simulation, SimulationState};

impl Simulation {
    /// The state beyond the config, for a checkpoint (at a sample).
    pub fn snapshot(&self) -> SimulationState {
        let n = self.chain.len();
        let xv = (0..self.members.len())
            .map(|slot| {
                let (mut x, mut v) = (vec![0.0; n], vec![0.0; n]);
                self.member_x(slot, &mut x);
                self.member_v(slot, &mut v);
                (x, v)
            })
            .collect();
        SimulationState {
            sample: self.sample,
            steps_since_check: self.steps_since_check,
            energy_checks: self.energy_checks,
            max_rel_error: self.max_rel_error.clone(),
            wall_impulse: (0..self.members.len())
                .map(|s| self.engine.wall_impulse(s))
                .collect(),
            dissipated: if self.chain.loads.damping.is_empty() {
                Vec::new()
            } else {
                (0..self.members.len())
                    .map(|s| self.engine.dissipated(s))
                    .collect()
            },
            drive_work: if self.chain.loads.drives.is_empty() {
                Vec::new()
            } else {
                (0..self.members.len())
                    .map(|s| self.engine.drive_work(s))
                    .collect()
            },
            later_kicks_energy: if self.later_kicks.is_empty() {
                Vec::new()
            } else {
                self.injected.clone()
            },
            xv,
        }
    }

    /// Puts back a state taken by [`Simulation::snapshot`] from a
    /// simulation of the same config; an error says what does not fit.
    pub fn restore(&mut self, state: &SimulationState) -> Result<(), String> {
        let k = self.members.len();
        let n = self.chain.len();
        if state.xv.len() != k
            || state.max_rel_error.len() != k
            || state.wall_impulse.len() != k
            || state.xv.iter().any(|(x, v)| x.len() != n || v.len() != n)
        {
            return Err(format!(
                "the checkpoint holds {} members, the run {k} members of {n} grains",
                state.xv.len()
            ));
        }
        if state.sample >= self.plan.samples {
            return Err(format!(
                "the checkpoint is at sample {} of a run of {}",
                state.sample, self.plan.samples
            ));
        }
        let damped = !self.chain.loads.damping.is_empty();
        if damped && state.dissipated.len() != k {
            return Err(format!(
                "the checkpoint holds the dissipated energy of {} members, the damped run has {k}",
                state.dissipated.len()
            ));
        }
        let driven = !self.chain.loads.drives.is_empty();
        if driven && state.drive_work.len() != k {
            return Err(format!(
                "the checkpoint holds the drives' work on {} members, the driven run has {k}",
                state.drive_work.len()
            ));
        }
        self.engine
            .seek(state.sample * self.plan.steps_per_sample, self.plan.dt_us);
        for (slot, ((x, v), imp)) in state.xv.iter().zip(&state.wall_impulse).enumerate() {
            self.engine.restore(slot, x, v, *imp);
            if damped {
                self.engine.restore_dissipated(slot, state.dissipated[slot]);
            }
            if driven {
                self.engine.restore_drive_work(slot, state.drive_work[slot]);
            }
        }
        if !self.later_kicks.is_empty() {
            if state.later_kicks_energy.len() != k {
                return Err(format!(
                    "the checkpoint holds the later kicks' energy of {} members, the run has {k}",
                    state.later_kicks_energy.len()
                ));
            }
            self.injected = state.later_kicks_energy.clone();
            self.rebase_energy_checks();
        }
        self.sample = state.sample;
        self.steps_since_check = state.steps_since_check;
        self.energy_checks = state.energy_checks;
        self.max_rel_error = state.max_rel_error.clone();
        Ok(())
    }
}
