use chain_sim::{Overrides, SimError, Simulation, load_config};

/// Check a run description and print what it resolves to, without running.
#[derive(clap::Args)]
#[command(after_help = "\
Prints the resolved chain as JSON: grains, contacts (D, a), the time step and
why, the number of steps and samples, the initial energy, `cost` (the plan
line, rows, disk, the memory a run holds and what this machine has
available) and `clock` (the clock factor against steel, null for a chain of
mixed grains). Exits non-zero with one line naming the field when the config
is wrong, or when building it would take more memory than this machine has
available (`chain-sim plan` prices such a run without building it).

Examples:
  chain-sim check my-chain.json
  chain-sim check preset:toy-n39-3-rubber | grep '\"dt_us\"'
  chain-sim check preset:homogeneous-n38-teflon | grep -A4 '\"clock\"'")]
pub struct Args {
    /// Run description: a JSON file, `-` for stdin, or preset:NAME.
    config: String,
}

pub fn run(args: Args) -> Result<(), SimError> {
    let loaded = load_config(&args.config, &Overrides::default())?;
    // Building it allocates every member's state: not past what this
    // machine has (one line instead of an abort).
    chain_sim::cost::refuse_past_memory(&loaded.config, None, false, true, &loaded.source)?;
    let sim = Simulation::new(&loaded.config, &loaded.source)?;
    let mut record =
        serde_json::to_value(sim.record(&loaded.config, loaded.as_given, &loaded.source))
            .expect("records serialise");
    // Nothing has run yet: the summary would only be zeros.
    if let Some(obj) = record.as_object_mut() {
        obj.remove("summary");
        obj.insert("steps".into(), serde_json::json!(sim.plan.steps()));
        obj.insert("samples".into(), serde_json::json!(sim.plan.samples));
        let cost = sim.cost();
        obj.insert(
            "cost".into(),
            serde_json::json!({
                "plan": cost.line(),
                "grain_steps": cost.grain_steps,
                "rows": cost.rows,
                "bytes_on_disk_estimate": cost.bytes,
                "memory_bytes_estimate": cost.memory,
                "memory_bytes_available": chain_sim::cost::available_memory().map(|(b, _)| b),
                "seconds_estimate": cost.seconds,
                "ns_per_grain_step_assumed": cost.ns_per_grain_step,
                "large": cost.is_large(),
            }),
        );
        if let Some(note) = &sim.plan.note {
            obj.insert("note".into(), serde_json::json!(note));
        }
    }
    super::print_out(&(serde_json::to_string_pretty(&record).expect("JSON") + "\n"))
}
