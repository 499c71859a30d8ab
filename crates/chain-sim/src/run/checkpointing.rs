//! A checkpointed run: its folder and the checkpoints that fall due
//! ([`Checkpointing`]), the run into the folder's parts, and the output
//! assembled from them at the end.

use std::path::PathBuf;
use std::time::Instant;

use chain_io::TrajectoryReader;

use super::driving::{energy_check, integrate};
use super::{Job, RunOutcome};
use crate::checkpoint::{self, At, Every, Header};
use crate::error::SimError;
use crate::sample_writer::{Layout, Parts};
use crate::simulation::Simulation;

/// A checkpointed run's folder, what its next checkpoint needs, and the
/// rows of each part written so far.
pub(super) struct Checkpointing {
    pub(super) dir: PathBuf,
    pub(super) header: Header,
    pub(super) every: Every,
    pub(super) last: Instant,
    pub(super) last_sample: u64,
    pub(super) part_rows: Vec<u64>,
}

impl Checkpointing {
    /// Saves the state at the simulation's sample after the parts so far
    /// (`complete`: every sample is in them).
    pub(super) fn save(&mut self, sim: &Simulation, complete: bool) -> Result<(), SimError> {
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

    pub(super) fn due(&self, sample: u64) -> bool {
        match self.every {
            Every::Seconds(s) => self.last.elapsed().as_secs_f64() >= s,
            Every::Samples(n) => sample - self.last_sample >= n,
        }
    }

    /// Samples from `sample` until a checkpoint counted in samples is due
    /// (`None` for one counted in seconds: it is looked at between
    /// blocks).
    pub(super) fn samples_until_due(&self, sample: u64) -> Option<u64> {
        match self.every {
            Every::Seconds(_) => None,
            Every::Samples(n) => Some((self.last_sample + n).saturating_sub(sample)),
        }
    }
}

/// A checkpointed run, from its current sample (0, or a checkpoint's):
/// integrate into the folder's parts, save the last checkpoint, assemble.
pub(super) fn drive_checkpointed(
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

/// Writes the output from the parts of a checkpointed run, through the
/// writer an uninterrupted run uses (so the files are byte-identical), and
/// removes the checkpoint folder.
pub(super) fn finish_parts(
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
