use std::process::{Command, Stdio};
use std::time::Instant;

use chain_sim::plan::{self, ReportOptions, RunSpec, Speed, Sweep};
use chain_sim::{SimError, numfmt};

/// What a sweep costs before it runs, or its makefile fragment.
#[derive(clap::Args)]
#[command(after_help = "\
SWEEP is a sweep description (JSON: {\"groups\": [...]}, the format is in
pipelines/sweeps/README.md), `-` for one on stdin, or one run description
(preset:NAME or a config file) for the plan of that one run.

Prints, per run and in total: steps, grain-steps (steps × grains × members),
expected core-hours, the disk each file needs (rows × bytes per row of the
trajectory and analysis schemas, uncompressed), the longest step, and how
many Slurm job steps `make sweep LAUNCH='$(SRUN)'` submits (one per file, in
one allocation). The ns per grain-step come from --ns-per-grain-step, or
else from one short calibration run on this machine per kind of run (grains,
members, steps per sample), --calibrate grain-steps each: three runs, timed
by their CPU time (what a core-hour is; wall time where the system does not
say), the fastest of which counts; say which
kernel the runs will use (--kernel; make passes KERNEL).

With --makefile FILE it writes, instead, the make rules of every run and
analysis (what `make sweep SWEEP=...` includes) and calibrates nothing.

Examples:
  # What the paper's steel chain with rubber walls costs here:
  chain-sim plan preset:steel-n38-dw-19 --calibrate 1e6
  # Every steel chain of the paper as 8-member ensembles, at 2 ns:
  chain-sim plan - --ns-per-grain-step 2 --totals <<< \\
      '{\"groups\": [{\"presets\": [\"steel-n38-*\"], \"members\": 8}]}'
  # One config, machine-readable:
  chain-sim plan my-chain.json --ns-per-grain-step 2 --json | grep core_hours
  # The rules of a sweep, for make:
  chain-sim plan - --dir out/sweeps/mine --makefile mine.mk <<< \\
      '{\"groups\": [{\"configs\": [\"my-chain.json\"], \"analyses\": [\"vmax\"]}]}'")]
pub struct Args {
    /// A sweep (JSON file or `-`), or one run description (preset:NAME, file).
    sweep: String,
    /// The folder the sweep's files go to (default out/sweeps/STEM).
    #[arg(long, value_name = "DIR")]
    dir: Option<String>,
    /// Write the sweep's make rules to FILE (nothing is calibrated).
    #[arg(long, value_name = "FILE")]
    makefile: Option<String>,
    /// The kernel the runs will use, and that calibrations run.
    #[arg(long, value_enum, default_value = "fastest")]
    kernel: Kernel,
    /// Cost every run at this speed instead of calibrating (e.g. from
    /// `make bench` on the cluster's nodes).
    #[arg(long, value_name = "NS", value_parser = super::positive)]
    ns_per_grain_step: Option<f64>,
    /// Grain-steps of each calibration run (at least 1000 steps).
    #[arg(long, value_name = "GRAIN_STEPS", value_parser = super::positive,
          default_value_t = 3e8)]
    calibrate: f64,
    /// CPUs of the allocation: adds a lower bound of the wall time.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    cores: Option<u64>,
    /// Only the totals, no line per run.
    #[arg(long)]
    totals: bool,
    /// The plan as JSON (every run with its files, the speeds, the totals).
    #[arg(long)]
    json: bool,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Kernel {
    Exact,
    Fastest,
}

impl Kernel {
    fn name(self) -> &'static str {
        match self {
            Kernel::Exact => "exact",
            Kernel::Fastest => "fastest",
        }
    }
}

/// Whether this chain-sim's `run` takes `--members` (issue 9's ensembles).
fn run_takes_members() -> bool {
    use clap::Args as _;
    super::run::Args::augment_args(clap::Command::new("run"))
        .get_arguments()
        .any(|a| a.get_long() == Some("members"))
}

fn read_first_line(path: &str, prefix: &str) -> Option<String> {
    let text = std::fs::read_to_string(path).ok()?;
    text.lines()
        .find(|l| l.starts_with(prefix))
        .map(|l| l.split_once(':').map_or(l, |(_, v)| v).trim().to_owned())
}

/// This machine in a few words: host, CPU model, CPUs, load average.
fn machine() -> String {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_owned())
        .unwrap_or_else(|_| "this host".into());
    let model = read_first_line("/proc/cpuinfo", "model name").unwrap_or_default();
    let cpus = std::thread::available_parallelism().map_or(0, |n| n.get());
    let load = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|l| l.split_whitespace().next().map(str::to_owned))
        .unwrap_or_else(|| "?".into());
    format!("{host}, {model}, {cpus} CPUs, load average {load}")
}

fn describe(k: &plan::CalibrationKey) -> String {
    format!(
        "N = {}, {} member{}, {}{} steps per sample",
        k.grains,
        k.members,
        if k.members == 1 { "" } else { "s" },
        if k.steps_per_sample == plan::CALIBRATION_MAX_STEPS_PER_SAMPLE {
            "≥ "
        } else {
            ""
        },
        k.steps_per_sample
    )
}

/// Calibration runs per kind of run; the fastest counts (the others were
/// slowed by whatever else the machine ran).
const CALIBRATION_REPEATS: usize = 3;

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

/// Times short runs like `run` with this very binary, `grain_steps` in all.
fn calibrate(
    run: &RunSpec,
    grain_steps: f64,
    kernel: Kernel,
    members: bool,
) -> Result<Speed, SimError> {
    let (mut args, done) = run.calibration_args(grain_steps / CALIBRATION_REPEATS as f64, members);
    if kernel == Kernel::Exact {
        args.push("--exact".into());
    }
    args.extend(["-q".into(), "-o".into(), "-".into()]);
    let shown = format!("chain-sim {}", args.join(" "));
    let exe = std::env::current_exe()
        .map_err(|e| SimError::Usage(format!("cannot find chain-sim itself to calibrate: {e}")))?;
    let mut times = Vec::new();
    let mut cpu = Vec::new();
    for _ in 0..CALIBRATION_REPEATS {
        let c0 = children_cpu_seconds();
        let t0 = Instant::now();
        let out = Command::new(&exe)
            .args(&args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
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
                path: run.config.clone(),
                problem: format!(
                    "calibration run `{shown}` failed: {}",
                    err.lines().last().unwrap_or("no message")
                ),
            });
        }
    }
    // CPU time where the system says it (what a core-hour is, and what a
    // busy machine's other work does not add to), else wall time.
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
    let k = run.calibration_key();
    let faithful = members || k.members == 1;
    Ok(Speed {
        ns_per_grain_step: best * 1e9 / done as f64,
        how: format!(
            "the fastest of {CALIBRATION_REPEATS} runs of {:.2e} grain-steps, {what}: {shown}{}",
            done as f64,
            if faithful {
                String::new()
            } else {
                "; as one member: this chain-sim run has no --members yet".into()
            }
        ),
    })
}

pub fn run(args: Args) -> Result<(), SimError> {
    let sweep: Sweep = plan::load(&args.sweep)?;
    let dir = args
        .dir
        .clone()
        .unwrap_or_else(|| plan::default_dir(&sweep.source));
    let dir = dir.trim_end_matches('/').to_owned();
    let members_wanted = sweep.runs.iter().any(|r| r.members.is_some());
    let members_supported = run_takes_members();

    if let Some(file) = &args.makefile {
        if members_wanted && !members_supported {
            eprintln!(
                "chain-sim: warning: {}: runs with members need `chain-sim run --members` \
                 (ensembles, not in this chain-sim yet): their rules will fail",
                sweep.source
            );
        }
        let text = plan::makefile(&sweep, &dir)?;
        let target = chain_io::OutputTarget::parse(file);
        let mut out = target.open()?;
        std::io::Write::write_all(&mut out, text.as_bytes()).map_err(|e| SimError::io(file, e))?;
        out.commit()?;
        let files: usize = sweep.runs.iter().map(|r| r.outputs(&dir).len()).sum();
        eprintln!(
            "chain-sim plan: {} runs, {files} files under {dir}/ -> {file}",
            sweep.runs.len()
        );
        return Ok(());
    }

    // One speed per kind of run: given, or calibrated once per kind.
    let mut speeds: Vec<(plan::CalibrationKey, Speed)> = Vec::new();
    if let Some(ns) = args.ns_per_grain_step {
        for r in &sweep.runs {
            let k = r.calibration_key();
            if !speeds.iter().any(|(s, _)| *s == k) {
                speeds.push((
                    k,
                    Speed {
                        ns_per_grain_step: ns,
                        how: "given (--ns-per-grain-step)".into(),
                    },
                ));
            }
        }
    } else {
        for r in &sweep.runs {
            let k = r.calibration_key();
            if speeds.iter().any(|(s, _)| *s == k) {
                continue;
            }
            speeds.push((
                k,
                calibrate(r, args.calibrate, args.kernel, members_supported)?,
            ));
        }
    }
    let speed_of = |r: &RunSpec| {
        let k = r.calibration_key();
        speeds
            .iter()
            .find(|(s, _)| *s == k)
            .map_or(f64::NAN, |(_, sp)| sp.ns_per_grain_step)
    };
    let est = plan::estimate(&sweep, &dir, &speed_of);
    let labelled: Vec<(String, Speed)> = if args.ns_per_grain_step.is_some() {
        speeds
            .first()
            .map(|(_, sp)| ("every run".to_owned(), sp.clone()))
            .into_iter()
            .collect()
    } else {
        speeds
            .iter()
            .map(|(k, sp)| (describe(k), sp.clone()))
            .collect()
    };
    let text = if args.json {
        serde_json::to_string_pretty(&plan::report_json(
            &sweep,
            &dir,
            &est,
            &labelled,
            args.kernel.name(),
            args.ns_per_grain_step.is_none().then(machine).as_deref(),
        ))
        .expect("JSON")
            + "\n"
    } else {
        plan::report(
            &sweep,
            &dir,
            &est,
            &labelled,
            &ReportOptions {
                totals_only: args.totals,
                cores: args.cores,
                kernel: args.kernel.name().into(),
                measured_on: args.ns_per_grain_step.is_none().then(machine),
            },
        )
    };
    super::print_out(&text)
}
