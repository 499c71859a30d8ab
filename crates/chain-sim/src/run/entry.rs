//! The entry points: a run from its config ([`run`]) and the resume of a
//! checkpointed one ([`resume`]).

use std::path::Path;
use std::time::Instant;

use chain_io::{OutputTarget, TrajectoryReader};

use super::checkpointing::{Checkpointing, drive_checkpointed, finish_parts};
use super::driving::drive_direct;
use super::{Job, RunOptions, RunOutcome};
use crate::checkpoint::{self, Every, Header, PlanRecord};
use crate::config::RunConfig;
use crate::engine::kernel::KernelRequest;
use crate::error::SimError;
use crate::simulation::{Simulation, SimulationOptions};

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
    if options.energies_only && options.checkpoint.is_some() {
        return Err(SimError::Run {
            path: source.into(),
            problem: "--energies-only writes no checkpoint parts: drop --checkpoint-every".into(),
        });
    }
    let sim = prepared(config, source, options, |cost| {
        if options.energies_only {
            cost.energies_only()
        } else {
            cost
        }
    })?;
    // The folder appears only with its marker, its lock (held here until
    // the run ends) and its header (see `checkpoint::create`).
    let (checkpointing, held) = match options.checkpoint {
        None => (None, None),
        Some(every) => {
            let (c, lock) =
                start_checkpoint(&sim, every, &config_as_given, source, target, options)?;
            (Some(c), Some(lock))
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

/// The simulation of `config`, once its memory, its size (its cost as
/// `written` makes it: what the run writes) and `--allow-large` allow it,
/// its plan printed when asked for.
pub(super) fn prepared(
    config: &RunConfig,
    source: &str,
    options: &RunOptions,
    written: impl FnOnce(crate::cost::Cost) -> crate::cost::Cost,
) -> Result<Simulation, SimError> {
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
    let cost = written(sim.cost());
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
    Ok(sim)
}

/// The checkpoint folder of a run that saves one `every` so often,
/// created beside its output file with its header, and the lock held on
/// it until the run ends.
fn start_checkpoint(
    sim: &Simulation,
    every: Every,
    config_as_given: &serde_json::Value,
    source: &str,
    target: &OutputTarget,
    options: &RunOptions,
) -> Result<(Checkpointing, checkpoint::Lock), SimError> {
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
        plan: plan_record(sim),
        at: None,
    };
    let (dir, lock) = checkpoint::create(path, &mut header)?;
    let checkpointing = Checkpointing {
        dir,
        header,
        every,
        last: Instant::now(),
        last_sample: 0,
        part_rows: Vec::new(),
    };
    Ok((checkpointing, lock))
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
    let mut sim = rebuild(&config, &mut header, &dir, options.threads, allow_large)?;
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

/// The simulation of a checkpointed run rebuilt from its header's `config`
/// (its memory checked first, its state file read), refused unless this
/// chain-sim plans it as the one that wrote the checkpoint did.
fn rebuild(
    config: &RunConfig,
    header: &mut Header,
    dir: &Path,
    threads: usize,
    allow_large: bool,
) -> Result<Simulation, SimError> {
    crate::cost::refuse_past_memory(
        config,
        header.only_members,
        allow_large,
        false,
        &dir.display().to_string(),
    )?;
    checkpoint::load_state(dir, header)?;
    let sim = Simulation::with_options(
        config,
        &header.source,
        SimulationOptions {
            kernel: header.kernel_request(),
            only_members: header.only_members,
            threads,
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
    Ok(sim)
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
