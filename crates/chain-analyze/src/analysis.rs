//! What every analysis shares: the [`Analysis`] trait, the run context
//! (chain, reference energy, time span), time ranges, and the driver that
//! streams a trajectory through an analysis into a Parquet table.
//!
//! The driver owns the plumbing: it drains the analysis' row buffer
//! ([`RowBuffer`], the table contract's `Rows`) every [`BATCH_ROWS`] rows,
//! so memory stays bounded whatever the file size, and stores the typed
//! results under [`ANALYSIS_RESULT_KEY`].

use arrow_array::RecordBatch;
use chain_io::tables::{AnyResults, EnsembleResults};
use chain_io::{
    ANALYSIS_RESULT_KEY, Frame, OutputTarget, RowBuffer, RunRecord, StageRecord, TableWriter,
    ToolInfo, derived_properties,
};
use chain_physics::Chain;
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::error::{Error, Result};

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
    /// Its parameters as resolved, for the provenance record.
    fn parameters(&self) -> serde_json::Value;
    /// One sample of the chain.
    fn push(&mut self, frame: &Frame<'_>) -> Result<()>;
    /// Its output rows so far (also what fixes the output's schema).
    fn rows(&mut self) -> &mut dyn RowBuffer;
    /// Called after the last frame: computes the results (and any rows
    /// that only exist at the end, such as a histogram).
    fn finish(&mut self) -> Result<Self::Results>;
}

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
    /// Its parameters as resolved, for the provenance record.
    fn parameters(&self) -> serde_json::Value;
    /// The state of `member` in slot `slot`, from this prototype (which
    /// holds the options) and what the run record says of the member
    /// (`None` when the analysis was built without a context).
    fn for_member(&self, slot: usize, member: u32, info: Option<&MemberInfo>) -> Result<Self>;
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
            // No frame at all: one member, as before ensembles.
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
    fn finish(&mut self) -> Result<Self::Results> {
        self.finish_members()
    }
}

/// What the run record says of one member of the file (for a run without
/// an ensemble: member 0, from `chain.run.initial_energy` and `summary`;
/// for an ensemble: `chain.run.ensemble.per_member`).
#[derive(Debug, Clone, PartialEq)]
pub struct MemberInfo {
    /// The member's number as the simulator gave it (0 for a single run).
    pub member: u32,
    /// The member's simulated E(0) if recorded (> 0), else `None`: then its
    /// first sample's K + V is its reference energy.
    pub recorded_energy: Option<f64>,
    /// The kinetic energy the initial state puts in: the kicks' Σ m v²/2,
    /// times (1 + ε) for a perturbed member m ≥ 1 (the perturbation adds
    /// exactly ε × the kick energy, orthogonal to the kick).
    pub kick_energy: f64,
    /// The simulator's max |E − E(0)|/E(0) of this member.
    pub reported_max_rel_energy_error: f64,
    /// The simulator's exact (left, right) wall impulses of this member.
    pub reported_impulse: (f64, f64),
}

/// What the analyses know about a run before reading any sample.
#[derive(Debug, Clone)]
pub struct Context {
    /// The input's name for messages (`-` for stdin).
    pub input: String,
    /// The chain of the run record: masses, contact laws, walls, drives.
    pub chain: Chain,
    /// The first member's E(0) if recorded (> 0), else `None` (see
    /// [`MemberInfo::recorded_energy`]).
    pub recorded_energy: Option<f64>,
    /// Energy of the initial kicks, Σ m_g v_g²/2 (0 if there are none).
    pub kick_energy: f64,
    /// First sample time of the run, µs (0 by the contract).
    pub t_first_us: f64,
    /// Last sample time of the run, µs.
    pub t_last_us: f64,
    /// The interval between samples, µs (0 when the record has none).
    pub sample_every_us: f64,
    /// Samples in the file, per member.
    pub samples: u64,
    /// The members of the file, in file order (their slots).
    pub members: Vec<MemberInfo>,
    /// The times of the kicks after the start (`chain.run.later_kicks`),
    /// in order: sample times, where the chain's energy changes.
    pub later_kick_times_us: Vec<f64>,
}

impl Context {
    /// Refuses a chain with power-law contacts, damping, gravity or moved
    /// walls for an analysis that applies the plain Hertz law itself
    /// (`what` names it): it would be silently wrong.
    pub fn require_hertz(&self, what: &str) -> crate::error::Result<()> {
        self.require_plain(what)?;
        if self.chain.is_hertz() {
            return Ok(());
        }
        let p = (0..=self.chain.len())
            .map(|k| self.chain.law(k).exponent)
            .find(|&p| p != chain_physics::power_law::HERTZ_EXPONENT)
            .unwrap_or(f64::NAN);
        Err(crate::error::Error::input(
            &self.input,
            format!("{what} assumes Hertz contacts (p = 3/2); this run has contacts with p = {p}"),
        ))
    }

    /// An error naming `what` when the run has damping, gravity or walls
    /// moved in by a static load, which the analysis does not model.
    pub fn require_plain(&self, what: &str) -> crate::error::Result<()> {
        if self.chain.is_plain() {
            return Ok(());
        }
        Err(crate::error::Error::input(
            &self.input,
            format!(
                "{what} does not model this run's {}",
                self.chain.beyond_plain()
            ),
        ))
    }

    /// From a run record and the number of samples in the file. The time
    /// span is `[0, (samples − 1)·sample_every_us]` (the contract: samples at
    /// every multiple of `sample_every_us` from 0, the last at or before
    /// `t_end_us`); a record without a sample interval gets `[0, t_end_us]`.
    pub fn new(input: &str, run: &RunRecord, samples: u64) -> Context {
        let chain = run.chain();
        let kick_energy: f64 = run
            .kicks
            .iter()
            .filter_map(|k| {
                let i = k.grain as usize;
                (1..=chain.len())
                    .contains(&i)
                    .then(|| 0.5 * chain.masses()[i - 1] * k.v_mm_per_us * k.v_mm_per_us)
            })
            .sum();
        let recorded = |e0: f64| (e0.is_finite() && e0 > 0.0).then_some(e0);
        let members = match &run.ensemble {
            None => vec![MemberInfo {
                member: 0,
                recorded_energy: recorded(run.initial_energy.total_mg_mm2_per_us2),
                kick_energy,
                reported_max_rel_energy_error: run.summary.max_rel_energy_error,
                reported_impulse: (
                    run.summary.wall_impulse_left_mg_mm_per_us,
                    run.summary.wall_impulse_right_mg_mm_per_us,
                ),
            }],
            Some(e) => e
                .per_member
                .iter()
                .map(|m| MemberInfo {
                    member: m.member,
                    recorded_energy: recorded(m.initial_energy_mg_mm2_per_us2),
                    kick_energy: if m.member == 0 {
                        kick_energy
                    } else {
                        kick_energy * (1.0 + e.perturbation)
                    },
                    reported_max_rel_energy_error: m.max_rel_energy_error,
                    reported_impulse: (
                        m.wall_impulse_left_mg_mm_per_us,
                        m.wall_impulse_right_mg_mm_per_us,
                    ),
                })
                .collect(),
        };
        let t_last_us = if run.sample_every_us > 0.0 && samples > 0 {
            (samples - 1) as f64 * run.sample_every_us
        } else {
            run.t_end_us
        };
        Context {
            input: input.to_owned(),
            chain,
            recorded_energy: members[0].recorded_energy,
            kick_energy,
            t_first_us: 0.0,
            t_last_us,
            sample_every_us: run.sample_every_us,
            samples,
            members,
            later_kick_times_us: run.later_kicks.iter().map(|k| k.at_us).collect(),
        }
    }

    /// Whether some member's reference energy must be computed from its
    /// first sample (which then needs `x` as well as `v`).
    pub fn needs_first_sample_energy(&self) -> bool {
        self.members.iter().any(|m| m.recorded_energy.is_none())
    }

    /// Members in the file (K).
    pub fn member_count(&self) -> usize {
        self.members.len()
    }
}

/// The reference energy E_ref of one member: its recorded E(0), or K + V of
/// its first sample. Resolved on the first frame.
#[derive(Debug, Clone, Copy)]
pub struct RefEnergy {
    value: Option<f64>,
    /// Whether E = 0 at the first sample is a chain at rest until a later
    /// kick, rather than an error.
    rest_ok: bool,
}

impl RefEnergy {
    /// `recorded`: the member's [`MemberInfo::recorded_energy`].
    pub fn new(recorded: Option<f64>) -> Self {
        RefEnergy {
            value: recorded,
            rest_ok: false,
        }
    }

    /// As [`RefEnergy::new`], taking E = 0 at the first sample when
    /// `rest_ok` (a chain at rest until a later kick).
    pub fn allowing_rest(mut self, rest_ok: bool) -> Self {
        self.rest_ok = rest_ok;
        self
    }

    /// E_ref, computing it from `frame` if not yet known.
    #[inline]
    pub fn get(&mut self, chain: &Chain, frame: &Frame<'_>, input: &str) -> Result<f64> {
        if let Some(e) = self.value {
            return Ok(e);
        }
        if frame.x_mm.is_empty() || frame.v_mm_per_us.is_empty() {
            return Err(Error::input(
                input,
                "no recorded initial energy and the first sample was read without positions",
            ));
        }
        let e = chain.energy(frame.x_mm, frame.v_mm_per_us);
        // A chain driven from rest starts with E = 0.
        let at_rest = e == 0.0 && (self.rest_ok || !chain.drives().is_empty());
        if !(e.is_finite() && (e > 0.0 || at_rest)) {
            return Err(Error::input(
                input,
                format!(
                    "the reference energy (first sample's K + V) is {e}; expected a positive number"
                ),
            ));
        }
        self.value = Some(e);
        Ok(e)
    }

    pub fn value(&self) -> Option<f64> {
        self.value
    }
}

/// How a time range was asked for on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RangeSpec {
    /// Every sample.
    Whole,
    /// The last fraction of the run: `[t_end − f·t_end, t_end]`.
    LastFraction(f64),
    /// Inclusive bounds; a missing one is the run's own end.
    Between {
        /// The first time, µs (`--from-us`).
        from_us: Option<f64>,
        /// The last time, µs (`--to-us`).
        to_us: Option<f64>,
    },
}

/// A resolved, non-empty, inclusive time range inside the run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TimeRange {
    /// The first time inside, µs.
    pub from_us: f64,
    /// The last time inside, µs.
    pub to_us: f64,
}

impl TimeRange {
    /// Whether sample time `t` is inside (with a rounding margin).
    #[inline]
    pub fn contains(&self, t: f64) -> bool {
        let eps = 1e-9 * (1.0 + t.abs());
        t >= self.from_us - eps && t <= self.to_us + eps
    }
}

impl RangeSpec {
    /// Checks the range against the run's span; an error names the input.
    pub fn resolve(&self, ctx: &Context) -> Result<TimeRange> {
        let (t0, t1) = (ctx.t_first_us, ctx.t_last_us);
        let (from, to) = match *self {
            RangeSpec::Whole => (t0, t1),
            RangeSpec::LastFraction(f) => {
                if !(f > 0.0 && f <= 1.0) {
                    return Err(Error::option(
                        "--last-fraction",
                        format!("{f:?}: expected a number in (0, 1]"),
                    ));
                }
                (t1 - f * (t1 - t0), t1)
            }
            RangeSpec::Between { from_us, to_us } => (from_us.unwrap_or(t0), to_us.unwrap_or(t1)),
        };
        if !(from.is_finite() && to.is_finite()) || from > to {
            return Err(Error::input(
                &ctx.input,
                format!("time range {from:?} to {to:?} µs is empty or reversed"),
            ));
        }
        let eps = 1e-9 * (1.0 + t1.abs());
        if from < t0 - eps || to > t1 + eps {
            return Err(Error::input(
                &ctx.input,
                format!(
                    "time range {from:?} to {to:?} µs is outside the run, which has samples from {t0:?} to {t1:?} µs"
                ),
            ));
        }
        Ok(TimeRange {
            from_us: from,
            to_us: to,
        })
    }
}

/// This tool, as written into provenance.
pub fn tool() -> ToolInfo {
    ToolInfo::new("chain-analyze", env!("CARGO_PKG_VERSION"))
}

/// This stage's record: analysis `name` with its resolved `parameters`
/// reading `reader` (its input as named: `-` for stdin). One function for
/// [`run_to_table`] and the fan-out (`crate::fanout`), so that both record
/// the same.
pub fn stage_record(
    reader: &chain_io::TrajectoryReader,
    name: &str,
    parameters: serde_json::Value,
) -> StageRecord {
    StageRecord {
        tool: tool(),
        stage: name.to_owned(),
        input: reader.name().display().to_string(),
        parameters,
    }
}

/// Feeds one frame to `analysis`, then hands its buffered rows to `write`
/// once there are [`BATCH_ROWS`] of them.
fn push_and_drain<A: Analysis + ?Sized>(
    analysis: &mut A,
    frame: &Frame<'_>,
    mut write: impl FnMut(RecordBatch) -> Result<()>,
) -> Result<()> {
    analysis.push(frame)?;
    let rows = analysis.rows();
    if rows.len() >= BATCH_ROWS
        && let Some(batch) = rows.take_batch()
    {
        write(batch)?;
    }
    Ok(())
}

/// Streams `frames` through `analysis` without any file: returns the output
/// batches and the results. For callers that hold samples in memory.
pub fn run_in_memory<'a, A: Analysis + ?Sized>(
    analysis: &mut A,
    frames: impl IntoIterator<Item = Frame<'a>>,
) -> Result<(Vec<RecordBatch>, A::Results)> {
    let mut out = Vec::new();
    for f in frames {
        push_and_drain(analysis, &f, |b| {
            out.push(b);
            Ok(())
        })?;
    }
    let result = analysis.finish()?;
    out.extend(analysis.rows().take_batch());
    Ok((out, result))
}

/// Streams every sample of `reader` into `push`, turning an analysis error
/// raised inside the reader's callback back into this crate's error.
pub fn stream<F>(reader: chain_io::TrajectoryReader, needs: Needs, mut push: F) -> Result<()>
where
    F: FnMut(&Frame<'_>) -> Result<()>,
{
    let name = reader.name().clone();
    let mut failure: Option<Error> = None;
    let r = reader.for_each_frame(needs.x, needs.v, |frame| match push(&frame) {
        Ok(()) => Ok(()),
        Err(e) => {
            failure = Some(e);
            Err(chain_io::Error::Invalid {
                path: name.clone(),
                problem: "analysis stopped".into(),
            })
        }
    });
    match (r, failure) {
        (_, Some(e)) => Err(e),
        (Err(e), None) => Err(e.into()),
        (Ok(()), None) => Ok(()),
    }
}

/// Reads `reader`, runs `analysis` over every sample and writes its table
/// to `target`, with the carried provenance and the results under
/// [`ANALYSIS_RESULT_KEY`]. The writer makes the output appear only when
/// complete (a file by rename; `-` spooled and copied to stdout at the
/// end), so an error never leaves a partial table. Returns the results.
pub fn run_to_table<A: Analysis + ?Sized>(
    reader: chain_io::TrajectoryReader,
    analysis: &mut A,
    target: &OutputTarget,
) -> Result<A::Results> {
    let stage = stage_record(&reader, analysis.name(), analysis.parameters());
    let mut metadata = reader.table().carried_metadata(stage)?;
    let schema = analysis.rows().spec().schema();
    let mut writer = TableWriter::create(target, schema, derived_properties())?;
    let needs = analysis.needs();
    stream(reader, needs, |frame| {
        push_and_drain(analysis, frame, |b| Ok(writer.write(&b)?))
    })?;
    let result = analysis.finish()?;
    if let Some(b) = analysis.rows().take_batch() {
        writer.write(&b)?;
    }
    metadata.push((ANALYSIS_RESULT_KEY.to_owned(), result_json(&result)));
    writer.finish(metadata)?;
    Ok(result)
}

/// The results as stored in the metadata: a JSON object with its keys
/// sorted (through `serde_json::Value`), as the analyses have always
/// written them.
pub fn result_json(result: &impl Serialize) -> String {
    serde_json::to_value(result)
        .expect("results serialise (string keys only)")
        .to_string()
}
