//! Tests of sweep plans, by subject: `expand` (reading and expanding a
//! sweep, its mistakes), `shards` (make rules and member shards), `costs`
//! (calibration, estimates, the report), `pointers` (grids of JSON
//! pointers).

use super::*;
use crate::error::SimError;

mod costs;
mod expand;
mod pointers;
mod shards;

fn sweep(text: &str) -> Result<Sweep, SimError> {
    parse(text, "s.json")
}

fn whole(s: &Sweep) -> Vec<Part<'_>> {
    parts(s, &Sizing::default()).expect("few parts")
}

/// The paper's literal step, 1 s: 10^11 steps.
const LONG: &str = r#"{"groups": [{"presets": ["steel-n38-dw-19"],
    "overrides": {"dt_us": 1e-5}, "members": 32, "seeds": 1, "analyses": ["vmax", "energy"]}]}"#;

fn ids(parts: &[Part]) -> Vec<String> {
    parts.iter().map(|p| p.id()).collect()
}
