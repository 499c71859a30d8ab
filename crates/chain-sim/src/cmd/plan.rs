use chain_sim::SimError;
use chain_sim::engine::kernel::KernelRequest;
use chain_sim::plan::{self, CalibrationKey, Part, ReportOptions, Sizing, Speed};

/// What a sweep costs before it runs, or its makefile fragment.
#[derive(clap::Args)]
#[command(after_help = "\
SWEEP is a sweep description (JSON: {\"groups\": [...]}, the format is in
pipelines/sweeps/README.md), `-` for one on stdin, or one run description
(preset:NAME or a config file) for the plan of that one run.

Prints, per run and in total: steps, grain-steps (steps × grains × members),
expected core-hours, the disk each file needs (trajectories at the measured
Parquet bytes per row, tables at their schemas' widths), the longest step,
and how many Slurm job steps `make sweep LAUNCH='$(SRUN)'` submits (one per
file, in one allocation).

With a time limit per step (--max-step-hours, or `max_step_hours` in the
sweep: the cluster's), an ensemble that would outlast it is split into
shards of its members (`chain-sim run ... --only-members A-B`, member 0 in
the first), each its own make target and job step, with its own analyses.
Shards are sized at --ns-per-grain-step, or else at the documented speed of
their engine on the kernel (src/cost/), never at a calibration: the same
sweep always splits the same way, so the files keep their names.

The ns per grain-step of the estimate: --ns-per-grain-step; --documented
for src/cost/'s figure per engine and kernel; or else a calibration here,
per kind of part (grains, members, steps per sample): three short runs like
it (ensembles in lanes, as the part will run), --calibrate grain-steps in
all, timed by their CPU time (what a core-hour is; wall time where the
system does not say), the fastest of which counts. Say which kernel the runs
use (--kernel; make passes KERNEL).

With --makefile FILE it writes, instead, the make rules of every run and
shard (what `make sweep SWEEP=...` includes) and calibrates nothing.

Examples:
  # What the paper's steel chain with rubber walls costs here:
  chain-sim plan preset:steel-n38-dw-19 --calibrate 1e6
  # Every steel chain of the paper as 8-member ensembles, at 2 ns:
  chain-sim plan - --ns-per-grain-step 2 --totals <<< \\
      '{\"groups\": [{\"presets\": [\"steel-n38-*\"], \"members\": 8}]}'
  # 32 members of 1 s at dt = 1e-5 µs, split for a 24 h limit per step:
  chain-sim plan - --documented --max-step-hours 24 --kernel exact \\
      --totals <<< '{\"groups\": [{\"presets\": [\"steel-n38-dw-19\"], \\
      \"overrides\": {\"dt_us\": 1e-5}, \"members\": 32}]}'
  # Any field by its JSON pointer: N = 10, 20, 40 at D_w = 1 and 5 (6 runs):
  chain-sim plan - --documented --totals <<< '{\"groups\": [{\"presets\": \\
      [\"steel-n38-dw-19\"], \"overrides\": {\"/walls/right/d_w\": [1, 5], \\
      \"/grains/0/count\": [10, 20, 40]}}]}'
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
    kernel: KernelRequest,
    /// The longest a job step may run, in hours (overrides the sweep's
    /// `max_step_hours`): longer ensembles are split into member shards.
    #[arg(long, value_name = "HOURS", value_parser = super::positive)]
    max_step_hours: Option<f64>,
    /// Cost every run, and size shards, at this speed instead of
    /// calibrating (e.g. from `make bench` on the cluster's nodes).
    #[arg(long, value_name = "NS", value_parser = super::positive,
          conflicts_with = "documented")]
    ns_per_grain_step: Option<f64>,
    /// Cost every run at the documented speed of its engine and kernel
    /// (src/cost/) instead of calibrating.
    #[arg(long)]
    documented: bool,
    /// Grain-steps of each calibration (at least 1000 steps per run).
    #[arg(long, value_name = "GRAIN_STEPS", value_parser = super::positive,
          default_value_t = 1.5e9)]
    calibrate: f64,
    /// CPUs of the allocation: adds a lower bound of the wall time.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    cores: Option<u64>,
    /// Only the totals, no line per run.
    #[arg(long)]
    totals: bool,
    /// The plan as JSON (every run with its shards and files, the speeds,
    /// the totals).
    #[arg(long)]
    json: bool,
}

/// Where the speed of each part comes from.
enum Speeds {
    Given(f64),
    Documented,
    Calibrated(Vec<(CalibrationKey, Speed)>),
}

impl Speeds {
    fn of(&self, p: &Part, exact: bool) -> f64 {
        match self {
            Speeds::Given(ns) => *ns,
            Speeds::Documented => p.engine(exact).ns_per_grain_step(),
            Speeds::Calibrated(list) => {
                let k = CalibrationKey::of(p);
                list.iter()
                    .find(|(s, _)| *s == k)
                    .map_or(f64::NAN, |(_, sp)| sp.ns_per_grain_step)
            }
        }
    }

    /// Each speed with what it is for.
    fn labelled(&self, parts: &[Part], exact: bool) -> Vec<(String, Speed)> {
        match self {
            Speeds::Given(ns) => vec![(
                "every run".into(),
                Speed {
                    ns_per_grain_step: *ns,
                    how: "given (--ns-per-grain-step)".into(),
                },
            )],
            Speeds::Documented => {
                let mut engines: Vec<_> = parts.iter().map(|p| p.engine(exact)).collect();
                engines.sort();
                engines.dedup();
                engines
                    .into_iter()
                    .map(|e| {
                        (
                            e.describe(),
                            Speed {
                                ns_per_grain_step: e.ns_per_grain_step(),
                                how: "documented (src/cost/, --documented)".into(),
                            },
                        )
                    })
                    .collect()
            }
            Speeds::Calibrated(list) => list
                .iter()
                .map(|(k, sp)| (k.describe(), sp.clone()))
                .collect(),
        }
    }
}

pub fn run(args: Args) -> Result<(), SimError> {
    let sweep = plan::load(&args.sweep)?;
    let dir = args
        .dir
        .clone()
        .unwrap_or_else(|| plan::default_dir(&sweep.source));
    let dir = dir.trim_end_matches('/').to_owned();
    let exact = args.kernel == KernelRequest::Exact;
    let sizing = Sizing {
        max_step_hours: args.max_step_hours.or(sweep.max_step_hours),
        ns_per_grain_step: args.ns_per_grain_step,
        exact,
    };
    let parts = plan::parts(&sweep, &sizing)?;

    if let Some(file) = &args.makefile {
        return write_makefile(&args, file, &sweep, &parts, &dir);
    }

    let speeds = speeds(&args, &parts, exact)?;
    let est = plan::estimate(&parts, &dir, &sizing, &|p| speeds.of(p, exact));
    let opts = ReportOptions {
        totals_only: args.totals,
        cores: args.cores,
        sizing,
        measured_on: matches!(speeds, Speeds::Calibrated(_)).then(plan::machine),
    };
    let labelled = speeds.labelled(&parts, exact);
    let text = if args.json {
        serde_json::to_string_pretty(&plan::report_json(&sweep, &dir, &est, &labelled, &opts))
            .expect("JSON")
            + "\n"
    } else {
        plan::report(&sweep, &dir, &est, &labelled, &opts)
    };
    super::print_out(&text)
}

/// `--makefile FILE`: the sweep's make rules written to `file`, and a line
/// on stderr saying what they make.
fn write_makefile(
    args: &Args,
    file: &str,
    sweep: &plan::Sweep,
    parts: &[Part],
    dir: &str,
) -> Result<(), SimError> {
    let mut made_by = format!("chain-sim plan {} --dir {dir}", sweep.source);
    if args.kernel != KernelRequest::Fastest {
        made_by.push_str(&format!(" --kernel {}", args.kernel.name()));
    }
    if let Some(h) = args.max_step_hours {
        made_by.push_str(&format!(" --max-step-hours {}", plan::number(h)));
    }
    if let Some(ns) = args.ns_per_grain_step {
        made_by.push_str(&format!(" --ns-per-grain-step {}", plan::number(ns)));
    }
    made_by.push_str(" --makefile FILE");
    let text = plan::makefile(sweep, parts, dir, &made_by)?;
    let target = chain_io::OutputTarget::parse(file);
    let mut out = target.open()?;
    std::io::Write::write_all(&mut out, text.as_bytes()).map_err(|e| SimError::io(file, e))?;
    out.commit()?;
    let files: usize = parts.iter().map(|p| p.outputs(dir).len()).sum();
    let shards = parts.iter().filter(|p| p.shard.is_some()).count();
    eprintln!(
        "chain-sim plan: {} runs{}, {files} files under {dir}/ -> {file}",
        sweep.runs.len(),
        if shards > 0 {
            format!(" ({shards} shards)")
        } else {
            String::new()
        }
    );
    Ok(())
}

/// The speeds the parts are costed at: given, documented, or calibrated
/// here once per kind of part.
fn speeds(args: &Args, parts: &[Part], exact: bool) -> Result<Speeds, SimError> {
    Ok(if let Some(ns) = args.ns_per_grain_step {
        Speeds::Given(ns)
    } else if args.documented {
        Speeds::Documented
    } else {
        let exe = std::env::current_exe().map_err(|e| {
            SimError::Usage(format!("cannot find chain-sim itself to calibrate: {e}"))
        })?;
        let mut list: Vec<(CalibrationKey, Speed)> = Vec::new();
        for p in parts {
            let k = CalibrationKey::of(p);
            if !list.iter().any(|(s, _)| *s == k) {
                list.push((k, plan::calibrate(&exe, p, args.calibrate, exact)?));
            }
        }
        Speeds::Calibrated(list)
    })
}
