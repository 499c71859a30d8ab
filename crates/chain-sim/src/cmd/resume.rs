use std::path::PathBuf;

use chain_sim::{RunOptions, SimError, resume};

/// Finish a run that was stopped, from its checkpoint.
#[derive(clap::Args)]
#[command(after_help = "\
A run started with --checkpoint-every keeps OUT.checkpoint/ beside its output
OUT: the trajectory so far (in parts), every member's state at the last
checkpoint, and the config and options. `resume` rebuilds the run from that
folder, checks that it plans the same steps, and continues from the last
checkpoint; killed again, it can be resumed again. The finished OUT is
byte-identical to the file an uninterrupted run writes, and the folder is
removed. CHECKPOINT is the folder or OUT itself; OUT is written where the run
would have written it (the header holds its absolute path), whatever the
current folder.

One process at a time runs a checkpoint: a resume while the run (or another
resume) still runs fails with `... is being run by process P` and changes
nothing. A folder is resumed, and its files removed, only when its marker
holds the id of its header (a checkpoint.json copied elsewhere is refused);
even then only the files the run wrote are removed, never another file or
folder put there.

Examples:
  chain-sim run my-chain.json --checkpoint-every 100 -q -o ck.parquet
  # (killed, or not: a finished run leaves no folder to resume)
  chain-sim run my-chain.json --checkpoint-every 100 -q -o ck2.parquet \\
      & sleep 0.05; kill -9 $! || true; wait
  test -e ck2.parquet || chain-sim resume ck2.parquet -q")]
pub struct Args {
    /// The checkpoint folder (OUT.checkpoint) or the output file OUT.
    checkpoint: PathBuf,
    /// Fail, writing nothing, when the energy error passes --energy-tolerance.
    #[arg(long)]
    strict: bool,
    /// Largest acceptable relative energy error |E − E₀|/E₀.
    #[arg(long, value_name = "REL", value_parser = super::positive,
          allow_hyphen_values = true,
          default_value_t = chain_sim::DEFAULT_ENERGY_TOLERANCE)]
    energy_tolerance: f64,
    /// Start even past the memory this machine has available (a run started
    /// with --allow-large resumes with it).
    #[arg(long)]
    allow_large: bool,
    /// No progress bar and no summary line.
    #[arg(short, long)]
    quiet: bool,
}

pub fn run(args: Args) -> Result<(), SimError> {
    let options = RunOptions {
        strict: args.strict,
        energy_tolerance: args.energy_tolerance,
        progress: !args.quiet,
        allow_large: args.allow_large,
        ..RunOptions::default()
    };
    let outcome = resume(&args.checkpoint, &options)?;
    for w in &outcome.warnings {
        chain_io::cli::warn("chain-sim", w);
    }
    if !args.quiet {
        eprintln!(
            "{}",
            outcome.summary_line(&args.checkpoint.display().to_string())
        );
    }
    Ok(())
}
