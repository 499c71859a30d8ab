use crate::Result;
use crate::ensemble::reduce;
use chain_io::OutputTarget;

/// Mean, standard deviation and standard error over the members of a per-member table.
#[derive(clap::Args)]
#[command(after_help = "\
Reads a per-member table of chain-analyze (vmax, energy, fluctuation,
contacts, impulse, ke-density, spectrum, velocities --per-member), sorted by
its key (every column before `member`: t_us; window, t_start_us, t_end_us;
t_us, grain; …), then member, and writes one row per key value: the key
columns, `members` (K) and, for every numeric column C after `member`,
C_mean, C_std (ddof = 1) and C_sem = C_std/√K over the members. Streaming:
one key's K rows at a time. A key missing a member, members out of order or
twice, or keys out of order are an error naming the row, and no output
appears. chain.run and chain.analyze.result are carried from the input; the
reduction's own result is chain.ensemble.result (docs/analyses.md).

Examples:
  # |v_max|(t) of 8 realisations, then its mean, std and sem at every sample:
  chain-sim run my-chain.json --members 8 -q -o ens.parquet
  chain-analyze vmax ens.parquet -o vmax-ens.parquet
  chain-analyze ensemble vmax-ens.parquet -o vmax-mean.parquet

  # κ(t) over 4 members, in a pipe from the simulator:
  chain-sim run my-chain.json --members 4 -q -o - \\
      | chain-analyze fluctuation - -o - \\
      | chain-analyze ensemble - -o kappa-mean.parquet")]
pub struct Args {
    /// The per-member table (Parquet from chain-analyze), `-` for stdin.
    #[arg(value_name = "TABLE")]
    input: String,
    /// The output table, `-` for stdout (written only when complete).
    #[arg(short = 'o', long = "output", value_name = "OUT")]
    output: String,
}

pub fn run(args: Args) -> Result<()> {
    reduce(&args.input, &OutputTarget::parse(&args.output)).map(|_| ())
}
