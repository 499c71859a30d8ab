//! One pass, many analyses: a trajectory read once (decoded once, from a
//! file or a pipe) and every frame handed to several analyses, each
//! writing its own table (`chain-analyze many`).
//!
//! Each output is what [`run_to_table`](crate::run_to_table) writes for
//! that analysis alone, byte for byte: the same stage record (name, input,
//! parameters), the same carried metadata, the same batches in the same
//! order (each analysis' rows drained at `BATCH_ROWS` as the single run
//! drains them), the same result object. An analysis sees exactly the
//! frames it would see alone: the file is decoded with the columns any of
//! them needs, and each is lent only the columns it declares
//! ([`Needs`]), the others empty, as the reader lends them to a single run.
//!
//! Atomic as a whole as far as files allow: every output is a temporary
//! until every analysis has finished; an error in any analysis (a bad
//! frame, a range without samples) leaves no output at all. The outputs are
//! then committed one after another (each by its own rename), so only a
//! failure of a commit itself (a full disk) can leave some, each whole.

use std::collections::BTreeMap;

use arrow_array::RecordBatch;
use chain_io::{
    ANALYSIS_RESULT_KEY, Frame, OutputTarget, RowBuffer, StageRecord, TableWriter,
    TrajectoryReader, carry_metadata, derived_properties,
};

use crate::analysis::{
    Analysis, BATCH_ROWS, MemberInfo, Needs, check_input, result_json, stage_record, stream,
};
use crate::error::{Error, Result};

/// An [`Analysis`] whose result type is erased (its result object comes
/// out as the JSON text the metadata stores), so that analyses of
/// different kinds can sit in one list.
pub trait AnyAnalysis: Send {
    /// [`Analysis::name`]: the name its stage record carries.
    fn name(&self) -> &'static str;
    /// [`Analysis::needs`]: the columns it is lent.
    fn needs(&self) -> Needs;
    /// [`Analysis::reads_energy_series`].
    fn reads_energy_series(&self) -> bool;
    /// [`Analysis::parameters`]: its resolved parameters, for provenance.
    fn parameters(&self) -> serde_json::Value;
    /// [`Analysis::push`]: one sample of the chain.
    fn push(&mut self, frame: &Frame<'_>) -> Result<()>;
    /// [`Analysis::rows`]: its output rows so far, drained by the fan-out.
    fn rows(&mut self) -> &mut dyn RowBuffer;
    /// [`Analysis::run_ended`].
    fn run_ended(&mut self, members: &[MemberInfo]);
    /// [`Analysis::finish`], its results as stored under
    /// [`ANALYSIS_RESULT_KEY`].
    fn finish_json(&mut self) -> Result<String>;
}

impl<A: Analysis + Send> AnyAnalysis for A {
    fn name(&self) -> &'static str {
        Analysis::name(self)
    }
    fn needs(&self) -> Needs {
        Analysis::needs(self)
    }
    fn reads_energy_series(&self) -> bool {
        Analysis::reads_energy_series(self)
    }
    fn parameters(&self) -> serde_json::Value {
        Analysis::parameters(self)
    }
    #[inline]
    fn push(&mut self, frame: &Frame<'_>) -> Result<()> {
        Analysis::push(self, frame)
    }
    fn rows(&mut self) -> &mut dyn RowBuffer {
        Analysis::rows(self)
    }
    fn run_ended(&mut self, members: &[MemberInfo]) {
        Analysis::run_ended(self, members)
    }
    fn finish_json(&mut self) -> Result<String> {
        Analysis::finish(self).map(|r| result_json(&r))
    }
}

/// `frame` with only the columns `needs` asks for (the others empty), as
/// [`TrajectoryReader::for_each_frame`] lends it to a run of that analysis
/// alone.
#[inline]
fn lent<'a>(frame: &Frame<'a>, needs: Needs) -> Frame<'a> {
    Frame {
        x_mm: if needs.x { frame.x_mm } else { &[] },
        v_mm_per_us: if needs.v { frame.v_mm_per_us } else { &[] },
        ..*frame
    }
}

/// A problem one analysis found with the input, saying which analysis:
/// `PATH: NAME: problem` (among several, the input's name alone does not
/// tell).
pub fn tagged(name: &str, e: Error) -> Error {
    match e {
        Error::Input { path, problem } => Error::Input {
            path,
            problem: format!("{name}: {problem}"),
        },
        other => other,
    }
}

/// One analysis of the fan-out with its open output.
struct Lane {
    analysis: Box<dyn AnyAnalysis>,
    needs: Needs,
    writer: TableWriter,
    stage: StageRecord,
}

impl Lane {
    #[inline]
    fn push(&mut self, frame: &Frame<'_>) -> Result<()> {
        let name = self.analysis.name();
        self.analysis
            .push(&lent(frame, self.needs))
            .map_err(|e| tagged(name, e))?;
        let rows = self.analysis.rows();
        if rows.len() >= BATCH_ROWS
            && let Some(batch) = rows.take_batch()
        {
            self.write(&batch)?;
        }
        Ok(())
    }

    fn write(&mut self, batch: &RecordBatch) -> Result<()> {
        Ok(self.writer.write(batch)?)
    }
}

/// What a derived table carries of its input's metadata: every key of it
/// but the stages, and the stages with this one appended
/// ([`chain_io::carry_metadata`]).
pub struct Carried {
    metadata: BTreeMap<String, String>,
    stages: Vec<StageRecord>,
}

impl Carried {
    /// What a table derived from `reader`'s file carries.
    pub fn of(reader: &TrajectoryReader) -> Result<Carried> {
        Ok(Carried {
            metadata: reader.table().metadata().clone(),
            stages: reader.table().stages()?,
        })
    }

    /// What a table derived from a file with the key-value metadata
    /// `metadata` and no stages carries: a trajectory's, which holds the
    /// run record (`chain.run`) and nothing else (the checksum record
    /// every table gets of its own, and drops from what it carries).
    pub fn of_trajectory(metadata: Vec<(String, String)>) -> Carried {
        Carried {
            metadata: metadata.into_iter().collect(),
            stages: Vec::new(),
        }
    }

    fn with(&self, stage: StageRecord) -> Result<Vec<(String, String)>> {
        Ok(carry_metadata(&self.metadata, self.stages.clone(), stage)?)
    }
}

/// Several analyses fed the same frames, each into its own table: a
/// temporary until [`FanOut::finish`] has finished every analysis, then
/// committed. Fed from a file by [`run_to_tables`], or frame by frame by a
/// run in the same process (`chain-sim run --analyze`).
pub struct FanOut {
    lanes: Vec<Lane>,
}

impl FanOut {
    /// Opens the output of every job (distinct targets, none the input:
    /// the caller checks that, `chain_io::guard::check`), for analyses of
    /// the input named `input` (as their stage records name it).
    pub fn create(input: &str, jobs: Vec<(Box<dyn AnyAnalysis>, OutputTarget)>) -> Result<FanOut> {
        let mut lanes = Vec::with_capacity(jobs.len());
        for (mut analysis, target) in jobs {
            let stage = stage_record(input, analysis.name(), analysis.parameters());
            let schema = analysis.rows().spec().schema();
            let writer = TableWriter::create(&target, schema, derived_properties())?;
            let needs = analysis.needs();
            lanes.push(Lane {
                analysis,
                needs,
                writer,
                stage,
            });
        }
        Ok(FanOut { lanes })
    }

    /// The columns any of the analyses reads.
    pub fn needs(&self) -> Needs {
        self.lanes
            .iter()
            .fold(Needs { x: false, v: false }, |n, l| Needs {
                x: n.x || l.needs.x,
                v: n.v || l.needs.v,
            })
    }

    /// One frame, to every analysis (each lent the columns it reads).
    #[inline]
    pub fn push(&mut self, frame: &Frame<'_>) -> Result<()> {
        for lane in self.lanes.iter_mut() {
            lane.push(frame)?;
        }
        Ok(())
    }

    /// Finishes every analysis, then commits every table with the metadata
    /// `carried` gives for its stage and its results. `ended`: the members
    /// as the run record says once the run has ended, for analyses built
    /// from its record at the start ([`Analysis::run_ended`]); `None` when
    /// they were built from the finished record (a file's).
    pub fn finish(mut self, ended: Option<&[MemberInfo]>, carried: &Carried) -> Result<()> {
        // Every analysis finishes (and writes its last rows) before any
        // output is committed.
        let mut metadata = Vec::with_capacity(self.lanes.len());
        for lane in self.lanes.iter_mut() {
            let name = lane.analysis.name();
            if let Some(members) = ended {
                lane.analysis.run_ended(members);
            }
            let result = lane.analysis.finish_json().map_err(|e| tagged(name, e))?;
            if let Some(batch) = lane.analysis.rows().take_batch() {
                lane.write(&batch)?;
            }
            let mut m = carried.with(lane.stage.clone())?;
            m.push((ANALYSIS_RESULT_KEY.to_owned(), result));
            metadata.push(m);
        }
        for (lane, metadata) in self.lanes.into_iter().zip(metadata) {
            lane.writer.finish(metadata)?;
        }
        Ok(())
    }
}

/// Reads `reader` once and runs every analysis of `jobs` over every
/// sample, each into its own target. The targets must be distinct and none
/// the input (the caller checks that, `chain_io::guard::check`, before
/// opening the input). Nothing is committed unless every analysis
/// finishes.
pub fn run_to_tables(
    reader: TrajectoryReader,
    jobs: Vec<(Box<dyn AnyAnalysis>, OutputTarget)>,
) -> Result<()> {
    for (analysis, _) in &jobs {
        check_input(&reader, analysis.name(), analysis.reads_energy_series())?;
    }
    let carried = Carried::of(&reader)?;
    let mut fanout = FanOut::create(&reader.name().display().to_string(), jobs)?;
    // Decode what any of them reads.
    let needs = fanout.needs();
    stream(reader, needs, |frame| fanout.push(frame))?;
    fanout.finish(None, &carried)
}
