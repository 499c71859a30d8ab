//! The driver: integrate, sample, check energy, write the trajectory.

use std::io::IsTerminal;
use std::sync::mpsc::{Receiver, sync_channel};
use std::thread;
use std::time::Instant;

use chain_io::{OutputTarget, RunRecord, TrajectoryWriter};

use crate::chain::AUTO_DT_DIVISOR;
use crate::config::RunConfig;
use crate::error::SimError;
use crate::simulation::{Simulation, SimulationOptions};

/// Default energy-error level past which a run warns (or fails, `--strict`).
pub const DEFAULT_ENERGY_TOLERANCE: f64 = 1e-5;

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
    /// Run only these members of the config's ensemble (first, last).
    pub only_members: Option<(u32, u32)>,
    /// Start even past the sizes of [`crate::cost::Cost::is_large`].
    pub allow_large: bool,
    /// Print the plan (one line on stderr) before the first step.
    pub print_plan: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            strict: false,
            energy_tolerance: DEFAULT_ENERGY_TOLERANCE,
            progress: true,
            exact: false,
            only_members: None,
            allow_large: false,
            print_plan: false,
        }
    }
}

/// What a finished run reports.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    pub record: RunRecord,
    pub wall_seconds: f64,
    /// Wall time per grain-step of every member (per member-grain-step).
    pub ns_per_grain_step: f64,
    /// Members integrated.
    pub members: usize,
    pub kernel: &'static str,
    /// Lines for the user (rounding notes, energy warnings).
    pub warnings: Vec<String>,
}

impl RunOutcome {
    /// The largest relative energy error of any member.
    pub fn max_rel_energy_error(&self) -> f64 {
        match &self.record.ensemble {
            Some(e) => e
                .per_member
                .iter()
                .fold(0.0f64, |a, m| a.max(m.max_rel_energy_error)),
            None => self.record.summary.max_rel_energy_error,
        }
    }

    /// The one summary line printed at the end of a run.
    pub fn summary_line(&self, output: &str) -> String {
        let r = &self.record;
        format!(
            "chain-sim: {} grains{}, {} steps of dt = {:.6e} µs{}, {} samples to {} µs, max |ΔE/E| = {:.2e}, {:.3} ns per {}grain-step ({} kernel, {:.2} s) -> {}",
            r.grain_count,
            if self.members > 1 {
                format!(" × {} members", self.members)
            } else {
                String::new()
            },
            r.summary.steps,
            r.time_step.dt_us,
            r.time_step
                .steps_per_collision
                .map(|s| format!(" (t_c/{s:.0})"))
                .unwrap_or_default(),
            r.summary.samples,
            r.t_end_us,
            self.max_rel_energy_error(),
            self.ns_per_grain_step,
            if self.members > 1 { "member-" } else { "" },
            self.kernel,
            self.wall_seconds,
            output
        )
    }
}

/// Samples handed from the integrator to the writer thread: per sample,
/// every member's N displacements and velocities, members in order.
struct Block {
    t: Vec<f64>,
    x: Vec<f64>,
    v: Vec<f64>,
}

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
    let mut sim = Simulation::with_options(
        config,
        source,
        SimulationOptions {
            exact: options.exact,
            only_members: options.only_members,
        },
    )?;
    let mut warnings: Vec<String> = sim.plan.note.iter().cloned().collect();
    let cost = sim.cost();
    if cost.is_large() && !options.allow_large {
        return Err(SimError::Run {
            path: source.into(),
            problem: format!(
                "refused before the first step: {} (past {} of output or {:e} grain-steps; --allow-large starts it anyway)",
                cost.line(),
                crate::cost::bytes(crate::cost::LARGE_OUTPUT_BYTES),
                crate::cost::LARGE_GRAIN_STEPS as f64
            ),
        });
    }
    if options.print_plan {
        eprintln!("chain-sim: plan: {}", cost.line());
    }
    let n = sim.chain.len();
    let members = sim.members().to_vec();
    let k = members.len();
    let writer = match sim.ensemble() {
        None => TrajectoryWriter::create(target, n)?,
        Some(_) => TrajectoryWriter::create_ensemble(target, n, members.clone())?,
    };
    let ensemble_file = sim.ensemble().is_some();

    let (tx, rx) = sync_channel::<Block>(4);
    let writer_thread = thread::spawn(move || write_blocks(writer, rx, n, &members, ensemble_file));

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
        let per_block = samples_per_block(n * k);
        let mut block = new_block(n * k, per_block);
        push_sample(&mut block, &sim, n);
        loop {
            if block.t.len() == per_block || !sim.has_next() {
                let full = std::mem::replace(&mut block, new_block(n * k, per_block));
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
            push_sample(&mut block, &sim, n);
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
    let err = sim.max_rel_energy_error();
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
    let grain_steps = record.summary.steps as f64 * (n * k) as f64;
    Ok(RunOutcome {
        members: k,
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

/// Samples per block handed to the writer: about 2^18 values of x (and of
/// v), at least one sample.
fn samples_per_block(values_per_sample: usize) -> usize {
    ((1usize << 18) / values_per_sample.max(1)).clamp(1, 256)
}

fn new_block(values_per_sample: usize, samples: usize) -> Block {
    Block {
        t: Vec::with_capacity(samples),
        x: Vec::with_capacity(samples * values_per_sample),
        v: Vec::with_capacity(samples * values_per_sample),
    }
}

fn push_sample(block: &mut Block, sim: &Simulation, n: usize) {
    block.t.push(sim.t_us());
    for slot in 0..sim.members().len() {
        let at = block.x.len();
        block.x.resize(at + n, 0.0);
        block.v.resize(at + n, 0.0);
        sim.member_x(slot, &mut block.x[at..]);
        sim.member_v(slot, &mut block.v[at..]);
    }
}

fn write_blocks(
    mut writer: TrajectoryWriter,
    rx: Receiver<Block>,
    n: usize,
    members: &[u32],
    ensemble_file: bool,
) -> Result<TrajectoryWriter, SimError> {
    let k = members.len();
    for block in rx {
        for (s, t) in block.t.iter().enumerate() {
            for (slot, &member) in members.iter().enumerate() {
                let at = (s * k + slot) * n;
                let (x, v) = (&block.x[at..at + n], &block.v[at..at + n]);
                if ensemble_file {
                    writer.push_member(*t, member, x, v)?;
                } else {
                    writer.push(*t, x, v)?;
                }
            }
        }
    }
    Ok(writer)
}
