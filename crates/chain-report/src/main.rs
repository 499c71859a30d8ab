//! The `chain-report` command: a thin layer over the library that parses
//! the arguments, runs one subcommand, and ends through
//! `chain_io::cli::main`: any error one short line on stderr
//! (`chain-report: error: …`, escaped and cut) and an exit status: 1 for a
//! file that is missing or wrong, 2 for a mistake on the command line.

mod cmd;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

const TOOL: &str = "chain-report";

#[derive(Parser)]
#[command(
    name = "chain-report",
    version,
    about = "Figures (PNG + SVG + provenance JSON) and the report page of the chain toolkit",
    long_about = "Draws the paper's figures from chain-analyze tables and chain-fit results.\n\
        Each figure subcommand writes STEM.png, STEM.svg and STEM.json (provenance) atomically.\n\
        Errors: one line on stderr naming the file and what was expected; exit status 1 (2 for usage).",
    after_help = "\
Each figure subcommand takes ITEMS: files, and tokens that arrange them (panel:TITLE, label:TEXT, \
series:TEXT, x:/y:/err:SPEC, fit:FILE.json, slope:B, table:FILE; see `chain-report SUB --help` and \
docs/report.md). Tables of points across runs for a fit come from `chain-fit collect`.

Examples:
  chain-analyze ke-density traj.parquet -o ke.parquet
  chain-report heatmap ke.parquet --label-from dw -o fig1
  chain-analyze vmax traj.parquet -o vmax.parquet
  chain-fit erfc vmax.parquet -o erfc.json
  chain-report series vmax.parquet fit:erfc.json -o fig3
  chain-report page --figures . --fits . -o index.html --expect fig1,fig3"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    Heatmap(cmd::heatmap::Args),
    Series(cmd::series::Args),
    Kappa(cmd::kappa::Args),
    Spectrum(cmd::spectrum::Args),
    Hist(cmd::hist::Args),
    Scatter(cmd::scatter::Args),
    Means(cmd::means::Args),
    Page(cmd::page::Args),
}

fn main() -> ExitCode {
    chain_io::cli::main(TOOL, |cli: Cli| match cli.command {
        Command::Heatmap(a) => cmd::heatmap::run(a),
        Command::Series(a) => cmd::series::run(a),
        Command::Kappa(a) => cmd::kappa::run(a),
        Command::Spectrum(a) => cmd::spectrum::run(a),
        Command::Hist(a) => cmd::hist::run(a),
        Command::Scatter(a) => cmd::scatter::run(a),
        Command::Means(a) => cmd::means::run(a),
        Command::Page(a) => cmd::page::run(a),
    })
}
