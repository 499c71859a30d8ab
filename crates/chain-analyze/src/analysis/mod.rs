//! What every analysis shares: the [`Analysis`] trait, the run context
//! (chain, reference energy, time span), time ranges, and the driver that
//! streams a trajectory through an analysis into a Parquet table.
//!
//! The driver owns the plumbing: it drains the analysis' row buffer
//! ([`RowBuffer`], the table contract's `Rows`) every [`BATCH_ROWS`] rows,
//! so memory stays bounded whatever the file size, and stores the typed
//! results under [`ANALYSIS_RESULT_KEY`](chain_io::ANALYSIS_RESULT_KEY).
//!
//! Its parts: [`MemberState`] and [`PerMember`], the member-by-member form
//! most analyses take (`per_member`); [`Context`], what the run record says
//! before any sample (`context`); [`RangeSpec`] and [`TimeRange`], the time
//! ranges (`range`); and the driver, [`run_to_table`] and its kin
//! (`driver`).

use chain_io::{Frame, RowBuffer};
use serde::Serialize;

use crate::error::Result;

mod context;
mod driver;
mod per_member;
mod range;

pub use context::{Context, MemberInfo, RefEnergy};
pub use driver::{
    check_input, result_json, run_in_memory, run_to_table, stage_record, stream, tool,
};
pub use per_member::{MemberState, PerMember};
pub use range::{RangeSpec, TimeRange};

/// Rows an analysis buffers before the driver writes them out.
pub const BATCH_ROWS: usize = 1 << 16;

/// Which trajectory columns an analysis reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Needs {
    /// The positions (`x_mm`); without them the reader skips that column.
    pub x: bool,
    /// The velocities (`v_mm_per_us`).
    pub v: bool,
}

/// A streaming analysis: frames go in one at a time, in order; rows collect
/// in its table's buffer, which the driver drains; typed results come out
/// at the end.
pub trait Analysis {
    /// Its result object, `chain_io::tables::NAME::Results`.
    type Results: Serialize;
    /// The analysis' name on the command line (`vmax`, `energy`, …).
    fn name(&self) -> &'static str;
    /// The columns it reads.
    fn needs(&self) -> Needs;
    /// Whether it can read an energy series (K and V per member and
    /// sample, no grains: `chain-sim run --energies-only`) to the same
    /// result, taking K and E from [`Frame::kinetic`] and [`Frame::energy`].
    fn reads_energy_series(&self) -> bool {
        false
    }
    /// Its parameters as resolved, for the provenance record.
    fn parameters(&self) -> serde_json::Value;
    /// One sample of the chain.
    fn push(&mut self, frame: &Frame<'_>) -> Result<()>;
    /// Its output rows so far (also what fixes the output's schema).
    fn rows(&mut self) -> &mut dyn RowBuffer;
    /// What the run record says of the members once the run has ended
    /// (each one's energy error and wall impulses), for an analysis built
    /// from the record at the run's start, beside the run in its own
    /// process (`chain-sim run --analyze`); called before
    /// [`Analysis::finish`]. Built from a file's record, an analysis has it
    /// already. Those that copy nothing of it keep the default.
    fn run_ended(&mut self, _members: &[MemberInfo]) {}
    /// Called after the last frame: computes the results (and any rows
    /// that only exist at the end, such as a histogram).
    fn finish(&mut self) -> Result<Self::Results>;
}
