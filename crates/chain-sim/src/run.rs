//! The driver: integrate, sample, check energy, write the trajectory.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use chain_io::{OutputTarget, RunRecord, TrajectoryReader, TrajectoryWriter};

use crate::chain::AUTO_DT_DIVISOR;
use crate::checkpoint::{self, At, Every, Header, PlanRecord};
use crate::config::RunConfig;
use crate::engine::kernel::KernelRequest;
use crate::error::SimError;
use crate::sample_writer::{Block, Layout, Parts, RowSink, WriterThread, samples_per_block};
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
    /// The kernel asked for (see [`crate::engine::kernel`]).
    pub kernel: KernelRequest,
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
            kernel: KernelRequest::Fastest,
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
            "chain-sim: {} grains{}, {} steps of dt = {:.6e} µs{}, {} samples to {} µs, max {} = {:.2e}, {:.3} ns per {}grain-step ({} kernel, {:.2} s) -> {}",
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
            if r.summary.dissipated_mg_mm2_per_us2.is_some() {
                "|ΔE + W_dissipated|/E"
            } else {
                "|ΔE/E|"
            },
            self.max_rel_energy_error(),
            self.ns_per_grain_step,
            if self.members > 1 { "member-" } else { "" },
            self.kernel,
            self.wall_seconds,
            output
        )
    }
}

/// A checkpointed run's folder, what its next checkpoint needs, and the
/// rows of each part written so far.
struct Checkpointing {
    dir: PathBuf,
    header: Header,
    every: Every,
    last: Instant,
    last_sample: u64,
    part_rows: Vec<u64>,
}

impl Checkpointing {
    /// Saves the state at the simulation's sample after the parts so far
    /// (`complete`: every sample is in them).
    fn save(&mut self, sim: &Simulation, complete: bool) -> Result<(), SimError> {
        let state = sim.snapshot();
        self.header.at = Some(At {
            state: state.clone(),
            state_file: format!("state-{:06}.f64", self.part_rows.len()),
            part_rows: self.part_rows.clone(),
            complete,
        });
        checkpoint::save(&self.dir, &self.header, &state)?;
        self.last = Instant::now();
        self.last_sample = sim.sample();
        Ok(())
    }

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
            kernel: options.kernel,
            only_members: options.only_members,
            threads: options.threads,
        },
    )?;
    let cost = sim.cost();
    if cost.is_large() && !options.allow_large {
        return Err(SimError::Run {
            path: source.into(),
            problem: format!(
                "refused before the first step: {} rows, ≈ {} on disk, {} grain-steps (limits {}, {:e}; --allow-large starts it anyway)",
                crate::cost::count(cost.rows),
                crate::cost::bytes(cost.bytes),
                crate::cost::count(cost.grain_steps),
                crate::cost::bytes(crate::cost::LARGE_OUTPUT_BYTES),
                crate::cost::LARGE_GRAIN_STEPS as f64
            ),
        });
    }
    if options.print_plan {
        eprintln!(
            "chain-sim: plan: {} on {}",
            cost.line(),
            sim.engine_id().describe()
        );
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
                exact: options.kernel == KernelRequest::Exact,
                kernel: Some(options.kernel.name().into()),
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
                part_rows: Vec::new(),
            })
        }
    };
    let folder = checkpointing.as_ref().map(|c| c.dir.clone());
    let job = Job {
        config,
        as_given: config_as_given,
        source,
        target,
        options,
    };
    let outcome = match checkpointing {
        None => drive_direct(sim, &job),
        Some(c) => drive_checkpointed(sim, &job, c),
    };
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
            kernel: header.kernel_request(),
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
    opts.kernel = header.kernel_request();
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
        part_rows,
    };
    let job = Job {
        config: &config,
        as_given: header.config.clone(),
        source: &header.source,
        target: &target,
        options: &opts,
    };
    let outcome = if complete {
        finish_parts(sim, &job, checkpointing, 0.0)
    } else {
        drive_checkpointed(sim, &job, checkpointing)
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

/// What a run was asked to do, as every part of the driver needs it.
pub(crate) struct Job<'a> {
    pub(crate) config: &'a RunConfig,
    /// The config exactly as given, for the record.
    pub(crate) as_given: serde_json::Value,
    pub(crate) source: &'a str,
    pub(crate) target: &'a OutputTarget,
    pub(crate) options: &'a RunOptions,
}

impl Job<'_> {
    fn record(&self, sim: &Simulation) -> RunRecord {
        sim.record(self.config, self.as_given.clone(), self.source)
    }
}

/// How long the integration took, for the summary line.
#[derive(Debug, Clone, Copy)]
struct Timing {
    wall_seconds: f64,
    /// Steps integrated × N × members held.
    grain_steps: f64,
}

impl Timing {
    fn ns_per_grain_step(&self) -> f64 {
        if self.grain_steps > 0.0 {
            self.wall_seconds * 1e9 / self.grain_steps
        } else {
            0.0
        }
    }
}

/// A run straight into its output: integrate, then the footer.
fn drive_direct(sim: Simulation, job: &Job<'_>) -> Result<RunOutcome, SimError> {
    let writer = Layout::of(&sim).writer(job.target)?;
    drive_into(sim, job, writer)
}

/// A run from its current sample into `writer` (which holds the samples
/// before it: none, or those of a run being continued), then the footer.
pub(crate) fn drive_into(
    sim: Simulation,
    job: &Job<'_>,
    writer: TrajectoryWriter,
) -> Result<RunOutcome, SimError> {
    let (sim, writer, timing) = integrate(sim, job, writer, None)?;
    finish(sim, writer, job, timing)
}

/// A checkpointed run, from its current sample (0, or a checkpoint's):
/// integrate into the folder's parts, save the last checkpoint, assemble.
fn drive_checkpointed(
    sim: Simulation,
    job: &Job<'_>,
    mut c: Checkpointing,
) -> Result<RunOutcome, SimError> {
    let parts = Parts::new(
        c.dir.clone(),
        c.part_rows.len() + 1,
        Layout::of(&sim),
        job.record(&sim).to_metadata(),
    );
    let (sim, _, timing) =
        integrate(sim, job, parts, Some(&mut c)).map_err(|e| give_up(e, Some(&c)))?;
    // Every sample is in the parts: only the assembly is left.
    c.save(&sim, true)?;
    finish_parts(sim, job, c, timing.ns_per_grain_step())
}

/// The integration loop with its writer thread into `sink`, from the
/// simulation's current sample to the end, with checkpoints when `c` is
/// given (the last part closed at the end). Whatever happens, the writer
/// thread is joined before returning, so an error leaves no stray
/// temporary.
fn integrate<S: RowSink>(
    mut sim: Simulation,
    job: &Job<'_>,
    sink: S,
    mut c: Option<&mut Checkpointing>,
) -> Result<(Simulation, S, Timing), SimError> {
    let writer = WriterThread::start(sink, Layout::of(&sim));
    let progress = progress_bar(job.options, &sim);
    let (started, first_sample) = (Instant::now(), sim.sample());
    let resumed = sim.sample() > 0 || c.as_ref().is_some_and(|c| !c.part_rows.is_empty());
    let looped = sample_loop(
        &mut sim,
        &writer,
        c.as_deref_mut(),
        progress.as_ref(),
        resumed,
        job.source,
    );
    let last_part = match (&looped, &c) {
        (Ok(true), Some(_)) => Some(writer.cut()),
        _ => None,
    };
    let written = writer.join();
    let sink = match (looped, written) {
        (Err(e), _) | (Ok(_), Err(e)) => return Err(e),
        (Ok(false), _) => return Err(run_error(job.target, "the writer stopped early")),
        (Ok(true), Ok(sink)) => sink,
    };
    if let Some(c) = c {
        match last_part.flatten() {
            Some(Ok(rows)) => c.part_rows.push(rows),
            Some(Err(e)) => return Err(e),
            None => {
                return Err(run_error(
                    job.target,
                    "the writer stopped before the last part",
                ));
            }
        }
    }
    if let Some(bar) = progress {
        bar.finish_and_clear();
    }
    let held = (sim.chain.len() * sim.members().len()) as f64;
    let timing = Timing {
        wall_seconds: started.elapsed().as_secs_f64(),
        grain_steps: ((sim.sample() - first_sample) * sim.plan.steps_per_sample) as f64 * held,
    };
    Ok((sim, sink, timing))
}

/// Integrates block by block, hands each block to the writer, and takes
/// the checkpoints that fall due; false when the writer stopped first.
fn sample_loop<S: RowSink>(
    sim: &mut Simulation,
    writer: &WriterThread<S>,
    mut c: Option<&mut Checkpointing>,
    progress: Option<&indicatif::ProgressBar>,
    resumed: bool,
    source: &str,
) -> Result<bool, SimError> {
    let values = sim.chain.len() * sim.members().len();
    let per_block = samples_per_block(values);
    let mut block = Block::with_capacity(values, per_block);
    if !resumed {
        block.push_current(sim);
    }
    loop {
        let at_checkpoint = c
            .as_ref()
            .is_some_and(|c| c.due(sim.sample()) && sim.has_next() && !block.is_empty());
        if block.len() == per_block || !sim.has_next() || at_checkpoint {
            let full = std::mem::replace(&mut block, Block::with_capacity(values, per_block));
            if !full.is_empty() && !writer.send(full) {
                return Ok(false);
            }
            if let Some(bar) = progress {
                bar.set_position(sim.sample() + 1);
            }
        }
        if at_checkpoint && let Some(c) = c.as_deref_mut() {
            match writer.cut() {
                None => return Ok(false),
                Some(rows) => c.part_rows.push(rows?),
            }
            c.save(sim, false)?;
        }
        if !sim.has_next() {
            return Ok(true);
        }
        // As many samples as the block holds, to the end, or to the next
        // checkpoint counted in samples.
        let left = sim.plan.samples - 1 - sim.sample();
        let until_checkpoint = c
            .as_ref()
            .and_then(|c| c.samples_until_due(sim.sample()))
            .unwrap_or(u64::MAX);
        let count = ((per_block - block.len()) as u64)
            .min(left)
            .min(until_checkpoint)
            .max(1);
        block.advance(sim, count, source)?;
    }
}

/// A progress bar over the samples, when asked for and stderr is a
/// terminal.
fn progress_bar(options: &RunOptions, sim: &Simulation) -> Option<indicatif::ProgressBar> {
    (options.progress && std::io::stderr().is_terminal()).then(|| {
        let bar = indicatif::ProgressBar::new(sim.plan.samples);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} samples ({percent}%), ETA {eta}",
            )
            .expect("valid template"),
        );
        bar.set_position(sim.sample());
        bar
    })
}

fn run_error(target: &OutputTarget, problem: &str) -> SimError {
    SimError::Run {
        path: target.display_name().display().to_string(),
        problem: problem.into(),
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
fn finish(
    sim: Simulation,
    writer: TrajectoryWriter,
    job: &Job<'_>,
    timing: Timing,
) -> Result<RunOutcome, SimError> {
    let record = job.record(&sim);
    let warnings = energy_check(&sim, &record, job.source, job.options)?;
    writer.finish(vec![record.to_metadata()])?;
    Ok(RunOutcome {
        members: sim.members().len(),
        ns_per_grain_step: timing.ns_per_grain_step(),
        record,
        wall_seconds: timing.wall_seconds,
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
            "largest relative energy error {err:.3e} exceeds {:.1e}: dt_us = {} is too large (shortest collision time {} µs; \"auto\" uses t_c/{AUTO_DT_DIVISOR})",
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
fn finish_parts(
    sim: Simulation,
    job: &Job<'_>,
    c: Checkpointing,
    ns_per_grain_step: f64,
) -> Result<RunOutcome, SimError> {
    let started = Instant::now();
    let record = job.record(&sim);
    let warnings = match energy_check(&sim, &record, job.source, job.options) {
        Ok(w) => w,
        Err(e) => return Err(give_up(e, Some(&c))),
    };
    let layout = Layout::of(&sim);
    let mut writer = layout.writer(job.target)?;
    let expected: u64 = sim.plan.samples * (layout.grains * layout.members.len()) as u64;
    let total: u64 = c.part_rows.iter().sum();
    if total != expected {
        return Err(SimError::Run {
            path: c.dir.display().to_string(),
            problem: format!("the parts hold {total} rows, the run {expected}"),
        });
    }
    let rows_per_sample = (layout.grains * layout.members.len()) as u64;
    let mut first_sample = 0;
    for i in 1..=c.part_rows.len() {
        let part = c.dir.join(checkpoint::part_name(i));
        let name = part
            .to_str()
            .ok_or_else(|| SimError::Usage("the checkpoint folder's path is not UTF-8".into()))?;
        let reader = TrajectoryReader::open_part(name, first_sample)?;
        first_sample += c.part_rows[i - 1] / rows_per_sample;
        let mut failed = None;
        reader.for_each_frame(true, true, |f| {
            if let Err(e) = layout.push(
                &mut writer,
                f.t_us,
                f.member,
                (f.x_mm, f.v_mm_per_us),
                f.scalars,
            ) {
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
