//! The `chain-fit` command: parses the command line, hands it to the
//! library (`src/cmd/NAME.rs` per subcommand), prints any error as one line
//! and exits 0 (converged), 1 (bad input or a failed fit), 2 (bad command
//! line) or 3 (a fit ran but did not converge; its result is written).

mod cmd;

use clap::error::ErrorKind;
use clap::{Parser, Subcommand};

const TOOL: &str = "chain-fit";
const EXIT_ERROR: i32 = 1;
const EXIT_USAGE: i32 = 2;
const EXIT_NOT_CONVERGED: i32 = 3;

const EXAMPLES: &str = "\
Examples:
  # Eq. (4) on the fastest grain's speed, straight from the simulator:
  chain-sim run my-chain.json -o - | chain-analyze vmax - -o - \\
      | chain-fit erfc - -o fit.json

  # the Maxwell-Boltzmann temperature of the last 10 % of a run (Fig. 6):
  chain-analyze velocities traj.parquet -o velocities.parquet
  chain-fit maxwell velocities.parquet --zero-mean -o mb.json

Every model has its own help with worked examples: chain-fit erfc --help.
The result (JSON, schema chain-fit/1) and the sweep table are described in
docs/fit.md.

Exit status: 0 converged; 1 bad input or failed fit (one line on stderr);
2 bad command line; 3 a fit did not converge (result still written).";

/// Fits the study's models (Eq. (4), power law, line, log-log quadratic,
/// Maxwell-Boltzmann) to chain-toolkit tables with argmin: standard
/// errors, R², provenance.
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
    Collect(cmd::collect::Args),
}

fn main() {
    let code = match Cli::try_parse() {
        Ok(cli) => run(cli),
        Err(e) => command_line_error(e),
    };
    std::process::exit(code);
}

fn run(cli: Cli) -> i32 {
    let result = match cli.command {
        Command::Erfc(a) => cmd::erfc::run(a).map(fitted),
        Command::Powerlaw(a) => cmd::powerlaw::run(a).map(fitted),
        Command::Line(a) => cmd::line::run(a).map(fitted),
        Command::Quadratic(a) => cmd::quadratic::run(a).map(fitted),
        Command::Maxwell(a) => cmd::maxwell::run(a).map(fitted),
        Command::Collect(a) => cmd::collect::run(a).map(|_| 0),
    };
    match result {
        Ok(code) => code,
        // `chain-fit … -o - | head`: the reader has all it wanted.
        Err(e) if e.is_broken_pipe() => 0,
        Err(e) => {
            eprintln!("{TOOL}: error: {e}");
            EXIT_ERROR
        }
    }
}

/// Prints the notices of fits that did not converge; the exit status.
fn fitted(done: chain_fit::Done) -> i32 {
    for notice in &done.notices {
        eprintln!("{TOOL}: warning: {notice}");
    }
    if done.converged {
        0
    } else {
        EXIT_NOT_CONVERGED
    }
}

/// `--help` and `--version` print and exit 0; a mistake is one line,
/// `chain-fit: error: …`, and exit status 2.
fn command_line_error(e: clap::Error) -> i32 {
    match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
            // A closed pipe (`chain-fit --help | head`) is not an error.
            let _ = e.print();
            0
        }
        ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            eprintln!(
                "{TOOL}: error: no subcommand: chain-fit erfc|powerlaw|line|quadratic|maxwell IN… \
                 or chain-fit collect ITEMS… (see {TOOL} --help)"
            );
            EXIT_USAGE
        }
        _ => {
            eprintln!(
                "{TOOL}: error: {} (see {TOOL} --help)",
                first_line(&e.render().to_string())
            );
            EXIT_USAGE
        }
    }
}

/// The first line of clap's message without its `error: `, with the
/// indented lines that complete it (the missing arguments of "the
/// following required arguments were not provided:").
fn first_line(message: &str) -> String {
    let mut lines = message.lines();
    let first = lines.next().unwrap_or_default();
    let mut out = first.strip_prefix("error: ").unwrap_or(first).to_owned();
    if out.ends_with(':') {
        let rest: Vec<&str> = lines
            .take_while(|l| l.starts_with("  "))
            .map(str::trim)
            .collect();
        out.push(' ');
        out.push_str(&rest.join(", "));
    }
    out
}
