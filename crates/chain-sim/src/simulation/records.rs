//! What a run measured: each member's summary, the per-frame columns, the
//! ensemble record and the full run record for the metadata.

use chain_io::{
    EngineRecord, EnsembleRecord, MemberRecord, RunRecord, RunSummary, TimeStepRecord, ToolInfo,
};

use super::{ENERGY_CHECK_MIN_STEPS, Simulation};
use crate::chain::AUTO_DT_DIVISOR;
use crate::config::{RunConfig, TimeStep};
use crate::ensemble;

impl Simulation {
    /// What the run measured for the member in `slot`.
    pub fn member_summary(&self, slot: usize) -> RunSummary {
        let [left, right] = self.engine.wall_impulse(slot);
        RunSummary {
            steps: self.sample * self.plan.steps_per_sample,
            samples: self.sample + 1,
            max_rel_energy_error: self.max_rel_error[slot],
            energy_checks: self.energy_checks,
            energy_check_every_steps: ENERGY_CHECK_MIN_STEPS,
            final_energy: self.engine.energy(slot),
            wall_impulse_left_mg_mm_per_us: left,
            wall_impulse_right_mg_mm_per_us: right,
            dissipated_mg_mm2_per_us2: self.dissipated(slot),
            drive_work_mg_mm2_per_us2: self.drive_work(slot),
            later_kicks_energy_mg_mm2_per_us2: (!self.later_kicks.is_empty())
                .then_some(self.injected[slot]),
        }
    }

    /// The work the drives did on the member in `slot` so far; `None` for
    /// a run without drives.
    pub fn drive_work(&self, slot: usize) -> Option<f64> {
        (!self.chain.loads.drives.is_empty()).then(|| self.engine.drive_work(slot))
    }

    /// Which per-frame columns this run's trajectory carries.
    pub fn frame_columns(&self) -> chain_io::FrameColumns {
        let moved = |slot: usize| {
            self.chain
                .loads
                .resolved_drives
                .iter()
                .any(|d| d.slot == slot)
        };
        chain_io::FrameColumns([
            !self.chain.loads.damping.is_empty(),
            !self.chain.loads.drives.is_empty(),
            moved(0),
            moved(self.chain.len() + 1),
        ])
    }

    /// The member in `slot`'s per-frame values now, for the columns of
    /// [`Simulation::frame_columns`].
    pub fn frame_scalars(&self, slot: usize) -> chain_io::FrameScalars {
        let [on_w, _, on_left, on_right] = self.frame_columns().0;
        let walls = self.engine.wall_x_of(slot);
        chain_io::FrameScalars {
            dissipated: on_w.then(|| self.engine.dissipated(slot)),
            drive_work: self.drive_work(slot),
            wall_left_x_mm: on_left.then_some(walls[0]),
            wall_right_x_mm: on_right.then_some(walls[1]),
        }
    }

    /// The energy the damping of the member in `slot` dissipated so far;
    /// `None` for a conservative run.
    pub fn dissipated(&self, slot: usize) -> Option<f64> {
        (!self.chain.loads.damping.is_empty()).then(|| self.engine.dissipated(slot))
    }

    /// What the run measured, for the metadata: the first member's.
    pub fn summary(&self) -> RunSummary {
        self.member_summary(0)
    }

    /// The ensemble record: K, ε, the seed, how a member is derived, and
    /// every held member's energies and impulses.
    pub fn ensemble_record(&self) -> Option<EnsembleRecord> {
        let e = self.ensemble.as_ref()?;
        Some(EnsembleRecord {
            members: e.members,
            perturbation: e.perturbation,
            seed: e.seed,
            derivation: ensemble::DERIVATION.into(),
            only: e.only.clone(),
            per_member: self
                .members
                .iter()
                .enumerate()
                .map(|(slot, &member)| {
                    let s = self.member_summary(slot);
                    MemberRecord {
                        member,
                        initial_energy_mg_mm2_per_us2: self.initial[slot].total_mg_mm2_per_us2,
                        final_energy_mg_mm2_per_us2: s.final_energy.total_mg_mm2_per_us2,
                        max_rel_energy_error: s.max_rel_energy_error,
                        wall_impulse_left_mg_mm_per_us: s.wall_impulse_left_mg_mm_per_us,
                        wall_impulse_right_mg_mm_per_us: s.wall_impulse_right_mg_mm_per_us,
                        dissipated_mg_mm2_per_us2: s.dissipated_mg_mm2_per_us2,
                        drive_work_mg_mm2_per_us2: s.drive_work_mg_mm2_per_us2,
                        later_kicks_energy_mg_mm2_per_us2: s.later_kicks_energy_mg_mm2_per_us2,
                    }
                })
                .collect(),
        })
    }

    /// The full run record for the metadata. `initial_energy` and
    /// `summary` describe the first member held (member 0 of a whole
    /// ensemble): exactly what the plain run of the system records.
    pub fn record(
        &self,
        config: &RunConfig,
        config_as_given: serde_json::Value,
        source: &str,
    ) -> RunRecord {
        RunRecord {
            tool: ToolInfo::new("chain-sim", env!("CARGO_PKG_VERSION")),
            name: config.name.clone(),
            description: config.description.clone(),
            config_source: source.into(),
            config: config_as_given,
            grain_count: self.chain.len() as u32,
            // A periodic chain's runs as blocks of strided records: the
            // record stays O(period) (`chain_io::runs`).
            grains: chain_io::provenance::compact_grains(&self.chain.grains),
            walls: self.chain.walls_record(),
            contacts: chain_io::provenance::compact_contacts(&self.chain.contacts),
            kicks: self.chain.kicks_record(),
            later_kicks: self.chain.later_kicks.clone(),
            gravity_mm_per_us2: (self.chain.loads.gravity != 0.0)
                .then_some(self.chain.loads.gravity),
            precompression: self.chain.loads.precompression.clone(),
            drives: self.chain.loads.drives.clone(),
            integrator: self.integrator_name().into(),
            kernel: self.integrator_variant().into(),
            engine: Some(EngineRecord {
                name: self.selection.id.kind.name().into(),
                kernel: self.selection.id.kernel.name().into(),
                reason: self.selection.reason.clone(),
            }),
            time_step: TimeStepRecord {
                requested: match config.dt_us {
                    TimeStep::Auto => serde_json::json!(format!("auto (t_c / {AUTO_DT_DIVISOR})")),
                    TimeStep::Fixed(dt) => serde_json::json!(dt),
                },
                dt_us: self.plan.dt_us,
                shortest_collision_time_us: self.plan.shortest_collision_time_us,
                steps_per_collision: self
                    .plan
                    .shortest_collision_time_us
                    .map(|t| t / self.plan.dt_us),
            },
            t_end_us: self.plan.t_last_us(),
            sample_every_us: self.plan.sample_every_us,
            steps_per_sample: self.plan.steps_per_sample,
            initial_energy: self.initial[0],
            summary: self.summary(),
            clock: self.chain.clock(),
            ensemble: self.ensemble_record(),
        }
    }
}
