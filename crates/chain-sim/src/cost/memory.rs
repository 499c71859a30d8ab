//! The memory a run holds, priced from measured peaks, against the memory
//! this machine (or its cgroup) has available: the check that refuses a
//! run before anything is allocated.

use super::{EngineId, bytes};

/// The memory a run holds, measured (peak resident set, `/usr/bin/time`)
/// on N = 10⁴…2·10⁷ and K = 1…64 with every sample written (the writer
/// pipeline full): at most 10 % above the measured peak from 120 MB to
/// 6 GB (22 % at 65 MB), never below (`memory_is_priced_above_the_measured_peaks`).
/// A fixed part (the process and its libraries) …
pub(crate) const MEMORY_BASE: u64 = 16 << 20;
/// … per grain, whatever the members: masses, prefactors and their copies
/// in the chain, the kernels and the energy sums (check measured 86 B per
/// grain in all at N = 2·10⁷, K = 1) …
pub(crate) const MEMORY_PER_GRAIN: u64 = 56;
/// … per grain and member slot of the engine (lanes padded to whole groups
/// of [`LANES`](super::LANES)): x, v and the force scratch …
pub(crate) const MEMORY_PER_SLOT_GRAIN: u64 = 24;
/// … per grain and member: the initial velocities …
pub(crate) const MEMORY_PER_MEMBER_GRAIN: u64 = 8;
/// … and, while the run writes, per grain (at least 2¹⁶ grains): the
/// trajectory writer's batch of rows and the one being encoded …
pub(crate) const MEMORY_WRITER_PER_GRAIN: u64 = 112;
/// … per value of a sample (N × K, at least 2¹⁸): the blocks of samples
/// between the integrator and the writer thread, 6 in flight of x and v
/// (`sample_writer.rs`: a channel of 4, one being filled, one being written) …
pub(crate) const MEMORY_BLOCKS_PER_VALUE: u64 = 96;
/// … and per row of a Parquet row group (N × K rows, at least 2²⁰): the
/// encoded pages held until the row group is flushed.
pub(crate) const MEMORY_ROW_GROUP_PER_ROW: u64 = 26;

/// Bytes a simulation of `members` members of `grains` grains holds once
/// built (what `chain-sim check` builds), `slots` members per step in its
/// engine ([`crate::engine::EngineId::slots`]).
pub(crate) fn build_memory(grains: u64, members: u64, slots: u64) -> u64 {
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
pub(crate) fn run_memory(grains: u64, members: u64, slots: u64) -> u64 {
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
pub(crate) fn config_size(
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
/// the members `only`) whose memory (`run_memory`; `build_memory` when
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
