//! The `chain-sim` command: a thin layer over the library that parses
//! arguments, calls it, and turns any error into one line and exit code 1.

mod cmd;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "chain-sim",
    version,
    about = "Simulate 1D chains of Hertzian spheres between walls (no dissipation), velocity Verlet, Parquet trajectories",
    long_about = None,
    after_help = "Examples:\n  chain-sim run preset:fig1-steel-dw19 -o dw19.parquet\n  chain-sim run my-chain.json -o - | chain-analyze vmax - -o vmax.parquet\n  chain-sim check my-chain.json\n  chain-sim presets\n  chain-sim materials\n\nUnits: mm, µs, mg (1 GPa = 1 mg mm⁻¹ µs⁻²). See docs/data-contract.md for the output."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    Run(cmd::run::Args),
    Check(cmd::check::Args),
    Materials(cmd::materials::Args),
    Presets(cmd::presets::ListArgs),
    Preset(cmd::presets::ShowArgs),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(args) => cmd::run::run(args),
        Command::Check(args) => cmd::check::run(args),
        Command::Materials(args) => cmd::materials::run(args),
        Command::Presets(args) => cmd::presets::list(args),
        Command::Preset(args) => cmd::presets::show(args),
    };
    if let Err(err) = result {
        eprintln!("chain-sim: error: {err}");
        std::process::exit(1);
    }
}
