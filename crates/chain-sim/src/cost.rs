//! What a run costs before it starts — the one home of it: steps,
//! grain-steps, rows and bytes from the trajectory's schema (the ensemble
//! schema, with its `member` column, when the run has members), the time at
//! the documented speed of its engine and kernel (or at a speed measured
//! elsewhere, [`Cost::at`]), the memory it holds ([`run_memory`]), the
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
pub fn lane_slots(members: u64, threads: usize, kernel: Kernel) -> u64 {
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
/// the groups of [`lane_slots`]'s layout dealt out by `runs`, as a run
/// deals them. Their sum is [`lane_slots`]; a step's wall time on that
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
/// [`lane_slots`] (on one thread; the sum is the same on any number) for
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
pub const DISK_BYTES_PER_ROW: u64 = 17;
pub const DISK_BYTES_PER_ENSEMBLE_ROW: u64 = 17;

/// Past this output on disk a run needs `--allow-large`.
pub const LARGE_OUTPUT_BYTES: u64 = 16 << 30;
/// Past this many (member-)grain-steps a run needs `--allow-large` (about
/// a day at the single-chain speed).
pub const LARGE_GRAIN_STEPS: u64 = 100_000_000_000_000;

/// The memory a run holds, measured (peak resident set, `/usr/bin/time`)
/// on N = 10⁴…2·10⁷ and K = 1…64 with every sample written (the writer
/// pipeline full): at most 10 % above the measured peak from 120 MB to
/// 6 GB (22 % at 65 MB), never below (`memory_is_priced_above_the_measured_peaks`).
/// A fixed part (the process and its libraries) …
pub const MEMORY_BASE: u64 = 16 << 20;
/// … per grain, whatever the members: masses, prefactors and their copies
/// in the chain, the kernels and the energy sums (check measured 86 B per
/// grain in all at N = 2·10⁷, K = 1) …
pub const MEMORY_PER_GRAIN: u64 = 56;
/// … per grain and member slot of the engine (lanes padded to whole groups
/// of [`LANES`]): x, v and the force scratch …
pub const MEMORY_PER_SLOT_GRAIN: u64 = 24;
/// … per grain and member: the initial velocities …
pub const MEMORY_PER_MEMBER_GRAIN: u64 = 8;
/// … and, while the run writes, per grain (at least 2¹⁶ grains): the
/// trajectory writer's batch of rows and the one being encoded …
pub const MEMORY_WRITER_PER_GRAIN: u64 = 112;
/// … per value of a sample (N × K, at least 2¹⁸): the blocks of samples
/// between the integrator and the writer thread, 6 in flight of x and v
/// (`sample_writer.rs`: a channel of 4, one being filled, one being written) …
pub const MEMORY_BLOCKS_PER_VALUE: u64 = 96;
/// … and per row of a Parquet row group (N × K rows, at least 2²⁰): the
/// encoded pages held until the row group is flushed.
pub const MEMORY_ROW_GROUP_PER_ROW: u64 = 26;

/// Bytes a simulation of `members` members of `grains` grains holds once
/// built (what `chain-sim check` builds), `slots` members per step in its
/// engine ([`crate::engine::EngineId::slots`]).
pub fn build_memory(grains: u64, members: u64, slots: u64) -> u64 {
    MEMORY_BASE
        .saturating_add(grains.saturating_mul(MEMORY_PER_GRAIN))
        .saturating_add(
            grains
                .saturating_mul(slots)
                .saturating_mul(MEMORY_PER_SLOT_GRAIN),
        )
        .saturating_add(
            grains
                .saturating_mul(members)
                .saturating_mul(MEMORY_PER_MEMBER_GRAIN),
        )
}

/// Bytes a run holds at its peak: the simulation ([`build_memory`]) and
/// what writing its trajectory holds (checkpoints and their resume add
/// nothing to the peak: a checkpoint is taken with the pipeline drained).
/// For N = 2·10⁷ grains, one member: ≈ 6.5 GB (5.95 GB measured).
pub fn run_memory(grains: u64, members: u64, slots: u64) -> u64 {
    let values = grains.saturating_mul(members);
    build_memory(grains, members, slots)
        .saturating_add(grains.max(1 << 16).saturating_mul(MEMORY_WRITER_PER_GRAIN))
        .saturating_add(values.max(1 << 18).saturating_mul(MEMORY_BLOCKS_PER_VALUE))
        .saturating_add(values.max(1 << 20).saturating_mul(MEMORY_ROW_GROUP_PER_ROW))
}

/// The memory this process may still use: the smaller of the kernel's
/// estimate (`MemAvailable` in `/proc/meminfo`) and what the limit of its
/// control group leaves (cgroup v2 `memory.max`, v1
/// `memory.limit_in_bytes`, at every level up the hierarchy). `None`
/// where the system says neither (the check is then skipped).
pub fn available_memory() -> Option<(u64, &'static str)> {
    let meminfo = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|text| {
            text.lines().find_map(|l| {
                let kb = l.strip_prefix("MemAvailable:")?.trim().strip_suffix("kB")?;
                kb.trim()
                    .parse::<u64>()
                    .ok()
                    .map(|kb| kb.saturating_mul(1024))
            })
        })
        .map(|b| (b, "MemAvailable"));
    let cgroup = cgroup_available().map(|b| (b, "its cgroup limit"));
    match (meminfo, cgroup) {
        (Some(m), Some(c)) => Some(if c.0 < m.0 { c } else { m }),
        (m, c) => m.or(c),
    }
}

/// What the memory limits of this process's control groups leave.
fn cgroup_available() -> Option<u64> {
    let read = |p: &std::path::Path| -> Option<u64> {
        std::fs::read_to_string(p).ok()?.trim().parse::<u64>().ok()
    };
    let groups = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    let mut least: Option<u64> = None;
    for line in groups.lines() {
        let mut fields = line.splitn(3, ':');
        let (Some(_), Some(controllers), Some(path)) =
            (fields.next(), fields.next(), fields.next())
        else {
            continue;
        };
        let (root, limit, usage) = if controllers.is_empty() {
            ("/sys/fs/cgroup", "memory.max", "memory.current")
        } else if controllers.split(',').any(|c| c == "memory") {
            (
                "/sys/fs/cgroup/memory",
                "memory.limit_in_bytes",
                "memory.usage_in_bytes",
            )
        } else {
            continue;
        };
        let mut dir = std::path::PathBuf::from(root);
        dir.extend(path.split('/').filter(|c| !c.is_empty() && *c != ".."));
        // Every level up to the root: a parent's limit binds too.
        loop {
            if let (Some(max), Some(used)) = (read(&dir.join(limit)), read(&dir.join(usage)))
                && max < 1 << 60
            {
                let left = max.saturating_sub(used);
                least = Some(least.map_or(left, |l| l.min(left)));
            }
            if dir.as_os_str().len() <= root.len() || !dir.pop() {
                break;
            }
        }
    }
    least
}

/// The grains and members a run of `config` will hold (`only`: the members
/// it is restricted to), read from the config alone, nothing built; `None`
/// when the config is wrong in a way that building it reports.
pub fn config_size(
    config: &crate::config::RunConfig,
    only: Option<(u32, u32)>,
) -> Option<(u64, u64)> {
    let grains = crate::segments::grain_total(&config.grains)?;
    if grains == 0 || grains > crate::chain::MAX_GRAINS {
        return None;
    }
    let k = match &config.ensemble {
        None if only.is_some() => return None,
        None => 1,
        Some(e) => u32::try_from(e.members)
            .ok()
            .filter(|k| (1..=crate::ensemble::MAX_MEMBERS).contains(k))?,
    };
    let members = match only {
        None => k,
        Some((first, last)) if first <= last && last < k => last - first + 1,
        Some(_) => return None,
    };
    Some((grains, u64::from(members)))
}

/// Refuses, before anything is allocated, a run of `config` (restricted to
/// the members `only`) whose memory ([`run_memory`]; [`build_memory`] when
/// `building_only`, as `chain-sim check` does) is past what this machine
/// has available, unless `allow_large`. One line, naming `source`.
pub fn refuse_past_memory(
    config: &crate::config::RunConfig,
    only: Option<(u32, u32)>,
    allow_large: bool,
    building_only: bool,
    source: &str,
) -> Result<(), crate::SimError> {
    if allow_large {
        return Ok(());
    }
    let Some((grains, members)) = config_size(config, only) else {
        return Ok(());
    };
    let slots = EngineId::for_members(members, crate::engine::kernel::Kernel::Exact).slots(members);
    let need = if building_only {
        build_memory(grains, members, slots)
    } else {
        run_memory(grains, members, slots)
    };
    let Some((available, from)) = available_memory() else {
        return Ok(());
    };
    if need <= available {
        return Ok(());
    }
    let size = if members > 1 {
        format!("{members} members × {grains} grains")
    } else {
        format!("{grains} grains")
    };
    Err(crate::SimError::Run {
        path: source.into(),
        problem: if building_only {
            format!(
                "building it takes ≈ {} of memory ({size}) > {} available ({from}); `chain-sim plan` prices it",
                bytes(need),
                bytes(available)
            )
        } else {
            format!(
                "refused before the first step: ≈ {} of memory ({size}) > {} available ({from}); --allow-large",
                bytes(need),
                bytes(available)
            )
        },
    })
}

/// Bytes per row of a schema, uncompressed: the widths of its fixed-width
/// columns (8 for any other).
pub fn schema_bytes(schema: &Schema) -> u64 {
    schema
        .fields()
        .iter()
        .map(|f| f.data_type().primitive_width().unwrap_or(8) as u64)
        .sum()
}

/// Bytes per trajectory row, uncompressed, from its schema: with the
/// `member` column for an ensemble's file.
pub fn trajectory_row_bytes(ensemble: bool) -> u64 {
    if ensemble {
        schema_bytes(&chain_io::trajectory::ensemble_trajectory_schema())
    } else {
        schema_bytes(&chain_io::trajectory_schema())
    }
}

/// The cost of one run (or of one shard of an ensemble's members).
#[derive(Debug, Clone, PartialEq)]
pub struct Cost {
    pub grains: u64,
    /// Members integrated (1 without an ensemble).
    pub members: u64,
    pub samples: u64,
    pub steps: u64,
    /// steps × N × K.
    pub grain_steps: u64,
    /// samples × N × K.
    pub rows: u64,
    /// Whether the trajectory has the `member` column.
    pub ensemble: bool,
    /// Uncompressed, from the trajectory's schema.
    pub bytes_per_row: u64,
    /// The estimate on disk: rows × [`DISK_BYTES_PER_ROW`] (or
    /// [`DISK_BYTES_PER_ENSEMBLE_ROW`]).
    pub bytes: u64,
    pub engine: EngineId,
    /// Member slots the engine advances per step ([`slots`]).
    pub slots: u64,
    pub ns_per_grain_step: f64,
    /// steps × N × slots × ns.
    pub seconds: f64,
    /// The memory it holds at its peak ([`run_memory`]).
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

/// A count as it is, or past 99 999 as 1.23e9 (three significant digits).
pub fn count(n: u64) -> String {
    if n < 100_000 {
        n.to_string()
    } else {
        format!("{:.2e}", n as f64)
    }
}

/// Three significant digits, without an exponent from 1e-4 to 1e9.
pub fn amount(x: f64) -> String {
    if (1000.0..1e9).contains(&x.abs()) {
        format!(
            "{:.0}",
            crate::numfmt::significant(x, 3).parse::<f64>().unwrap_or(x)
        )
    } else {
        crate::numfmt::significant(x, 3)
    }
}

/// Bytes as kB, MB, GB, TB, PB (powers of 1000, three significant digits).
pub fn bytes(b: u64) -> String {
    let b = b as f64;
    for (unit, scale) in [
        ("PB", 1e15),
        ("TB", 1e12),
        ("GB", 1e9),
        ("MB", 1e6),
        ("kB", 1e3),
    ] {
        if b >= scale {
            return format!("{} {unit}", crate::numfmt::significant(b / scale, 3));
        }
    }
    format!("{b} B")
}

/// Seconds as s, min, h or days (three significant digits).
pub fn duration(s: f64) -> String {
    let sig = |x: f64| crate::numfmt::significant(x, 3);
    if s < 120.0 {
        format!("{} s", sig(s))
    } else if s < 7200.0 {
        format!("{} min", sig(s / 60.0))
    } else if s < 3.0 * 86400.0 {
        format!("{} h", sig(s / 3600.0))
    } else {
        format!("{} days", sig(s / 86400.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::{EngineKind, kernel::Kernel};

    #[test]
    fn units() {
        assert_eq!(bytes(999), "999 B");
        assert_eq!(bytes(12_345_678), "12.3 MB");
        assert_eq!(bytes(3_400_000_000_000), "3.4 TB");
        assert_eq!(bytes(LARGE_OUTPUT_BYTES), "17.2 GB");
        assert_eq!(duration(30.0), "30 s");
        assert_eq!(duration(3600.0 * 30.0), "30 h");
        assert_eq!(duration(86400.0 * 10.0), "10 days");
        assert_eq!(amount(2063.7), "2060");
        assert_eq!(amount(0.000521), "0.000521");
        assert_eq!(amount(12.345), "12.3");
        assert_eq!(count(99_999), "99999");
        assert_eq!(count(100_000_000_000), "1.00e11");
    }

    #[test]
    fn widths_come_from_the_schemas() {
        assert_eq!(trajectory_row_bytes(false), 8 + 4 + 8 + 8);
        assert_eq!(trajectory_row_bytes(true), 8 + 4 + 4 + 8 + 8);
    }

    #[test]
    fn lanes_pad_to_whole_groups_and_time_follows() {
        let e = EngineId::for_members(12, Kernel::Avx512);
        assert_eq!(e.kind, EngineKind::Lanes);
        assert_eq!(e.slots(12), 16);
        assert_eq!(
            EngineId::for_members(1, Kernel::Exact).kind,
            EngineKind::Single
        );
        let c = Cost::of_run(10, 12, 11, 1000, e, true);
        assert_eq!(c.grain_steps, 1000 * 10 * 12);
        assert!((c.seconds - 1000.0 * 10.0 * 16.0 * 0.5e-9).abs() < 1e-15);
        let c = c.at(2.0);
        assert!((c.seconds - 1000.0 * 10.0 * 16.0 * 2e-9).abs() < 1e-15);
        assert_eq!(c.bytes, 11 * 10 * 12 * DISK_BYTES_PER_ENSEMBLE_ROW);
        assert_eq!(c.uncompressed_bytes(), 11 * 10 * 12 * 32);
    }

    /// The price follows the groups `layout` makes and `runs` deals out:
    /// 4-wide units on the exact kernel (K = 5: 4 + 1 members, 8 slots;
    /// K = 19 on 2 threads: 12 + 7 members, 12 + 8 slots), whole groups of
    /// 8 on AVX-512; the same sum on any number of threads.
    #[test]
    fn lanes_are_priced_as_layout_lays_them_out() {
        for (k, t, want) in [
            (5u64, 2usize, vec![4u64, 4]),
            (5, 1, vec![8]),
            (19, 2, vec![12, 8]),
            (19, 1, vec![20]),
            (8, 2, vec![4, 4]),
            (11, 1, vec![12]),
            (32, 3, vec![12, 12, 8]),
            (1, 4, vec![4]),
        ] {
            assert_eq!(thread_slots(k, t, Kernel::Exact), want, "K = {k} on {t}");
        }
        for kernel in [Kernel::Exact, Kernel::Avx2, Kernel::Portable] {
            for k in 1..=40u64 {
                for t in [1, 2, 3, 4, 7, 16] {
                    let per = thread_slots(k, t, kernel);
                    assert_eq!(per.iter().sum::<u64>(), lane_slots(k, t, kernel));
                    assert_eq!(
                        lane_slots(k, t, kernel),
                        k.div_ceil(4) * 4,
                        "K = {k} on {t}"
                    );
                    assert!(per.iter().all(|&s| s > 0), "K = {k} on {t}: {per:?}");
                }
                if k > 1 {
                    let e = EngineId::for_members(k, kernel);
                    assert_eq!(slots(e, k), k.div_ceil(4) * 4, "K = {k}");
                }
            }
        }
        // AVX-512: whole groups, wherever it is priced
        for k in [2u64, 5, 8, 9, 19, 32] {
            assert_eq!(lane_slots(k, 2, Kernel::Avx512), k.div_ceil(8) * 8);
            assert_eq!(thread_slots(k, 1, Kernel::Avx512), vec![k.div_ceil(8) * 8]);
        }
        // the time: 12 members on the exact kernel, 12 slots of 1.9 ns
        let c = Cost::of_run(
            10,
            12,
            11,
            1000,
            EngineId::for_members(12, Kernel::Exact),
            true,
        );
        assert_eq!(c.slots, 12);
        assert!((c.seconds - 1000.0 * 10.0 * 12.0 * 1.9e-9).abs() < 1e-15);
        // the memory: storage in groups of 8 all the same
        assert_eq!(c.memory, run_memory(10, 12, 16));
        // one member: the single-chain engine, no lanes
        assert_eq!(slots(EngineId::for_members(1, Kernel::Exact), 1), 1);
    }

    /// The model against the peaks measured (`/usr/bin/time`, every sample
    /// written, release build): at most 10 % above, never below.
    #[test]
    fn memory_is_priced_above_the_measured_peaks() {
        // (N, K, measured kB)
        for (n, k, kb) in [
            (4_000_000u64, 1u64, 1_263_108u64),
            (20_000_000, 1, 5_806_856),
            (100_000, 64, 983_632),
            (1_000_000, 8, 1_312_648),
            (250_000, 64, 2_396_064),
            (10_000, 64, 121_428),
            (1_000, 64, 63_092),
        ] {
            let slots = EngineId::for_members(k, Kernel::Avx512).slots(k);
            let model = run_memory(n, k, slots) as f64;
            let measured = (kb * 1024) as f64;
            assert!(
                model >= measured && model <= 1.25 * measured,
                "N = {n}, K = {k}: {model} vs {measured}"
            );
        }
        // `check` builds it: 1.72 GB measured at N = 2·10⁷.
        let built = build_memory(20_000_000, 1, 1) as f64;
        assert!((1_723_920.0 * 1024.0..1.1 * 1_723_920.0 * 1024.0).contains(&built));
        // 4096 members of 10⁶ grains: hundreds of GB, said in the plan line.
        let c = Cost::of_run(
            1_000_000,
            4096,
            11,
            100,
            EngineId::for_members(4096, Kernel::Avx512),
            true,
        );
        assert!(c.memory > 600_000_000_000, "{}", c.memory);
        assert!(c.line().contains("≈ 631 GB of memory"), "{}", c.line());
    }

    #[test]
    fn the_limits() {
        let steps = LARGE_GRAIN_STEPS / 38 + 1;
        assert!(Cost::new(38, 1, 2, 1, steps, EngineId::for_members(1, Kernel::Avx512)).is_large());
        assert!(
            !Cost::new(
                38,
                1,
                2,
                1,
                steps - 1,
                EngineId::for_members(1, Kernel::Avx512)
            )
            .is_large()
        );
        let line = Cost::new(
            38,
            32,
            100_001,
            1,
            1e11 as u64,
            EngineId::for_members(32, Kernel::Exact),
        )
        .line();
        assert!(line.starts_with("38 grains × 32 members, 1.00e11 steps (1.22e14 grain-steps), 100001 samples → 1.22e8 rows, ≈ 2.07 GB on disk, ≈ "), "{line}");
        assert!(
            line.ends_with(" at ~1.9 ns per member-grain-step"),
            "{line}"
        );
    }
}
