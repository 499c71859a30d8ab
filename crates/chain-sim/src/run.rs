//! The driver: integrate, sample, check energy, write the trajectory.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread;
use std::time::Instant;

use chain_io::{OutputTarget, RunRecord, TrajectoryReader, TrajectoryWriter};

use crate::chain::AUTO_DT_DIVISOR;
use crate::checkpoint::{self, At, Every, Header, PlanRecord};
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
    /// Keep a checkpoint folder beside the output and save the state this
    /// often (see [`crate::checkpoint`]).
    pub checkpoint: Option<Every>,
    /// Threads for an ensemble's groups (0: every CPU this process may
    /// use; see [`SimulationOptions::threads`]).
    pub threads: usize,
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
            checkpoint: None,
            threads: 0,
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
    pub kernel: String,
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

/// What the integrator tells the writer thread.
enum ToWriter {
    Samples(Block),
    /// Close the current part (a checkpoint) and report its rows.
    Cut(SyncSender<Result<u64, SimError>>),
}

/// Where the writer thread puts the rows: the output itself, or the parts
/// of a checkpoint folder.
enum Sink {
    Direct(TrajectoryWriter),
    Parts(Parts),
}

/// The parts of a checkpointed run: part `next` is being written.
struct Parts {
    dir: PathBuf,
    next: usize,
    current: Option<(TrajectoryWriter, u64)>,
    layout: Layout,
    /// The record every part carries (structurally valid; the final file
    /// gets the final one).
    metadata: (String, String),
}

/// How rows are laid out: N grains, the members in order, and whether the
/// file has a member column.
#[derive(Clone)]
struct Layout {
    grains: usize,
    members: Vec<u32>,
    ensemble: bool,
}

impl Layout {
    fn writer(&self, target: &OutputTarget) -> Result<TrajectoryWriter, SimError> {
        Ok(if self.ensemble {
            TrajectoryWriter::create_ensemble(target, self.grains, self.members.clone())?
        } else {
            TrajectoryWriter::create(target, self.grains)?
        })
    }

    fn push(
        &self,
        w: &mut TrajectoryWriter,
        t: f64,
        member: u32,
        x: &[f64],
        v: &[f64],
    ) -> Result<(), SimError> {
        if self.ensemble {
            w.push_member(t, member, x, v)?;
        } else {
            w.push(t, x, v)?;
        }
        Ok(())
    }
}

impl Parts {
    fn writer(&mut self) -> Result<&mut (TrajectoryWriter, u64), SimError> {
        if self.current.is_none() {
            let path = self.dir.join(checkpoint::part_name(self.next));
            self.current = Some((self.layout.writer(&OutputTarget::File(path))?, 0));
        }
        Ok(self.current.as_mut().expect("just opened"))
    }

    /// Closes the current part (an empty part when nothing was written).
    fn cut(&mut self) -> Result<u64, SimError> {
        let (w, rows) = match self.current.take() {
            Some(c) => c,
            None => (
                self.layout.writer(&OutputTarget::File(
                    self.dir.join(checkpoint::part_name(self.next)),
                ))?,
                0,
            ),
        };
        w.finish(vec![self.metadata.clone()])?;
        self.next += 1;
        Ok(rows)
    }
}

fn write_blocks(mut sink: Sink, rx: Receiver<ToWriter>, layout: Layout) -> Result<Sink, SimError> {
    let (n, k) = (layout.grains, layout.members.len());
    for msg in rx {
        match msg {
            ToWriter::Samples(block) => {
                for (s, t) in block.t.iter().enumerate() {
                    for (slot, &member) in layout.members.iter().enumerate() {
                        let at = (s * k + slot) * n;
                        let (x, v) = (&block.x[at..at + n], &block.v[at..at + n]);
                        match &mut sink {
                            Sink::Direct(w) => layout.push(w, *t, member, x, v)?,
                            Sink::Parts(parts) => {
                                let (w, rows) = parts.writer()?;
                                layout.push(w, *t, member, x, v)?;
                                *rows += n as u64;
                            }
                        }
                    }
                }
            }
            ToWriter::Cut(reply) => {
                let result = match &mut sink {
                    Sink::Parts(parts) => parts.cut(),
                    Sink::Direct(_) => Ok(0),
                };
                let failed = result.is_err();
                let _ = reply.send(result);
                if failed {
                    break;
                }
            }
        }
    }
    Ok(sink)
}

/// A checkpointed run's folder and what its next checkpoint needs.
struct Checkpointing {
    dir: PathBuf,
    header: Header,
    every: Every,
    last: Instant,
    last_sample: u64,
}

impl Checkpointing {
    fn due(&self, sample: u64) -> bool {
        match self.every {
            Every::Seconds(s) => self.last.elapsed().as_secs_f64() >= s,
            Every::Samples(n) => sample - self.last_sample >= n,
        }
    }

    /// Samples from `sample` until a checkpoint counted in samples is due
    /// (`None` for one counted in seconds: it is looked at between
    /// blocks).
    fn samples_until_due(&self, sample: u64) -> Option<u64> {
        match self.every {
            Every::Seconds(_) => None,
            Every::Samples(n) => Some((self.last_sample + n).saturating_sub(sample)),
        }
    }
}

/// Runs `config` and writes its trajectory to `target`. The Parquet
/// encoding runs on a second thread, so a densely sampled run costs little
/// more than the integration. Nothing is left at `target` unless the run
/// completes (and, under `strict`, stays within the energy tolerance).
/// With `options.checkpoint` the run keeps a checkpoint folder beside the
/// output and can be finished by [`resume`] after any interruption.
pub fn run(
    config: &RunConfig,
    config_as_given: serde_json::Value,
    source: &str,
    target: &OutputTarget,
    options: &RunOptions,
) -> Result<RunOutcome, SimError> {
    // The memory first: building the members' state is the allocation.
    crate::cost::refuse_past_memory(
        config,
        options.only_members,
        options.allow_large,
        false,
        source,
    )?;
    let sim = Simulation::with_options(
        config,
        source,
        SimulationOptions {
            exact: options.exact,
            only_members: options.only_members,
            threads: options.threads,
        },
    )?;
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
    // The folder appears only with its marker, its lock (held here until
    // the run ends) and its header (see `checkpoint::create`).
    let mut held = None;
    let checkpointing = match options.checkpoint {
        None => None,
        Some(every) => {
            let OutputTarget::File(path) = target else {
                return Err(SimError::Usage(
                    "--checkpoint-every needs an output file (-o FILE), not a pipe".into(),
                ));
            };
            let mut header = Header {
                format: checkpoint::FORMAT.into(),
                tool_version: env!("CARGO_PKG_VERSION").into(),
                id: String::new(),
                output: path.clone(),
                source: source.into(),
                config: config_as_given.clone(),
                exact: options.exact,
                only_members: options.only_members,
                allow_large: options.allow_large,
                every: every.into(),
                plan: plan_record(&sim),
                at: None,
            };
            let (dir, lock) = checkpoint::create(path, &mut header)?;
            held = Some(lock);
            Some(Checkpointing {
                dir,
                header,
                every,
                last: Instant::now(),
                last_sample: 0,
            })
        }
    };
    let folder = checkpointing.as_ref().map(|c| c.dir.clone());
    let outcome = drive(
        sim,
        config,
        config_as_given,
        source,
        target,
        options,
        checkpointing,
        Vec::new(),
    );
    drop(held);
    kept_folder(outcome, folder.as_deref())
}

/// A finished checkpointed run whose folder is still there: it holds files
/// chain-sim did not write (they are never removed), which the user hears of.
fn kept_folder(
    outcome: Result<RunOutcome, SimError>,
    folder: Option<&Path>,
) -> Result<RunOutcome, SimError> {
    let mut outcome = outcome?;
    if let Some(dir) = folder
        && dir.exists()
    {
        outcome.warnings.push(format!(
            "kept {}: it holds files chain-sim did not write (its own are removed)",
            dir.display()
        ));
    }
    Ok(outcome)
}

/// Finishes a checkpointed run from its checkpoint folder (or its output
/// file's name): takes the folder's lock and proves it is the folder the
/// run made ([`checkpoint::open`]: refused, and nothing touched, when it
/// is not, or when another process runs it), rebuilds the chain from the
/// config the header holds, checks the plan is the same, puts the state
/// back, and continues; the result is bit-identical to the run never
/// stopped, written to the header's (absolute) output whatever the
/// current folder.
pub fn resume(arg: &Path, options: &RunOptions) -> Result<RunOutcome, SimError> {
    let dir = if arg.join(checkpoint::HEADER).is_file()
        || arg.join(checkpoint::LOCK).is_file()
        || arg.extension().is_some_and(|e| e == "checkpoint")
    {
        arg.to_path_buf()
    } else {
        checkpoint::folder_of(arg)
    };
    let (dir, mut header, lock) = match checkpoint::open(&dir)? {
        checkpoint::Opened::Finished { output, what } => return already_finished(&output, &what),
        checkpoint::Opened::Held { dir, header, lock } => (dir, *header, lock),
    };
    let config = RunConfig::from_json(&header.config.to_string(), &header.source)?;
    let allow_large = header.allow_large || options.allow_large;
    crate::cost::refuse_past_memory(
        &config,
        header.only_members,
        allow_large,
        false,
        &dir.display().to_string(),
    )?;
    checkpoint::load_state(&dir, &mut header)?;
    let mut sim = Simulation::with_options(
        &config,
        &header.source,
        SimulationOptions {
            exact: header.exact,
            only_members: header.only_members,
            threads: options.threads,
        },
    )?;
    if plan_record(&sim) != header.plan {
        return Err(SimError::Run {
            path: dir.display().to_string(),
            problem: format!(
                "this chain-sim plans the run differently from the one that wrote the checkpoint (version {}): {}",
                header.tool_version,
                plan_record(&sim).differences(&header.plan)
            ),
        });
    }
    checkpoint::remove_unnamed(&dir, &header);
    let target = OutputTarget::File(header.output.clone());
    let mut opts = options.clone();
    opts.exact = header.exact;
    opts.only_members = header.only_members;
    opts.allow_large = allow_large;
    let part_rows = header
        .at
        .as_ref()
        .map_or_else(Vec::new, |at| at.part_rows.clone());
    let complete = header.at.as_ref().is_some_and(|a| a.complete);
    if let Some(at) = &mut header.at {
        sim.restore(&at.state).map_err(|problem| SimError::Run {
            path: dir.display().to_string(),
            problem,
        })?;
        // Back in the simulation: the header keeps no second copy of
        // every member's state (the state file has it).
        at.state.xv = Vec::new();
    }
    let every: Every = header.every.into();
    let folder = dir.clone();
    let checkpointing = Checkpointing {
        dir,
        header: header.clone(),
        every,
        last: Instant::now(),
        last_sample: sim.sample(),
    };
    let as_given = header.config.clone();
    let outcome = if complete {
        finish_parts(
            sim,
            &config,
            as_given,
            &header.source,
            &target,
            &opts,
            checkpointing,
            part_rows,
            0.0,
        )
    } else {
        drive(
            sim,
            &config,
            as_given,
            &header.source,
            &target,
            &opts,
            Some(checkpointing),
            part_rows,
        )
    };
    drop(lock);
    kept_folder(outcome, Some(&folder))
}

/// The outcome of resuming a run that had finished.
fn already_finished(output: &Path, what: &str) -> Result<RunOutcome, SimError> {
    let reader = TrajectoryReader::open(&output.display().to_string())?;
    let record = reader.run().clone();
    Ok(RunOutcome {
        members: record.ensemble.as_ref().map_or(1, |e| e.per_member.len()),
        ns_per_grain_step: 0.0,
        wall_seconds: 0.0,
        kernel: record.kernel.clone(),
        warnings: vec![format!("{} was already finished; {what}", output.display())],
        record,
    })
}

fn plan_record(sim: &Simulation) -> PlanRecord {
    PlanRecord {
        dt_us: sim.plan.dt_us,
        steps_per_sample: sim.plan.steps_per_sample,
        samples: sim.plan.samples,
        grains: sim.chain.len(),
        members: sim.members().to_vec(),
    }
}

/// The integration loop with its writer thread, from the simulation's
/// current sample (0, or a checkpoint's) to the end.
#[allow(clippy::too_many_arguments)]
fn drive(
    mut sim: Simulation,
    config: &RunConfig,
    config_as_given: serde_json::Value,
    source: &str,
    target: &OutputTarget,
    options: &RunOptions,
    mut checkpointing: Option<Checkpointing>,
    mut part_rows: Vec<u64>,
) -> Result<RunOutcome, SimError> {
    let n = sim.chain.len();
    let k = sim.members().len();
    let layout = Layout {
        grains: n,
        members: sim.members().to_vec(),
        ensemble: sim.ensemble().is_some(),
    };
    let resumed = sim.sample() > 0 || !part_rows.is_empty();
    let sink = match &checkpointing {
        None => Sink::Direct(layout.writer(target)?),
        Some(c) => Sink::Parts(Parts {
            dir: c.dir.clone(),
            next: part_rows.len() + 1,
            current: None,
            layout: layout.clone(),
            metadata: sim
                .record(config, config_as_given.clone(), source)
                .to_metadata(),
        }),
    };

    let (tx, rx) = sync_channel::<ToWriter>(4);
    let writer_layout = layout.clone();
    let writer_thread = thread::spawn(move || write_blocks(sink, rx, writer_layout));

    let progress = (options.progress && std::io::stderr().is_terminal()).then(|| {
        let bar = indicatif::ProgressBar::new(sim.plan.samples);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} samples ({percent}%), ETA {eta}",
            )
            .expect("valid template"),
        );
        bar.set_position(sim.sample());
        bar
    });

    let started = Instant::now();
    let first_sample = sim.sample();
    // The integration loop; whatever it returns, the writer thread is
    // joined before leaving, so an error never leaves a stray temporary.
    let integrated = (|| -> Result<bool, SimError> {
        let per_block = samples_per_block(n * k);
        let mut block = new_block(n * k, per_block);
        if !resumed {
            push_sample(&mut block, &sim, n);
        }
        loop {
            let at_checkpoint = checkpointing
                .as_ref()
                .is_some_and(|c| c.due(sim.sample()) && sim.has_next() && !block.t.is_empty());
            if block.t.len() == per_block || !sim.has_next() || at_checkpoint {
                let full = std::mem::replace(&mut block, new_block(n * k, per_block));
                if !full.t.is_empty() && tx.send(ToWriter::Samples(full)).is_err() {
                    return Ok(false);
                }
                if let Some(bar) = &progress {
                    bar.set_position(sim.sample() + 1);
                }
            }
            if at_checkpoint && let Some(c) = checkpointing.as_mut() {
                let (reply_tx, reply_rx) = sync_channel(1);
                if tx.send(ToWriter::Cut(reply_tx)).is_err() {
                    return Ok(false);
                }
                let rows = reply_rx.recv().map_err(|_| SimError::Run {
                    path: c.dir.display().to_string(),
                    problem: "the writer stopped before the checkpoint".into(),
                })??;
                part_rows.push(rows);
                let state = sim.snapshot();
                c.header.at = Some(At {
                    state: state.clone(),
                    state_file: format!("state-{:06}.f64", part_rows.len()),
                    part_rows: part_rows.clone(),
                    complete: false,
                });
                checkpoint::save(&c.dir, &c.header, &state)?;
                c.last = Instant::now();
                c.last_sample = sim.sample();
            }
            if !sim.has_next() {
                return Ok(true);
            }
            // As many samples as the block holds, to the end, or to the
            // next checkpoint counted in samples.
            let left = sim.plan.samples - 1 - sim.sample();
            let until_checkpoint = checkpointing
                .as_ref()
                .and_then(|c| c.samples_until_due(sim.sample()))
                .unwrap_or(u64::MAX);
            let count = ((per_block - block.t.len()) as u64)
                .min(left)
                .min(until_checkpoint)
                .max(1);
            advance_into(&mut block, &mut sim, count, source)?;
        }
    })();
    // The last part closes with everything written.
    let closed = match (&integrated, &checkpointing) {
        (Ok(true), Some(_)) => {
            let (reply_tx, reply_rx) = sync_channel(1);
            tx.send(ToWriter::Cut(reply_tx))
                .ok()
                .and_then(|_| reply_rx.recv().ok())
        }
        _ => None,
    };
    drop(tx);
    let written = writer_thread
        .join()
        .expect("the writer thread does not panic");
    let sink = match (integrated, written) {
        (Err(e), _) | (Ok(_), Err(e)) => return Err(give_up(e, checkpointing.as_ref())),
        (Ok(false), _) => {
            return Err(SimError::Run {
                path: target.display_name().display().to_string(),
                problem: "the writer stopped early".into(),
            });
        }
        (Ok(true), Ok(sink)) => sink,
    };
    let wall_seconds = started.elapsed().as_secs_f64();
    if let Some(bar) = progress {
        bar.finish_and_clear();
    }
    let steps_done = (sim.sample() - first_sample) * sim.plan.steps_per_sample;
    match (sink, checkpointing) {
        (Sink::Direct(writer), None) => finish(
            sim,
            writer,
            config,
            config_as_given,
            source,
            options,
            wall_seconds,
            steps_done,
        ),
        (Sink::Parts(_), Some(mut c)) => {
            let rows = match closed {
                Some(Ok(rows)) => rows,
                Some(Err(e)) => return Err(e),
                None => {
                    return Err(SimError::Run {
                        path: c.dir.display().to_string(),
                        problem: "the writer stopped before the last part".into(),
                    });
                }
            };
            part_rows.push(rows);
            // Every sample is in the parts: only the assembly is left.
            let state = sim.snapshot();
            c.header.at = Some(At {
                state: state.clone(),
                state_file: format!("state-{:06}.f64", part_rows.len()),
                part_rows: part_rows.clone(),
                complete: true,
            });
            checkpoint::save(&c.dir, &c.header, &state)?;
            let ns = if steps_done > 0 {
                wall_seconds * 1e9 / (steps_done as f64 * (n * k) as f64)
            } else {
                0.0
            };
            finish_parts(
                sim,
                config,
                config_as_given,
                source,
                target,
                options,
                c,
                part_rows,
                ns,
            )
        }
        _ => unreachable!("the sink matches the checkpointing"),
    }
}

/// An error ends a checkpointed run for good unless it is an I/O error
/// (disk full, a lost mount): then the folder stays for `resume`.
fn give_up(e: SimError, c: Option<&Checkpointing>) -> SimError {
    if let Some(c) = c
        && !matches!(e, SimError::Io(_))
    {
        checkpoint::remove(&c.dir);
    }
    e
}

/// Checks the energy error and writes the footer with the final record.
#[allow(clippy::too_many_arguments)]
fn finish(
    sim: Simulation,
    writer: TrajectoryWriter,
    config: &RunConfig,
    config_as_given: serde_json::Value,
    source: &str,
    options: &RunOptions,
    wall_seconds: f64,
    steps_done: u64,
) -> Result<RunOutcome, SimError> {
    let record = sim.record(config, config_as_given, source);
    let warnings = energy_check(&sim, &record, source, options)?;
    writer.finish(vec![record.to_metadata()])?;
    let grain_steps = steps_done as f64 * (sim.chain.len() * sim.members().len()) as f64;
    Ok(RunOutcome {
        members: sim.members().len(),
        ns_per_grain_step: if grain_steps > 0.0 {
            wall_seconds * 1e9 / grain_steps
        } else {
            0.0
        },
        record,
        wall_seconds,
        kernel: sim.integrator_variant().to_owned(),
        warnings,
    })
}

/// The energy warning (or, under `strict`, the error) of a finished run,
/// and the plan's notes.
fn energy_check(
    sim: &Simulation,
    record: &RunRecord,
    source: &str,
    options: &RunOptions,
) -> Result<Vec<String>, SimError> {
    let mut warnings: Vec<String> = sim.plan.note.iter().cloned().collect();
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
            return Err(SimError::Run {
                path: source.into(),
                problem: format!("{message} (--strict)"),
            });
        }
        warnings.push(message);
    }
    Ok(warnings)
}

/// Writes the output from the parts of a checkpointed run, through the
/// writer an uninterrupted run uses (so the files are byte-identical), and
/// removes the checkpoint folder.
#[allow(clippy::too_many_arguments)]
fn finish_parts(
    sim: Simulation,
    config: &RunConfig,
    config_as_given: serde_json::Value,
    source: &str,
    target: &OutputTarget,
    options: &RunOptions,
    c: Checkpointing,
    part_rows: Vec<u64>,
    ns_per_grain_step: f64,
) -> Result<RunOutcome, SimError> {
    let started = Instant::now();
    let record = sim.record(config, config_as_given, source);
    let warnings = match energy_check(&sim, &record, source, options) {
        Ok(w) => w,
        Err(e) => return Err(give_up(e, Some(&c))),
    };
    let layout = Layout {
        grains: sim.chain.len(),
        members: sim.members().to_vec(),
        ensemble: sim.ensemble().is_some(),
    };
    let mut writer = layout.writer(target)?;
    let expected: u64 = sim.plan.samples * (layout.grains * layout.members.len()) as u64;
    let total: u64 = part_rows.iter().sum();
    if total != expected {
        return Err(SimError::Run {
            path: c.dir.display().to_string(),
            problem: format!("the parts hold {total} rows, the run {expected}"),
        });
    }
    for i in 1..=part_rows.len() {
        let part = c.dir.join(checkpoint::part_name(i));
        let reader =
            TrajectoryReader::open(part.to_str().ok_or_else(|| {
                SimError::Usage("the checkpoint folder's path is not UTF-8".into())
            })?)?;
        let mut failed = None;
        reader.for_each_frame(true, true, |f| {
            if let Err(e) = layout.push(&mut writer, f.t_us, f.member, f.x_mm, f.v_mm_per_us) {
                failed = Some(e);
                return Err(chain_io::Error::Invalid {
                    path: part.clone(),
                    problem: "the output stopped".into(),
                });
            }
            Ok(())
        })?;
        if let Some(e) = failed {
            return Err(e);
        }
    }
    writer.finish(vec![record.to_metadata()])?;
    checkpoint::remove(&c.dir);
    Ok(RunOutcome {
        members: layout.members.len(),
        ns_per_grain_step,
        wall_seconds: started.elapsed().as_secs_f64(),
        record,
        kernel: sim.integrator_variant().to_owned(),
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

/// Integrates `count` samples onto the end of `block`.
fn advance_into(
    block: &mut Block,
    sim: &mut Simulation,
    count: u64,
    source: &str,
) -> Result<(), SimError> {
    let (at, values) = (block.x.len(), sim.chain.len() * sim.members().len());
    let end = at + count as usize * values;
    block.x.resize(end, 0.0);
    block.v.resize(end, 0.0);
    let first = sim.sample();
    sim.advance_samples(count, &mut block.x[at..], &mut block.v[at..], source)?;
    block
        .t
        .extend((first + 1..=first + count).map(|s| sim.t_of(s)));
    Ok(())
}

fn push_sample(block: &mut Block, sim: &Simulation, n: usize) {
    block.t.push(sim.t_us());
    let (at, values) = (block.x.len(), n * sim.members().len());
    block.x.resize(at + values, 0.0);
    block.v.resize(at + values, 0.0);
    sim.all_xv(&mut block.x[at..], &mut block.v[at..]);
}
