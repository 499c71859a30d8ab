//! From a run description to the chain that is simulated: per-grain radius,
//! mass and material; per-contact D and a (walls included); initial
//! velocities; and the time step and sampling plan.

use chain_io::{
    ClockRecord, ContactRecord, GrainRecord, KickRecord, LaterKickRecord, WallRecord, WallsRecord,
};

use crate::config::Wall;
use crate::loads::{self, Loads};
use crate::materials::Material;

mod build;
mod plan;
mod time_scales;

pub use plan::Plan;

/// The automatic time step is the shortest two-body collision time among
/// the contacts, at the largest initial speed, divided by this. Velocity
/// Verlet's energy error scales as (dt/t_c)²: on the N = 38 steel chain it
/// is 1.0e-6 at t_c/1180 and 4e-7 at t_c/2000, so 2000 keeps |ΔE/E| ≤ 1e-6
/// on the paper's systems with a margin (checked by the
/// `auto_dt_keeps_energy_error_below_1e_6_*` tests and the presets test).
/// docs/time-step.md compares the figures' numbers at t_c/250 … t_c/4000.
pub const AUTO_DT_DIVISOR: f64 = 2000.0;

/// The largest kick speed accepted, mm/µs (1 km/s; the paper's kick is
/// 9.9·10⁻⁵): beyond it the collision times underflow the time step.
pub const MAX_KICK_MM_PER_US: f64 = 1.0;

/// The most grains one chain may have, over all its segments: tested (a
/// short run and `check` at this N, `make bench`). One member of this N
/// holds ≈ 1.8 GB once built (what `check` builds, 1.72 GB measured) and
/// ≈ 6.5 GB while it runs and writes (5.95 GB measured): about 320 bytes
/// per grain, ≈ 150 more per grain and member of an ensemble
/// ([`crate::cost::run_memory`], checked against the memory available
/// before anything is allocated).
pub const MAX_GRAINS: u64 = 20_000_000;

/// The resolved chain. Grains and contacts are kept as runs of identical
/// records (a homogeneous chain is one grain record and three contact
/// records whatever its N), with the per-grain masses and per-contact
/// prefactors expanded for the kernels.
#[derive(Debug, Clone)]
pub struct Chain {
    /// Runs of identical grains, left to right (`count` each).
    pub grains: Vec<GrainRecord>,
    /// The material of each record of `grains`.
    pub materials: Vec<Material>,
    /// The left and the right wall, as the config resolves them.
    pub walls: [Wall; 2],
    /// Runs of identical contacts 0..=N; contact k joins grain k and k+1
    /// (0 and N+1: the walls).
    pub contacts: Vec<ContactRecord>,
    /// Initial velocities of grains 1..=N.
    pub v0: Vec<f64>,
    /// The kicks after the start (`at_us` > 0), in time order.
    pub later_kicks: Vec<LaterKickRecord>,
    /// The static state's displacements when thermal displacements moved
    /// the grains off it (`loads.x0` holds the displaced ones).
    static_x: Option<Vec<f64>>,
    /// Gravity, damping and the static state (`crate::loads`); its
    /// `x0` are the initial displacements.
    pub loads: Loads,
    masses: Vec<f64>,
    prefactors: Vec<f64>,
}

impl Chain {
    /// N, the number of grains.
    pub fn len(&self) -> usize {
        self.masses.len()
    }

    /// Whether the chain has no grain (a config cannot give one).
    pub fn is_empty(&self) -> bool {
        self.masses.is_empty()
    }

    /// m_1..m_N.
    pub fn masses(&self) -> Vec<f64> {
        self.masses.clone()
    }

    /// a_0..a_N.
    pub fn prefactors(&self) -> Vec<f64> {
        self.prefactors.clone()
    }

    /// The record of contact `k` (0..=N).
    pub fn contact(&self, k: usize) -> &ContactRecord {
        let at = self.contacts.partition_point(|c| c.contact as usize <= k);
        &self.contacts[at - 1]
    }

    /// The grain record and material of grain `i` (1-based).
    pub fn grain(&self, i: usize) -> (&GrainRecord, &Material) {
        let at = self.grains.partition_point(|g| g.grain as usize <= i);
        (&self.grains[at - 1], &self.materials[at - 1])
    }

    /// The chain as the contact law sees it (masses and prefactors, and
    /// each contact's law when a segment sets one): its energies, reduced
    /// masses and wall forces are `chain_physics`'s.
    ///
    /// With the loads: the walls where the static state puts them,
    /// gravity and each contact's damping.
    pub fn physics(&self) -> chain_physics::Chain {
        let physics = self.elastic_physics();
        if self.loads.is_none() {
            return physics;
        }
        let physics = physics
            .with_walls_at(self.loads.wall_x)
            .with_gravity(self.loads.gravity)
            .with_drives(self.loads.resolved_drives.clone());
        if self.loads.damping.is_empty() {
            return physics;
        }
        physics.with_damping(
            self.loads
                .damping
                .iter()
                .map(|d| d.as_ref().map(loads::law_of))
                .collect(),
        )
    }

    /// The masses and contact laws alone.
    fn elastic_physics(&self) -> chain_physics::Chain {
        if self.contacts.iter().all(|c| c.exponent.is_none()) {
            return chain_physics::Chain::new(self.masses(), self.prefactors());
        }
        let laws = self
            .contacts
            .iter()
            .flat_map(|c| std::iter::repeat_n(c.law(), c.count as usize))
            .collect();
        chain_physics::Chain::with_laws(self.masses(), laws)
    }

    /// The energy of the rest state the run starts from (0 without a
    /// static load), `physics` being this chain's [`Chain::physics`]:
    /// what the energy error is measured above.
    pub fn rest_energy(&self, physics: &chain_physics::Chain) -> f64 {
        if !self.loads.is_static() {
            return 0.0;
        }
        physics.potential(self.static_x.as_ref().unwrap_or(&self.loads.x0))
    }

    /// The clock factor against stainless steel when every grain is of one
    /// material and radius (`None` otherwise, e.g. the toy models).
    pub fn clock(&self) -> Option<ClockRecord> {
        let first = self.materials.first()?;
        let r = self.grains.first()?.radius_mm;
        if self.materials.iter().any(|m| m != first) || self.grains.iter().any(|g| g.radius_mm != r)
        {
            return None;
        }
        Some(first.clock())
    }

    /// The walls as `chain.run.walls` records them: kind, material, D_w
    /// and position when not 0.
    pub fn walls_record(&self) -> WallsRecord {
        let rec = |w: &Wall, k: usize| WallRecord {
            kind: match w {
                Wall::Material(_) => "material",
                Wall::Prefactor(_) => "d_w",
                Wall::Free => "free",
            }
            .into(),
            material: match w {
                Wall::Material(m) => Some(m.record()),
                _ => None,
            },
            d_w_mm_us2_per_mg: self.contact(k).d_mm_us2_per_mg,
            x_mm: {
                let x = self.loads.wall_x[usize::from(k != 0)];
                (x != 0.0).then_some(x)
            },
        };
        let n = self.len();
        WallsRecord {
            left: rec(&self.walls[0], 0),
            right: rec(&self.walls[1], n),
        }
    }

    /// The initial kicks as `chain.run.kicks` records them: every grain
    /// whose initial velocity is not 0 (1-based, mm/µs).
    pub fn kicks_record(&self) -> Vec<KickRecord> {
        self.v0
            .iter()
            .enumerate()
            .filter(|(_, v)| **v != 0.0)
            .map(|(i, v)| KickRecord {
                grain: i as u32 + 1,
                v_mm_per_us: *v,
            })
            .collect()
    }
}
