//! What each part of a sweep costs: at the documented speed of its engine
//! and kernel ([`crate::cost`]), at one given speed, or at a speed
//! calibrated here by short real runs like it (the same system, dt,
//! members and engine: an ensemble's shards run in lanes), and the totals.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

use super::{OutputFile, Part, Sizing, number};
use crate::error::SimError;
use crate::numfmt;

/// Calibration runs keep the run's steps per sample up to this many (a
/// sample costs its Parquet row; past this the writing is negligible).
pub(crate) const CALIBRATION_MAX_STEPS_PER_SAMPLE: u64 = 4096;
/// Calibration runs per kind of part; the fastest counts (the others were
/// slowed by whatever else the machine ran).
pub(crate) const CALIBRATION_REPEATS: usize = 3;

/// Parts that one calibration measures for: grains, members the part
/// integrates, and steps per sample (rounded down to a power of two, at
/// most `CALIBRATION_MAX_STEPS_PER_SAMPLE`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct CalibrationKey {
    /// N, grains per member.
    pub grains: u64,
    /// Members the part integrates.
    pub members: u64,
    /// Steps per sample, rounded down to a power of two.
    pub steps_per_sample: u64,
}

impl CalibrationKey {
    /// The key that `part` is measured by.
    pub fn of(part: &Part) -> CalibrationKey {
        CalibrationKey {
            grains: part.run.shape.grains,
            members: part.members(),
            steps_per_sample: bucket(part.run.shape.steps_per_sample),
        }
    }

    /// `N = 38, 8 members, ≥ 4096 steps per sample`.
    pub fn describe(&self) -> String {
        format!(
            "N = {}, {} member{}, {}{} steps per sample",
            self.grains,
            self.members,
            if self.members == 1 { "" } else { "s" },
            if self.steps_per_sample == CALIBRATION_MAX_STEPS_PER_SAMPLE {
                "≥ "
            } else {
                ""
            },
            self.steps_per_sample
        )
    }
}

pub(super) fn bucket(steps_per_sample: u64) -> u64 {
    let s = steps_per_sample.clamp(1, CALIBRATION_MAX_STEPS_PER_SAMPLE);
    1 << (63 - s.leading_zeros())
}

/// A short run like a part.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct CalibrationRun {
    /// The arguments of `chain-sim`, without the kernel and the output.
    pub args: Vec<String>,
    /// steps × N × members it integrates.
    pub grain_steps: u64,
    /// The same with the member slots the engine advances per step on the
    /// kernel ([`crate::cost::slots`]): what the speed is per, as the
    /// part's price counts them.
    pub slot_grain_steps: u64,
}

/// The arguments of a short run like `part`, of about `grain_steps`
/// grain-steps (at least 1000 steps): the same system, dt and members (the
/// first of the ensemble, as many as the part holds, so the same engine),
/// at most the run's own length, sampled every
/// `CalibrationKey::of(part).steps_per_sample` steps; `exact`: on the
/// exact kernel.
pub(crate) fn calibration_run(part: &Part, grain_steps: f64, exact: bool) -> CalibrationRun {
    let shape = &part.run.shape;
    let k = part.members();
    let per_step = (shape.grains * k).max(1);
    let want = ((grain_steps / per_step as f64).ceil() as u64).max(1000);
    let steps = want.min(shape.steps.max(1));
    let every = bucket(shape.steps_per_sample).min(steps).max(1);
    let samples = (steps / every).max(1);
    let dt = shape.dt_us;
    // 12 digits: `4096 × 1e-5` as 0.04096, not 0.040960000000000003 (a run
    // takes a sample interval within 10^-6 of a multiple of dt, and an end
    // within 10^-12 of a multiple of the interval)
    let twelve = |x: f64| -> f64 { numfmt::significant(x, 12).parse().expect("a number") };
    let interval = twelve(every as f64 * dt);
    let end = match twelve(samples as f64 * interval) {
        t if (t / interval - samples as f64).abs() < 1e-13 * samples as f64 => t,
        _ => samples as f64 * interval,
    };
    let mut args = vec![
        "run".to_owned(),
        part.run.config.clone(),
        "--dt-us".into(),
        number(dt),
        "--sample-every-us".into(),
        number(interval),
        "--t-end-us".into(),
        number(end),
    ];
    if let Some(m) = part.run.members {
        args.extend(["--members".into(), m.to_string()]);
        if let Some(s) = part.run.seed {
            args.extend(["--seed".into(), s.to_string()]);
        }
    }
    if k < shape.members {
        args.extend(["--only-members".into(), format!("0-{}", k - 1)]);
    }
    let done = samples * every;
    CalibrationRun {
        args,
        grain_steps: done * per_step,
        slot_grain_steps: done * shape.grains * crate::cost::slots(part.engine(exact), k),
    }
}

/// How fast parts go: ns per (member-)grain-step, and where it comes from.
#[derive(Debug, Clone, PartialEq)]
pub struct Speed {
    /// ns per (member-)grain-step.
    pub ns_per_grain_step: f64,
    /// How it was found (a calibration run's command and timing, "given",
    /// or the documented figure).
    pub how: String,
}

/// CPU seconds (user + system) of this process's waited-for children, from
/// /proc/self/stat (cutime, cstime, in USER_HZ = 100 ticks per second on
/// Linux); None elsewhere.
fn children_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // the fields after the command name, which is in parentheses: state is
    // field 3, cutime 16, cstime 17
    let rest = &stat[stat.rfind(')')? + 1..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = f.get(13)?.parse::<f64>().ok()? + f.get(14)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// Times a few (`CALIBRATION_REPEATS`) short runs like `part` with the chain-sim
/// at `exe`, `grain_steps` in all, on the kernel; the fastest counts, by
/// its CPU time (what a core-hour is, and what a busy machine's other work
/// does not add to) where the system says it, else by wall time.
pub fn calibrate(
    exe: &Path,
    part: &Part,
    grain_steps: f64,
    exact: bool,
) -> Result<Speed, SimError> {
    let run = calibration_run(part, grain_steps / CALIBRATION_REPEATS as f64, exact);
    let mut args = run.args.clone();
    if exact {
        args.push("--exact".into());
    }
    // One thread, as a job step of one CPU runs it (a core-hour is the
    // CPU time either way; more threads only add their hand-offs).
    args.extend(["--threads".into(), "1".into()]);
    args.extend(["-q".into(), "-o".into(), "-".into()]);
    let shown = format!("chain-sim {}", args.join(" "));
    let mut times = Vec::new();
    let mut cpu = Vec::new();
    for _ in 0..CALIBRATION_REPEATS {
        let c0 = children_cpu_seconds();
        let t0 = Instant::now();
        // The trajectory is written, as in the run, and thrown away.
        let out = Command::new(exe)
            .args(&args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .output()
            .map_err(|e| SimError::Usage(format!("calibration run `{shown}`: {e}")))?;
        times.push(t0.elapsed().as_secs_f64());
        if let (Some(a), Some(b)) = (c0, children_cpu_seconds()) {
            cpu.push(b - a);
        }
        if !out.status.success() {
            let err = String::from_utf8_lossy(&out.stderr);
            return Err(SimError::Run {
                path: part.run.config.clone(),
                problem: format!(
                    "calibration run `{shown}` failed: {}",
                    err.lines().last().unwrap_or("no message")
                ),
            });
        }
    }
    let list = |v: &[f64]| {
        v.iter()
            .map(|t| numfmt::significant(*t, 3))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let (best, what) = if cpu.len() == times.len() && cpu.iter().all(|c| *c > 0.0) {
        (
            cpu.iter().copied().fold(f64::INFINITY, f64::min),
            format!("{} s of CPU ({} s wall)", list(&cpu), list(&times)),
        )
    } else {
        (
            times.iter().copied().fold(f64::INFINITY, f64::min),
            format!("{} s wall", list(&times)),
        )
    };
    let padded = run.slot_grain_steps != run.grain_steps;
    Ok(Speed {
        ns_per_grain_step: best * 1e9 / run.slot_grain_steps as f64,
        how: format!(
            "the fastest of {CALIBRATION_REPEATS} runs of {:.2e} grain-steps, {what}: {shown}{}",
            run.grain_steps as f64,
            if padded {
                "; per lane: the members fill whole groups of lanes (8 on AVX-512, 4 on the others)"
            } else {
                ""
            }
        ),
    })
}

/// This machine in a few words: host, CPU model, CPUs, load average.
pub fn machine() -> String {
    let first = |path: &str, prefix: &str| -> Option<String> {
        let text = std::fs::read_to_string(path).ok()?;
        text.lines()
            .find(|l| l.starts_with(prefix))
            .map(|l| l.split_once(':').map_or(l, |(_, v)| v).trim().to_owned())
    };
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_owned())
        .unwrap_or_else(|_| "this host".into());
    let model = first("/proc/cpuinfo", "model name").unwrap_or_default();
    let cpus = std::thread::available_parallelism().map_or(0, |n| n.get());
    let load = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|l| l.split_whitespace().next().map(str::to_owned))
        .unwrap_or_else(|| "?".into());
    format!("{host}, {model}, {cpus} CPUs, load average {load}")
}

/// The estimate of one part.
#[derive(Debug, Clone, PartialEq)]
pub struct PartEstimate<'a> {
    /// The part estimated.
    pub part: Part<'a>,
    /// The speed it is estimated at, ns per (member-)grain-step.
    pub ns_per_grain_step: f64,
    /// At that speed, lane padding included.
    pub seconds: f64,
    /// Past the limit at the sizing speed (it could not be split further).
    pub over_limit: bool,
    /// The files it makes: its trajectory (kept) and its analyses' tables.
    pub outputs: Vec<OutputFile>,
}

impl PartEstimate<'_> {
    /// Job steps under a launcher: one per file, but one for all the
    /// tables of analyses run in the simulator's process.
    pub(crate) fn steps_submitted(&self) -> usize {
        if self.part.analyzes_in_process() {
            1
        } else {
            self.outputs.len()
        }
    }
}

/// The estimate of every part at `speed` (ns per grain-step of each).
pub fn estimate<'a>(
    parts: &[Part<'a>],
    dir: &str,
    sizing: &Sizing,
    speed: &dyn Fn(&Part) -> f64,
) -> Vec<PartEstimate<'a>> {
    parts
        .iter()
        .map(|p| {
            let ns = speed(p);
            PartEstimate {
                part: *p,
                ns_per_grain_step: ns,
                seconds: p.cost(sizing.exact).at(ns).seconds,
                over_limit: sizing.over(p),
                outputs: p.outputs(dir),
            }
        })
        .collect()
}

/// Totals over the parts.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Totals {
    /// Runs of the sweep.
    pub runs: usize,
    /// Runs split into shards.
    pub split_runs: usize,
    /// The shards of those runs.
    pub shards: usize,
    /// Parts: runs not split, and shards.
    pub parts: usize,
    /// Time steps, summed over the runs.
    pub steps: u64,
    /// (Member-)grain-steps, summed over the parts.
    pub grain_steps: u64,
    /// Members, summed over the runs.
    pub members: u64,
    /// Core-seconds at the speeds of the estimate.
    pub seconds: f64,
    /// Core-seconds at the documented speeds, fastest and exact kernel.
    pub documented_seconds: [f64; 2],
    /// Bytes of the kept trajectories, uncompressed.
    pub trajectory_bytes: u64,
    /// The same on disk, estimated ([`OutputFile::disk_bytes`]).
    pub trajectory_disk_bytes: u64,
    /// Trajectories kept.
    pub trajectory_files: usize,
    /// Bytes of the analyses' tables, uncompressed.
    pub table_bytes: u64,
    /// Analysis tables written.
    pub table_files: usize,
    /// Job steps under a launcher (`PartEstimate::steps_submitted`).
    pub steps_submitted: usize,
    /// Seconds of the longest part, at the speed of the estimate.
    pub longest_seconds: f64,
    /// The longest part's id.
    pub longest: String,
    /// The largest temporary file a part not kept writes while it runs
    /// ([`Part::temporary_bytes`](super::Part::temporary_bytes)); 0 when
    /// every trajectory is kept.
    pub largest_temporary: u64,
    /// That part's id (empty when every trajectory is kept).
    pub largest_temporary_part: String,
    /// The part that holds the most memory, and how much
    /// (`crate::cost::run_memory`).
    pub largest_memory: u64,
    /// That part's id.
    pub largest_memory_part: String,
    /// Parts longer than a day on one CPU.
    pub over_a_day: usize,
    /// Parts past the limit even so (at the sizing speed).
    pub over_limit: usize,
    /// Parts past the limit at the speed of the estimate.
    pub over_limit_here: usize,
    /// Parts run with `--allow-large`.
    pub large: usize,
}

/// A day, in seconds: past it a single step outlasts many clusters' limit.
pub(crate) const DAY_S: f64 = 86400.0;

/// The totals; `limit_s`, the limit per step, if there is one.
pub fn totals(est: &[PartEstimate], limit_s: Option<f64>) -> Totals {
    let mut t = Totals {
        parts: est.len(),
        ..Default::default()
    };
    let mut last_run: Option<&str> = None;
    for e in est {
        let r = e.part.run;
        if last_run != Some(r.id.as_str()) {
            t.runs += 1;
            t.steps = t.steps.saturating_add(r.shape.steps);
            t.members += r.member_count();
            if e.part.shard.is_some() {
                t.split_runs += 1;
            }
            last_run = Some(&r.id);
        }
        if e.part.shard.is_some() {
            t.shards += 1;
        }
        t.grain_steps = t.grain_steps.saturating_add(e.part.grain_steps());
        t.seconds += e.seconds;
        t.documented_seconds[0] += e.part.cost(false).seconds;
        t.documented_seconds[1] += e.part.cost(true).seconds;
        for o in &e.outputs {
            if o.kind == "trajectory" {
                t.trajectory_bytes += o.bytes();
                t.trajectory_disk_bytes += o.disk_bytes;
                t.trajectory_files += 1;
            } else {
                t.table_bytes += o.bytes();
                t.table_files += 1;
            }
        }
        t.steps_submitted += e.steps_submitted();
        t.over_a_day += usize::from(e.seconds > DAY_S);
        t.over_limit += usize::from(e.over_limit);
        t.over_limit_here += usize::from(limit_s.is_some_and(|l| e.seconds > l));
        t.large += usize::from(e.part.cost(false).is_large());
        let temporary = e.part.temporary_bytes();
        if temporary > t.largest_temporary {
            t.largest_temporary = temporary;
            t.largest_temporary_part = e.part.id();
        }
        let memory = e.part.cost(false).memory;
        if memory > t.largest_memory || t.largest_memory_part.is_empty() {
            t.largest_memory = memory;
            t.largest_memory_part = e.part.id();
        }
        if e.seconds > t.longest_seconds || t.longest.is_empty() {
            t.longest_seconds = e.seconds;
            t.longest = e.part.id();
        }
    }
    t
}
