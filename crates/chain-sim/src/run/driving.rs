//! The integration loop: blocks of samples handed to the writer thread,
//! the progress bar, and the energy check and footer at the end.

use std::io::IsTerminal;
use std::time::Instant;

use chain_io::{OutputTarget, RunRecord, TrajectoryWriter};

use super::checkpointing::Checkpointing;
use super::{Job, RunOptions, RunOutcome, Timing};
use crate::chain::AUTO_DT_DIVISOR;
use crate::error::SimError;
use crate::sample_writer::{Block, EnergySink, Layout, RowSink, WriterThread, samples_per_block};
use crate::simulation::Simulation;

/// A run straight into its output: integrate, then the footer.
pub(super) fn drive_direct(sim: Simulation, job: &Job<'_>) -> Result<RunOutcome, SimError> {
    if job.options.energies_only {
        let sink = EnergySink::create(&sim, job)?;
        let (sim, sink, timing) = integrate(sim, job, sink, None)?;
        return finish(sim, job, timing, |metadata| sink.writer.finish(metadata));
    }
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
    finish(sim, job, timing, |metadata| writer.finish(metadata))
}

/// The integration loop with its writer thread into `sink`, from the
/// simulation's current sample to the end, with checkpoints when `c` is
/// given (the last part closed at the end). Whatever happens, the writer
/// thread is joined before returning, so an error leaves no stray
/// temporary.
pub(super) fn integrate<S: RowSink>(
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

/// Checks the energy error and has `commit` write the footer with the
/// final record.
fn finish(
    sim: Simulation,
    job: &Job<'_>,
    timing: Timing,
    commit: impl FnOnce(Vec<(String, String)>) -> chain_io::Result<()>,
) -> Result<RunOutcome, SimError> {
    let record = job.record(&sim);
    let warnings = energy_check(&sim, &record, job.source, job.options)?;
    commit(vec![record.to_metadata()])?;
    Ok(RunOutcome::of(&sim, record, timing, warnings))
}

/// The energy warning (or, under `strict`, the error) of a finished run,
/// and the plan's notes.
pub(super) fn energy_check(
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
