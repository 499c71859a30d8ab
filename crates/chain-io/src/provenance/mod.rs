//! Provenance carried in Parquet key-value metadata.
//!
//! Every file of the toolkit explains itself without its ancestors:
//!
//! * [`RUN_KEY`] (`chain.run`) holds the simulator's [`RunRecord`]: the
//!   config as given and everything resolved from it. Derived files carry
//!   it unchanged.
//! * [`STAGES_KEY`] (`chain.stages`) holds a JSON array of [`StageRecord`]s,
//!   one per stage after the simulator, oldest first. Each stage appends
//!   its own entry to what it read.
//! * [`ANALYSIS_RESULT_KEY`] (`chain.analyze.result`) holds an analysis'
//!   scalar results (the typed results are beside each table's contract in
//!   [`crate::tables`]).
//!
//! Numbers round-trip: serde_json is built with `float_roundtrip`, so every
//! f64 of a record reads back bit for bit.
//!
//! The records are split by job: `chain` holds the grains, contacts, walls
//! and kicks as resolved (and their compaction into runs), `run` the run
//! record around them, `check` the structural checks every reader relies
//! on, and `synthetic` the hand-built records of tests and examples. Every
//! item is re-exported here.

use serde::{Deserialize, Serialize};

mod chain;
mod check;
mod run;
mod synthetic;

pub use chain::{
    ContactKind, ContactRecord, DampingRecord, GrainRecord, KickRecord, LaterKickRecord,
    MaterialRecord, PrecompressionRecord, WallRecord, WallsRecord, compact_contacts,
    compact_grains,
};
pub use run::{
    ClockRecord, EnergyRecord, EngineRecord, EnsembleRecord, MemberRecord, RunRecord, RunSummary,
    TimeStepRecord,
};

/// Key of the simulator's run record (JSON).
pub const RUN_KEY: &str = "chain.run";
/// Key of the list of later stages (JSON array).
pub const STAGES_KEY: &str = "chain.stages";
/// Key of an analysis' scalar results (JSON object).
pub const ANALYSIS_RESULT_KEY: &str = "chain.analyze.result";

/// The largest kick speed a record may hold, mm/µs: chain-sim's
/// `MAX_KICK_MM_PER_US`, the most its configs accept.
pub const MAX_KICK_MM_PER_US: f64 = 1.0;

/// A tool and its version, as written into every output.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ToolInfo {
    /// The tool's name (`chain-sim`).
    pub name: String,
    /// Its version.
    pub version: String,
}

impl ToolInfo {
    /// A tool of `name` at `version`.
    pub fn new(name: &str, version: &str) -> Self {
        ToolInfo {
            name: name.to_owned(),
            version: version.to_owned(),
        }
    }
}

/// One stage after the simulator: which tool, with which parameters, on
/// which input.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageRecord {
    /// The tool that ran the stage.
    pub tool: ToolInfo,
    /// The subcommand or analysis, e.g. `vmax`.
    pub stage: String,
    /// The input it read (a path, or `-`).
    pub input: String,
    /// Its parameters, as JSON.
    pub parameters: serde_json::Value,
}

/// A synthetic record of N grains alternating between two masses, its
/// grains and contacts compacted as chain-sim writes them (the tests of
/// `chain` and `check` share it).
#[cfg(test)]
fn alternating(n: usize) -> RunRecord {
    let masses: Vec<f64> = (0..n).map(|i| [7.0, 2.0][i % 2]).collect();
    // Contacts alternate too (the walls differ from the grain contacts).
    let prefactors: Vec<f64> = (0..=n)
        .map(|k| match k {
            0 => 5.0,
            k if k == n => 6.0,
            k => [1.0, 3.0][k % 2],
        })
        .collect();
    let mut run = RunRecord::synthetic(&masses, &prefactors, 1.0);
    run.grains = compact_grains(&run.grains);
    run.contacts = compact_contacts(&run.contacts);
    run
}
