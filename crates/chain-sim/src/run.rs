//! The driver: integrate, sample, check energy, write the trajectory.

use std::io::IsTerminal;
use std::sync::mpsc::{Receiver, sync_channel};
use std::thread;
use std::time::Instant;

use chain_io::{
    EnergyRecord, OutputTarget, RunRecord, RunSummary, TimeStepRecord, ToolInfo, TrajectoryWriter,
};

use crate::chain::{AUTO_DT_DIVISOR, Chain, Plan};
use crate::config::{RunConfig, TimeStep};
use crate::error::SimError;
use crate::integrator::{self, ChainState, Integrator};

/// The energy is checked at a sample once at least this many steps have
/// passed since the last check, and within a sample every
/// [`ENERGY_CHECK_MAX_STEPS`] steps.
pub const ENERGY_CHECK_MIN_STEPS: u64 = 64;
pub const ENERGY_CHECK_MAX_STEPS: u64 = 1024;

/// Default energy-error level past which a run warns (or fails, `--strict`).
pub const DEFAULT_ENERGY_TOLERANCE: f64 = 1e-5;

/// A chain being integrated, sample by sample: the library's way to run a
/// simulation without files.
pub struct Simulation {
    pub chain: Chain,
    pub plan: Plan,
    state: ChainState,
    integrator: Box<dyn Integrator + Send>,
    initial: EnergyRecord,
    sample: u64,
    steps_since_check: u64,
    max_rel_error: f64,
    energy_checks: u64,
}

impl Simulation {
    /// Resolves and checks a config; `source` names it in errors.
    pub fn new(config: &RunConfig, source: &str) -> Result<Simulation, SimError> {
        Self::with_kernel(config, source, false)
    }

    /// As [`Simulation::new`]; `exact` picks the bit-reproducible kernel.
    pub fn with_kernel(
        config: &RunConfig,
        source: &str,
        exact: bool,
    ) -> Result<Simulation, SimError> {
        let chain = Chain::from_config(config, source)?;
        let plan = Plan::from_config(config, &chain, source)?;
        let integrator =
            integrator::by_name(config.integrator.as_deref(), exact).ok_or_else(|| {
                SimError::Config {
                    path: source.into(),
                    field: "integrator".into(),
                    problem: format!(
                        "unknown scheme `{}`; known: {}",
                        config.integrator.as_deref().unwrap_or(""),
                        integrator::KNOWN.join(", ")
                    ),
                }
            })?;
        let state = ChainState::from_chain(chain.physics(), &chain.v0);
        let initial = state.energy();
        Ok(Simulation {
            chain,
            plan,
            state,
            integrator,
            initial,
            sample: 0,
            steps_since_check: 0,
            max_rel_error: 0.0,
            energy_checks: 0,
        })
    }

    pub fn state(&self) -> &ChainState {
        &self.state
    }

    pub fn integrator_name(&self) -> &'static str {
        self.integrator.name()
    }

    pub fn integrator_variant(&self) -> &'static str {
        self.integrator.variant()
    }

    pub fn initial_energy(&self) -> EnergyRecord {
        self.initial
    }

    /// Index of the current sample (0 at the start).
    pub fn sample(&self) -> u64 {
        self.sample
    }

    /// Time of the current sample, µs (an exact multiple of the interval).
    pub fn t_us(&self) -> f64 {
        self.sample as f64 * self.plan.sample_every_us
    }

    /// False once the last sample has been reached.
    pub fn has_next(&self) -> bool {
        self.sample + 1 < self.plan.samples
    }

    /// Largest |E − E₀|/E₀ seen so far.
    pub fn max_rel_energy_error(&self) -> f64 {
        self.max_rel_error
    }

    fn check_energy(&mut self) {
        self.energy_checks += 1;
        self.steps_since_check = 0;
        let e0 = self.initial.total_mg_mm2_per_us2;
        if e0 > 0.0 {
            let e = self.state.energy().total_mg_mm2_per_us2;
            let rel = ((e - e0) / e0).abs();
            // NaN (a blown-up state) must register as the worst error.
            if rel.is_nan() || rel > self.max_rel_error {
                self.max_rel_error = if rel.is_nan() { f64::INFINITY } else { rel };
            }
        }
    }

    /// Integrates to the next sample time. Errors when the state stops
    /// being finite (a time step far too large).
    pub fn advance_to_next_sample(&mut self, source: &str) -> Result<(), SimError> {
        let dt = self.plan.dt_us;
        let mut remaining = self.plan.steps_per_sample;
        while remaining > 0 {
            let steps = remaining.min(ENERGY_CHECK_MAX_STEPS);
            self.integrator.advance(&mut self.state, dt, steps);
            remaining -= steps;
            self.steps_since_check += steps;
            if steps == ENERGY_CHECK_MAX_STEPS {
                self.check_energy();
            }
        }
        self.sample += 1;
        if self.steps_since_check >= ENERGY_CHECK_MIN_STEPS || !self.has_next() {
            self.check_energy();
        }
        if !self.state.is_finite() {
            return Err(SimError::Run {
                path: source.into(),
                problem: format!(
                    "the state is no longer finite at t = {} µs: dt_us = {} is far too large for these contacts (shortest collision time {:?} µs)",
                    self.t_us(),
                    dt,
                    self.plan.shortest_collision_time_us
                ),
            });
        }
        Ok(())
    }

    /// What the run measured, for the metadata.
    pub fn summary(&self) -> RunSummary {
        let [left, right] = self.state.wall_impulse();
        RunSummary {
            steps: self.sample * self.plan.steps_per_sample,
            samples: self.sample + 1,
            max_rel_energy_error: self.max_rel_error,
            energy_checks: self.energy_checks,
            energy_check_every_steps: ENERGY_CHECK_MIN_STEPS,
            final_energy: self.state.energy(),
            wall_impulse_left_mg_mm_per_us: left,
            wall_impulse_right_mg_mm_per_us: right,
        }
    }

    /// The full run record for the metadata.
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
            grains: self.chain.grains.clone(),
            walls: self.chain.walls_record(),
            contacts: self.chain.contacts.clone(),
            kicks: self.chain.kicks_record(),
            integrator: self.integrator.name().into(),
            kernel: self.integrator.variant().into(),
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
            initial_energy: self.initial,
            summary: self.summary(),
            clock: self.chain.clock(),
        }
    }
}

/// How a run behaves beyond its config.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Fail (and write nothing) when the energy error passes the tolerance.
    pub strict: bool,
    pub energy_tolerance: f64,
    /// Draw a progress bar (only when stderr is a terminal).
    pub progress: bool,
    /// Use the bit-reproducible kernel (see `integrator::velocity_verlet`).
    pub exact: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            strict: false,
            energy_tolerance: DEFAULT_ENERGY_TOLERANCE,
            progress: true,
            exact: false,
        }
    }
}

/// What a finished run reports.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    pub record: RunRecord,
    pub wall_seconds: f64,
    pub ns_per_grain_step: f64,
    pub kernel: &'static str,
    /// Lines for the user (rounding notes, energy warnings).
    pub warnings: Vec<String>,
}

impl RunOutcome {
    /// The one summary line printed at the end of a run.
    pub fn summary_line(&self, output: &str) -> String {
        let r = &self.record;
        format!(
            "chain-sim: {} grains, {} steps of dt = {:.6e} µs{}, {} samples to {} µs, max |ΔE/E| = {:.2e}, {:.3} ns per grain-step ({} kernel, {:.2} s) -> {}",
            r.grain_count,
            r.summary.steps,
            r.time_step.dt_us,
            r.time_step
                .steps_per_collision
                .map(|s| format!(" (t_c/{s:.0})"))
                .unwrap_or_default(),
            r.summary.samples,
            r.t_end_us,
            r.summary.max_rel_energy_error,
            self.ns_per_grain_step,
            self.kernel,
            self.wall_seconds,
            output
        )
    }
}

/// Samples handed from the integrator to the writer thread.
struct Block {
    t: Vec<f64>,
    x: Vec<f64>,
    v: Vec<f64>,
}

const SAMPLES_PER_BLOCK: usize = 256;

/// Runs `config` and writes its trajectory to `target`. The Parquet
/// encoding runs on a second thread, so a densely sampled run costs little
/// more than the integration. Nothing is left at `target` unless the run
/// completes (and, under `strict`, stays within the energy tolerance).
pub fn run(
    config: &RunConfig,
    config_as_given: serde_json::Value,
    source: &str,
    target: &OutputTarget,
    options: &RunOptions,
) -> Result<RunOutcome, SimError> {
    let mut sim = Simulation::with_kernel(config, source, options.exact)?;
    let mut warnings: Vec<String> = sim.plan.note.iter().cloned().collect();
    let n = sim.chain.len();
    let writer = TrajectoryWriter::create(target, n)?;

    let (tx, rx) = sync_channel::<Block>(4);
    let writer_thread = thread::spawn(move || write_blocks(writer, rx));

    let progress = (options.progress && std::io::stderr().is_terminal()).then(|| {
        let bar = indicatif::ProgressBar::new(sim.plan.samples);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} samples ({percent}%), ETA {eta}",
            )
            .expect("valid template"),
        );
        bar
    });

    let started = Instant::now();
    // The integration loop; whatever it returns, the writer thread is
    // joined before leaving, so an error never leaves a stray temporary.
    let integrated = (|| -> Result<bool, SimError> {
        let mut block = new_block(n);
        push_sample(&mut block, &sim);
        loop {
            if block.t.len() == SAMPLES_PER_BLOCK || !sim.has_next() {
                let full = std::mem::replace(&mut block, new_block(n));
                if tx.send(full).is_err() {
                    return Ok(false);
                }
                if let Some(bar) = &progress {
                    bar.set_position(sim.sample() + 1);
                }
            }
            if !sim.has_next() {
                return Ok(true);
            }
            sim.advance_to_next_sample(source)?;
            push_sample(&mut block, &sim);
        }
    })();
    drop(tx);
    let written = writer_thread
        .join()
        .expect("the writer thread does not panic");
    let (writer, completed) = match (integrated, written) {
        (Err(e), _) | (Ok(_), Err(e)) => return Err(e),
        (Ok(completed), Ok(writer)) => (writer, completed),
    };
    if !completed {
        return Err(SimError::Run {
            path: target.display_name().display().to_string(),
            problem: "the writer stopped early".into(),
        });
    }
    let wall_seconds = started.elapsed().as_secs_f64();
    if let Some(bar) = progress {
        bar.finish_and_clear();
    }

    let record = sim.record(config, config_as_given, source);
    let err = record.summary.max_rel_energy_error;
    if err.is_nan() || err > options.energy_tolerance {
        let message = format!(
            "largest relative energy error {err:.3e} exceeds {:.1e}: dt_us = {} is too large for these contacts (shortest collision time {} µs; \"auto\" uses t_c/{AUTO_DT_DIVISOR})",
            options.energy_tolerance,
            record.time_step.dt_us,
            record
                .time_step
                .shortest_collision_time_us
                .map_or("n/a".to_string(), |t| format!("{t:.4}")),
        );
        if options.strict {
            // Dropping the writer removes the temporary file.
            drop(writer);
            return Err(SimError::Run {
                path: source.into(),
                problem: format!("{message} (--strict)"),
            });
        }
        warnings.push(message);
    }
    writer.finish(vec![record.to_metadata()])?;
    let grain_steps = record.summary.steps as f64 * n as f64;
    Ok(RunOutcome {
        ns_per_grain_step: if grain_steps > 0.0 {
            wall_seconds * 1e9 / grain_steps
        } else {
            0.0
        },
        record,
        wall_seconds,
        kernel: sim.integrator_variant(),
        warnings,
    })
}

fn new_block(n: usize) -> Block {
    Block {
        t: Vec::with_capacity(SAMPLES_PER_BLOCK),
        x: Vec::with_capacity(SAMPLES_PER_BLOCK * n),
        v: Vec::with_capacity(SAMPLES_PER_BLOCK * n),
    }
}

fn push_sample(block: &mut Block, sim: &Simulation) {
    block.t.push(sim.t_us());
    block.x.extend_from_slice(sim.state().x());
    block.v.extend_from_slice(sim.state().v());
}

fn write_blocks(
    mut writer: TrajectoryWriter,
    rx: Receiver<Block>,
) -> Result<TrajectoryWriter, SimError> {
    for block in rx {
        let n = block.x.len() / block.t.len().max(1);
        for (s, t) in block.t.iter().enumerate() {
            writer.push(
                *t,
                &block.x[s * n..(s + 1) * n],
                &block.v[s * n..(s + 1) * n],
            )?;
        }
    }
    Ok(writer)
}
