//! `chain-fit MODEL IN… -o OUT`: see `chain-fit --help`.

fn main() {
    std::process::exit(chain_fit::cli::main());
}
