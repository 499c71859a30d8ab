//! Continuing a finished run to a later end (`chain-sim continue`).
//!
//! A finished trajectory holds everything its run needs to go on: the
//! config as given and the kernel (`chain.run`), every member's
//! displacements, velocities and per-frame values at the last sample
//! (exact doubles: a sample is taken where the state is synchronised),
//! and each member's wall impulses and largest energy error so far. The
//! continuation rebuilds the run from its record with `t_end_us` moved
//! on, checks that it plans the same time step and sample grid, puts the
//! last sample's state back (as a resume from a checkpoint does), copies
//! the input's samples into the output and integrates the rest: the
//! output is the trajectory the run would have written had it been asked
//! for the later end in the first place, sample for sample and bit for
//! bit on the same kernel (the energy checks aside: the input's run
//! checked its energy at its last sample, which a run going on need not).
//!
//! ```no_run
//! use chain_io::OutputTarget;
//! use chain_sim::{RunOptions, continue_run};
//! let target = OutputTarget::parse("longer.parquet");
//! let outcome = continue_run("short.parquet", 20_000.0, &target, &RunOptions::default())?;
//! assert_eq!(outcome.record.t_end_us, 20_000.0);
//! # Ok::<(), chain_sim::SimError>(())
//! ```

use chain_io::{OutputTarget, RunRecord, TrajectoryReader, TrajectoryWriter};

use crate::config::RunConfig;
use crate::engine::kernel::KernelRequest;
use crate::error::SimError;
use crate::run::{self, Job, RunOptions, RunOutcome};
use crate::sample_writer::Layout;
use crate::simulation::{Simulation, SimulationOptions, SimulationState};

/// Continues the finished trajectory `input` to `t_end_us`, into `target`
/// (see the module doc). `options.kernel` and `options.only_members` are
/// the input's own; the rest (tolerance, threads, progress) apply.
pub fn continue_run(
    input: &str,
    t_end_us: f64,
    target: &OutputTarget,
    options: &RunOptions,
) -> Result<RunOutcome, SimError> {
    let reader = TrajectoryReader::open(input)?;
    reader.require_grains("continue")?;
    let record = reader.run().clone();
    let bad = |problem: String| SimError::Run {
        path: input.into(),
        problem,
    };
    let t_last = record.t_end_us;
    if !(t_end_us > t_last && t_end_us.is_finite()) {
        return Err(bad(format!(
            "--t-end-us {} is not after the run's end, {} µs",
            crate::numfmt::echo(t_end_us),
            crate::numfmt::echo(t_last)
        )));
    }
    let mut as_given = record.config.clone();
    let Some(fields) = as_given.as_object_mut() else {
        return Err(bad("chain.run.config is not a JSON object".into()));
    };
    fields.insert("t_end_us".into(), serde_json::json!(t_end_us));
    let config = RunConfig::from_json(&as_given.to_string(), &record.config_source)?;
    let mut opts = options.clone();
    opts.kernel = kernel_of(&record).map_err(bad)?;
    opts.only_members = only_members(&record);
    crate::cost::refuse_past_memory(&config, opts.only_members, opts.allow_large, false, input)?;
    let mut sim = Simulation::with_options(
        &config,
        &record.config_source,
        SimulationOptions {
            kernel: opts.kernel,
            only_members: opts.only_members,
            threads: opts.threads,
        },
    )?;
    same_grid(&sim, &record, &reader).map_err(bad)?;
    let layout = Layout::of(&sim);
    let mut writer = layout.writer(target)?;
    let last = copy_samples(reader, &layout, &mut writer, sim.chain.len())?;
    let state = state_at(&record, last).map_err(bad)?;
    sim.restore(&state).map_err(bad)?;
    let job = Job {
        config: &config,
        as_given,
        source: &record.config_source,
        target,
        options: &opts,
    };
    run::drive_into(sim, &job, writer)
}

/// The kernel the input ran: its engine record's, or `exact` for a file
/// without one (written before engines were recorded, on that kernel).
fn kernel_of(record: &RunRecord) -> Result<KernelRequest, String> {
    let Some(engine) = &record.engine else {
        return Ok(KernelRequest::Exact);
    };
    <KernelRequest as clap::ValueEnum>::from_str(&engine.kernel, false).map_err(|_| {
        format!(
            "chain.run.engine.kernel `{}` is no kernel this chain-sim has",
            engine.kernel
        )
    })
}

/// The members the input holds, when it holds part of its ensemble.
fn only_members(record: &RunRecord) -> Option<(u32, u32)> {
    let only = record.ensemble.as_ref()?.only.as_ref()?;
    Some((*only.first()?, *only.last()?))
}

/// The continued run must step and sample as the input did.
fn same_grid(
    sim: &Simulation,
    record: &RunRecord,
    reader: &TrajectoryReader,
) -> Result<(), String> {
    let plan = &sim.plan;
    if plan.dt_us != record.time_step.dt_us || plan.steps_per_sample != record.steps_per_sample {
        return Err(format!(
            "this chain-sim plans dt = {} µs and {} steps per sample; the file ran {} and {}",
            crate::numfmt::echo(plan.dt_us),
            plan.steps_per_sample,
            crate::numfmt::echo(record.time_step.dt_us),
            record.steps_per_sample
        ));
    }
    if sim.members() != reader.members() {
        return Err(format!(
            "the file holds members {:?}, the continued run {:?}",
            reader.members(),
            sim.members()
        ));
    }
    Ok(())
}

/// The last sample of every member: its index and, per member slot,
/// displacements, velocities and per-frame values.
struct Last {
    sample: u64,
    xv: Vec<(Vec<f64>, Vec<f64>)>,
    scalars: Vec<chain_io::FrameScalars>,
}

/// Copies every sample of `reader` into `writer` and keeps the last one.
fn copy_samples(
    reader: TrajectoryReader,
    layout: &Layout,
    writer: &mut TrajectoryWriter,
    n: usize,
) -> Result<Last, SimError> {
    let members = reader.members().len();
    let mut last = Last {
        sample: 0,
        xv: vec![(vec![0.0; n], vec![0.0; n]); members],
        scalars: vec![chain_io::FrameScalars::default(); members],
    };
    let mut failed = None;
    reader
        .for_each_frame(true, true, |f| {
            if let Err(e) =
                layout.push(writer, f.t_us, f.member, (f.x_mm, f.v_mm_per_us), f.scalars)
            {
                failed = Some(e);
                return Err(chain_io::Error::Invalid {
                    path: "-".into(),
                    problem: "the output stopped".into(),
                });
            }
            last.sample = f.index;
            let (x, v) = &mut last.xv[f.slot];
            x.copy_from_slice(f.x_mm);
            v.copy_from_slice(f.v_mm_per_us);
            last.scalars[f.slot] = f.scalars;
            Ok(())
        })
        .or_else(|e| failed.take().map_or(Err(e.into()), Err))?;
    Ok(last)
}

/// The simulation's state at the input's last sample, from its record
/// (impulses, energy errors, checks) and its frames (x, v, the energy
/// dissipated and the drives' work).
fn state_at(record: &RunRecord, last: Last) -> Result<SimulationState, String> {
    let s = &record.summary;
    // What the later kicks so far gave each member (none: no later kicks).
    let kicked: Vec<f64> = match &record.ensemble {
        Some(e) => e
            .per_member
            .iter()
            .map(|m| m.later_kicks_energy_mg_mm2_per_us2)
            .collect::<Option<Vec<f64>>>()
            .unwrap_or_default(),
        None => s.later_kicks_energy_mg_mm2_per_us2.into_iter().collect(),
    };
    let (errors, impulses): (Vec<f64>, Vec<[f64; 2]>) = match &record.ensemble {
        Some(e) => e
            .per_member
            .iter()
            .map(|m| {
                (
                    m.max_rel_energy_error,
                    [
                        m.wall_impulse_left_mg_mm_per_us,
                        m.wall_impulse_right_mg_mm_per_us,
                    ],
                )
            })
            .unzip(),
        None => (
            vec![s.max_rel_energy_error],
            vec![[
                s.wall_impulse_left_mg_mm_per_us,
                s.wall_impulse_right_mg_mm_per_us,
            ]],
        ),
    };
    if errors.len() != last.xv.len() {
        return Err(format!(
            "chain.run records {} members, the file holds {}",
            errors.len(),
            last.xv.len()
        ));
    }
    // Every member's value where the file has the column, else none.
    let column = |pick: fn(&chain_io::FrameScalars) -> Option<f64>| -> Vec<f64> {
        last.scalars
            .iter()
            .map(pick)
            .collect::<Option<Vec<f64>>>()
            .unwrap_or_default()
    };
    Ok(SimulationState {
        sample: last.sample,
        // A finished run checks its energy at its last sample.
        steps_since_check: 0,
        energy_checks: s.energy_checks,
        max_rel_error: errors,
        wall_impulse: impulses,
        dissipated: column(|f| f.dissipated),
        drive_work: column(|f| f.drive_work),
        later_kicks_energy: kicked,
        xv: last.xv,
    })
}
