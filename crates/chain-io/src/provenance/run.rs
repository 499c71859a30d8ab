//! The simulator's run record ([`RunRecord`], stored under `chain.run`) and
//! the parts of it that are not the chain itself: the time step, the
//! energies and summary the run measured, the clock factor, the ensemble and
//! the engine. Its accessors turn it back into the chain the physics runs.

use chain_physics::{Chain, Side, elastic};
use serde::{Deserialize, Serialize};

use super::{
    ContactRecord, DampingRecord, GrainRecord, KickRecord, LaterKickRecord, PrecompressionRecord,
    RUN_KEY, ToolInfo, WallsRecord,
};
use crate::drives::DriveRecord;
use crate::runs;

/// How the time step was chosen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimeStepRecord {
    /// What the config asked for: a number or `"auto"`.
    pub requested: serde_json::Value,
    /// The time step used, µs.
    pub dt_us: f64,
    /// Shortest two-body Hertz collision time among the contacts at the
    /// largest initial speed, t_c = 2.94328·δ_max/v.
    pub shortest_collision_time_us: Option<f64>,
    /// t_c / dt.
    pub steps_per_collision: Option<f64>,
}

/// Kinetic, potential and total energy, in mg·mm²/µs².
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EnergyRecord {
    /// Kinetic energy.
    pub kinetic_mg_mm2_per_us2: f64,
    /// Potential energy.
    pub potential_mg_mm2_per_us2: f64,
    /// Their sum.
    pub total_mg_mm2_per_us2: f64,
}

/// What the run measured while it ran (only known at its end).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// Time steps taken.
    pub steps: u64,
    /// Samples written (per member).
    pub samples: u64,
    /// Largest |E(t) − E(0)| / E(0) over the energy checks.
    pub max_rel_energy_error: f64,
    /// How many times the energy was checked: at a sample once at least
    /// `energy_check_every_steps` steps have passed since the last check,
    /// within a long sample interval every 1024 steps, and at the last
    /// sample. (So with fewer than 64 steps per sample not every sample is
    /// checked.)
    pub energy_checks: u64,
    /// The fewest steps between two energy checks at samples.
    pub energy_check_every_steps: u64,
    /// The energy at the end of the run.
    pub final_energy: EnergyRecord,
    /// ∫F dt of the left wall on grain 1 (positive: pushes right), summed
    /// every step exactly as velocity Verlet transfers momentum, in mg·mm/µs.
    pub wall_impulse_left_mg_mm_per_us: f64,
    /// ∫F dt of the right wall on grain N (negative: pushes left).
    pub wall_impulse_right_mg_mm_per_us: f64,
    /// The energy the damping dissipated over the run, in step with the
    /// scheme; absent for a conservative run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dissipated_mg_mm2_per_us2: Option<f64>,
    /// The work the drives did on the chain over the run, in step with the
    /// scheme; absent for a run without drives.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drive_work_mg_mm2_per_us2: Option<f64>,
    /// The energy the later kicks gave the chain (each one's change of
    /// the total at its sample), which the energy check adds to E(0);
    /// absent for a run without later kicks.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub later_kicks_energy_mg_mm2_per_us2: Option<f64>,
}

/// The chain's clock against a reference material: a homogeneous chain is an
/// exact time-rescaling of the reference one by `factor` =
/// (ρD/ρD_ref)^{2/5} at the same kick and radius (`chain_physics::elastic`).
/// Recorded when every grain is of one material and radius; the walls do
/// not enter (steel grains between soft walls run on the steel clock).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClockRecord {
    /// The reference material's slug (`stainless-steel`).
    pub reference: String,
    /// ρD of the reference, (mm/µs)⁻².
    pub rho_d_reference_us2_per_mm2: f64,
    /// ρD of this chain's grains.
    pub rho_d_us2_per_mm2: f64,
    /// (ρD/ρD_ref)^{2/5}.
    pub factor: f64,
}

/// An ensemble: K realisations of the system that differ only by a seeded
/// perturbation of their initial velocities (`chain-sim/src/ensemble.rs`).
/// Any member can be rerun alone from (config, perturbation, seed, member).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnsembleRecord {
    /// K, the members of the ensemble (0..K).
    pub members: u32,
    /// ε: each perturbation's kinetic energy over the kick energy.
    pub perturbation: f64,
    /// The seed of the perturbations.
    pub seed: u64,
    /// How member m's initial state is derived from the config, ε and the
    /// seed.
    pub derivation: String,
    /// The members this file holds, when not all of them (a rerun of one
    /// member: `[m]`); absent means 0..K.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub only: Option<Vec<u32>>,
    /// Per member held (in file order): what a plain run's `initial_energy`
    /// and `summary` say of it.
    pub per_member: Vec<MemberRecord>,
}

impl EnsembleRecord {
    /// The members the file holds, in order.
    pub fn member_ids(&self) -> Vec<u32> {
        match &self.only {
            Some(ids) => ids.clone(),
            None => (0..self.members).collect(),
        }
    }
}

/// One member's energies and wall impulses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MemberRecord {
    /// The member, 0..K.
    pub member: u32,
    /// E(0), mg·mm²/µs².
    pub initial_energy_mg_mm2_per_us2: f64,
    /// E at the end, mg·mm²/µs².
    pub final_energy_mg_mm2_per_us2: f64,
    /// Largest \|E(t) − E(0)\| / E(0) over the energy checks.
    pub max_rel_energy_error: f64,
    /// As [`RunSummary::wall_impulse_left_mg_mm_per_us`].
    pub wall_impulse_left_mg_mm_per_us: f64,
    /// As [`RunSummary::wall_impulse_right_mg_mm_per_us`].
    pub wall_impulse_right_mg_mm_per_us: f64,
    /// As [`RunSummary::dissipated_mg_mm2_per_us2`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dissipated_mg_mm2_per_us2: Option<f64>,
    /// As [`RunSummary::drive_work_mg_mm2_per_us2`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drive_work_mg_mm2_per_us2: Option<f64>,
    /// As [`RunSummary::later_kicks_energy_mg_mm2_per_us2`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub later_kicks_energy_mg_mm2_per_us2: Option<f64>,
}

/// The engine that integrated a run (`chain.run.engine`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EngineRecord {
    /// `single` (one member) or `lanes` (one member per SIMD lane).
    pub name: String,
    /// The kernel asked for or picked: `exact` or `avx512` (`kernel` beside
    /// it names the compiled variant).
    pub kernel: String,
    /// Why this engine and kernel: the members, the physics, the CPU or
    /// the request.
    pub reason: String,
}

/// The simulator's run record, stored as JSON under [`RUN_KEY`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// The simulator and its version.
    pub tool: ToolInfo,
    /// The config's `name`, if it has one.
    pub name: Option<String>,
    /// The config's `description`, if it has one.
    pub description: Option<String>,
    /// A path, or `preset:NAME`.
    pub config_source: String,
    /// The config exactly as given.
    pub config: serde_json::Value,
    /// N, the number of grains.
    pub grain_count: u32,
    /// The grains, as runs of identical ones ([`GrainRecord`]).
    pub grains: Vec<GrainRecord>,
    /// The walls as resolved.
    pub walls: WallsRecord,
    /// N+1 entries, contact 0 (left wall) to contact N (right wall).
    pub contacts: Vec<ContactRecord>,
    /// The initial kicks.
    pub kicks: Vec<KickRecord>,
    /// The kicks after the start, in time order; absent: none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub later_kicks: Vec<LaterKickRecord>,
    /// Gravity, mm/µs² (+ towards the right wall); absent: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity_mm_per_us2: Option<f64>,
    /// The static load the run started from; absent: none (the grains
    /// start touching, or resting under gravity when it acts).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub precompression: Option<PrecompressionRecord>,
    /// Prescribed motions of walls and grains ([`crate::drives`]); absent:
    /// none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub drives: Vec<DriveRecord>,
    /// The integration scheme: `velocity-verlet` (`none` in a synthetic record).
    pub integrator: String,
    /// Which compiled kernel ran the integrator (`avx512`, `avx2`, `exact-avx2`,
    /// `exact`): trajectories are bit-identical for the same kernel.
    #[serde(default)]
    pub kernel: String,
    /// Which engine ran and why it was picked (absent in files written
    /// before it was recorded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub engine: Option<EngineRecord>,
    /// How the time step was chosen.
    pub time_step: TimeStepRecord,
    /// The run's end, µs.
    pub t_end_us: f64,
    /// The interval between samples, µs.
    pub sample_every_us: f64,
    /// Time steps per sample interval.
    pub steps_per_sample: u64,
    /// The energy at t = 0.
    pub initial_energy: EnergyRecord,
    /// What the run measured while it ran.
    pub summary: RunSummary,
    /// The clock factor against steel, for chains of one grain material
    /// (absent in files written before it was recorded).
    #[serde(default)]
    pub clock: Option<ClockRecord>,
    /// The ensemble, for a trajectory of several realisations (absent for
    /// a plain run). `initial_energy` and `summary` then describe member 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ensemble: Option<EnsembleRecord>,
}

impl RunRecord {
    /// Parses and checks a record: N ≥ 1 grains listed, N + 1 contacts.
    pub fn from_json(text: &str) -> Result<RunRecord, String> {
        let run: RunRecord =
            serde_json::from_str(text).map_err(|e| format!("not a valid run record ({e})"))?;
        run.check()?;
        Ok(run)
    }

    /// The chain as the contact law sees it: masses and prefactors, and
    /// each contact's law when some contact records one.
    ///
    /// With the walls where the record puts them, its gravity and its
    /// contacts' damping.
    pub fn chain(&self) -> Chain {
        let chain = if self.contacts.iter().all(|c| c.exponent.is_none()) {
            Chain::new(self.masses_mg(), self.prefactors())
        } else {
            Chain::with_laws(
                self.masses_mg(),
                runs::expand(&self.contacts, 0, ContactRecord::law),
            )
        };
        let walls = [
            self.walls.left.x_mm.unwrap_or(0.0),
            self.walls.right.x_mm.unwrap_or(0.0),
        ];
        let drives = crate::drives::resolve(
            &self.drives,
            self.grain_count as usize,
            self.walls_present(),
        )
        .expect("a checked record's drives resolve");
        let chain = chain
            .with_walls_at(walls)
            .with_gravity(self.gravity_mm_per_us2.unwrap_or(0.0))
            .with_drives(drives);
        if self.contacts.iter().all(|c| c.damping.is_none()) {
            return chain;
        }
        let damping = runs::expand(&self.contacts, 0, |c| {
            c.damping.as_ref().and_then(DampingRecord::damping)
        });
        chain.with_damping(damping)
    }

    /// Which ends have a wall ([left, right]): a free end's contact has no
    /// stiffness.
    pub fn walls_present(&self) -> [bool; 2] {
        let n = self.grain_count as u64;
        [0, n].map(|k| runs::find(&self.contacts, k).is_some_and(|c| c.law().stiffness > 0.0))
    }

    /// The grain next to a wall (grain 1 on the left, grain N on the right).
    pub fn end_grain(&self, side: Side) -> &GrainRecord {
        let i = match side {
            Side::Left => 1,
            Side::Right => self.grain_count,
        };
        // A checked record covers both; the list's ends otherwise.
        self.grain(i).unwrap_or_else(|| match side {
            Side::Left => &self.grains[0],
            Side::Right => &self.grains[self.grains.len() - 1],
        })
    }

    /// The record of grain `i` (1-based), by binary search (O(log records)).
    pub fn grain(&self, i: u32) -> Option<&GrainRecord> {
        runs::find(&self.grains, i.into())
    }

    /// The record of contact `k` (0..=N), by binary search.
    pub fn contact(&self, k: u32) -> Option<&ContactRecord> {
        runs::find(&self.contacts, k.into())
    }

    /// D of the grain–grain contacts (contact 1), if there are two grains.
    pub fn d_g(&self) -> Option<f64> {
        if self.grain_count < 2 {
            return None;
        }
        self.contact(1)?.d_mm_us2_per_mg
    }

    /// D_w of a wall contact (`None` at a free end).
    pub fn d_w(&self, side: Side) -> Option<f64> {
        let k = match side {
            Side::Left => 0,
            Side::Right => self.grain_count,
        };
        self.contact(k)?.d_mm_us2_per_mg
    }

    /// ρD of the grains: grain 1's density × D_g.
    pub fn rho_d(&self) -> Option<f64> {
        Some(elastic::rho_d(
            self.grains.first()?.material.density_mg_per_mm3,
            self.d_g()?,
        ))
    }

    /// ρD_w of a wall: the density of the grain against it × D_w (the
    /// paper's abscissa for soft walls).
    pub fn rho_d_w(&self, side: Side) -> Option<f64> {
        Some(elastic::rho_d(
            self.end_grain(side).material.density_mg_per_mm3,
            self.d_w(side)?,
        ))
    }

    /// The clock factor, 1 when not recorded.
    pub fn clock_factor(&self) -> f64 {
        self.clock.as_ref().map_or(1.0, |c| c.factor)
    }

    /// Grain masses in mg, grain 1 first.
    pub fn masses_mg(&self) -> Vec<f64> {
        runs::expand(&self.grains, 1, |g| g.mass_mg)
    }

    /// Potential prefactors a_k of contacts 0..=N.
    pub fn prefactors(&self) -> Vec<f64> {
        runs::expand(&self.contacts, 0, |c| c.a_mg_per_sqrt_mm_per_us2)
    }

    /// The record as the JSON stored under [`RUN_KEY`].
    pub fn to_metadata(&self) -> (String, String) {
        (
            RUN_KEY.to_owned(),
            serde_json::to_string(self).expect("run records serialise"),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every f64 of a run record reads back bit for bit (serde_json's
    /// `float_roundtrip`), including values whose shortest decimal form the
    /// default parser rounds one ulp off.
    #[test]
    fn every_f64_round_trips_bit_for_bit() {
        let awkward = [
            0.1 + 0.2,
            1.0 / 3.0,
            -100.983_612_080_875_4,
            5e-324,
            2.225_073_858_507_201e-308,
            1.797_693_134_862_315_7e308,
            9.899e-5,
            0.029_498_525_073_746_312,
            std::f64::consts::PI * 1e-7,
        ];
        let mut masses = Vec::new();
        let mut x = 1.234_567_890_123_456_7e-3;
        for i in 0..200 {
            // Pseudo-random mantissas: x ← frac(x · 1e3 + i · π).
            x = (x * 1e3 + i as f64 * std::f64::consts::PI).fract() + 1e-3;
            masses.push(x.abs() * 10f64.powi(i % 17 - 8));
        }
        masses.extend(awkward.iter().map(|v| v.abs()));
        let prefactors: Vec<f64> = masses
            .iter()
            .map(|m| m * 0.999_999_9)
            .chain([0.5])
            .collect();
        let mut run = RunRecord::synthetic(&masses, &prefactors, 0.1 + 0.2);
        run.summary.wall_impulse_left_mg_mm_per_us = -100.983_612_080_875_4;
        let (_, text) = run.to_metadata();
        let back = RunRecord::from_json(&text).unwrap();
        for (a, b) in run.grains.iter().zip(&back.grains) {
            assert_eq!(a.mass_mg.to_bits(), b.mass_mg.to_bits(), "{}", a.mass_mg);
        }
        for (a, b) in run.contacts.iter().zip(&back.contacts) {
            assert_eq!(
                a.a_mg_per_sqrt_mm_per_us2.to_bits(),
                b.a_mg_per_sqrt_mm_per_us2.to_bits()
            );
        }
        assert_eq!(back, run);
        assert_eq!(
            back.summary.wall_impulse_left_mg_mm_per_us.to_bits(),
            (-100.983_612_080_875_4f64).to_bits()
        );
    }

    #[test]
    fn contact_laws_are_written_only_when_given_and_reach_the_chain() {
        let hertz = RunRecord::synthetic(&[1.0, 2.0], &[1.0, 1.0, 1.0], 1.0);
        let text = hertz.to_metadata().1;
        assert!(!text.contains("exponent") && !text.contains("stiffness"));
        assert!(RunRecord::from_json(&text).unwrap().chain().is_hertz());

        let mut run = hertz.clone();
        run.contacts[1].exponent = Some(2.5);
        run.contacts[1].stiffness = Some(7.0);
        // Only p given: k = (5/2) a.
        run.contacts[2].exponent = Some(1.0);
        let back = RunRecord::from_json(&run.to_metadata().1).unwrap();
        assert_eq!(back, run);
        let chain = back.chain();
        assert_eq!((chain.law(1).exponent, chain.law(1).stiffness), (2.5, 7.0));
        assert_eq!((chain.law(2).exponent, chain.law(2).stiffness), (1.0, 2.5));
        assert_eq!((chain.law(0).exponent, chain.law(0).stiffness), (1.5, 2.5));
        // V = 7 δ^{3.5}/3.5 at contact 1 (δ_1 = x_1 − x_2 = 0.2).
        let v = chain.potential(&[0.1, -0.1]);
        assert!((v - 2.0 * 0.2f64.powf(3.5)).abs() < 1e-15);

        for (p, k, what) in [
            (0.0, 1.0, "exponent 0 must be > 0"),
            (f64::INFINITY, 1.0, "exponent inf"),
            (2.0, -1.0, "stiffness -1 must be > 0"),
        ] {
            let mut bad = hertz.clone();
            bad.contacts[1].exponent = Some(p);
            bad.contacts[1].stiffness = Some(k);
            let err = bad.check().unwrap_err();
            assert!(err.contains(what), "{err}");
        }
    }
}
