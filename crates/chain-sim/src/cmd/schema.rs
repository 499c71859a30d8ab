use chain_sim::{SimError, schema};

/// Print the JSON Schema of a run description (for editors and validators).
#[derive(clap::Args)]
#[command(after_help = "\
The schema (JSON Schema 2020-12) is generated from the types the parser reads
configs into, so it takes exactly their keys: unknown keys are refused
(additionalProperties false), optional fields show their defaults. What
depends on other fields (a kick's grain within the chain, the overlap bound,
a Table I slug) is checked by `chain-sim check`.

An editor completes and checks a config against it: save it once, then in
VS Code's settings.json
  \"json.schemas\": [{\"fileMatch\": [\"*.chain.json\"], \"url\": \"./run.schema.json\"}]
or in the config itself \"$schema\": \"./run.schema.json\" (chain-sim refuses
the key: keep it to the editor's setting for files you run).

Examples:
  chain-sim schema > run.schema.json
  chain-sim schema | jq '.properties | keys'")]
pub struct Args {}

pub fn run(_args: Args) -> Result<(), SimError> {
    let text =
        serde_json::to_string_pretty(&schema::run_description()).expect("a schema serialises");
    super::print_out(&(text + "\n"))
}
