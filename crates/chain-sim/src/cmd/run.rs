use chain_io::OutputTarget;
use chain_sim::{Overrides, RunOptions, SimError, load_config, run as simulate};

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

A progress bar with ETA is drawn on stderr when it is a terminal; one summary
line follows (steps, dt, energy error, ns per grain-step).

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

  # Bit-identical on every machine (the exact kernel):
  chain-sim run preset:toy-n39-3-rubber --t-end-us 20000 --exact -q \\
      -o toy.parquet")]
pub struct Args {
    /// Run description: a JSON file, `-` for stdin, or preset:NAME.
    config: String,
    /// Output Parquet file, or `-` for stdout. Written to a temporary name
    /// and renamed when complete.
    #[arg(short, long, value_name = "OUT")]
    output: String,
    /// Override t_end_us of the config.
    #[arg(long, value_name = "US", allow_negative_numbers = true)]
    t_end_us: Option<f64>,
    /// Override sample_every_us of the config.
    #[arg(long, value_name = "US", allow_negative_numbers = true)]
    sample_every_us: Option<f64>,
    /// Override dt_us of the config (a number or `auto`).
    #[arg(long, value_name = "US|auto", value_parser = time_step, allow_negative_numbers = true)]
    dt_us: Option<String>,
    /// Fail, writing nothing, when the energy error passes --energy-tolerance
    /// (otherwise it is a warning).
    #[arg(long)]
    strict: bool,
    /// Largest acceptable relative energy error |E − E₀|/E₀.
    #[arg(long, value_name = "REL", value_parser = super::positive,
          allow_negative_numbers = true,
          default_value_t = chain_sim::run::DEFAULT_ENERGY_TOLERANCE)]
    energy_tolerance: f64,
    /// Use the exact kernel (correctly rounded square roots): bit-identical
    /// trajectories on every machine, about half the speed of AVX-512.
    #[arg(long)]
    exact: bool,
    /// No progress bar and no summary line.
    #[arg(short, long)]
    quiet: bool,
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
    // A preset is no file; `-o` must not be the config file.
    let config = Some(&args.config).filter(|c| !c.starts_with("preset:"));
    chain_io::guard::check(config, [&args.output])?;
    let overrides = Overrides {
        t_end_us: args.t_end_us,
        sample_every_us: args.sample_every_us,
        dt_us: args.dt_us,
    };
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
