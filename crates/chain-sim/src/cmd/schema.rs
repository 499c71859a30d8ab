use chain_sim::{SimError, schema};

/// Print the JSON Schema of a run description (for editors and validators).
#[derive(clap::Args)]
#[command(after_help = "\
The schema (JSON Schema 2020-12) is generated from the types the parser reads
configs into, so it takes exactly their keys: unknown keys are refused
(additionalProperties false), optional fields are marked, with their
defaults. What
depends on other fields (a kick's grain within the chain, the overlap bound,
a Table I slug) is checked by `chain-sim check`.

An editor completes and checks a config against it: save it once, then name
it in the config, \"$schema\": \"./run.schema.json\" (chain-sim ignores the
key), or map configs to it, in VS Code's settings.json:
  \"json.schemas\": [{\"fileMatch\": [\"*.chain.json\"],
                    \"url\": \"./run.schema.json\"}]

Examples:
  chain-sim schema > run.schema.json
  chain-sim schema | grep -c '\"description\"'")]
pub struct Args {}

pub fn run(_args: Args) -> Result<(), SimError> {
    let text =
        serde_json::to_string_pretty(&schema::run_description()).expect("a schema serialises");
    super::print_out(&(text + "\n"))
}
