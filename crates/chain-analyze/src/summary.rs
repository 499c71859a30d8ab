//! `summary`: the headline numbers of a trajectory in one pass, as JSON for
//! shell pipelines: energy error, ⟨K⟩/E, κ at the end, mean contacts and
//! mean wall forces, with the provenance of the file.

use chain_io::tables::{contacts, energy, fluctuation, impulse};
use chain_io::{Frame, RunRecord, StageRecord, TrajectoryReader};
use serde::Serialize;
use serde_json::json;

use crate::analysis::{Analysis, Context, Needs, RangeSpec, stream, tool};
use crate::contacts::Contacts;
use crate::energy::Energy;
use crate::error::Result;
use crate::fluctuation::Fluctuation;
use crate::impulse::Impulse;

/// Options of the summary.
#[derive(Debug, Clone, Copy)]
pub struct SummaryOptions {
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

/// Energy, fluctuation, contacts and impulse over one pass.
pub struct Summary {
    pub energy: Energy,
    pub fluctuation: Fluctuation,
    pub contacts: Contacts,
    pub impulse: Impulse,
    t_first: Option<f64>,
    t_last: f64,
    samples: u64,
    grains: usize,
}

impl Summary {
    pub fn new(ctx: &Context, run: &RunRecord, opts: &SummaryOptions) -> Result<Summary> {
        let range = opts.range.resolve(ctx)?;
        Ok(Summary {
            energy: Energy::new(ctx, Some(run.summary.max_rel_energy_error)).without_rows(),
            fluctuation: Fluctuation::new(ctx, opts.tau_us)?.without_rows(),
            contacts: Contacts::new(ctx, range).without_rows(),
            impulse: Impulse::new(
                ctx,
                range,
                (
                    run.summary.wall_impulse_left_mg_mm_per_us,
                    run.summary.wall_impulse_right_mg_mm_per_us,
                ),
            )
            .without_rows(),
            t_first: None,
            t_last: 0.0,
            samples: 0,
            grains: ctx.chain.len(),
        })
    }

    pub fn push(&mut self, frame: &Frame<'_>) -> Result<()> {
        self.t_first.get_or_insert(frame.t_us);
        self.t_last = frame.t_us;
        self.samples += 1;
        self.energy.push(frame)?;
        self.fluctuation.push(frame)?;
        self.contacts.push(frame)?;
        self.impulse.push(frame)
    }

    /// The results (without provenance).
    pub fn finish(&mut self) -> Result<SummaryResults> {
        Ok(SummaryResults {
            grains: self.grains,
            samples: self.samples,
            t_first_us: self.t_first,
            t_last_us: self.t_last,
            energy: self.energy.finish()?,
            fluctuation: self.fluctuation.finish()?,
            contacts: self.contacts.finish()?,
            impulse: self.impulse.finish()?,
        })
    }
}

/// The headline numbers; each sub-object is the result object of that
/// analysis (docs/analyses.md).
#[derive(Debug, Clone, Serialize)]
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
    pub input: String,
    #[serde(flatten)]
    pub results: SummaryResults,
    #[serde(rename = "chain.run")]
    pub run: RunRecord,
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
    let mut summary = Summary::new(&ctx, &run, opts)?;
    let range = opts.range.resolve(&ctx)?;
    let stage = StageRecord {
        tool: tool(),
        stage: "summary".into(),
        input: input.clone(),
        parameters: json!({"tau_us": opts.tau_us, "from_us": range.from_us, "to_us": range.to_us}),
    };
    let mut stages = reader.table().stages()?;
    stages.push(stage);
    stream(reader, Needs { x: true, v: true }, |f| summary.push(f))?;
    Ok(SummaryReport {
        input,
        results: summary.finish()?,
        run,
        stages,
    })
}
