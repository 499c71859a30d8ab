//! `chain-report`: parse the arguments, run, print one line on error.

use clap::Parser;

fn main() {
    let cli = chain_report::cli::Cli::parse();
    if let Err(e) = chain_report::cli::run(cli) {
        eprintln!("chain-report: error: {e}");
        std::process::exit(1);
    }
}
