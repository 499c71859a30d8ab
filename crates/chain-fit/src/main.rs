//! The `chain-fit` command: parses the command line, hands it to the
//! library (`src/cmd/NAME.rs` per subcommand) and ends through
//! `chain_io::cli::main`: any error one line on stderr, exit 0 (converged), 1 (bad input or a failed fit), 2 (bad command
//! line) or 3 (a fit ran but did not converge; its result is written).

mod cmd;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

const TOOL: &str = "chain-fit";
const EXIT_NOT_CONVERGED: u8 = 3;

const EXAMPLES: &str = "\
Examples:
  # Eq. (4) on the fastest grain's speed, straight from the simulator:
  chain-sim run my-chain.json -o - | chain-analyze vmax - -o - \\
      | chain-fit erfc - -o fit.json

  # the Maxwell-Boltzmann temperature of the last 10 % of a run (Fig. 6):
  chain-analyze velocities traj.parquet -o velocities.parquet
  chain-fit maxwell velocities.parquet --zero-mean -o mb.json

Every model has its own help with worked examples: chain-fit erfc --help.
The result (JSON, schema chain-fit/2) and the sweep table are described in
docs/fit.md.

Exit status: 0 converged; 1 bad input or failed fit (one line on stderr);
2 bad command line; 3 a fit did not converge (result still written).";

/// Fits the study's models (Eq. (4), power law, line, log-log quadratic,
/// Maxwell-Boltzmann, κ(t)'s tail) to chain-toolkit tables with argmin:
/// standard errors (jackknife over an ensemble's members), R², provenance.
#[derive(Debug, Parser)]
#[command(name = TOOL, version, after_help = EXAMPLES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    Erfc(cmd::erfc::Args),
    Powerlaw(cmd::powerlaw::Args),
    Line(cmd::line::Args),
    Quadratic(cmd::quadratic::Args),
    Maxwell(cmd::maxwell::Args),
    KappaTail(cmd::kappa_tail::Args),
    Collect(cmd::collect::Args),
}

fn main() -> ExitCode {
    chain_io::cli::main(TOOL, |cli: Cli| match cli.command {
        Command::Erfc(a) => cmd::erfc::run(a).map(fitted),
        Command::Powerlaw(a) => cmd::powerlaw::run(a).map(fitted),
        Command::Line(a) => cmd::line::run(a).map(fitted),
        Command::Quadratic(a) => cmd::quadratic::run(a).map(fitted),
        Command::Maxwell(a) => cmd::maxwell::run(a).map(fitted),
        Command::KappaTail(a) => cmd::kappa_tail::run(a).map(fitted),
        Command::Collect(a) => cmd::collect::run(a).map(|_| 0),
    })
}

/// Prints the notices of fits that did not converge; the exit status.
fn fitted(done: chain_fit::Done) -> u8 {
    for notice in &done.notices {
        chain_io::cli::warn(TOOL, notice);
    }
    if done.converged {
        0
    } else {
        EXIT_NOT_CONVERGED
    }
}
