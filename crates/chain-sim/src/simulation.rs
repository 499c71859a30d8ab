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

use chain_io::{
    EnergyRecord, EngineRecord, EnsembleRecord, MemberRecord, RunRecord, RunSummary,
    TimeStepRecord, ToolInfo,
};

use crate::chain::{AUTO_DT_DIVISOR, Chain, Plan};
use crate::config::{RunConfig, TimeStep};
use crate::engine::kernel::KernelRequest;
use crate::engine::{self, Engine, EngineId, Needs, Selection, cpu::Cpu};
use crate::ensemble;
use crate::error::SimError;
use crate::integrator::ensemble::{self as lanes, Group, Shared};
use crate::integrator::{self, ChainState};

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
    pub chain: Chain,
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

/// One sample interval's steps in blocks of at most
/// [`ENERGY_CHECK_MAX_STEPS`], and the energy checks between them: after
/// every full block, and at the sample's end once
/// [`ENERGY_CHECK_MIN_STEPS`] steps have passed since the last check (and
/// at the last sample). Every engine, and every thread of one, follows
/// it, so members are checked at the same steps however they ran.
#[derive(Debug, Clone, Copy)]
struct CheckSchedule {
    steps_per_sample: u64,
    steps_since_check: u64,
    checks: u64,
}

enum Step {
    Advance(u64),
    CheckEnergy,
}

impl CheckSchedule {
    fn sample(&mut self, last: bool, mut act: impl FnMut(Step)) {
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
fn record_energies(worst: &mut [f64], reference: &[f64], scale: &[f64], energies: &[f64]) {
    for (((worst, &e0), &s), &e) in worst.iter_mut().zip(reference).zip(scale).zip(energies) {
        if s > 0.0 {
            let rel = ((e - e0) / s).abs();
            if rel.is_nan() || rel > *worst {
                *worst = if rel.is_nan() { f64::INFINITY } else { rel };
            }
        }
    }
}

/// One thread's part of [`Simulation::advance_samples`]: a run of groups,
/// its members' rows of every sample, and their worst energy errors.
struct Lot<'a, 'g> {
    groups: Vec<Group<'g>>,
    x: Vec<&'a mut [f64]>,
    v: Vec<&'a mut [f64]>,
    worst: &'a mut [f64],
}

impl Lot<'_, '_> {
    /// Advances the groups over their samples, from sample `first` of
    /// `samples`, as [`Simulation::advance_to_next_sample`] does each,
    /// and stops after a sample at which a group is no longer finite.
    fn run(
        mut self,
        shared: &Shared<'_>,
        (reference, scale): (&[f64], &[f64]),
        mut schedule: CheckSchedule,
        first: u64,
        samples: u64,
    ) -> Share {
        let offset = self.groups[0].first();
        let count = self.x.len() as u64;
        for (done, (xs, vs)) in self.x.into_iter().zip(self.v).enumerate() {
            let last = first + done as u64 + 2 >= samples;
            let (groups, worst) = (&mut self.groups, &mut *self.worst);
            schedule.sample(last, |step| match step {
                Step::Advance(steps) => groups.iter_mut().for_each(|g| g.advance(shared, steps)),
                Step::CheckEnergy => {
                    for g in groups.iter() {
                        let members = g.first()..g.first() + g.len();
                        record_energies(
                            &mut worst[members.start - offset..members.end - offset],
                            &reference[members.clone()],
                            &scale[members],
                            &g.total_energies(shared),
                        );
                    }
                }
            });
            if !self.groups.iter().all(|g| g.is_finite()) {
                return Share {
                    schedule,
                    samples: done as u64 + 1,
                };
            }
            let n = shared.grains();
            for g in &self.groups {
                let rows = (g.first() - offset) * n..(g.first() - offset + g.len()) * n;
                g.rows(n, &mut xs[rows.clone()], &mut vs[rows]);
            }
        }
        Share {
            schedule,
            samples: count,
        }
    }
}

/// What one thread of [`Simulation::advance_samples`] did.
struct Share {
    schedule: CheckSchedule,
    /// Samples its groups completed (all asked, unless one stopped being
    /// finite).
    samples: u64,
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

    pub fn with_options(
        config: &RunConfig,
        source: &str,
        options: SimulationOptions,
    ) -> Result<Simulation, SimError> {
        let chain = Chain::from_config(config, source)?;
        let plan = Plan::from_config(config, &chain, source)?;
        integrator::scheme(config.integrator.as_deref()).ok_or_else(|| SimError::Config {
            path: source.into(),
            field: "integrator".into(),
            problem: format!(
                "unknown scheme `{}`; known: {}",
                chain_io::clip(config.integrator.as_deref().unwrap_or("")),
                integrator::KNOWN.join(", ")
            ),
        })?;
        let physics = chain.physics();
        let (ensemble, members, v0s) = match (&config.ensemble, options.only_members) {
            (None, None) => (None, vec![0], vec![chain.v0.clone()]),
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
                    ensemble::initial_velocities(&physics, &chain.v0, perturbation, seed, &members);
                let setup = EnsembleSetup {
                    members: k,
                    perturbation,
                    seed,
                    only: only.map(|_| members.clone()),
                };
                (Some(setup), members, v0s)
            }
        };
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
    /// every member ([`energy_scale`]: E₀ without a static load; with
    /// drives, at least ½ M V² at their largest speed V).
    pub fn max_rel_energy_error(&self) -> f64 {
        self.max_rel_error.iter().fold(0.0, |a, &b| a.max(b))
    }

    fn schedule(&self) -> CheckSchedule {
        CheckSchedule {
            steps_per_sample: self.plan.steps_per_sample,
            steps_since_check: self.steps_since_check,
            checks: self.energy_checks,
        }
    }

    fn adopt(&mut self, schedule: CheckSchedule) {
        self.steps_since_check = schedule.steps_since_check;
        self.energy_checks = schedule.checks;
    }

    /// Integrates to the next sample time. Errors when the state stops
    /// being finite (a time step far too large).
    pub fn advance_to_next_sample(&mut self, source: &str) -> Result<(), SimError> {
        let dt = self.plan.dt_us;
        let mut schedule = self.schedule();
        let last = self.sample + 2 >= self.plan.samples;
        let Simulation {
            engine,
            reference,
            scale,
            max_rel_error,
            ..
        } = self;
        let mut energies = Vec::with_capacity(reference.len());
        schedule.sample(last, |step| match step {
            Step::Advance(steps) => engine.advance(dt, steps),
            Step::CheckEnergy => {
                engine.total_energies(&mut energies);
                record_energies(max_rel_error, reference, scale, &energies);
            }
        });
        self.adopt(schedule);
        self.sample += 1;
        if !self.engine.is_finite() {
            return Err(self.not_finite(source));
        }
        self.kick_at_this_sample();
        Ok(())
    }

    /// The next sample at which later kicks act, after this one.
    fn next_kick_sample(&self) -> Option<u64> {
        self.later_kicks
            .iter()
            .map(|&(s, _, _)| s)
            .find(|&s| s > self.sample)
    }

    /// Gives every member the later kicks of this sample (the state is
    /// synchronised here), and adds the change of each one's total energy
    /// to what its energy checks compare with.
    fn kick_at_this_sample(&mut self) {
        let kicks: Vec<(usize, f64)> = self
            .later_kicks
            .iter()
            .filter(|&&(s, _, _)| s == self.sample)
            .map(|&(_, grain, dv)| (grain, dv))
            .collect();
        if kicks.is_empty() {
            return;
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
    }

    /// The energy checks' reference and scale from E(0) and `injected`.
    fn rebase_energy_checks(&mut self) {
        for (slot, e) in self.initial.iter().enumerate() {
            let reference = e.total_mg_mm2_per_us2 + self.injected[slot];
            self.reference[slot] = reference;
            self.scale[slot] = energy_scale(reference, self.rest_energy).max(self.driven_scale);
        }
    }

    fn not_finite(&self, source: &str) -> SimError {
        SimError::Run {
            path: source.into(),
            problem: format!(
                "the state is no longer finite at t = {} µs: dt_us = {} is far too large for these contacts (shortest collision time {} µs)",
                crate::numfmt::echo(self.t_us()),
                crate::numfmt::echo(self.plan.dt_us),
                self.plan
                    .shortest_collision_time_us
                    .map_or_else(|| "n/a".to_owned(), crate::numfmt::echo)
            ),
        }
    }

    /// Integrates `count` more samples and writes each one's displacements
    /// and velocities, member-major as [`Simulation::all_xv`], into `x` and
    /// `v` (sample s at s·K·N; `count`·K·N values each). The same as
    /// `count` × ([`Simulation::advance_to_next_sample`], `all_xv`), bit
    /// for bit, but an ensemble's groups (of 8 members, or 4 where that
    /// shares the vectors out more evenly: [`lanes::layout`]) are shared
    /// out over the threads of [`SimulationOptions::threads`]: the groups
    /// are independent, and each runs its `count` samples with no wait for
    /// the others (one join per call, not one per sample, so the threads cost
    /// nothing noticeable even at N = 38).
    pub fn advance_samples(
        &mut self,
        count: u64,
        x: &mut [f64],
        v: &mut [f64],
        source: &str,
    ) -> Result<(), SimError> {
        let kn = self.chain.len() * self.members.len();
        assert!(x.len() == count as usize * kn && v.len() == x.len());
        assert!(
            self.sample + count < self.plan.samples,
            "past the last sample"
        );
        // Later kicks act between samples: the runs of samples end where
        // one acts, and its sample is taken again once it has.
        if let Some(k) = self.next_kick_sample()
            && k < self.sample + count
        {
            let first = k - self.sample;
            let (x0, x1) = x.split_at_mut(first as usize * kn);
            let (v0, v1) = v.split_at_mut(first as usize * kn);
            self.advance_samples(first, x0, v0, source)?;
            return self.advance_samples(count - first, x1, v1, source);
        }
        let threads = self.threads.min(self.engine.parts());
        if threads <= 1 || count == 0 {
            for (xs, vs) in x.chunks_mut(kn.max(1)).zip(v.chunks_mut(kn.max(1))) {
                self.advance_to_next_sample(source)?;
                self.all_xv(xs, vs);
            }
            return Ok(());
        }
        let n = self.chain.len();
        let (dt, first, samples) = (self.plan.dt_us, self.sample, self.plan.samples);
        let schedule = self.schedule();
        let Simulation {
            engine,
            reference,
            scale,
            max_rel_error,
            ..
        } = self;
        let (shared, groups) = engine
            .split(dt)
            .expect("an engine of several parts lends them out");
        // Contiguous runs of groups, as even in vectors as whole groups
        // allow (the runs the engine's layout was made for); each sample's
        // rows and the worst errors cut at the same members.
        let runs = lanes::runs(&groups, threads);
        let mut lots = Vec::new();
        let mut groups = groups.into_iter();
        let mut worst = &mut max_rel_error[..];
        for per in runs {
            let run: Vec<Group<'_>> = groups.by_ref().take(per).collect();
            let (mine, rest) = worst.split_at_mut(run.iter().map(|g| g.len()).sum());
            worst = rest;
            lots.push(Lot {
                groups: run,
                x: Vec::new(),
                v: Vec::new(),
                worst: mine,
            });
        }
        for (mut xs, mut vs) in x.chunks_mut(kn).zip(v.chunks_mut(kn)) {
            for lot in &mut lots {
                let len = lot.worst.len() * n;
                let (xa, xb) = std::mem::take(&mut xs).split_at_mut(len);
                let (va, vb) = std::mem::take(&mut vs).split_at_mut(len);
                lot.x.push(xa);
                lot.v.push(va);
                (xs, vs) = (xb, vb);
            }
        }
        let (shared, reference) = (&shared, (&reference[..], &scale[..]));
        let work = |lot: Lot<'_, '_>| lot.run(shared, reference, schedule, first, samples);
        let shares: Vec<Share> = std::thread::scope(|scope| {
            let mut lots = lots.into_iter();
            let own = lots.next().expect("at least one lot");
            let others: Vec<_> = lots.map(|lot| scope.spawn(move || work(lot))).collect();
            let mut shares = vec![work(own)];
            shares.extend(
                others
                    .into_iter()
                    .map(|h| h.join().expect("a kernel thread does not panic")),
            );
            shares
        });
        // Every run followed the same schedule; the first sample at which
        // any group stopped being finite is where the run fails.
        let done = shares.iter().map(|s| s.samples).min().unwrap_or(count);
        let schedule = shares
            .iter()
            .find(|s| s.samples == done)
            .map_or(schedule, |s| s.schedule);
        self.adopt(schedule);
        self.sample = first + done;
        if done < count {
            return Err(self.not_finite(source));
        }
        if self.later_kicks.iter().any(|&(s, _, _)| s == self.sample) {
            self.kick_at_this_sample();
            let last = (count as usize - 1) * kn;
            self.all_xv(&mut x[last..], &mut v[last..]);
        }
        Ok(())
    }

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

/// The later kicks of `chain` as (sample, grain 0-based, Δv) in time
/// order, each at a sample time of `plan`'s grid (`Chain::from_config`
/// checked it). A kick past the run's end is kept and never reached: it
/// acts in a continuation of the run (`chain-sim continue`).
fn later_kick_samples(chain: &Chain, plan: &Plan) -> Vec<(u64, usize, f64)> {
    chain
        .later_kicks
        .iter()
        .map(|kick| {
            let sample = (kick.at_us / plan.sample_every_us).round() as u64;
            (sample, kick.grain as usize - 1, kick.v_mm_per_us)
        })
        .collect()
}
