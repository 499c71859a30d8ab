use chain_sim::{SimError, presets};

/// Print one preset's JSON (to copy and edit).
#[derive(clap::Args)]
#[command(after_help = "\
Prints the config as JSON, as pipelines/presets/NAME.json holds it: a starting
point for a run description of your own.

Examples:
  chain-sim preset toy-n39-3-rubber > my-toy.json
  chain-sim check my-toy.json")]
pub struct Args {
    /// The preset's name (see `chain-sim presets`).
    name: String,
}

pub fn run(args: Args) -> Result<(), SimError> {
    let preset = presets::get(&args.name).ok_or_else(|| {
        SimError::Usage(format!(
            "no preset `{}`; `chain-sim presets` lists the {}",
            chain_io::clip(&args.name),
            presets::names().len()
        ))
    })?;
    super::print_out(&preset.json())
}
