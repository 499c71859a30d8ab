//! The `chain-sim` command: a thin layer over the library that parses
//! arguments, dispatches to `cmd/NAME.rs`, and ends through
//! `chain_io::cli::main`: any error one line (`chain-sim: error: …`) and
//! exit status 1, a command-line mistake 2, a closed stdout pipe 0.

mod cmd;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "chain-sim",
    version,
    about = "Simulate 1D chains of Hertzian spheres between walls (no dissipation), velocity Verlet, Parquet trajectories",
    long_about = None,
    after_help = "\
Units: mm, µs, mg (1 GPa = 1 mg mm⁻¹ µs⁻²). CONFIG is a JSON run description:
a path, `-` for stdin, or preset:NAME (`chain-sim presets`). The trajectory's
format is in docs/data-contract.md; `chain-sim SUBCOMMAND --help` for more.

Examples:
  chain-sim presets
  chain-sim run preset:steel-n38-dw-19 --t-end-us 20000 -o dw19.parquet
  chain-sim run my-chain.json -o - | chain-analyze vmax - -o vmax.parquet
  chain-sim check my-chain.json
  chain-sim continue dw19.parquet --t-end-us 40000 -o dw19-longer.parquet
  chain-sim clock preset:homogeneous-n38-teflon
  chain-sim materials
  chain-sim kernels
  chain-sim schema > run.schema.json"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    Run(cmd::run::Args),
    Resume(cmd::resume::Args),
    Continue(cmd::continue_run::Args),
    Check(cmd::check::Args),
    Clock(cmd::clock::Args),
    Kernels(cmd::kernels::Args),
    Materials(cmd::materials::Args),
    Presets(cmd::presets::Args),
    Preset(cmd::preset::Args),
    Plan(cmd::plan::Args),
    Schema(cmd::schema::Args),
}

fn main() -> ExitCode {
    chain_io::cli::main("chain-sim", |cli: Cli| match cli.command {
        Command::Run(args) => cmd::run::run(args),
        Command::Resume(args) => cmd::resume::run(args),
        Command::Continue(args) => cmd::continue_run::run(args),
        Command::Check(args) => cmd::check::run(args),
        Command::Clock(args) => cmd::clock::run(args),
        Command::Kernels(args) => cmd::kernels::run(args),
        Command::Materials(args) => cmd::materials::run(args),
        Command::Presets(args) => cmd::presets::run(args),
        Command::Preset(args) => cmd::preset::run(args),
        Command::Plan(args) => cmd::plan::run(args),
        Command::Schema(args) => cmd::schema::run(args),
    })
}
