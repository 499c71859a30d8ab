use chain_sim::{RunOptions, SimError, continue_run};

/// Continue a finished run to a later end, into a new trajectory.
#[derive(clap::Args)]
#[command(after_help = "\
Rebuilds the run from the trajectory's own record (chain.run: the config as
given, the kernel, the members) with t_end_us moved to --t-end-us, puts back
every member's state at its last sample (displacements, velocities, wall
impulses, the energy dissipated and the drives' work), copies its samples
and integrates on. OUT is the trajectory one run to --t-end-us writes, sample
for sample and bit for bit on the same kernel; the input is left as it is
(OUT may not be it).

Examples:
  chain-sim run preset:steel-n38-dw-19 --t-end-us 2000 -q -o short.parquet
  chain-sim continue short.parquet --t-end-us 4000 -q -o longer.parquet
  chain-analyze vmax longer.parquet -o vmax.parquet")]
pub struct Args {
    /// The finished trajectory (Parquet from chain-sim run).
    input: String,
    /// The new end, µs (after the input's last sample).
    #[arg(long, value_name = "US", value_parser = super::positive, allow_hyphen_values = true)]
    t_end_us: f64,
    /// Output Parquet file, or `-` for stdout.
    #[arg(short, long, value_name = "OUT")]
    output: String,
    /// Fail, writing nothing, when the energy error passes --energy-tolerance.
    #[arg(long)]
    strict: bool,
    /// Largest acceptable relative energy error |E − E₀|/E₀.
    #[arg(long, value_name = "REL", value_parser = super::positive,
          allow_hyphen_values = true,
          default_value_t = chain_sim::DEFAULT_ENERGY_TOLERANCE)]
    energy_tolerance: f64,
    /// Threads that advance an ensemble (default: every CPU this process
    /// may use); the trajectory does not depend on it.
    #[arg(long, value_name = "T")]
    threads: Option<std::num::NonZeroUsize>,
    /// Start even past the sizes a run is refused at.
    #[arg(long)]
    allow_large: bool,
    /// No progress bar and no summary line.
    #[arg(short, long)]
    quiet: bool,
}

pub fn run(args: Args) -> Result<(), SimError> {
    chain_io::guard::check(Some(&args.input), [&args.output])?;
    let target = super::trajectory_target(&args.output)?;
    let options = RunOptions {
        strict: args.strict,
        energy_tolerance: args.energy_tolerance,
        progress: !args.quiet,
        allow_large: args.allow_large,
        threads: args.threads.map_or(0, usize::from),
        ..RunOptions::default()
    };
    let outcome = continue_run(&args.input, args.t_end_us, &target, &options)?;
    for w in &outcome.warnings {
        eprintln!("chain-sim: warning: {w}");
    }
    if !args.quiet {
        eprintln!("{}", outcome.summary_line(&args.output));
    }
    Ok(())
}
