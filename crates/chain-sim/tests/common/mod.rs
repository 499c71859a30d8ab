//! What the physics tests of chain-sim share: a config from JSON, a run
//! to its end, the mass of the grain they kick.

use chain_sim::{RunConfig, Simulation};

/// The config `json`, parsed (a test's own JSON: it must be valid).
pub fn config(json: &str) -> RunConfig {
    RunConfig::from_json(json, "test").unwrap()
}

/// Every sample of `sim`, to the end.
pub fn run_to_end(sim: &mut Simulation) {
    while sim.has_next() {
        sim.advance_to_next_sample("test").unwrap();
    }
}

/// The mass of a 6 mm stainless-steel grain, as the simulator has it.
pub fn grain_mass() -> f64 {
    let cfg = config(
        r#"{"grains": [{"count": 1, "radius_mm": 6.0, "material": "stainless-steel"}],
            "walls": {"left": {"free": true}, "right": {"free": true}}, "t_end_us": 1.0, "sample_every_us": 1.0}"#,
    );
    Simulation::new(&cfg, "test")
        .unwrap()
        .chain
        .physics()
        .masses()[0]
}
