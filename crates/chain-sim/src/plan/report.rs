//! The plan as a person reads it (a line per run, the totals, what would
//! be submitted) and as JSON (every run, its shards and files).

use std::fmt::Write as _;

use serde_json::{Value, json};

use super::{OutputFile, PartEstimate, Sizing, Speed, Sweep, Totals, totals};
use crate::cost::{self, LARGE_GRAIN_STEPS, LARGE_OUTPUT_BYTES, amount, bytes, count, duration};
use crate::numfmt;

/// Options of the printed plan.
#[derive(Debug, Clone, Default)]
pub struct ReportOptions {
    /// Only the totals, not a line per run.
    pub totals_only: bool,
    /// CPUs of the allocation, for a wall-time bound.
    pub cores: Option<u64>,
    /// How runs were split, and the kernel.
    pub sizing: Sizing,
    /// The machine the calibrations ran on, if they did.
    pub measured_on: Option<String>,
}

fn plural(n: u64) -> &'static str {
    if n == 1 { "" } else { "s" }
}

fn kernel(sizing: &Sizing) -> &'static str {
    if sizing.exact { "exact" } else { "fastest" }
}

/// The estimates of each run: consecutive parts of one run.
fn by_run<'e, 'a>(est: &'e [PartEstimate<'a>]) -> Vec<&'e [PartEstimate<'a>]> {
    est.chunk_by(|a, b| std::ptr::eq(a.part.run, b.part.run))
        .collect()
}

fn bytes_of(est: &[PartEstimate], trajectory: bool) -> u64 {
    est.iter()
        .flat_map(|e| &e.outputs)
        .filter(|o| (o.kind == "trajectory") == trajectory)
        .map(|o| if trajectory { o.disk_bytes } else { o.bytes() })
        .sum()
}

/// What the sharded runs' analyses make, for the note.
const SHARD_TABLES: &str = "the analyses of a split run run per shard: \
    ANALYSIS/RUN_membersA-B.parquet holds the rows of that shard's members; nothing combines \
    the shards' tables yet (the coming `chain-analyze ensemble` reduces one table): read them \
    together \
    (polars: pl.scan_parquet(\"DIR/ANALYSIS/RUN_members*.parquet\"))";

/// The plan as text: the speed and where it comes from, a line per run,
/// the totals, what would be submitted.
pub fn report(
    sweep: &Sweep,
    dir: &str,
    est: &[PartEstimate],
    speeds: &[(String, Speed)],
    opts: &ReportOptions,
) -> String {
    let mut s = String::new();
    let t = totals(est, opts.sizing.max_step_hours.map(|h| h * 3600.0));
    header_text(&mut s, sweep, dir, &t, speeds, opts);
    if !opts.totals_only {
        runs_table(&mut s, est);
    }
    totals_text(&mut s, &t, opts);
    s
}

/// The report's first lines: the sweep, the step limit and its shards, and
/// the speeds it is costed at.
fn header_text(
    s: &mut String,
    sweep: &Sweep,
    dir: &str,
    t: &Totals,
    speeds: &[(String, Speed)],
    opts: &ReportOptions,
) {
    writeln!(
        s,
        "plan: {}{}: {} run{} in {} group{}, kernel {}, files under {dir}/",
        sweep.source,
        sweep
            .about
            .as_deref()
            .map(|a| format!(" ({})", chain_io::clip(a)))
            .unwrap_or_default(),
        t.runs,
        plural(t.runs as u64),
        sweep.groups,
        plural(sweep.groups as u64),
        kernel(&opts.sizing),
    )
    .unwrap();
    if let Some(h) = opts.sizing.max_step_hours {
        writeln!(
            s,
            "limit: {} per step: {} run{} split into {} shards of members (--only-members A-B, \
             member 0 in the first), sized at {}",
            duration(h * 3600.0),
            t.split_runs,
            plural(t.split_runs as u64),
            t.shards,
            opts.sizing.speed(),
        )
        .unwrap();
    }
    match &opts.measured_on {
        Some(m) => writeln!(
            s,
            "ns per grain-step (one grain of one member, one step), measured on {m}:"
        ),
        None => writeln!(s, "ns per grain-step (one grain of one member, one step):"),
    }
    .unwrap();
    for (what, sp) in speeds {
        writeln!(
            s,
            "  {what}: {} ns  ({})",
            numfmt::significant(sp.ns_per_grain_step, 3),
            sp.how
        )
        .unwrap();
    }
}

/// A line per run: its size, shards, steps, core-hours and files.
fn runs_table(s: &mut String, est: &[PartEstimate]) {
    let w = est
        .iter()
        .map(|e| e.part.run.id.len())
        .max()
        .unwrap_or(3)
        .max(3);
    writeln!(
        s,
        "\n{:w$}  {:>5} {:>7} {:>6} {:>9} {:>11} {:>9} {:>10} {:>10} {:>5}",
        "run",
        "N",
        "members",
        "shards",
        "steps",
        "grain-steps",
        "core-h",
        "trajectory",
        "tables",
        "steps"
    )
    .unwrap();
    for run in by_run(est) {
        let r = run[0].part.run;
        let shards = match run.len() {
            1 => "-".to_owned(),
            n => format!(
                "{n}×{}",
                run.iter().map(|e| e.part.members()).max().unwrap()
            ),
        };
        writeln!(
            s,
            "{:w$}  {:>5} {:>7} {:>6} {:>9} {:>11} {:>9} {:>10} {:>10} {:>5}",
            r.id,
            r.shape.grains,
            r.member_count(),
            shards,
            count(r.shape.steps),
            count(run.iter().map(|e| e.part.grain_steps()).sum()),
            amount(run.iter().map(|e| e.seconds).sum::<f64>() / 3600.0),
            if r.keep {
                bytes(bytes_of(run, true))
            } else {
                "piped".into()
            },
            bytes(bytes_of(run, false)),
            run.iter().map(|e| e.steps_submitted()).sum::<usize>(),
        )
        .unwrap();
    }
}

/// The plan's totals: runs, time, memory and disk, with its notes.
fn totals_text(s: &mut String, t: &Totals, opts: &ReportOptions) {
    totals_summary(s, t);
    totals_notes(s, t, opts);
    if let Some(c) = opts.cores {
        let wall = (t.seconds / c as f64).max(t.longest_seconds);
        writeln!(
            s,
            "on {c} CPUs: at least {} of wall time (the larger of total/{c} and the longest step)",
            duration(wall)
        )
        .unwrap();
    }
    writeln!(
        s,
        "disk: ≈ {}: {} trajector{} ≈ {} (Parquet at the bytes per row measured: {} B, {} \
         with members; {} uncompressed), {} analysis table{} ≤ {} (rows × the widths of \
         their schemas)",
        bytes(t.trajectory_disk_bytes + t.table_bytes),
        t.trajectory_files,
        if t.trajectory_files == 1 { "y" } else { "ies" },
        bytes(t.trajectory_disk_bytes),
        cost::DISK_BYTES_PER_ROW,
        cost::DISK_BYTES_PER_ENSEMBLE_ROW,
        bytes(t.trajectory_bytes),
        t.table_files,
        plural(t.table_files as u64),
        bytes(t.table_bytes),
    )
    .unwrap();
    if t.largest_temporary > 0 {
        writeln!(
            s,
            "temporary: ≈ {} in TMPDIR while {} runs, the largest of the runs not kept (each \
             written into an unlinked file its analysis reads, gone when it ends): one such \
             file for each stage running at once (`make -j`)",
            bytes(t.largest_temporary),
            t.largest_temporary_part,
        )
        .unwrap();
    }
    writeln!(
        s,
        "submitted: 1 job (the salloc or sbatch allocation), {} job step{} (one per file, \
         or per run whose analyses run in its process; `make sweep LAUNCH='$(SRUN)'`)",
        t.steps_submitted,
        plural(t.steps_submitted as u64),
    )
    .unwrap();
}

/// The totals' first lines: runs and steps, the expected and documented
/// core-hours, the longest step and the largest in memory.
fn totals_summary(s: &mut String, t: &Totals) {
    writeln!(
        s,
        "\ntotal: {} run{}, {} member{}{}, {} steps, {} grain-steps",
        t.runs,
        plural(t.runs as u64),
        t.members,
        plural(t.members),
        if t.shards > 0 {
            format!(" ({} runs in {} shards)", t.split_runs, t.shards)
        } else {
            String::new()
        },
        count(t.steps),
        count(t.grain_steps)
    )
    .unwrap();
    writeln!(
        s,
        "expected: {} core-hours ({} on one CPU) of simulation at the speeds above \
         (the analyses read a row per sample and grain, one per `steps per sample` \
         grain-steps: a small fraction more)",
        amount(t.seconds / 3600.0),
        duration(t.seconds),
    )
    .unwrap();
    writeln!(
        s,
        "at the documented speeds (src/cost/): {} core-hours on the fastest kernel, {} on the exact",
        amount(t.documented_seconds[0] / 3600.0),
        amount(t.documented_seconds[1] / 3600.0),
    )
    .unwrap();
    writeln!(
        s,
        "longest step: {}, {} on one CPU",
        t.longest,
        duration(t.longest_seconds)
    )
    .unwrap();
    writeln!(
        s,
        "largest in memory: {}, ≈ {} (src/cost/; chain-sim run refuses a run past the memory its machine has available)",
        t.largest_memory_part,
        bytes(t.largest_memory)
    )
    .unwrap();
}

/// The totals' notes: steps past a day or the step limit, shards' tables,
/// runs past `chain-sim run`'s limits.
fn totals_notes(s: &mut String, t: &Totals, opts: &ReportOptions) {
    let they = |n: usize| if n == 1 { "it" } else { "them" };
    match opts.sizing.max_step_hours {
        None if t.over_a_day > 0 => writeln!(
            s,
            "note: {} run{} need more than a day on one CPU, longer than many clusters \
             allow one job step: give the limit (`max_step_hours` in the sweep, \
             --max-step-hours, make's MAX_STEP_HOURS) to split {} into shards of members",
            t.over_a_day,
            plural(t.over_a_day as u64),
            they(t.over_a_day),
        )
        .unwrap(),
        Some(h) if t.over_limit > 0 => writeln!(
            s,
            "note: {} step{} outlast{} the {} limit even as one member: shorten t_end_us \
             (a run is split by members only)",
            t.over_limit,
            plural(t.over_limit as u64),
            if t.over_limit == 1 { "s" } else { "" },
            duration(h * 3600.0),
        )
        .unwrap(),
        _ => {}
    }
    if let (Some(h), None) = (opts.sizing.max_step_hours, opts.sizing.ns_per_grain_step)
        && t.over_limit_here > t.over_limit
    {
        writeln!(
            s,
            "note: at the speeds above {} step{} would outlast the {} limit (the shards are \
                 sized at the documented speeds): size them at this machine's with \
                 --ns-per-grain-step (make's NS_PER_GRAIN_STEP)",
            t.over_limit_here,
            plural(t.over_limit_here as u64),
            duration(h * 3600.0),
        )
        .unwrap();
    }
    if t.shards > 0 {
        writeln!(s, "note: {SHARD_TABLES}").unwrap();
    }
    if t.large > 0 {
        writeln!(
            s,
            "note: {} step{} past chain-sim run's limits ({} of output or {:e} grain-steps) \
             run with --allow-large",
            t.large,
            plural(t.large as u64),
            bytes(LARGE_OUTPUT_BYTES),
            LARGE_GRAIN_STEPS as f64,
        )
        .unwrap();
    }
}

fn files_json(outputs: &[OutputFile]) -> Vec<Value> {
    outputs
        .iter()
        .map(|o| {
            json!({
                "path": o.path, "kind": o.kind, "rows": o.rows,
                "bytes_per_row": o.bytes_per_row, "bytes": o.bytes(),
                "disk_bytes": o.disk_bytes,
            })
        })
        .collect()
}

fn command(e: &PartEstimate) -> String {
    format!("chain-sim {}", e.part.sim_args().join(" "))
}

/// The plan as JSON: every run with its shards and files, the speeds, the
/// totals.
pub fn report_json(
    sweep: &Sweep,
    dir: &str,
    est: &[PartEstimate],
    speeds: &[(String, Speed)],
    opts: &ReportOptions,
) -> Value {
    let t = totals(est, opts.sizing.max_step_hours.map(|h| h * 3600.0));
    let runs: Vec<Value> = by_run(est).into_iter().map(run_json).collect();
    json!({
        "sweep": sweep.source,
        "about": sweep.about,
        "dir": dir,
        "kernel": kernel(&opts.sizing),
        "max_step_hours": opts.sizing.max_step_hours,
        "sized_at": opts.sizing.speed(),
        "measured_on": opts.measured_on,
        "speeds": speeds.iter().map(|(what, sp)| json!({
            "parts": what, "ns_per_grain_step": sp.ns_per_grain_step, "how": sp.how,
        })).collect::<Vec<_>>(),
        "runs": runs,
        "totals": totals_json(&t),
    })
}

/// One run of the JSON report, with its shards and files.
fn run_json(run: &[PartEstimate]) -> Value {
    let r = run[0].part.run;
    let seconds: f64 = run.iter().map(|e| e.seconds).sum();
    let split = run[0].part.shard.is_some();
    json!({
        "id": r.id,
        "group": r.group,
        "command": (!split).then(|| command(&run[0])),
        "grains": r.shape.grains,
        "members": r.member_count(),
        "steps": r.shape.steps,
        "samples": r.shape.samples,
        "dt_us": r.shape.dt_us,
        "grain_steps": run.iter().map(|e| e.part.grain_steps()).sum::<u64>(),
        "memory_bytes": run.iter().map(|e| e.part.cost(false).memory).max(),
        "ns_per_grain_step": run[0].ns_per_grain_step,
        "seconds": seconds,
        "core_hours": seconds / 3600.0,
        "kept": r.keep,
        "over_limit": run.iter().any(|e| e.over_limit),
        "shards": split.then(|| run.iter().map(|e| json!({
            "id": e.part.id(),
            "members": e.part.shard.map(|(a, b)| [a, b]),
            "command": command(e),
            "grain_steps": e.part.grain_steps(),
            "memory_bytes": e.part.cost(false).memory,
            "ns_per_grain_step": e.ns_per_grain_step,
            "seconds": e.seconds,
            "over_limit": e.over_limit,
            "files": e.outputs.iter().map(|o| &o.path).collect::<Vec<_>>(),
        })).collect::<Vec<_>>()),
        "files": run.iter().flat_map(|e| files_json(&e.outputs)).collect::<Vec<_>>(),
    })
}

/// The totals of the JSON report.
fn totals_json(t: &Totals) -> Value {
    json!({
        "runs": t.runs,
        "members": t.members,
        "split_runs": t.split_runs,
        "shards": t.shards,
        "parts": t.parts,
        "steps": t.steps,
        "grain_steps": t.grain_steps,
        "seconds": t.seconds,
        "core_hours": t.seconds / 3600.0,
        "documented_core_hours": {
            "fastest": t.documented_seconds[0] / 3600.0,
            "exact": t.documented_seconds[1] / 3600.0,
        },
        "longest_step": t.longest,
        "longest_seconds": t.longest_seconds,
        "largest_memory_step": t.largest_memory_part,
        "largest_memory_bytes": t.largest_memory,
        "steps_over_a_day": t.over_a_day,
        "steps_over_the_limit": t.over_limit,
        "steps_over_the_limit_at_these_speeds": t.over_limit_here,
        "steps_allowed_large": t.large,
        "trajectory_bytes": t.trajectory_bytes,
        "trajectory_disk_bytes": t.trajectory_disk_bytes,
        "trajectory_files": t.trajectory_files,
        "table_bytes": t.table_bytes,
        "table_files": t.table_files,
        "largest_temporary_step": (t.largest_temporary > 0).then_some(&t.largest_temporary_part),
        "largest_temporary_bytes": t.largest_temporary,
        "jobs": 1,
        "job_steps": t.steps_submitted,
        "shard_tables": (t.shards > 0).then_some(SHARD_TABLES),
    })
}
