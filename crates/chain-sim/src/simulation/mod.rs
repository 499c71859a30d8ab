//! A chain, or an ensemble of its realisations, integrated sample by
//! sample: the library's way to run a simulation without files.
//!
//! One [`Simulation`] holds one or more *members* (realisations of the
//! system; see [`crate::ensemble`]) and one [`Engine`] that advances them
//! all, picked by [`engine::select`] for the members and the kernel asked
//! for (the single-chain engine for one member, the lanes for several,
//! each member bit-identical to its single-chain run).
//!
//! Both advance in the same blocks (at most [`ENERGY_CHECK_MAX_STEPS`]
//! steps, and whole sample intervals), check every member's energy at the
//! same steps, and sum the wall impulses the same way, so a member's
//! trajectory and record are the same whichever engine ran it, and
//! whichever thread ran its group ([`Simulation::advance_samples`]).
//!
//! | file | job |
//! |---|---|
//! | `mod.rs` | [`Simulation`]: construction and what it holds |
//! | `checks.rs` | the energy checks' schedule and record |
//! | `advance.rs` | advancing by samples, on one thread or several |
//! | `kicks.rs` | the later kicks between samples |
//! | `snapshot.rs` | the state a checkpoint saves and puts back |
//! | `records.rs` | what a run measured: summaries, metadata records |

mod advance;
mod checks;
mod kicks;
mod records;
mod snapshot;

pub use checks::energy_scale;

use chain_io::EnergyRecord;

use crate::chain::{Chain, Plan};
use crate::config::RunConfig;
use crate::engine::kernel::KernelRequest;
use crate::engine::{self, Engine, EngineId, Needs, Selection, cpu::Cpu};
use crate::ensemble;
use crate::error::SimError;
use crate::integrator::{self, ChainState};
use kicks::later_kick_samples;

/// The energy is checked at a sample once at least this many steps have
/// passed since the last check, and within a sample every
/// [`ENERGY_CHECK_MAX_STEPS`] steps.
pub const ENERGY_CHECK_MIN_STEPS: u64 = 64;
pub const ENERGY_CHECK_MAX_STEPS: u64 = 1024;

/// The ensemble a simulation belongs to.
#[derive(Debug, Clone, PartialEq)]
pub struct EnsembleSetup {
    pub members: u32,
    pub perturbation: f64,
    pub seed: u64,
    /// Set when only these members run (a rerun of one member).
    pub only: Option<Vec<u32>>,
}

/// How a simulation is built beyond its config.
#[derive(Debug, Clone, Copy, Default)]
pub struct SimulationOptions {
    /// The kernel asked for (`--kernel`; `Exact` is `--exact`, the
    /// bit-reproducible one: see [`crate::engine::kernel`]).
    pub kernel: KernelRequest,
    /// Run only these members of the config's ensemble, `first..=last`
    /// (each bit-identical to its rows in the whole ensemble's file): a
    /// rerun of one member, or one shard of an ensemble split across jobs.
    pub only_members: Option<(u32, u32)>,
    /// Threads that advance an ensemble's groups of members
    /// ([`Simulation::advance_samples`]); 0: as many as this process may
    /// use (its CPU affinity: one under `srun` without `--cpus-per-task`).
    /// The results do not depend on it.
    pub threads: usize,
}

/// Everything a simulation holds that the config does not: what a
/// checkpoint saves and a resume puts back.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SimulationState {
    pub sample: u64,
    pub steps_since_check: u64,
    pub energy_checks: u64,
    /// Per member slot.
    pub max_rel_error: Vec<f64>,
    /// Per member slot: the wall impulses (left, right).
    pub wall_impulse: Vec<[f64; 2]>,
    /// Per member slot: the energy dissipated so far (empty for a
    /// conservative run).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub dissipated: Vec<f64>,
    /// Per member slot: the work the drives did so far (empty for a run
    /// without drives).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub drive_work: Vec<f64>,
    /// Per member slot: the energy the later kicks gave so far (empty for
    /// a run without later kicks).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub later_kicks_energy: Vec<f64>,
    /// Per member slot: displacements then velocities of grains 1..=N
    /// (kept beside the header in a binary file, not in JSON).
    #[serde(skip)]
    pub xv: Vec<(Vec<f64>, Vec<f64>)>,
}

/// One or more members of a chain being integrated, sample by sample.
pub struct Simulation {
    /// The resolved chain.
    pub chain: Chain,
    /// Its time step and sampling.
    pub plan: Plan,
    engine: Box<dyn Engine>,
    /// Which engine and kernel, and why.
    selection: Selection,
    /// The members held, in order.
    members: Vec<u32>,
    ensemble: Option<EnsembleSetup>,
    initial: Vec<EnergyRecord>,
    /// Per member: the total its energy checks compare with, E(0) plus
    /// what the later kicks gave so far (`injected`).
    reference: Vec<f64>,
    /// Per member: the energy the later kicks gave so far.
    injected: Vec<f64>,
    /// The later kicks in time order: (sample, grain 0-based, Δv).
    later_kicks: Vec<(u64, usize, f64)>,
    /// What [`energy_scale`] measures from: the rest state's energy, and
    /// the drives' least scale.
    rest_energy: f64,
    driven_scale: f64,
    /// Per member: what its energy error is relative to
    /// ([`energy_scale`]).
    scale: Vec<f64>,
    sample: u64,
    steps_since_check: u64,
    max_rel_error: Vec<f64>,
    energy_checks: u64,
    /// Threads for [`Simulation::advance_samples`] (at least 1).
    threads: usize,
}

impl Simulation {
    /// Resolves and checks a config; `source` names it in errors.
    pub fn new(config: &RunConfig, source: &str) -> Result<Simulation, SimError> {
        Self::with_options(config, source, SimulationOptions::default())
    }

    /// As [`Simulation::new`], on the kernel `kernel` asks for.
    pub fn with_kernel(
        config: &RunConfig,
        source: &str,
        kernel: KernelRequest,
    ) -> Result<Simulation, SimError> {
        Self::with_options(
            config,
            source,
            SimulationOptions {
                kernel,
                ..SimulationOptions::default()
            },
        )
    }

    /// As [`Simulation::new`], with the kernel, threads and members of
    /// `options`.
    pub fn with_options(
        config: &RunConfig,
        source: &str,
        options: SimulationOptions,
    ) -> Result<Simulation, SimError> {
        let chain = Chain::from_config(config, source)?;
        let plan = Plan::from_config(config, &chain, source)?;
        check_scheme(config, source)?;
        let physics = chain.physics();
        let Members {
            ensemble,
            members,
            v0s,
        } = ensemble_members(config, &chain, &physics, options.only_members, source)?;
        let needs = Needs::of(&physics, v0s.len());
        let selection = engine::select(&needs, options.kernel, &Cpu::this())
            .map_err(|problem| SimError::Usage(format!("--kernel: {problem}")))?;
        let threads = match options.threads {
            0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
            t => t,
        };
        let mut engine =
            engine::build_for_threads(selection.id, &physics, &chain.loads.x0, &v0s, threads);
        if let Some(speed) = chain
            .later_kicks
            .iter()
            .map(|k| k.v_mm_per_us.abs())
            .reduce(f64::max)
        {
            engine.raise_overlap_floor(speed);
        }
        let initial: Vec<EnergyRecord> = (0..members.len()).map(|s| engine.energy(s)).collect();
        let rest = chain.rest_energy(&physics);
        // With drives, at least the energy they give (a chain driven from
        // rest has none of its own).
        let driven = chain_physics::drive::energy_scale(
            physics.masses().iter().sum(),
            physics.drives(),
            plan.t_end_us,
        );
        let scale = initial
            .iter()
            .map(|e| energy_scale(e.total_mg_mm2_per_us2, rest).max(driven))
            .collect();
        let k = members.len();
        let later_kicks = later_kick_samples(&chain, &plan);
        Ok(Simulation {
            chain,
            plan,
            engine,
            selection,
            members,
            ensemble,
            reference: initial.iter().map(|e| e.total_mg_mm2_per_us2).collect(),
            injected: vec![0.0; k],
            later_kicks,
            rest_energy: rest,
            driven_scale: driven,
            initial,
            scale,
            sample: 0,
            steps_since_check: 0,
            max_rel_error: vec![0.0; k],
            energy_checks: 0,
            threads,
        })
    }

    /// The single-chain state (the first member's when there is one member).
    ///
    /// # Panics
    /// For a simulation of several members: use [`Simulation::member_x`].
    pub fn state(&self) -> &ChainState {
        self.engine
            .chain_state()
            .expect("several members: use member_x / member_v")
    }

    /// The members held, in order.
    pub fn members(&self) -> &[u32] {
        &self.members
    }

    /// The ensemble the members belong to; `None` without one.
    pub fn ensemble(&self) -> Option<&EnsembleSetup> {
        self.ensemble.as_ref()
    }

    /// Displacements of the member in slot `slot` (grains 1..=N), into `out`.
    pub fn member_x(&self, slot: usize, out: &mut [f64]) {
        self.engine.x_of(slot, out);
    }

    /// Displacements then velocities of every member slot, member-major
    /// (slot s's N values at s·N), into `x` and `v` (K·N each).
    pub fn all_xv(&self, x: &mut [f64], v: &mut [f64]) {
        self.engine.all_xv(x, v);
    }

    /// Velocities of the member in slot `slot`, into `out`.
    pub fn member_v(&self, slot: usize, out: &mut [f64]) {
        self.engine.v_of(slot, out);
    }

    /// The scheme, as `chain.run` records it: `velocity-verlet`.
    pub fn integrator_name(&self) -> &'static str {
        "velocity-verlet"
    }

    /// The kernel whose arithmetic ran (`avx512`, `avx2`, `exact-avx2`,
    /// `exact`, `portable`):
    /// every member is bit-identical to a single run on this kernel.
    pub fn integrator_variant(&self) -> &'static str {
        self.engine.variant()
    }

    /// The engine and kernel that run, and why they were picked.
    pub fn selection(&self) -> &Selection {
        &self.selection
    }

    /// What the run will cost (see [`crate::cost`]).
    pub fn cost(&self) -> crate::cost::Cost {
        crate::cost::Cost::new(
            self.chain.len() as u64,
            self.members.len() as u64,
            self.plan.samples,
            self.plan.steps_per_sample,
            self.plan.steps(),
            self.engine.id(),
        )
    }

    /// Which engine and kernel run.
    pub fn engine_id(&self) -> EngineId {
        self.engine.id()
    }

    /// Which engine runs: `single` or `lanes`.
    pub fn engine_name(&self) -> &'static str {
        self.engine.id().kind.name()
    }

    /// E(0) of the first member held.
    pub fn initial_energy(&self) -> EnergyRecord {
        self.initial[0]
    }

    /// Index of the current sample (0 at the start).
    pub fn sample(&self) -> u64 {
        self.sample
    }

    /// Time of the current sample, µs (an exact multiple of the interval).
    pub fn t_us(&self) -> f64 {
        self.t_of(self.sample)
    }

    /// Time of sample `sample`, µs.
    pub fn t_of(&self, sample: u64) -> f64 {
        sample as f64 * self.plan.sample_every_us
    }

    /// False once the last sample has been reached.
    pub fn has_next(&self) -> bool {
        self.sample + 1 < self.plan.samples
    }

    /// Largest |E + W_dissipated − W_drive − E₀|/scale seen so far, over
    /// every member (the scale: E₀ without a static load; with
    /// drives, at least ½ M V² at their largest speed V).
    pub fn max_rel_energy_error(&self) -> f64 {
        self.max_rel_error.iter().fold(0.0, |a, &b| a.max(b))
    }
}

/// The config's integrator is one this build has ([`integrator::KNOWN`]).
fn check_scheme(config: &RunConfig, source: &str) -> Result<(), SimError> {
    integrator::scheme(config.integrator.as_deref())
        .ok_or_else(|| SimError::Config {
            path: source.into(),
            field: "integrator".into(),
            problem: format!(
                "unknown scheme `{}`; known: {}",
                chain_io::clip(config.integrator.as_deref().unwrap_or("")),
                integrator::KNOWN.join(", ")
            ),
        })
        .map(|_| ())
}

/// What [`ensemble_members`] sets up.
struct Members {
    /// The ensemble, when the config has one.
    ensemble: Option<EnsembleSetup>,
    /// The members held, in order.
    members: Vec<u32>,
    /// Each member's initial velocities.
    v0s: Vec<Vec<f64>>,
}

/// The members a simulation of `chain` holds (`only_members`: a shard of
/// its ensemble) and their initial velocities, with the ensemble's setup
/// when the config has one.
fn ensemble_members(
    config: &RunConfig,
    chain: &Chain,
    physics: &chain_physics::Chain,
    only_members: Option<(u32, u32)>,
    source: &str,
) -> Result<Members, SimError> {
    Ok(match (&config.ensemble, only_members) {
        (None, None) => Members {
            ensemble: None,
            members: vec![0],
            v0s: vec![chain.v0.clone()],
        },
        (None, Some(_)) => {
            return Err(SimError::Usage(
                "--only-member(s): the config has no ensemble (give --members K)".into(),
            ));
        }
        (Some(spec), only) => {
            let (k, perturbation, seed) = spec.check(source)?;
            if k > 1 && !chain.later_kicks.is_empty() && chain.v0.iter().all(|v| *v == 0.0) {
                return Err(SimError::Config {
                    path: source.into(),
                    field: "ensemble".into(),
                    problem: "the members differ by a perturbation of the velocities at t = 0, and every grain is at rest then (its kicks come later): kick at 0 as well, or sweep over a seed".into(),
                });
            }
            let members: Vec<u32> = match only {
                Some((first, last)) if first > last || last >= k => {
                    return Err(SimError::Usage(format!(
                        "--only-member(s) {first}{}: the ensemble has members 0..{k}",
                        if first == last {
                            String::new()
                        } else {
                            format!("-{last}")
                        }
                    )));
                }
                Some((first, last)) => (first..=last).collect(),
                None => (0..k).collect(),
            };
            let v0s =
                ensemble::initial_velocities(physics, &chain.v0, perturbation, seed, &members);
            let setup = EnsembleSetup {
                members: k,
                perturbation,
                seed,
                only: only.map(|_| members.clone()),
            };
            Members {
                ensemble: Some(setup),
                members,
                v0s,
            }
        }
    })
}
