//! `summary`: the headline numbers of a trajectory in one pass, as JSON for
//! shell pipelines: energy error, ⟨K⟩/E, κ at the end, mean contacts and
//! mean wall forces, with the provenance of the file.

use chain_io::tables::{AnyResults, contacts, energy, fluctuation, impulse};
use chain_io::{Frame, RunRecord, StageRecord, TrajectoryReader};
use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::analysis::{
    Context, MemberInfo, MemberState, Needs, PerMember, RangeSpec, stream, tool,
};
use crate::contacts::ContactsMember;
use crate::energy::EnergyMember;
use crate::error::Result;
use crate::fluctuation::FluctuationMember;
use crate::impulse::ImpulseMember;

/// Options of the summary.
#[derive(Debug, Clone, Copy)]
pub struct SummaryOptions {
    /// The window of σ_K, µs (`fluctuation --tau-us`).
    pub tau_us: f64,
    /// Range of the contact and force statistics.
    pub range: RangeSpec,
}

impl Default for SummaryOptions {
    fn default() -> Self {
        SummaryOptions {
            tau_us: 100.0,
            range: RangeSpec::LastFraction(0.1),
        }
    }
}

/// Energy, fluctuation, contacts and impulse over one pass, member by
/// member.
pub type Summary = PerMember<SummaryMember>;

/// One member's share of [`Summary`].
#[derive(Debug, Clone)]
pub struct SummaryMember {
    pub energy: EnergyMember,
    pub fluctuation: FluctuationMember,
    pub contacts: ContactsMember,
    pub impulse: ImpulseMember,
    t_first: Option<f64>,
    t_last: f64,
    samples: u64,
    grains: usize,
    /// Never filled: the sub-analyses keep no rows.
    scratch: Scratch,
}

#[derive(Debug, Clone, Default)]
struct Scratch {
    energy: energy::Rows,
    fluctuation: fluctuation::Rows,
    contacts: contacts::Rows,
    impulse: impulse::Rows,
}

impl Summary {
    /// The summary's analyses of `ctx`'s chain, as `opts` sets them.
    pub fn new(ctx: &Context, opts: &SummaryOptions) -> Result<Summary> {
        let range = opts.range.resolve(ctx)?;
        let proto = SummaryMember {
            energy: EnergyMember::new(ctx).without_rows(),
            fluctuation: FluctuationMember::new(ctx, opts.tau_us)?.without_rows(),
            contacts: ContactsMember::new(ctx, range).without_rows(),
            impulse: ImpulseMember::new(ctx, range).without_rows(),
            t_first: None,
            t_last: 0.0,
            samples: 0,
            grains: ctx.chain.len(),
            scratch: Scratch::default(),
        };
        Ok(PerMember::from_proto(proto, Some(ctx)))
    }
}

/// What the summary pools over the members of an ensemble.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SummaryPooled {
    pub fluctuation: fluctuation::Pooled,
    pub contacts: Option<contacts::Pooled>,
}

impl MemberState for SummaryMember {
    type Rows = energy::Rows;
    type Results = SummaryResults;
    type Pooled = SummaryPooled;

    fn name(&self) -> &'static str {
        "summary"
    }
    fn needs(&self) -> Needs {
        Needs { x: true, v: true }
    }
    fn parameters(&self) -> serde_json::Value {
        let c = self.contacts.parameters();
        json!({"tau_us": self.fluctuation.parameters()["tau_us"],
               "from_us": c["from_us"], "to_us": c["to_us"]})
    }
    fn for_member(&self, slot: usize, member: u32, info: Option<&MemberInfo>) -> Result<Self> {
        Ok(SummaryMember {
            energy: self.energy.for_member(slot, member, info)?,
            fluctuation: self.fluctuation.for_member(slot, member, info)?,
            contacts: self.contacts.for_member(slot, member, info)?,
            impulse: self.impulse.for_member(slot, member, info)?,
            ..self.clone()
        })
    }
    fn push(&mut self, frame: &Frame<'_>, _rows: &mut energy::Rows) -> Result<()> {
        self.t_first.get_or_insert(frame.t_us);
        self.t_last = frame.t_us;
        self.samples += 1;
        let s = &mut self.scratch;
        self.energy.push(frame, &mut s.energy)?;
        self.fluctuation.push(frame, &mut s.fluctuation)?;
        self.contacts.push(frame, &mut s.contacts)?;
        self.impulse.push(frame, &mut s.impulse)
    }
    /// The results (without provenance).
    fn finish(&mut self, _rows: &mut energy::Rows) -> Result<SummaryResults> {
        let s = &mut self.scratch;
        Ok(SummaryResults {
            grains: self.grains,
            samples: self.samples,
            t_first_us: self.t_first,
            t_last_us: self.t_last,
            energy: self.energy.finish(&mut s.energy)?,
            fluctuation: self.fluctuation.finish(&mut s.fluctuation)?,
            contacts: self.contacts.finish(&mut s.contacts)?,
            impulse: self.impulse.finish(&mut s.impulse)?,
        })
    }
    fn pooled(states: &[Self]) -> Option<SummaryPooled> {
        Some(SummaryPooled {
            fluctuation: FluctuationMember::pooled_of(states.iter().map(|s| &s.fluctuation)),
            contacts: ContactsMember::pooled_of(states.iter().map(|s| &s.contacts)),
        })
    }
}

/// The headline numbers of one member; each sub-object is the result object
/// of that analysis (docs/analyses.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SummaryResults {
    pub grains: usize,
    pub samples: u64,
    pub t_first_us: Option<f64>,
    pub t_last_us: f64,
    pub energy: energy::Results,
    pub fluctuation: fluctuation::Results,
    pub contacts: contacts::Results,
    pub impulse: impulse::Results,
}

/// What `chain-analyze summary` prints: results first, provenance last.
#[derive(Debug, Clone, Serialize)]
pub struct SummaryReport {
    /// The trajectory's name as given (`-` for stdin).
    pub input: String,
    /// One member's results, or an ensemble's (the mean in the same
    /// fields, `members`, `per_member`, `across_members`, `pooled`).
    #[serde(flatten)]
    pub results: AnyResults<SummaryResults, SummaryPooled>,
    /// The simulator's run record, carried from the input.
    #[serde(rename = "chain.run")]
    pub run: RunRecord,
    /// The input's stages with this one appended.
    #[serde(rename = "chain.stages")]
    pub stages: Vec<StageRecord>,
}

impl SummaryReport {
    /// The report as a JSON value (keys then sorted).
    pub fn to_value(&self) -> serde_json::Value {
        serde_json::to_value(self).expect("the report serialises")
    }
}

/// Reads `reader` in one pass and returns the summary with provenance
/// (`chain.run` as recorded, `chain.stages` with this stage appended).
pub fn summarize(reader: TrajectoryReader, opts: &SummaryOptions) -> Result<SummaryReport> {
    let input = reader.name().display().to_string();
    let run = reader.run().clone();
    let ctx = Context::new(&input, &run, reader.samples());
    let mut summary = Summary::new(&ctx, opts)?;
    let range = opts.range.resolve(&ctx)?;
    let stage = StageRecord {
        tool: tool(),
        stage: "summary".into(),
        input: input.clone(),
        parameters: json!({"tau_us": opts.tau_us, "from_us": range.from_us, "to_us": range.to_us}),
    };
    let mut stages = reader.table().stages()?;
    stages.push(stage);
    stream(reader, Needs { x: true, v: true }, |f| {
        summary.push_frame(f)
    })?;
    Ok(SummaryReport {
        input,
        results: summary.finish_members()?,
        run,
        stages,
    })
}
