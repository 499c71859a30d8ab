//! The driver: integrate, sample, check energy, write the trajectory.
//!
//! | file | job |
//! |---|---|
//! | `mod.rs` | what a run is asked ([`RunOptions`], `Job`) and gives back |
//! | `entry.rs` | the entry points: [`run`] and [`resume`] |
//! | `driving.rs` | the integration loop, its writer thread, the footer |
//! | `checkpointing.rs` | a checkpointed run: its folder, parts, assembly |
//! | `analyzed.rs` | a run that writes nothing, its frames handed to consumers in the process ([`run_analyzed`]) |

mod analyzed;
mod checkpointing;
mod driving;
mod entry;

pub use analyzed::{FrameSink, run_analyzed};
pub(crate) use driving::drive_into;
pub use entry::{resume, run};

use chain_io::{OutputTarget, RunRecord};

use crate::checkpoint::Every;
use crate::config::RunConfig;
use crate::engine::kernel::KernelRequest;
use crate::simulation::Simulation;
#[cfg(doc)]
use crate::simulation::SimulationOptions;

/// Default energy-error level past which a run warns (or fails, `--strict`).
pub const DEFAULT_ENERGY_TOLERANCE: f64 = 1e-5;

/// How a run behaves beyond its config.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Fail (and write nothing) when the energy error passes the tolerance.
    pub strict: bool,
    /// The relative energy error past which a run warns (or, `strict`,
    /// fails); [`DEFAULT_ENERGY_TOLERANCE`] by default.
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
    /// Write each member's K and V at every sample (an energy series,
    /// `chain_io::EnergySeriesWriter`) instead of every grain's x and v.
    pub energies_only: bool,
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
            energies_only: false,
        }
    }
}

/// What a finished run reports.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// The run record written as `chain.run`.
    pub record: RunRecord,
    /// Wall time of the integration, s.
    pub wall_seconds: f64,
    /// Wall time per grain-step of every member (per member-grain-step).
    pub ns_per_grain_step: f64,
    /// Members integrated.
    pub members: usize,
    /// The kernel whose arithmetic ran ([`Simulation::integrator_variant`]).
    pub kernel: String,
    /// Lines for the user (rounding notes, energy warnings).
    pub warnings: Vec<String>,
}

impl RunOutcome {
    /// The outcome of `sim`'s finished run: its final `record`, how long
    /// it took, and the `warnings` for the user.
    fn of(sim: &Simulation, record: RunRecord, timing: Timing, warnings: Vec<String>) -> Self {
        RunOutcome {
            members: sim.members().len(),
            ns_per_grain_step: timing.ns_per_grain_step(),
            record,
            wall_seconds: timing.wall_seconds,
            kernel: sim.integrator_variant().to_owned(),
            warnings,
        }
    }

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
    pub(crate) fn record(&self, sim: &Simulation) -> RunRecord {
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
