use chain_io::OutputTarget;
use chain_sim::{Overrides, RunOptions, SimError, load_config, run as simulate};

/// Run a simulation and write its trajectory as Parquet.
#[derive(clap::Args)]
#[command(after_help = "\
CONFIG is a JSON run description (a path, `-` for stdin, or preset:NAME; see
`chain-sim presets`). The output has one row per sample and grain:
t_us, grain (1-based), x_mm (displacement from rest), v_mm_per_us; the key-value
metadata `chain.run` holds the config and everything resolved from it.

Examples:
  # The paper's steel chain with rubber walls, 1 s, to a file:
  chain-sim run preset:fig1-steel-dw19 -o dw19.parquet

  # A shorter run of the same system, piped into an analysis:
  chain-sim run preset:fig1-steel-dw19 --t-end-us 20000 -o - | chain-analyze vmax - -o vmax.parquet

  # The paper's literal time step, failing if energy drifts past 1e-7:
  chain-sim run my.json --dt-us 1e-5 --strict --energy-tolerance 1e-7 -o my.parquet

A minimal config:
  {\"grains\": [{\"count\": 38, \"radius_mm\": 6.0, \"material\": \"stainless-steel\"}],
   \"walls\": {\"left\": {\"material\": \"rubber-hard\"}, \"right\": {\"d_w\": 19.0}},
   \"kicks\": [{\"grain\": 1, \"v_mm_per_us\": 9.899e-5}],
   \"dt_us\": \"auto\", \"t_end_us\": 10000.0, \"sample_every_us\": 1.0}

A progress bar with ETA is drawn on stderr when it is a terminal; one summary
line follows (steps, dt, energy error, ns per grain-step).")]
pub struct Args {
    /// Run description: a JSON file, `-` for stdin, or preset:NAME.
    config: String,
    /// Output Parquet file, or `-` for stdout. Written to a temporary name
    /// and renamed when complete.
    #[arg(short, long, value_name = "OUT")]
    output: String,
    /// Override t_end_us of the config.
    #[arg(long, value_name = "US")]
    t_end_us: Option<f64>,
    /// Override sample_every_us of the config.
    #[arg(long, value_name = "US")]
    sample_every_us: Option<f64>,
    /// Override dt_us of the config (a number or `auto`).
    #[arg(long, value_name = "US|auto")]
    dt_us: Option<String>,
    /// Fail, writing nothing, when the energy error passes --energy-tolerance
    /// (otherwise it is a warning).
    #[arg(long)]
    strict: bool,
    /// Largest acceptable relative energy error |E − E₀|/E₀.
    #[arg(long, value_name = "REL", default_value_t = chain_sim::run::DEFAULT_ENERGY_TOLERANCE)]
    energy_tolerance: f64,
    /// Use the exact kernel (correctly rounded square roots): bit-identical
    /// trajectories on every machine, about half the speed of AVX-512.
    #[arg(long)]
    exact: bool,
    /// No progress bar and no summary line.
    #[arg(short, long)]
    quiet: bool,
}

pub fn run(args: Args) -> Result<(), SimError> {
    let overrides = Overrides {
        t_end_us: args.t_end_us,
        sample_every_us: args.sample_every_us,
        dt_us: args.dt_us,
    };
    if args.energy_tolerance.is_nan() || args.energy_tolerance <= 0.0 {
        return Err(SimError::Usage(format!(
            "--energy-tolerance: expected a number > 0, got {}",
            args.energy_tolerance
        )));
    }
    let loaded = load_config(&args.config, &overrides)?;
    let target = OutputTarget::parse(&args.output);
    if target == OutputTarget::Stdout && std::io::IsTerminal::is_terminal(&std::io::stdout()) {
        return Err(SimError::Usage(
            "-o -: stdout is a terminal; pipe it into the next stage or give a file name".into(),
        ));
    }
    let options = RunOptions {
        strict: args.strict,
        energy_tolerance: args.energy_tolerance,
        progress: !args.quiet,
        exact: args.exact,
    };
    let outcome = simulate(
        &loaded.config,
        loaded.as_given,
        &loaded.source,
        &target,
        &options,
    )?;
    for w in &outcome.warnings {
        eprintln!("chain-sim: warning: {w}");
    }
    if !args.quiet {
        eprintln!("{}", outcome.summary_line(&args.output));
    }
    Ok(())
}
