//! The driver: streams a trajectory through an analysis, drains its rows
//! every [`BATCH_ROWS`] into the output table (or memory), and stores the
//! stage record and the typed results in the table's metadata.

use arrow_array::RecordBatch;
use chain_io::{
    ANALYSIS_RESULT_KEY, Frame, OutputTarget, StageRecord, TableWriter, ToolInfo,
    derived_properties,
};
use serde::Serialize;

use super::{Analysis, BATCH_ROWS, Needs};
use crate::error::{Error, Result};

/// This tool, as written into provenance.
pub fn tool() -> ToolInfo {
    ToolInfo::new("chain-analyze", env!("CARGO_PKG_VERSION"))
}

/// This stage's record: analysis `name` with its resolved `parameters`
/// reading `input` (as named: `-` for stdin, a file's path, or the run
/// beside which it ran). One function for [`run_to_table`] and the fan-out
/// (`crate::fanout`), so that both record the same.
pub fn stage_record(input: &str, name: &str, parameters: serde_json::Value) -> StageRecord {
    StageRecord {
        tool: tool(),
        stage: name.to_owned(),
        input: input.to_owned(),
        parameters,
    }
}

/// Refuses an energy series for analysis `name` unless it
/// `reads_energy_series`: it needs the grains, which the series lacks.
pub fn check_input(
    reader: &chain_io::TrajectoryReader,
    name: &str,
    reads_energy_series: bool,
) -> Result<()> {
    if !reads_energy_series {
        reader.require_grains(name)?;
    }
    Ok(())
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
    check_input(&reader, analysis.name(), analysis.reads_energy_series())?;
    let input = reader.name().display().to_string();
    let stage = stage_record(&input, analysis.name(), analysis.parameters());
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
/// sorted (through `serde_json::Value`), whatever the order of the result
/// type's fields.
pub fn result_json(result: &impl Serialize) -> String {
    serde_json::to_value(result)
        .expect("results serialise (string keys only)")
        .to_string()
}
