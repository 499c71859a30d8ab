//! The member-by-member form of an analysis: [`MemberState`], one
//! member's running state, and [`PerMember`], which holds one per member
//! slot, routes every frame to its member and combines their results into
//! one member's object or the ensemble's.

use chain_io::tables::{AnyResults, EnsembleResults};
use chain_io::{Frame, RowBuffer};
use serde::Serialize;
use serde::de::DeserializeOwned;

use super::{Analysis, Context, MemberInfo, Needs};
use crate::error::{Error, Result};

/// One member's share of a per-member analysis: its running state, fed
/// that member's frames in time order. [`PerMember`] holds one per member
/// slot, routes every frame to its member's state, and lends all of them
/// the one row buffer of the table, so rows follow the frames (time, then
/// member) in large batches.
pub trait MemberState: Sized {
    /// The table's row buffer (`chain_io::tables::NAME::Rows`).
    type Rows: RowBuffer + Default;
    /// One member's result object (`chain_io::tables::NAME::Results`).
    type Results: Serialize + DeserializeOwned;
    /// What the analysis pools over the members (`()` where it pools
    /// nothing).
    type Pooled: Serialize + DeserializeOwned;
    /// Whether [`MemberState::end_sample`] must run once every member of a
    /// sample has been pushed (for tables keyed below the sample, such as
    /// `ke-density`'s time and grain).
    const ENDS_SAMPLES: bool = false;

    /// The analysis' name on the command line, as [`Analysis::name`].
    fn name(&self) -> &'static str;
    /// The columns it reads, as [`Analysis::needs`].
    fn needs(&self) -> Needs;
    /// As [`Analysis::reads_energy_series`].
    fn reads_energy_series(&self) -> bool {
        false
    }
    /// Its parameters as resolved, for the provenance record.
    fn parameters(&self) -> serde_json::Value;
    /// The state of `member` in slot `slot`, from this prototype (which
    /// holds the options) and what the run record says of the member
    /// (`None` when the analysis was built without a context).
    fn for_member(&self, slot: usize, member: u32, info: Option<&MemberInfo>) -> Result<Self>;
    /// What the run record says of this member once the run has ended
    /// ([`Analysis::run_ended`]); the default copies nothing.
    fn run_ended(&mut self, _info: &MemberInfo) {}
    /// One sample of this member.
    fn push(&mut self, frame: &Frame<'_>, rows: &mut Self::Rows) -> Result<()>;
    /// After the last member of a sample (only if `ENDS_SAMPLES`).
    fn end_sample(_states: &mut [Self], _rows: &mut Self::Rows) {}
    /// This member's results after its last frame (and any rows that only
    /// exist at the end).
    fn finish(&mut self, rows: &mut Self::Rows) -> Result<Self::Results>;
    /// Every member's results, in slot order. The default finishes the
    /// members one after another; tables keyed by something other than time
    /// (a spectrum's `k`) interleave the members' final rows.
    fn finish_all(states: &mut [Self], rows: &mut Self::Rows) -> Result<Vec<Self::Results>> {
        states.iter_mut().map(|s| s.finish(rows)).collect()
    }
    /// What is pooled over the members (called after `finish_all`, for
    /// K > 1 only).
    fn pooled(_states: &[Self]) -> Option<Self::Pooled> {
        None
    }
}

/// A per-member analysis over an ensemble (or one member): one
/// [`MemberState`] per member slot, frames routed by `frame.slot`, one row
/// buffer for all. Memory: K states, whatever the run length.
///
/// Results: for one member exactly that member's object; for K > 1 the
/// ensemble object ([`EnsembleResults`]: the mean over the members in the
/// same fields, `members`, `per_member`, `across_members`, and `pooled`
/// where the analysis pools).
pub struct PerMember<S: MemberState> {
    proto: S,
    input: String,
    infos: Vec<MemberInfo>,
    states: Vec<S>,
    ids: Vec<u32>,
    rows: S::Rows,
    sample: Option<u64>,
}

impl<S: MemberState> PerMember<S> {
    /// The analysis whose options `proto` holds, over the members of `ctx`
    /// ([`Context::members`]); `None` for analyses that need nothing of the
    /// run record (then any members are taken as they come).
    pub fn from_proto(proto: S, ctx: Option<&Context>) -> Self {
        PerMember {
            proto,
            input: ctx.map_or_else(|| "-".to_owned(), |c| c.input.clone()),
            infos: ctx.map(|c| c.members.clone()).unwrap_or_default(),
            states: Vec::new(),
            ids: Vec::new(),
            rows: S::Rows::default(),
            sample: None,
        }
    }

    /// The prototype (the options), before any frame.
    pub fn proto_mut(&mut self) -> &mut S {
        &mut self.proto
    }

    /// The members' states so far, in slot order.
    pub fn states(&self) -> &[S] {
        &self.states
    }

    fn spawn(&mut self, slot: usize, member: u32) -> Result<()> {
        if slot != self.states.len() {
            return Err(Error::Input {
                path: self.input.clone(),
                problem: format!(
                    "a frame of member slot {slot} came before slot {}: frames must come in \
                     (time, member) order",
                    self.states.len()
                ),
            });
        }
        let info = if self.infos.is_empty() {
            None
        } else {
            let info = self.infos.get(slot).ok_or_else(|| Error::Input {
                path: self.input.clone(),
                problem: format!(
                    "a frame of member {member} in slot {slot}, but the run record lists {} \
                     member(s)",
                    self.infos.len()
                ),
            })?;
            if info.member != member {
                return Err(Error::Input {
                    path: self.input.clone(),
                    problem: format!(
                        "slot {slot} holds member {member}, but the run record lists member {} \
                         there",
                        info.member
                    ),
                });
            }
            Some(info)
        };
        let state = self.proto.for_member(slot, member, info)?;
        self.states.push(state);
        self.ids.push(member);
        Ok(())
    }

    /// Pushes a frame to its member's state.
    #[inline]
    pub fn push_frame(&mut self, frame: &Frame<'_>) -> Result<()> {
        if S::ENDS_SAMPLES && self.sample != Some(frame.index) {
            if self.sample.is_some() {
                S::end_sample(&mut self.states, &mut self.rows);
            }
            self.sample = Some(frame.index);
        }
        if frame.slot >= self.states.len() {
            self.spawn(frame.slot, frame.member)?;
        }
        self.states[frame.slot].push(frame, &mut self.rows)
    }

    /// Finishes every member and combines their results.
    pub fn finish_members(&mut self) -> Result<AnyResults<S::Results, S::Pooled>> {
        if S::ENDS_SAMPLES && self.sample.take().is_some() {
            S::end_sample(&mut self.states, &mut self.rows);
        }
        if self.states.is_empty() {
            // No frame at all: one member, the record's first (or member 0).
            let member = self.infos.first().map_or(0, |i| i.member);
            self.spawn(0, member)?;
        }
        let mut results = S::finish_all(&mut self.states, &mut self.rows)?;
        if results.len() == 1 {
            return Ok(AnyResults::One(results.pop().expect("one result")));
        }
        let pooled = S::pooled(&self.states);
        let members = self.ids.iter().copied().zip(results).collect();
        EnsembleResults::of(members, pooled)
            .map(AnyResults::Ensemble)
            .map_err(|problem| Error::Input {
                path: self.input.clone(),
                problem,
            })
    }
}

impl<S: MemberState> Analysis for PerMember<S> {
    type Results = AnyResults<S::Results, S::Pooled>;

    fn name(&self) -> &'static str {
        self.proto.name()
    }
    fn needs(&self) -> Needs {
        self.proto.needs()
    }
    fn reads_energy_series(&self) -> bool {
        self.proto.reads_energy_series()
    }
    fn parameters(&self) -> serde_json::Value {
        self.proto.parameters()
    }
    #[inline]
    fn push(&mut self, frame: &Frame<'_>) -> Result<()> {
        self.push_frame(frame)
    }
    fn rows(&mut self) -> &mut dyn RowBuffer {
        &mut self.rows
    }
    fn run_ended(&mut self, members: &[MemberInfo]) {
        if self.infos.is_empty() {
            // Built without a record: it copies nothing of one.
            return;
        }
        for (state, info) in self.states.iter_mut().zip(members) {
            state.run_ended(info);
        }
        self.infos = members.to_vec();
    }
    fn finish(&mut self) -> Result<Self::Results> {
        self.finish_members()
    }
}
