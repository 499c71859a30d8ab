//! Provenance carried in Parquet key-value metadata.
//!
//! Every file of the toolkit explains itself without its ancestors:
//!
//! * [`RUN_KEY`] (`chain.run`) holds the simulator's [`RunRecord`]: the
//!   config as given and everything resolved from it. Derived files carry
//!   it unchanged.
//! * [`STAGES_KEY`] (`chain.stages`) holds a JSON array of [`StageRecord`]s,
//!   one per stage after the simulator, oldest first. Each stage appends
//!   its own entry to what it read.
//! * [`ANALYSIS_RESULT_KEY`] (`chain.analyze.result`) holds an analysis'
//!   scalar results (the typed results are beside each table's contract in
//!   [`crate::tables`]).
//!
//! Numbers round-trip: serde_json is built with `float_roundtrip`, so every
//! f64 of a record reads back bit for bit.

use chain_physics::dissipation::{Damping, Model as DampingModel};
use chain_physics::power_law::Law;
use chain_physics::{Chain, Side, elastic};
use serde::{Deserialize, Serialize};

use crate::drives::DriveRecord;
use crate::runs::{self, Run};

/// Key of the simulator's run record (JSON).
pub const RUN_KEY: &str = "chain.run";
/// Key of the list of later stages (JSON array).
pub const STAGES_KEY: &str = "chain.stages";
/// Key of an analysis' scalar results (JSON object).
pub const ANALYSIS_RESULT_KEY: &str = "chain.analyze.result";

/// The largest kick speed a record may hold, mm/µs: chain-sim's
/// `MAX_KICK_MM_PER_US`, the most its configs accept.
pub const MAX_KICK_MM_PER_US: f64 = 1.0;

/// A tool and its version, as written into every output.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ToolInfo {
    /// The tool's name (`chain-sim`).
    pub name: String,
    /// Its version.
    pub version: String,
}

impl ToolInfo {
    /// A tool of `name` at `version`.
    pub fn new(name: &str, version: &str) -> Self {
        ToolInfo {
            name: name.to_owned(),
            version: version.to_owned(),
        }
    }
}

/// One stage after the simulator: which tool, with which parameters, on
/// which input.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageRecord {
    /// The tool that ran the stage.
    pub tool: ToolInfo,
    /// The subcommand or analysis, e.g. `vmax`.
    pub stage: String,
    /// The input it read (a path, or `-`).
    pub input: String,
    /// Its parameters, as JSON.
    pub parameters: serde_json::Value,
}

/// Elastic constants of a material, in the toolkit's units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MaterialRecord {
    /// Table I slug (`stainless-steel`), or `None` for an inline material.
    pub name: Option<String>,
    /// Young's modulus, GPa.
    pub youngs_gpa: f64,
    /// Poisson's ratio.
    pub poisson: f64,
    /// Density, mg/mm³.
    pub density_mg_per_mm3: f64,
}

fn one() -> u32 {
    1
}

fn is_one(x: &u32) -> bool {
    *x == 1
}

/// A run of `count` identical grains, the first of them 1-based `grain`,
/// `stride` apart (`count` is 1 in files written before runs were merged;
/// `stride` is written only when not 1, and is 1 in files written before
/// strides). A chain of one material and radius is one record, whatever
/// its N; a periodic one (R₁, R₂, R₁, R₂, …) one block of records of stride
/// the period ([`crate::runs`] gives the layout), so `chain.run` stays small
/// for any N.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GrainRecord {
    /// The first grain of the run, 1-based.
    pub grain: u32,
    /// How many grains the record stands for.
    #[serde(default = "one")]
    pub count: u32,
    /// The distance between them.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub stride: u32,
    /// Radius, mm.
    pub radius_mm: f64,
    /// Mass, mg.
    pub mass_mg: f64,
    /// The grains' material.
    pub material: MaterialRecord,
}

/// What sits on either side of a contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ContactKind {
    /// Between grains `contact` and `contact + 1`.
    GrainGrain,
    /// Grain 1 against the left wall (`contact` = 0).
    LeftWall,
    /// Grain N against the right wall (`contact` = N).
    RightWall,
    /// An end with no wall: never any force (`a` = 0).
    FreeEnd,
}

/// One of the N+1 contacts. Contact `k` joins grain `k` and grain `k+1`,
/// where grain 0 and grain N+1 stand for the left and right walls (fixed,
/// displacement 0). With `x` the displacements from the barely-touching rest
/// positions, the overlap is `δ_k = x_k − x_{k+1}` and the potential
/// `a·δ_k^{5/2}` for `δ_k > 0`.
///
/// A record stands for `count` identical contacts, the first of them
/// `contact`, `stride` apart (`count` 1 in files written before runs were
/// merged; `stride` as for [`GrainRecord`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactRecord {
    /// The first contact of the run, 0-based.
    pub contact: u32,
    /// How many contacts the record stands for.
    #[serde(default = "one")]
    pub count: u32,
    /// The distance between them.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub stride: u32,
    /// What sits on either side.
    pub kind: ContactKind,
    /// The prefactor D of Eq. (2) (for a wall, D_w); `None` at a free end.
    pub d_mm_us2_per_mg: Option<f64>,
    /// R_i R_j / (R_i + R_j), or the grain radius R at a wall.
    pub radius_eff_mm: f64,
    /// a = 2/(5D) · sqrt(radius_eff), Eq. (1); 0 at a free end.
    pub a_mg_per_sqrt_mm_per_us2: f64,
    /// p of the law F = k δ^p when the config set one; absent for the
    /// Hertz law of `a` (p = 3/2, k = (5/2) a), as in files written before.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exponent: Option<f64>,
    /// k of F = k δ^p in mg·mm^{1−p}·µs⁻², beside `exponent`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<f64>,
    /// The damping of these contacts; absent when undamped.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<DampingRecord>,
}

/// A contact's damping as resolved (`chain_physics::dissipation`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DampingRecord {
    /// `viscous` (F_d = γ δ̇) or `viscoelastic` (F_d = γ δ^{1/2} δ̇).
    pub model: String,
    /// γ: mg/µs (viscous) or mg·mm^{−1/2}/µs (viscoelastic).
    pub gamma: f64,
    /// Whether the contact force is clamped at 0 (never attractive).
    pub clamp: bool,
    /// The restitution γ was set for, when the config gave one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restitution: Option<f64>,
    /// The impact speed that restitution holds at (mm/µs), when it
    /// depends on one (every law but the unclamped linear spring).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub impact_speed_mm_per_us: Option<f64>,
}

impl DampingRecord {
    /// The damping law this record describes; `None` for an unknown
    /// model name.
    pub fn damping(&self) -> Option<Damping> {
        Some(Damping {
            model: DampingModel::from_name(&self.model)?,
            gamma: self.gamma,
            clamp: self.clamp,
        })
    }
}

/// A static load (`precompression` in the config): every contact carries
/// `force` at rest, besides the weights under gravity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PrecompressionRecord {
    /// F0 as given, N.
    pub force_n: f64,
    /// F0 in the toolkit's units, mg·mm/µs² (F0 / 1000).
    pub force_mg_mm_per_us2: f64,
}

impl ContactRecord {
    /// The contact's law sound: the prefactor finite and > 0 (0 only at a
    /// free end), an exponent > 0, a stiffness > 0 (any finite one at a
    /// free end) and a damping model known, its gamma ≥ 0.
    fn check(&self) -> Result<(), String> {
        let a = self.a_mg_per_sqrt_mm_per_us2;
        let free = self.kind == ContactKind::FreeEnd;
        if !(a.is_finite() && (a > 0.0 || (free && a == 0.0))) {
            return Err(format!(
                "contact {}: prefactor a = {a} must be > 0 (0 only at a free end)",
                self.contact
            ));
        }
        if let Some(p) = self.exponent
            && !(p.is_finite() && p > 0.0)
        {
            return Err(format!(
                "contact {}: exponent {p} must be > 0",
                self.contact
            ));
        }
        if let Some(k) = self.stiffness
            && !(k.is_finite() && (k > 0.0 || free))
        {
            return Err(format!(
                "contact {}: stiffness {k} must be > 0",
                self.contact
            ));
        }
        if let Some(d) = &self.damping {
            let Some(law) = d.damping() else {
                return Err(format!(
                    "contact {}: damping model `{}` is not viscous or viscoelastic",
                    self.contact,
                    crate::error::clip(&d.model)
                ));
            };
            if !(law.gamma.is_finite() && law.gamma >= 0.0) {
                return Err(format!(
                    "contact {}: damping gamma {} must be ≥ 0",
                    self.contact, law.gamma
                ));
            }
        }
        Ok(())
    }

    /// The law of these contacts: `exponent` and `stiffness` when given
    /// (k = (5/2) a when only p is), Hertz of `a` otherwise; no force at a
    /// free end.
    pub fn law(&self) -> Law {
        let hertz = Law::hertz(self.a_mg_per_sqrt_mm_per_us2);
        match self.exponent {
            _ if self.kind == ContactKind::FreeEnd => Law {
                stiffness: 0.0,
                ..hertz
            },
            None => hertz,
            Some(p) => Law {
                exponent: p,
                stiffness: self.stiffness.unwrap_or(hertz.stiffness),
            },
        }
    }
}

impl Run for GrainRecord {
    fn first(&self) -> u64 {
        self.grain.into()
    }
    fn count(&self) -> u64 {
        self.count.into()
    }
    fn stride(&self) -> u64 {
        self.stride.into()
    }
    fn placed(&self, grain: u32, count: u32, stride: u32) -> Self {
        GrainRecord {
            grain,
            count,
            stride,
            ..self.clone()
        }
    }
}

impl Run for ContactRecord {
    fn first(&self) -> u64 {
        self.contact.into()
    }
    fn count(&self) -> u64 {
        self.count.into()
    }
    fn stride(&self) -> u64 {
        self.stride.into()
    }
    fn placed(&self, contact: u32, count: u32, stride: u32) -> Self {
        ContactRecord {
            contact,
            count,
            stride,
            ..self.clone()
        }
    }
}

/// Contiguous runs of grains (as chain-sim builds them) in the fewest
/// records [`runs::compact`] finds: a periodic chain becomes blocks of
/// strided records; any other keeps its runs.
pub fn compact_grains(grains: &[GrainRecord]) -> Vec<GrainRecord> {
    runs::compact(grains, |g| {
        let m = &g.material;
        (
            g.radius_mm.to_bits(),
            g.mass_mg.to_bits(),
            m.name.clone(),
            [m.youngs_gpa, m.poisson, m.density_mg_per_mm3].map(f64::to_bits),
        )
    })
}

/// Contiguous runs of contacts in the fewest records, as
/// [`compact_grains`].
pub fn compact_contacts(contacts: &[ContactRecord]) -> Vec<ContactRecord> {
    runs::compact(contacts, |c| {
        (
            c.kind,
            [
                c.d_mm_us2_per_mg,
                Some(c.radius_eff_mm),
                Some(c.a_mg_per_sqrt_mm_per_us2),
                c.exponent,
                c.stiffness,
            ]
            .map(|x| x.map(f64::to_bits)),
        )
    })
}

/// A wall as resolved.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WallRecord {
    /// `material`, `d_w` or `free`.
    pub kind: String,
    /// The wall's material (`material` walls).
    pub material: Option<MaterialRecord>,
    /// D_w, mm·µs²/mg (`material` and `d_w` walls; `None` for a free end).
    pub d_w_mm_us2_per_mg: Option<f64>,
    /// The wall's displacement from the touching position, mm, when a
    /// static load moved it in; absent: 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x_mm: Option<f64>,
}

/// The two walls.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WallsRecord {
    /// The left wall.
    pub left: WallRecord,
    /// The right wall.
    pub right: WallRecord,
}

/// An initial velocity given to one grain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KickRecord {
    /// The grain, 1-based.
    pub grain: u32,
    /// Its velocity, mm/µs (+ towards the right wall).
    pub v_mm_per_us: f64,
}

/// A kick after the start: at a sample time, a velocity added to a grain's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LaterKickRecord {
    /// The grain, 1-based.
    pub grain: u32,
    /// The velocity added, mm/µs (+ towards the right wall).
    pub v_mm_per_us: f64,
    /// When, µs: a sample time of the run (the sample there shows the
    /// kicked velocity).
    pub at_us: f64,
}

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

    /// The structural checks every reader relies on: grains 1..N and
    /// contacts 0..N each covered exactly once, in order, by contiguous
    /// runs and blocks of strided records ([`runs::covered`]); masses, radii and the
    /// sample interval positive and finite; prefactors finite, positive
    /// except at a free end (0); kicks on grains 1..N, finite and at most
    /// [`MAX_KICK_MM_PER_US`]; initial energies finite, ≥ 0 and the total
    /// their sum; a clock
    /// factor finite, > 0 and (ρD/ρD_ref)^{2/5} of its own ρDs; the
    /// per-member records in the members' order.
    pub fn check(&self) -> Result<(), String> {
        let n = self.grain_count as u64;
        if n == 0 {
            return Err("grain_count is 0: a chain has at least one grain".into());
        }
        self.check_grains(n)?;
        self.check_contacts(n)?;
        self.check_times()?;
        self.check_kicks(n)?;
        self.check_energy_signs()?;
        self.check_placement(n)?;
        self.check_energy_sum()?;
        self.check_clock()?;
        self.check_ensemble()
    }

    /// Grains 1..N covered once each, in order, with masses and radii
    /// positive and finite.
    fn check_grains(&self, n: u64) -> Result<(), String> {
        let next = runs::covered(&self.grains, 1, "grain")?;
        for g in &self.grains {
            if !(g.mass_mg.is_finite() && g.mass_mg > 0.0) {
                return Err(format!(
                    "grain {}: mass_mg {} must be > 0",
                    g.grain, g.mass_mg
                ));
            }
            if !(g.radius_mm.is_finite() && g.radius_mm > 0.0) {
                return Err(format!(
                    "grain {}: radius_mm {} must be > 0",
                    g.grain, g.radius_mm
                ));
            }
        }
        if next != n + 1 {
            return Err(format!(
                "grain_count {n} does not match the {} grains listed",
                next - 1
            ));
        }
        Ok(())
    }

    /// Contacts 0..N covered once each, in order, each one's law sound
    /// ([`ContactRecord::check`]).
    fn check_contacts(&self, n: u64) -> Result<(), String> {
        let next = runs::covered(&self.contacts, 0, "contact")?;
        for c in &self.contacts {
            c.check()?;
        }
        if next != n + 1 {
            return Err(format!(
                "{next} contacts listed; a chain of {n} grains has {}",
                n + 1
            ));
        }
        Ok(())
    }

    /// The sample interval positive and finite, the end time ≥ 0.
    fn check_times(&self) -> Result<(), String> {
        if !(self.sample_every_us.is_finite() && self.sample_every_us > 0.0) {
            return Err(format!(
                "sample_every_us {} must be > 0",
                self.sample_every_us
            ));
        }
        if !(self.t_end_us.is_finite() && self.t_end_us >= 0.0) {
            return Err(format!("t_end_us {} must be ≥ 0", self.t_end_us));
        }
        Ok(())
    }

    /// Kicks on grains 1..N, finite and at most [`MAX_KICK_MM_PER_US`].
    fn check_kicks(&self, n: u64) -> Result<(), String> {
        for k in &self.kicks {
            if !(1..=n).contains(&(k.grain as u64)) {
                return Err(format!(
                    "kicks: grain {} is not one of grains 1..{n}",
                    k.grain
                ));
            }
            if !(k.v_mm_per_us.is_finite() && k.v_mm_per_us.abs() <= MAX_KICK_MM_PER_US) {
                return Err(format!(
                    "kicks: grain {}: v_mm_per_us {:e} must be finite and at most \
                     {MAX_KICK_MM_PER_US} in size",
                    k.grain, k.v_mm_per_us
                ));
            }
        }
        for k in &self.later_kicks {
            if !(1..=n).contains(&(k.grain as u64)) {
                return Err(format!(
                    "later_kicks: grain {} is not one of grains 1..{n}",
                    k.grain
                ));
            }
            if !(k.v_mm_per_us.is_finite() && k.v_mm_per_us.abs() <= MAX_KICK_MM_PER_US) {
                return Err(format!(
                    "later_kicks: grain {}: v_mm_per_us {:e} must be finite and at most \
                     {MAX_KICK_MM_PER_US} in size",
                    k.grain, k.v_mm_per_us
                ));
            }
            if !(k.at_us.is_finite() && k.at_us > 0.0) {
                return Err(format!(
                    "later_kicks: grain {}: at_us {:e} must be a time after the start",
                    k.grain, k.at_us
                ));
            }
        }
        Ok(())
    }

    /// The initial energies finite and ≥ 0; under gravity the potential
    /// (0 at the touching positions) and so the total may be negative.
    fn check_energy_signs(&self) -> Result<(), String> {
        let e = &self.initial_energy;
        let gravity = self.gravity_mm_per_us2.is_some_and(|g| g != 0.0);
        for (what, v) in [
            ("kinetic", e.kinetic_mg_mm2_per_us2),
            ("potential", e.potential_mg_mm2_per_us2),
            ("total", e.total_mg_mm2_per_us2),
        ] {
            if !(v.is_finite() && (v >= 0.0 || (gravity && what != "kinetic"))) {
                return Err(format!("initial_energy: {what} {v} must be ≥ 0"));
            }
        }
        Ok(())
    }

    /// Gravity and the walls' positions finite, and the drives ones the
    /// chain can carry ([`crate::drives::resolve`]).
    fn check_placement(&self, n: u64) -> Result<(), String> {
        if let Some(g) = self.gravity_mm_per_us2
            && !g.is_finite()
        {
            return Err(format!("gravity_mm_per_us2 {g} must be finite"));
        }
        for (side, w) in [("left", &self.walls.left), ("right", &self.walls.right)] {
            if let Some(x) = w.x_mm
                && !x.is_finite()
            {
                return Err(format!("walls.{side}.x_mm {x} must be finite"));
            }
        }
        crate::drives::resolve(&self.drives, n as usize, self.walls_present())
            .map_err(|e| format!("{}: {}", e.field, e.problem))?;
        Ok(())
    }

    /// The total initial energy the sum of kinetic and potential (within
    /// rounding).
    fn check_energy_sum(&self) -> Result<(), String> {
        let e = &self.initial_energy;
        let sum = e.kinetic_mg_mm2_per_us2 + e.potential_mg_mm2_per_us2;
        if (e.total_mg_mm2_per_us2 - sum).abs() > 1e-12 * sum.abs() {
            return Err(format!(
                "initial_energy: total {} is not kinetic + potential = {sum}",
                e.total_mg_mm2_per_us2
            ));
        }
        Ok(())
    }

    /// A clock factor finite, > 0 and (ρD/ρD_ref)^{2/5} of its own ρDs.
    fn check_clock(&self) -> Result<(), String> {
        let Some(c) = &self.clock else {
            return Ok(());
        };
        let (rho, rho_ref) = (c.rho_d_us2_per_mm2, c.rho_d_reference_us2_per_mm2);
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if !(positive(c.factor) && positive(rho) && positive(rho_ref)) {
            return Err(format!(
                "clock: factor {} (ρD {rho}, reference {rho_ref}) must be > 0",
                c.factor
            ));
        }
        let expected = elastic::clock_factor(rho, rho_ref);
        if (c.factor - expected).abs() > 1e-9 * expected {
            return Err(format!(
                "clock: factor {} is not (ρD/ρD_ref)^(2/5) = {expected}",
                c.factor
            ));
        }
        Ok(())
    }

    /// An ensemble's members within its count, one per-member record for
    /// each in the members' order with an initial energy ≥ 0, and a
    /// perturbation ≥ 0.
    fn check_ensemble(&self) -> Result<(), String> {
        let Some(e) = &self.ensemble else {
            return Ok(());
        };
        let ids = e.member_ids();
        if e.members == 0 || ids.is_empty() || ids.iter().any(|&m| m >= e.members) {
            return Err(format!(
                "ensemble of {} members lists members {:?}",
                e.members,
                crate::error::clip(&format!("{ids:?}"))
            ));
        }
        if e.per_member.len() != ids.len() {
            return Err(format!(
                "ensemble: {} per-member records for {} members",
                e.per_member.len(),
                ids.len()
            ));
        }
        if !(e.perturbation.is_finite() && e.perturbation >= 0.0) {
            return Err(format!(
                "ensemble: perturbation {} must be ≥ 0",
                e.perturbation
            ));
        }
        for (m, &id) in e.per_member.iter().zip(&ids) {
            let e0 = m.initial_energy_mg_mm2_per_us2;
            if m.member != id || !(e0.is_finite() && e0 >= 0.0) {
                return Err(format!(
                    "ensemble: per-member record of member {} (initial energy {e0}) where \
                     member {id} with an energy ≥ 0 was expected",
                    m.member
                ));
            }
        }
        Ok(())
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
}

/// [`RunRecord::synthetic`]'s grains: one record per grain, radius 1 mm,
/// of no real material (its constants zero: JSON has no NaN).
fn synthetic_grains(masses_mg: &[f64]) -> Vec<GrainRecord> {
    let material = MaterialRecord {
        name: Some("synthetic".into()),
        youngs_gpa: 0.0,
        poisson: 0.0,
        density_mg_per_mm3: 0.0,
    };
    masses_mg
        .iter()
        .enumerate()
        .map(|(i, &m)| GrainRecord {
            grain: i as u32 + 1,
            count: 1,
            stride: 1,
            radius_mm: 1.0,
            mass_mg: m,
            material: material.clone(),
        })
        .collect()
}

/// [`RunRecord::synthetic`]'s contacts 0..N with prefactors a_0..a_N: a
/// free end where a is 0, else the walls at the ends and grain–grain
/// contacts between.
fn synthetic_contacts(prefactors: &[f64]) -> Vec<ContactRecord> {
    let n = prefactors.len() - 1;
    prefactors
        .iter()
        .enumerate()
        .map(|(k, &a)| ContactRecord {
            contact: k as u32,
            count: 1,
            stride: 1,
            kind: if a == 0.0 {
                ContactKind::FreeEnd
            } else if k == 0 {
                ContactKind::LeftWall
            } else if k == n {
                ContactKind::RightWall
            } else {
                ContactKind::GrainGrain
            },
            d_mm_us2_per_mg: None,
            radius_eff_mm: 1.0,
            a_mg_per_sqrt_mm_per_us2: a,
            exponent: None,
            stiffness: None,
            damping: None,
        })
        .collect()
}

impl RunRecord {
    /// A run record for hand-built (synthetic) trajectories in tests and
    /// examples: grains of the given masses (radius 1 mm, no material),
    /// contacts with the given prefactors a_0..a_N (N+1 of them; 0 means no
    /// force, as at a free end), a fixed sampling interval, no kick.
    pub fn synthetic(masses_mg: &[f64], prefactors: &[f64], sample_every_us: f64) -> RunRecord {
        assert_eq!(
            prefactors.len(),
            masses_mg.len() + 1,
            "N grains have N+1 contacts"
        );
        let n = masses_mg.len();
        let grains = synthetic_grains(masses_mg);
        let contacts = synthetic_contacts(prefactors);
        let wall = WallRecord {
            kind: "synthetic".into(),
            material: None,
            d_w_mm_us2_per_mg: None,
            x_mm: None,
        };
        let zero = EnergyRecord {
            kinetic_mg_mm2_per_us2: 0.0,
            potential_mg_mm2_per_us2: 0.0,
            total_mg_mm2_per_us2: 0.0,
        };
        RunRecord {
            tool: ToolInfo::new("synthetic", "0"),
            name: Some("synthetic".into()),
            description: None,
            config_source: "synthetic".into(),
            config: serde_json::Value::Null,
            grain_count: n as u32,
            grains,
            walls: WallsRecord {
                left: wall.clone(),
                right: wall,
            },
            contacts,
            kicks: Vec::new(),
            later_kicks: Vec::new(),
            gravity_mm_per_us2: None,
            precompression: None,
            drives: Vec::new(),
            integrator: "none".into(),
            kernel: String::new(),
            engine: None,
            time_step: TimeStepRecord {
                requested: serde_json::Value::Null,
                dt_us: sample_every_us,
                shortest_collision_time_us: None,
                steps_per_collision: None,
            },
            t_end_us: 0.0,
            sample_every_us,
            steps_per_sample: 1,
            initial_energy: zero,
            clock: None,
            ensemble: None,
            summary: RunSummary {
                steps: 0,
                samples: 0,
                max_rel_energy_error: 0.0,
                energy_checks: 0,
                energy_check_every_steps: 0,
                final_energy: zero,
                wall_impulse_left_mg_mm_per_us: 0.0,
                wall_impulse_right_mg_mm_per_us: 0.0,
                dissipated_mg_mm2_per_us2: None,
                drive_work_mg_mm2_per_us2: None,
                later_kicks_energy_mg_mm2_per_us2: None,
            },
        }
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

    #[test]
    fn records_with_the_wrong_contact_count_are_refused() {
        let mut run = RunRecord::synthetic(&[1.0, 2.0], &[1.0, 1.0, 1.0], 1.0);
        run.contacts.pop();
        let err = RunRecord::from_json(&run.to_metadata().1).unwrap_err();
        assert!(
            err.contains("2 contacts listed; a chain of 2 grains has 3"),
            "{err}"
        );
    }

    /// A synthetic record of N grains alternating between two masses, its
    /// grains and contacts compacted as chain-sim writes them.
    fn alternating(n: usize) -> RunRecord {
        let masses: Vec<f64> = (0..n).map(|i| [7.0, 2.0][i % 2]).collect();
        // Contacts alternate too (the walls differ from the grain contacts).
        let prefactors: Vec<f64> = (0..=n)
            .map(|k| match k {
                0 => 5.0,
                k if k == n => 6.0,
                k => [1.0, 3.0][k % 2],
            })
            .collect();
        let mut run = RunRecord::synthetic(&masses, &prefactors, 1.0);
        run.grains = compact_grains(&run.grains);
        run.contacts = compact_contacts(&run.contacts);
        run
    }

    #[test]
    fn strided_records_round_trip_and_expand() {
        let run = alternating(9);
        // Grains: a block of two (1, 3, 5, 7 and 2, 4, 6, 8), then grain 9.
        let layout: Vec<_> = run
            .grains
            .iter()
            .map(|g| (g.grain, g.count, g.stride))
            .collect();
        assert_eq!(layout, [(1, 4, 2), (2, 4, 2), (9, 1, 1)]);
        let layout: Vec<_> = run
            .contacts
            .iter()
            .map(|c| (c.contact, c.count, c.stride))
            .collect();
        assert_eq!(layout, [(0, 1, 1), (1, 4, 2), (2, 4, 2), (9, 1, 1)]);
        let text = run.to_metadata().1;
        assert!(text.contains(r#""stride":2"#), "{text}");
        let back = RunRecord::from_json(&text).unwrap();
        assert_eq!(back, run);
        let masses: Vec<f64> = (0..9).map(|i| [7.0, 2.0][i % 2]).collect();
        assert_eq!(back.masses_mg(), masses);
        assert_eq!(
            back.prefactors(),
            [5.0, 3.0, 1.0, 3.0, 1.0, 3.0, 1.0, 3.0, 1.0, 6.0]
        );
        for i in 1..=9 {
            assert_eq!(back.grain(i).unwrap().mass_mg, masses[i as usize - 1]);
        }
        assert_eq!(back.grain(0), None);
        assert_eq!(back.grain(10), None);
        assert_eq!(back.contact(4).unwrap().a_mg_per_sqrt_mm_per_us2, 1.0);
        assert_eq!(back.contact(10), None);
        assert_eq!(back.end_grain(Side::Right).mass_mg, 7.0);
        assert_eq!(back.chain().masses(), masses.as_slice());
        // The laws expand with the strides too.
        let mut lawful = back.clone();
        lawful.contacts[1].exponent = Some(2.0);
        lawful.contacts[1].stiffness = Some(4.0);
        let chain = lawful.chain();
        assert_eq!((chain.law(1).exponent, chain.law(3).stiffness), (2.0, 4.0));
        assert_eq!(chain.law(2).exponent, 1.5);
    }

    #[test]
    fn records_of_plain_chains_are_written_as_before() {
        // A homogeneous chain: runs, and no `stride` anywhere.
        let mut run = RunRecord::synthetic(&[1.0; 5], &[2.0, 1.0, 1.0, 1.0, 1.0, 2.0], 1.0);
        run.grains = compact_grains(&run.grains);
        run.contacts = compact_contacts(&run.contacts);
        assert_eq!((run.grains.len(), run.contacts.len()), (1, 3));
        assert!(!run.to_metadata().1.contains("stride"));
    }

    #[test]
    fn files_without_stride_or_count_still_read() {
        let mut value = serde_json::to_value(RunRecord::synthetic(
            &[1.0, 2.0, 3.0],
            &[1.0, 1.0, 1.0, 1.0],
            1.0,
        ))
        .unwrap();
        for list in ["grains", "contacts"] {
            for r in value[list].as_array_mut().unwrap() {
                let r = r.as_object_mut().unwrap();
                assert!(r.remove("count").is_some() && !r.contains_key("stride"));
            }
        }
        let run = RunRecord::from_json(&value.to_string()).unwrap();
        assert!(run.grains.iter().all(|g| (g.count, g.stride) == (1, 1)));
        assert_eq!(run.masses_mg(), [1.0, 2.0, 3.0]);
        assert_eq!(run.grain(2).unwrap().mass_mg, 2.0);
    }

    #[test]
    fn records_that_miss_or_repeat_a_grain_or_contact_are_refused() {
        let run = alternating(9);
        let refused = |edit: &dyn Fn(&mut RunRecord), what: &str| {
            let mut bad = run.clone();
            edit(&mut bad);
            let err = RunRecord::from_json(&bad.to_metadata().1).unwrap_err();
            assert!(err.contains(what), "{what}: {err}");
            assert!(err.chars().count() <= 200, "{err}");
        };
        // Overlap: the block reaches grain 9, listed again.
        refused(&|r| r.grains[0].count = 5, "record 2 of the block");
        refused(
            &|r| {
                r.grains[0].count = 5;
                r.grains[1].count = 5;
            },
            "grains: grain 9 is listed twice",
        );
        // Gap: grain 9 missing.
        refused(&|r| r.grains[2].grain = 10, "grains: grain 9 is not listed");
        refused(&|r| r.contacts[1].stride = 3, "record 2 of the block");
        refused(&|r| r.contacts[0].stride = 0, "count 1 and stride 0");
        refused(
            &|r| {
                r.contacts.remove(0);
            },
            "contacts: contact 0 is not listed",
        );
        refused(
            &|r| r.grain_count = 10,
            "grain_count 10 does not match the 9",
        );
    }

    /// An alternating chain of 10⁵ grains, one record per grain, would
    /// make an 83 MB footer. Compacted, with its config in the repeat
    /// form, `chain.run` is a few kilobytes.
    #[test]
    fn an_alternating_chain_of_1e5_grains_has_a_small_record() {
        let n = 100_000;
        let mut run = alternating(n);
        run.config = serde_json::json!({
            "grains": [{"repeat": n / 2, "grains": [
                {"count": 1, "radius_mm": 6.0, "material": "stainless-steel"},
                {"count": 1, "radius_mm": 4.0, "material": "stainless-steel"}
            ]}],
            "walls": {"left": {"material": "stainless-steel"}, "right": {"d_w": 19.0}},
            "kicks": [{"grain": 1, "v_mm_per_us": 9.899e-5}],
            "t_end_us": 2.0, "sample_every_us": 2.0
        });
        let text = run.to_metadata().1;
        assert!(text.len() < 20_000, "{} bytes", text.len());
        // Contacts: the walls, a block of two over contacts 1..=99998, contact 99999.
        assert_eq!((run.grains.len(), run.contacts.len()), (2, 5));
        let back = RunRecord::from_json(&text).unwrap();
        assert_eq!(back.masses_mg().len(), n);
        assert_eq!(back.grain(n as u32).unwrap().mass_mg, 2.0);
    }
}
