use chain_analyze::Context;
use chain_analyze::cmd::many;
use chain_analyze::fanout::{Carried, FanOut};
use chain_sim::engine::kernel::KernelRequest;
use chain_sim::{
    FrameSink, Overrides, RunOptions, SimError, load_config, run as simulate, run_analyzed,
};

/// Run a simulation and write its trajectory as Parquet.
#[derive(clap::Args)]
#[command(after_help = "\
CONFIG is a JSON run description: a path, `-` for stdin, or preset:NAME (see
`chain-sim presets`). The output has one row per sample and grain: t_us, grain
(1-based), x_mm (displacement from rest), v_mm_per_us; the key-value metadata
`chain.run` holds the config and everything resolved from it (masses, D and a
of every contact, dt, energies, wall impulses, the clock factor).

A minimal config (units mm, µs, mg):
  {\"grains\": [{\"count\": 38, \"radius_mm\": 6.0, \"material\": \"stainless-steel\"}],
   \"walls\": {\"left\": {\"material\": \"rubber-hard\"}, \"right\": {\"d_w\": 19.0}},
   \"kicks\": [{\"grain\": 1, \"v_mm_per_us\": 9.899e-5}],
   \"dt_us\": \"auto\", \"t_end_us\": 10000.0, \"sample_every_us\": 1.0}

Periodic chains: a `grains` entry {\"repeat\": R, \"grains\": [segment, …]} stands for
its segments written out R times (no repeat inside a repeat).

Contact laws: a segment may add \"exponent\": p and \"stiffness\": k for F = k δ^p
on its grains' contacts (and its wall, at an end; an interface takes the left
segment's law), k in mg·mm^(1−p)·µs⁻²; \"contacts\": [{\"contact\": k | \"from\": a,
\"to\": b, \"exponent\": p, \"stiffness\": k}] overrides single contacts or ranges
(0 and N are the walls). Such a chain runs on the general engine
(docs/physics.md).

Loads (docs/physics.md; the general engine runs them):
  \"gravity_mm_per_us2\": g            + towards the right wall (9.81 m/s² = 9.81e-9);
                                      the run starts at rest on that wall
  \"damping\": {\"model\": \"viscous\" | \"viscoelastic\", \"gamma\": γ}
            or {\"model\": …, \"restitution\": e, \"impact_speed_mm_per_us\": v}
            and \"clamp\": false to let the damped force pull; a wall's own
            \"damping\" replaces it on that wall
  \"precompression\": {\"force_n\": F0} the run starts from the static state
                                      (every contact F0, plus weights)

Ensembles: --members K runs K realisations together, one per SIMD lane
(member 0 is the system as given; members 1..K add a seeded perturbation of
kinetic energy ε × the kick energy, zero momentum, orthogonal to the kick);
the trajectory gains a `member` column and chain.run an `ensemble` record.
--only-member M reruns member M alone, and --only-members A-B members A to B
(one shard of an ensemble split across jobs), each bit-identical to its rows
in the whole ensemble's file. The members' vectors are shared out over as
many threads as the process may use (--threads T sets it; the file is the
same): K = 8 is 4 + 4 members on 2 threads. A single chain of 10^4 grains
or more (4·10^4 on the avx512 kernel) splits its grains over them instead,
in step every time step (the file is again the same).

Analyses in this process: --analyze, the last option, takes the rest of the
command line as `chain-analyze many`'s (--NAME OUT for each analysis, its
options as --NAME-OPTION VALUE) and writes no trajectory. Every frame goes to
the analyses as the run makes it, and each writes the table `chain-analyze
many` writes of the trajectory: the same rows, results and run record, with
CONFIG as its stage record's input. The tables appear only once the run and
every analysis have finished. What the file would cost (its encoding, its
bytes on disk, their decoding) is never paid.

Before the first step a plan line (on a terminal; `chain-sim check` prints
it as `cost`) says what the run will cost: steps, rows, bytes on disk, an
estimate of the time, the memory it holds. A run past 16 GB of output or
10^14 grain-steps, or one that needs more memory than this machine has
available (MemAvailable, or its control group's limit), is refused before
anything is allocated unless --allow-large. A progress bar with ETA is drawn
on stderr when it is a terminal; one summary line follows (steps, dt, energy
error, ns per grain-step).

Examples:
  # The paper's steel chain with rubber walls (the preset runs 1 s; here its
  # first 20 ms) to a file:
  chain-sim run preset:steel-n38-dw-19 --t-end-us 20000 -o dw19.parquet

  # The same system piped into an analysis:
  chain-sim run preset:steel-n38-dw-19 --t-end-us 20000 -o - \\
      | chain-analyze vmax - -o vmax.parquet

  # The paper's literal time step, failing if the energy drifts past 1e-7:
  chain-sim run my-chain.json --t-end-us 10 --dt-us 1e-5 \\
      --strict --energy-tolerance 1e-7 -o literal.parquet

  # The next study's physics: a precompressed chain, a damped one, a
  # gravity column (presets; `chain-sim presets` lists them):
  chain-sim run preset:precompressed-n38-f1n --t-end-us 5000 -o pre.parquet
  chain-sim run preset:damped-n38-e0.95 --t-end-us 5000 -o damped.parquet

  # Any field by its JSON pointer (a sweep's \"/walls/left/d_w\": [...]):
  chain-sim run preset:steel-n38-dw-19 --set /walls/right/d_w=5 \\
      --set /grains/0/count=20 --t-end-us 5000 -q -o dw5-n20.parquet

  # 50 ms sampled every 10 us on the steel clock, on the Teflon chain's
  # clock: exactly the steel run's samples and steps:
  chain-sim run preset:homogeneous-n38-teflon --steel-clock \\
      --t-end-us 50000 --sample-every-us 10 -q -o teflon.parquet

  # An ensemble of 8 realisations, and its member 5 rerun alone:
  chain-sim run my-chain.json --members 8 --seed 1 -q -o ensemble.parquet
  chain-sim run my-chain.json --members 8 --seed 1 --only-member 5 -q \\
      -o member5.parquet

  # A long run that survives being killed: a checkpoint every 30 s, and,
  # after any interruption, the rest of it (the same file, byte for byte):
  chain-sim run preset:steel-n38-dw-19 --t-end-us 20000 --checkpoint-every 30s \\
      -q -o long.parquet
  chain-sim resume long.parquet -q

  # Only K and V of each member at every sample (38 times smaller here),
  # enough for the fluctuation of Fig. 5:
  chain-sim run preset:steel-n38-dw-19 --t-end-us 20000 --members 8 \\
      --energies-only -q -o - | chain-analyze fluctuation - -o kappa.parquet

  # An ensemble's analyses with no trajectory written (the figures' N = 38
  # stages are these):
  chain-sim run preset:steel-n38-dw-19 --t-end-us 20000 --members 8 -q \\
      --analyze --vmax vmax.parquet --fluctuation kappa.parquet \\
      --fluctuation-tau-us 50 --energy energy.parquet

  # Bit-identical on every machine (the exact kernel):
  chain-sim run preset:toy-n39-3-rubber --t-end-us 20000 --exact -q \\
      -o toy.parquet")]
pub struct Args {
    /// Run description: a JSON file, `-` for stdin, or preset:NAME.
    config: String,
    /// Output Parquet file, or `-` for stdout. Written to a temporary name
    /// and renamed when complete. Not with --analyze.
    #[arg(short, long, value_name = "OUT", required_unless_present = "analyze")]
    output: Option<String>,
    /// Override t_end_us of the config.
    #[arg(long, value_name = "US", allow_hyphen_values = true)]
    t_end_us: Option<f64>,
    /// Override sample_every_us of the config.
    #[arg(long, value_name = "US", allow_hyphen_values = true)]
    sample_every_us: Option<f64>,
    /// --t-end-us and --sample-every-us are on the steel clock: each is
    /// multiplied by the config's clock factor (ρD/ρD_steel)^{2/5} inside,
    /// without rounding, so that the run has exactly the samples and steps of
    /// the steel run (grains of one material and radius; see `chain-sim clock`).
    #[arg(long, requires_all = ["t_end_us", "sample_every_us"])]
    steel_clock: bool,
    /// Override dt_us of the config (a number or `auto`).
    #[arg(long, value_name = "US|auto", value_parser = time_step, allow_hyphen_values = true)]
    dt_us: Option<String>,
    /// Set the field POINTER (RFC 6901, `/walls/left/d_w`) of the config to
    /// VALUE (JSON, or else a string), before the flags above; repeatable.
    #[arg(long = "set", value_name = "POINTER=VALUE", value_parser = chain_sim::pointer::split,
          allow_hyphen_values = true)]
    set: Vec<(String, String)>,
    /// Fail, writing nothing, when the energy error passes --energy-tolerance
    /// (otherwise it is a warning).
    #[arg(long)]
    strict: bool,
    /// Largest acceptable relative energy error |E − E₀|/E₀.
    #[arg(long, value_name = "REL", value_parser = super::positive,
          allow_hyphen_values = true,
          default_value_t = chain_sim::DEFAULT_ENERGY_TOLERANCE)]
    energy_tolerance: f64,
    /// The kernel: `fastest` (what this CPU runs fastest), `exact`
    /// (correctly rounded square roots: bit-identical trajectories on every
    /// machine, about half the speed of AVX-512), `portable` (the exact
    /// arithmetic built for the baseline ISA alone, SSE2 or NEON, no
    /// run-time dispatch: the same bits as `exact`), `avx2` (an error
    /// without AVX2 and FMA) or `avx512` (an error without AVX-512F).
    /// `chain.run.engine` records which ran and why; `chain-sim kernels`
    /// lists what this CPU has.
    #[arg(long, value_enum, value_name = "NAME", default_value = "fastest")]
    kernel: KernelRequest,
    /// The same as `--kernel exact`.
    #[arg(long, conflicts_with = "kernel")]
    exact: bool,
    /// Run an ensemble of K members (sets ensemble.members of the config).
    #[arg(long, value_name = "K", allow_hyphen_values = true)]
    members: Option<i64>,
    /// The ensemble's seed (sets ensemble.seed; default 0).
    #[arg(long, value_name = "S")]
    seed: Option<u64>,
    /// ε, each perturbation's kinetic energy over the kick energy (sets
    /// ensemble.perturbation; default 1e-8).
    #[arg(long, value_name = "EPS", allow_hyphen_values = true)]
    perturbation: Option<f64>,
    /// Run only member M of the ensemble (0-based).
    #[arg(long, value_name = "M", conflicts_with = "only_members")]
    only_member: Option<u32>,
    /// Run only members A to B of the ensemble (inclusive, e.g. 8-15): one
    /// shard of an ensemble split across jobs.
    #[arg(long, value_name = "A-B", value_parser = member_range)]
    only_members: Option<(u32, u32)>,
    /// Save a checkpoint this often: a wall time (60s, 5m, 1h) or a number
    /// of samples. The run keeps OUT.checkpoint/ beside OUT and, killed at
    /// any moment, is finished by `chain-sim resume OUT`, byte-identical.
    #[arg(long, value_name = "TIME|SAMPLES", value_parser = chain_sim::checkpoint::Every::parse)]
    checkpoint_every: Option<chain_sim::checkpoint::Every>,
    /// Start a run past the size limits (16 GB of output or 10^14
    /// grain-steps, or more memory than this machine has available); without
    /// it such a run is refused before its first step.
    #[arg(long)]
    allow_large: bool,
    /// Threads that advance an ensemble, its members' vectors of 4 (8 on
    /// AVX-512) shared out evenly, or a single chain of 10^4 grains or
    /// more (4·10^4 on the avx512 kernel), its grains in ranges of whole
    /// vectors (default: every CPU this process may use; a single chain
    /// never takes more). The trajectory does not depend on it, bit for
    /// bit.
    #[arg(long, value_name = "T", value_parser = clap::value_parser!(u16).range(1..))]
    threads: Option<u16>,
    /// Write only each member's kinetic and potential energy at every
    /// sample (an energy series: t_us, member, kinetic_mg_mm2_per_us2,
    /// potential_mg_mm2_per_us2), N times fewer rows than the trajectory.
    /// `chain-analyze fluctuation` (and `energy`, without gravity) read it
    /// to the same table, byte for byte; the analyses of the grains refuse
    /// it. Not for a damped or
    /// driven run, nor with --checkpoint-every.
    #[arg(long, conflicts_with = "checkpoint_every")]
    energies_only: bool,
    /// No progress bar and no summary line.
    #[arg(short, long)]
    quiet: bool,
    /// Write no trajectory: hand every frame, as the run makes it, to the
    /// analyses of `chain-analyze many` in this process, each writing the
    /// table `chain-analyze NAME` writes of the trajectory (the same rows
    /// and results; its stage record names CONFIG as its input). The last
    /// option: the rest of the command line is `many`'s, --NAME OUT for
    /// each analysis and its options as --NAME-OPTION VALUE (`chain-analyze
    /// many --help`; `--analyze --help` shows them too).
    #[arg(long, value_name = "ANALYSES", num_args = 1.., allow_hyphen_values = true,
          conflicts_with_all = ["output", "checkpoint_every", "energies_only"])]
    analyze: Option<Vec<String>>,
}

/// `A-B`, two member numbers, A ≤ B.
fn member_range(text: &str) -> Result<(u32, u32), String> {
    let bad = || {
        format!(
            "expected A-B, two member numbers with A ≤ B (e.g. 8-15), got `{}`",
            chain_io::clip(text)
        )
    };
    let (a, b) = text.split_once('-').ok_or_else(bad)?;
    let (a, b): (u32, u32) = (
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    );
    if a > b {
        return Err(bad());
    }
    Ok((a, b))
}

/// `auto` or a finite number, kept as given (it is echoed in `chain.run`).
fn time_step(text: &str) -> Result<String, String> {
    match text.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(text.to_owned()),
        _ if text == "auto" => Ok(text.to_owned()),
        _ => Err(format!(
            "expected a number of µs or `auto`, got `{}`",
            chain_io::clip(text)
        )),
    }
}

pub fn run(args: Args) -> Result<(), SimError> {
    // A preset is no file; no output may be the config file.
    let config = Some(&args.config).filter(|c| !c.starts_with("preset:"));
    let analyses = match &args.analyze {
        None => None,
        Some(argv) => match many::Args::of_analyses(&args.config, argv) {
            Ok(analyses) => Some(analyses),
            Err(e) if e.kind() == clap::error::ErrorKind::DisplayHelp => {
                // Through the error path, so that a closed pipe is quiet.
                let mut out = std::io::stdout().lock();
                std::io::Write::write_all(&mut out, e.render().to_string().as_bytes())
                    .and_then(|()| std::io::Write::flush(&mut out))
                    .map_err(|err| SimError::io("-", err))?;
                return Ok(());
            }
            Err(e) => {
                let line = chain_io::cli::usage_line(&e.render().to_string());
                return Err(SimError::Analyses(line));
            }
        },
    };
    match &analyses {
        None => chain_io::guard::check(config, args.output.iter())?,
        Some(a) => {
            a.check_outputs().map_err(from_analysis)?;
            chain_io::guard::check(config, a.outputs())?;
        }
    }
    let mut overrides = Overrides {
        t_end_us: args.t_end_us,
        sample_every_us: args.sample_every_us,
        dt_us: args.dt_us,
        members: args.members,
        seed: args.seed,
        perturbation: args.perturbation,
        set: args.set,
    };
    if args.steel_clock
        && let (Some(t), Some(every)) = (args.t_end_us, args.sample_every_us)
    {
        let (t, every) = super::clock::on_steel_clock(&args.config, &overrides, t, every)?;
        (overrides.t_end_us, overrides.sample_every_us) = (Some(t), Some(every));
    }
    let loaded = load_config(&args.config, &overrides)?;
    let output = match &args.analyze {
        None => args.output.clone().unwrap_or_default(),
        Some(_) => "its analyses' tables".to_owned(),
    };
    let target = super::trajectory_target(&output)?;
    let options = RunOptions {
        strict: args.strict,
        energy_tolerance: args.energy_tolerance,
        progress: !args.quiet,
        kernel: if args.exact {
            KernelRequest::Exact
        } else {
            args.kernel
        },
        only_members: args.only_member.map(|m| (m, m)).or(args.only_members),
        allow_large: args.allow_large,
        // The plan is for a person watching; logs get the summary line.
        print_plan: !args.quiet && std::io::IsTerminal::is_terminal(&std::io::stderr()),
        checkpoint: args.checkpoint_every,
        threads: args.threads.map_or(0, usize::from),
        energies_only: args.energies_only,
    };
    let outcome = match analyses {
        None => simulate(
            &loaded.config,
            loaded.as_given,
            &loaded.source,
            &target,
            &options,
        )?,
        Some(analyses) => analyzed(&loaded, &args.config, &analyses, &options)?,
    };
    for w in &outcome.warnings {
        eprintln!("chain-sim: warning: {w}");
    }
    if !args.quiet {
        eprintln!("{}", outcome.summary_line(&output));
    }
    Ok(())
}

/// `chain-analyze many`'s analyses on a run's frames, on its writer thread.
struct Analyses(FanOut);

impl FrameSink for Analyses {
    #[inline]
    fn push(&mut self, frame: &chain_io::Frame<'_>) -> Result<(), SimError> {
        self.0.push(frame).map_err(from_analysis)
    }
}

/// The run of `loaded` into `analyses` (`--analyze`): built from its record
/// at the start, as `chain-analyze many` builds them from its trajectory's
/// (`input` names it in their stage records and messages), fed every
/// frame, finished with its final record, and committed only then.
fn analyzed(
    loaded: &chain_sim::LoadedConfig,
    input: &str,
    analyses: &many::Args,
    options: &RunOptions,
) -> Result<chain_sim::RunOutcome, SimError> {
    let (outcome, Analyses(fanout)) = run_analyzed(
        &loaded.config,
        loaded.as_given.clone(),
        &loaded.source,
        options,
        |record, samples| {
            let ctx = Context::new(input, record, samples);
            analyses
                .fan_out(&ctx, record)
                .map(Analyses)
                .map_err(from_analysis)
        },
    )?;
    let samples = outcome.record.summary.samples;
    let ended = Context::new(input, &outcome.record, samples);
    let carried = Carried::of_trajectory(vec![outcome.record.to_metadata()]);
    fanout
        .finish(Some(&ended.members), &carried)
        .map_err(from_analysis)?;
    Ok(outcome)
}

/// An error of the analyses, as chain-sim reports it (the same line).
fn from_analysis(e: chain_analyze::Error) -> SimError {
    match e {
        chain_analyze::Error::Io(e) => SimError::Io(e),
        chain_analyze::Error::Input { path, problem } => SimError::Run { path, problem },
        e @ chain_analyze::Error::Option { .. } => SimError::Analyses(e.to_string()),
        chain_analyze::Error::Write { path, source } => SimError::io(path, source),
    }
}
