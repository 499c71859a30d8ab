//! What a run costs before it starts — the one home of it: steps,
//! grain-steps, rows and bytes from the trajectory's schema (the ensemble
//! schema, with its `member` column, when the run has members), the time at
//! the documented speed of its engine and kernel (or at a speed measured
//! elsewhere, [`Cost::at`]), the memory it holds (`run_memory`), the
//! sizes past which `chain-sim run` refuses to start without
//! `--allow-large` (and the memory this machine has available,
//! [`refuse_past_memory`]), and how all of it is written.
//! `chain-sim run` and `check` print it ([`Cost::line`]); `chain-sim plan`
//! (`crate::plan`) costs every run and member shard of a sweep with it.
//!
//! The speeds are ns per grain-step (per member-grain-step for an
//! ensemble) measured by `make bench` on the 2-core development machine (a
//! Xeon at 2.6 GHz with AVX-512): whole process, output included, 32
//! members for the lanes engine; the AVX2 kernel's, which that machine
//! does not run, scaled from it by the AVX2 : exact ratio measured on an
//! AMD Zen 3 (docs/benchmarks.md). Other machines differ by a factor of
//! about two either way; the plan says which figure it used. The lanes
//! engine advances its members in the groups its `layout` makes
//! (`crate::integrator::ensemble`): 4-wide units (half groups of
//! [`HALF`]) on the AVX2, exact and portable kernels, so K members cost as
//! ⌈K/4⌉·4 would, whole groups of [`LANES`] on the AVX-512 kernel, ⌈K/8⌉·8
//! ([`slots`]; the same sum on any number of threads, [`thread_slots`]).
//!
//! ```
//! use chain_sim::cost::{Cost, EngineId};
//! use chain_sim::engine::kernel::Kernel;
//! let c = Cost::new(38, 1, 100_001, 339, 33_900_000, EngineId::for_members(1, Kernel::Avx512));
//! assert_eq!(c.rows, 38 * 100_001);
//! assert_eq!(c.grain_steps, 38 * 33_900_000);
//! assert_eq!(c.bytes_per_row, 28); // t_us, grain, x_mm, v_mm_per_us
//! assert!(!c.is_large());
//! // 32 members in lanes: the ensemble schema, 4 full groups of 8
//! let e = Cost::of_run(38, 32, 100_001, 33_900_000, EngineId::for_members(32, Kernel::Avx512), true);
//! assert_eq!(e.bytes_per_row, 32); // and `member`
//! assert_eq!(e.slots, 32);
//! // 5 members: a group of 8 on AVX-512, two units of 4 on the exact kernel
//! use chain_sim::cost::slots;
//! assert_eq!(slots(EngineId::for_members(5, Kernel::Avx512), 5), 8);
//! assert_eq!(slots(EngineId::for_members(5, Kernel::Exact), 5), 8);
//! assert_eq!(slots(EngineId::for_members(12, Kernel::Exact), 12), 12);
//! ```

use arrow_schema::Schema;

use crate::engine::kernel::Kernel;
/// Members per SIMD group of the lanes engine, and per half group
/// (`crate::integrator::ensemble`).
pub use crate::integrator::ensemble::{HALF, LANES};
use crate::integrator::ensemble::{layout, runs_of_widths};

/// The member slots the lanes engine advances per step for `members`
/// members on `threads` kernel threads of `kernel`: the widths of the
/// groups `layout` makes ([`LANES`] a full group, [`HALF`] a half one).
/// `layout` gives the AVX-512 kernel whole groups only on a CPU that has
/// it; that kernel is priced as such a CPU runs it, on any machine.
pub(crate) fn lane_slots(members: u64, threads: usize, kernel: Kernel) -> u64 {
    widths(members, threads, kernel).iter().sum::<usize>() as u64
}

/// The groups' widths of [`lane_slots`].
fn widths(members: u64, threads: usize, kernel: Kernel) -> Vec<usize> {
    let k = usize::try_from(members).unwrap_or(usize::MAX).max(1);
    if kernel == Kernel::Avx512 && !crate::engine::cpu::has_avx512() {
        return vec![LANES; k.div_ceil(LANES)];
    }
    layout(k, threads, kernel)
}

/// The member slots each of `threads` kernel threads advances per step:
/// the groups of `lane_slots`'s layout dealt out by `runs`, as a run
/// deals them. Their sum is `lane_slots`; a step's wall time on that
/// many threads is the largest's.
pub fn thread_slots(members: u64, threads: usize, kernel: Kernel) -> Vec<u64> {
    let widths = widths(members, threads, kernel);
    let mut out = Vec::new();
    let mut rest = &widths[..];
    for n in runs_of_widths(&widths, threads) {
        let (mine, later) = rest.split_at(n);
        out.push(mine.iter().sum::<usize>() as u64);
        rest = later;
    }
    out
}

/// The member slots `engine` advances per step for `members` members:
/// `lane_slots` (on one thread; the sum is the same on any number) for
/// the lanes engine, the members themselves for the others. What a
/// (member-)grain-step's speed is per.
pub fn slots(engine: EngineId, members: u64) -> u64 {
    match engine.kind {
        crate::engine::EngineKind::Lanes => lane_slots(members, 1, engine.kernel),
        _ => members,
    }
}

/// Which engine and kernel will run, for the time estimate.
pub use crate::engine::EngineId;

/// Bytes per trajectory row on disk, measured on N = 38 runs: 16.7 for one
/// member, 16.8 with the member column (x and v are stored plain, 16
/// bytes; t, grain and member snappy-compress to under one).
pub(crate) const DISK_BYTES_PER_ROW: u64 = 17;
/// The same for a row of an ensemble's trajectory, with its `member`
/// column (16.8 measured).
pub(crate) const DISK_BYTES_PER_ENSEMBLE_ROW: u64 = 17;

/// Past this output on disk a run needs `--allow-large`.
pub(crate) const LARGE_OUTPUT_BYTES: u64 = 16 << 30;
/// Past this many (member-)grain-steps a run needs `--allow-large` (about
/// a day at the single-chain speed).
pub(crate) const LARGE_GRAIN_STEPS: u64 = 100_000_000_000_000;

mod format;
mod memory;
#[cfg(test)]
mod tests;

pub(crate) use format::amount;
pub use format::{bytes, count, duration};
#[cfg(test)]
use memory::build_memory;
pub(crate) use memory::run_memory;
pub use memory::{available_memory, refuse_past_memory};

/// Bytes per row of a schema, uncompressed: the widths of its fixed-width
/// columns (8 for any other).
pub(crate) fn schema_bytes(schema: &Schema) -> u64 {
    schema
        .fields()
        .iter()
        .map(|f| f.data_type().primitive_width().unwrap_or(8) as u64)
        .sum()
}

/// Bytes per trajectory row, uncompressed, from its schema: with the
/// `member` column for an ensemble's file.
pub(crate) fn trajectory_row_bytes(ensemble: bool) -> u64 {
    if ensemble {
        schema_bytes(&chain_io::trajectory::ensemble_trajectory_schema())
    } else {
        schema_bytes(&chain_io::trajectory_schema())
    }
}

/// The cost of one run (or of one shard of an ensemble's members).
#[derive(Debug, Clone, PartialEq)]
pub struct Cost {
    /// N, grains per member.
    pub grains: u64,
    /// Members integrated (1 without an ensemble).
    pub members: u64,
    /// Samples in the trajectory.
    pub samples: u64,
    /// Time steps of the run.
    pub steps: u64,
    /// steps × N × K.
    pub grain_steps: u64,
    /// samples × N × K.
    pub rows: u64,
    /// Whether the trajectory has the `member` column.
    pub ensemble: bool,
    /// Uncompressed, from the trajectory's schema.
    pub bytes_per_row: u64,
    /// The estimate on disk: rows × `DISK_BYTES_PER_ROW` (or
    /// `DISK_BYTES_PER_ENSEMBLE_ROW`).
    pub bytes: u64,
    /// The engine and kernel that will run it.
    pub engine: EngineId,
    /// Member slots the engine advances per step ([`slots`]).
    pub slots: u64,
    /// The speed the time is estimated at, ns per grain-step of one slot:
    /// the engine's documented one ([`EngineId::ns_per_grain_step`]) or one
    /// given or calibrated ([`Cost::at`]).
    pub ns_per_grain_step: f64,
    /// steps × N × slots × ns.
    pub seconds: f64,
    /// The memory it holds at its peak (`run_memory`).
    pub memory: u64,
}

impl Cost {
    /// The cost of a run of `members` members as `crate::Simulation` holds
    /// them; its file has the `member` column when more than one member
    /// runs (a rerun of one member of an ensemble is costed as a plain
    /// run: [`Cost::of_run`] says which).
    pub fn new(
        grains: u64,
        members: u64,
        samples: u64,
        steps_per_sample: u64,
        steps: u64,
        engine: EngineId,
    ) -> Cost {
        let _ = steps_per_sample;
        let ensemble = members > 1 || engine.kind == crate::engine::EngineKind::Lanes;
        Cost::of_run(grains, members, samples, steps, engine, ensemble)
    }

    /// The cost of a run of `members` members, at the engine's documented
    /// speed; `ensemble`: its trajectory is an ensemble's.
    pub fn of_run(
        grains: u64,
        members: u64,
        samples: u64,
        steps: u64,
        engine: EngineId,
        ensemble: bool,
    ) -> Cost {
        let per = grains.saturating_mul(members);
        let rows = samples.saturating_mul(per);
        let disk = if ensemble {
            DISK_BYTES_PER_ENSEMBLE_ROW
        } else {
            DISK_BYTES_PER_ROW
        };
        Cost {
            grains,
            members,
            samples,
            steps,
            grain_steps: steps.saturating_mul(per),
            rows,
            ensemble,
            bytes_per_row: trajectory_row_bytes(ensemble),
            bytes: rows.saturating_mul(disk),
            engine,
            slots: slots(engine, members),
            ns_per_grain_step: 0.0,
            seconds: 0.0,
            // Storage, on one thread: whole groups of 8 (a half group
            // holds 8 lanes of storage too).
            memory: run_memory(grains, members, engine.slots(members)),
        }
        .at(engine.ns_per_grain_step())
    }

    /// The same run at `ns` per (member-)grain-step (a calibrated or given
    /// speed), lane padding included.
    pub fn at(mut self, ns: f64) -> Cost {
        self.ns_per_grain_step = ns;
        self.seconds = self.steps as f64 * (self.grains * self.slots) as f64 * ns * 1e-9;
        self
    }

    /// The same run written as an energy series (`--energies-only`): a
    /// row per sample and member, K and V, uncompressed on disk.
    pub fn energies_only(mut self) -> Cost {
        self.rows = self.samples.saturating_mul(self.members);
        self.bytes_per_row =
            schema_bytes(&chain_io::trajectory::energy_series_schema(self.ensemble));
        self.bytes = self.rows.saturating_mul(self.bytes_per_row);
        self
    }

    /// The cost of the run writing nothing (`chain-sim run --analyze`: its
    /// frames go to analyses in the same process): no rows, no bytes.
    pub fn written_nowhere(mut self) -> Cost {
        self.rows = 0;
        self.bytes = 0;
        self
    }

    /// rows × the schema's bytes per row.
    pub fn uncompressed_bytes(&self) -> u64 {
        self.rows.saturating_mul(self.bytes_per_row)
    }

    /// Past the sizes that need `--allow-large`.
    pub fn is_large(&self) -> bool {
        self.bytes > LARGE_OUTPUT_BYTES || self.grain_steps > LARGE_GRAIN_STEPS
    }

    /// One line: the plan.
    pub fn line(&self) -> String {
        format!(
            "{} grains{}, {} steps ({} grain-steps), {} samples → {} rows, ≈ {} on disk, ≈ {} of memory, ≈ {} at ~{} ns per {}grain-step",
            self.grains,
            if self.members > 1 {
                format!(" × {} members", self.members)
            } else {
                String::new()
            },
            count(self.steps),
            count(self.grain_steps),
            self.samples,
            count(self.rows),
            bytes(self.bytes),
            bytes(self.memory),
            duration(self.seconds),
            crate::numfmt::significant(self.ns_per_grain_step, 3),
            if self.members > 1 { "member-" } else { "" }
        )
    }
}
