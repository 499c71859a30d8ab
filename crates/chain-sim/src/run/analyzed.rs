//! A run that writes no trajectory: its frames go, as it integrates, to
//! consumers in the same process ([`FrameSink`]: `chain-sim run
//! --analyze`, `chain-analyze many`'s analyses), each frame exactly as a
//! reader of the trajectory would lend it. What the file would cost, its
//! encoding, its bytes on disk and their decoding, is never paid.

use chain_io::{Frame, FrameScalars, RunRecord};

use super::driving::{energy_check, integrate};
use super::{Job, RunOptions, RunOutcome};
use crate::config::RunConfig;
use crate::error::SimError;
use crate::sample_writer::{Layout, RowSink};

/// Where the frames of a run that writes no trajectory go, on the run's
/// writer thread (beside the integration).
pub trait FrameSink: Send + 'static {
    /// One member's sample: what `chain_io::TrajectoryReader::for_each_frame`
    /// would lend of the run's trajectory (both columns, in file order:
    /// time, then member), bit for bit.
    fn push(&mut self, frame: &Frame<'_>) -> Result<(), SimError>;
}

/// A [`FrameSink`] fed by the writer thread, the frames numbered (sample
/// index, member slot) as the trajectory's reader numbers them.
struct Frames<S> {
    sink: S,
    pushed: u64,
}

impl<S: FrameSink> RowSink for Frames<S> {
    fn push(
        &mut self,
        layout: &Layout,
        t: f64,
        member: u32,
        (x, v): (&[f64], &[f64]),
        scalars: FrameScalars,
    ) -> Result<(), SimError> {
        let members = layout.members.len() as u64;
        let frame = Frame {
            index: self.pushed / members,
            t_us: t,
            // Without a member column the trajectory's reader gives 0.
            member: if layout.ensemble { member } else { 0 },
            slot: (self.pushed % members) as usize,
            x_mm: x,
            v_mm_per_us: v,
            scalars,
            energies: None,
        };
        self.pushed += 1;
        self.sink.push(&frame)
    }
}

/// Runs `config` into the sink `start` makes, writing nothing: `start`
/// gets the run record at the start (as a reader of the trajectory would
/// parse it: everything but the members' energy errors and wall impulses,
/// which the run has not measured yet) and the samples it will have.
/// Returns the outcome, whose record is the final one (the trajectory's
/// `chain.run`), and the sink, for its consumers to finish with that
/// record. As [`run`](super::run) without a checkpoint: under `strict` an
/// energy error past the tolerance is an error, and the sink is dropped.
pub fn run_analyzed<S: FrameSink>(
    config: &RunConfig,
    config_as_given: serde_json::Value,
    source: &str,
    options: &RunOptions,
    start: impl FnOnce(&RunRecord, u64) -> Result<S, SimError>,
) -> Result<(RunOutcome, S), SimError> {
    if options.checkpoint.is_some() || options.energies_only {
        return Err(SimError::Usage(
            "--analyze writes no trajectory: it takes neither --checkpoint-every nor \
             --energies-only"
                .into(),
        ));
    }
    let sim = super::entry::prepared(config, source, options, |cost| cost.written_nowhere())?;
    // Not a file: the output of the frames is the sink's. The name is for
    // the driver's messages.
    let target = chain_io::OutputTarget::File(source.into());
    let job = Job {
        config,
        as_given: config_as_given,
        source,
        target: &target,
        options,
    };
    let at_start = as_read(&job.record(&sim), source)?;
    let frames = Frames {
        sink: start(&at_start, sim.plan.samples)?,
        pushed: 0,
    };
    let (sim, frames, timing) = integrate(sim, &job, frames, None)?;
    let record = as_read(&job.record(&sim), source)?;
    let warnings = energy_check(&sim, &record, source, options)?;
    Ok((RunOutcome::of(&sim, record, timing, warnings), frames.sink))
}

/// `record` through its metadata text and back, as a reader of the
/// trajectory gets it.
fn as_read(record: &RunRecord, source: &str) -> Result<RunRecord, SimError> {
    RunRecord::from_json(&record.to_metadata().1).map_err(|problem| SimError::Run {
        path: source.into(),
        problem: format!("the run record does not read back: {problem}"),
    })
}
