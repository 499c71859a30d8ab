use chain_sim::{SimError, presets};

/// List the presets: the paper's systems, ready to run as preset:NAME.
#[derive(clap::Args)]
#[command(after_help = "\
Examples:
  chain-sim presets
  chain-sim presets | grep fig5
  chain-sim run preset:fig1-steel-dw19 -o dw19.parquet")]
pub struct ListArgs {}

/// Print one preset's JSON (to copy and edit).
#[derive(clap::Args)]
#[command(after_help = "\
Examples:
  chain-sim preset fig9-toy-n39 > my-toy.json")]
pub struct ShowArgs {
    /// The preset's name (see `chain-sim presets`).
    name: String,
}

pub fn list(_: ListArgs) -> Result<(), SimError> {
    let mut out = String::new();
    for (name, json) in presets::PRESETS {
        let title = serde_json::from_str::<serde_json::Value>(json)
            .ok()
            .and_then(|v| v.get("name").and_then(|n| n.as_str()).map(str::to_owned))
            .unwrap_or_default();
        out += &format!("{name:<36} {title}\n");
    }
    super::print_out(&out)
}

pub fn show(args: ShowArgs) -> Result<(), SimError> {
    let json = presets::get(&args.name).ok_or_else(|| {
        SimError::Usage(format!(
            "no preset `{}`; known: {}",
            args.name,
            presets::names().join(", ")
        ))
    })?;
    super::print_out(json)
}
