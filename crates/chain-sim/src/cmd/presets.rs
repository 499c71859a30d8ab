use std::path::PathBuf;

use chain_sim::{SimError, presets};

/// List the presets: the paper's systems, ready to run as preset:NAME.
#[derive(clap::Args)]
#[command(after_help = "\
The presets are built by chain-sim itself from the study's constants and
Table I (see `chain-sim preset NAME` for one of them as JSON). The files in
pipelines/presets/ are the same configs, written with --write-to; a test
checks that they match.

Examples:
  chain-sim presets
  chain-sim presets | grep sweep-
  chain-sim run preset:steel-n38-dw-19 --t-end-us 20000 -o dw19.parquet
  # Every preset as NAME.json (how pipelines/presets/ is made):
  chain-sim presets --write-to presets")]
pub struct Args {
    /// Write every preset to DIR/NAME.json (created if missing) instead of
    /// listing them; `*.json` files in DIR that are not presets are named
    /// in a warning and left alone.
    #[arg(long, value_name = "DIR")]
    write_to: Option<PathBuf>,
}

pub fn run(args: Args) -> Result<(), SimError> {
    if let Some(dir) = args.write_to {
        let (written, strangers) = presets::write_all(&dir)?;
        for path in strangers {
            eprintln!(
                "chain-sim: warning: {}: not a preset (left as it is)",
                path.display()
            );
        }
        eprintln!(
            "chain-sim: {} presets written to {}",
            written.len(),
            dir.display()
        );
        return Ok(());
    }
    let mut out = String::new();
    for preset in presets::all() {
        out += &format!("{:<36} {}\n", preset.name, preset.title());
    }
    super::print_out(&out)
}
