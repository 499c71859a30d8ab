use std::io::Write;

use crate::{Error, Result};
use crate::{SummaryOptions, summarize};
use chain_io::{OutputTarget, TrajectoryReader};

/// Headline numbers as JSON: energy error, ⟨K⟩/E, κ at the end, contacts, wall forces.
#[derive(clap::Args)]
#[command(after_help = "\
One pass over the trajectory computing the results of energy, fluctuation
(--tau-us), contacts and impulse (over the range options, default the last
10 % of the run), printed as one JSON object with the file's provenance
(chain.run, chain.stages); docs/analyses.md describes every field.

Examples:
  chain-analyze summary traj.parquet

  # The last half of the run, to a file:
  chain-analyze summary traj.parquet --last-fraction 0.5 -o summary.json

  # One number in a shell pipeline:
  chain-analyze summary traj.parquet | grep kappa_final")]
pub struct Args {
    /// The trajectory (Parquet from chain-sim), `-` for stdin.
    #[arg(value_name = "IN")]
    input: String,
    /// The JSON output, `-` for stdout.
    #[arg(short = 'o', long = "output", default_value = "-", value_name = "OUT")]
    output: String,
    #[command(flatten)]
    range: super::Range,
    /// Window length τ of the fluctuation, µs.
    #[arg(
        long,
        default_value_t = 100.0,
        value_name = "TAU",
        allow_negative_numbers = true
    )]
    tau_us: f64,
}

pub fn run(args: Args) -> Result<()> {
    chain_io::guard::check([&args.input], [&args.output])?;
    let reader = TrajectoryReader::open(&args.input)?;
    reader.require_grains("summary")?;
    let opts = SummaryOptions {
        tau_us: args.tau_us,
        range: args.range.spec(super::LAST_TENTH),
    };
    let report = summarize(reader, &opts)?;
    let mut out = OutputTarget::parse(&args.output).open()?;
    let text = serde_json::to_string_pretty(&report).expect("the report serialises");
    writeln!(out, "{text}").map_err(|source| Error::Write {
        path: args.output.clone(),
        source,
    })?;
    out.commit()?;
    Ok(())
}
