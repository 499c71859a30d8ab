//! What every analysis shares: the [`Analysis`] trait, the run context
//! (chain, reference energy, time span), time ranges, and the driver that
//! streams a trajectory through an analysis into a Parquet table.

use std::io::Write;
use std::sync::Arc;

use arrow_array::{ArrayRef, RecordBatch};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use chain_io::{Frame, OutputTarget, RunRecord, StageRecord, TableWriter, ToolInfo};
use serde::Serialize;

use crate::error::{Error, Result};
use crate::physics::Chain;

/// Key of the analysis' scalar results in the output's key-value metadata.
pub const RESULT_KEY: &str = "chain.analyze.result";

/// Rows an analysis buffers before the driver writes them out.
pub const BATCH_ROWS: usize = 1 << 16;

/// Which trajectory columns an analysis reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Needs {
    pub x: bool,
    pub v: bool,
}

/// A streaming analysis: frames go in one at a time, in order; rows come out
/// in batches; scalar results come out at the end.
pub trait Analysis {
    /// The analysis' name on the command line (`vmax`, `energy`, …).
    fn name(&self) -> &'static str;
    /// The columns it reads.
    fn needs(&self) -> Needs;
    /// The schema of its output table.
    fn schema(&self) -> SchemaRef;
    /// Its parameters as resolved, for the provenance record.
    fn parameters(&self) -> serde_json::Value;
    /// One sample of the chain.
    fn push(&mut self, frame: &Frame<'_>) -> Result<()>;
    /// How many output rows are buffered.
    fn buffered_rows(&self) -> usize;
    /// The buffered rows as a batch (emptying the buffer), if there are any.
    fn take_batch(&mut self) -> Option<RecordBatch>;
    /// Called after the last frame: computes the scalar results (and any
    /// rows that only exist at the end, such as a histogram).
    fn finish(&mut self) -> Result<serde_json::Value>;
}

/// What the analyses know about a run before reading any sample.
#[derive(Debug, Clone)]
pub struct Context {
    /// The input's name for messages (`-` for stdin).
    pub input: String,
    pub chain: Chain,
    /// The simulator's E(0) if recorded (> 0), else `None`: then the first
    /// sample's K + V is the reference energy.
    pub recorded_energy: Option<f64>,
    /// Energy of the initial kicks, Σ m_g v_g²/2 (0 if there are none).
    pub kick_energy: f64,
    /// First and last sample time of the run, µs.
    pub t_first_us: f64,
    pub t_last_us: f64,
    pub sample_every_us: f64,
    pub samples: u64,
}

impl Context {
    /// From a run record and the number of samples in the file. The time
    /// span is `[0, (samples − 1)·sample_every_us]` (the contract: samples at
    /// every multiple of `sample_every_us` from 0, the last at or before
    /// `t_end_us`); a record without a sample interval gets `[0, t_end_us]`.
    pub fn new(input: &str, run: &RunRecord, samples: u64) -> Context {
        let chain = Chain::from_run(run);
        let e0 = run.initial_energy.total_mg_mm2_per_us2;
        let kick_energy = run
            .kicks
            .iter()
            .filter_map(|k| {
                let i = k.grain as usize;
                (1..=chain.n)
                    .contains(&i)
                    .then(|| 0.5 * chain.mass_mg[i - 1] * k.v_mm_per_us * k.v_mm_per_us)
            })
            .sum();
        let t_last_us = if run.sample_every_us > 0.0 && samples > 0 {
            (samples - 1) as f64 * run.sample_every_us
        } else {
            run.t_end_us
        };
        Context {
            input: input.to_owned(),
            chain,
            recorded_energy: (e0.is_finite() && e0 > 0.0).then_some(e0),
            kick_energy,
            t_first_us: 0.0,
            t_last_us,
            sample_every_us: run.sample_every_us,
            samples,
        }
    }

    /// Whether the reference energy must be computed from the first sample
    /// (which then needs `x` as well as `v`).
    pub fn needs_first_sample_energy(&self) -> bool {
        self.recorded_energy.is_none()
    }
}

/// The reference energy E_ref: the recorded E(0), or K + V of the first
/// sample. Resolved on the first frame.
#[derive(Debug, Clone, Copy)]
pub struct RefEnergy {
    value: Option<f64>,
}

impl RefEnergy {
    pub fn new(ctx: &Context) -> Self {
        RefEnergy {
            value: ctx.recorded_energy,
        }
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
        let e = chain.kinetic(frame.v_mm_per_us) + chain.potential(frame.x_mm);
        if !(e.is_finite() && e > 0.0) {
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
        from_us: Option<f64>,
        to_us: Option<f64>,
    },
}

/// A resolved, non-empty, inclusive time range inside the run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TimeRange {
    pub from_us: f64,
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
                        format!("{f}: expected a number in (0, 1]"),
                    ));
                }
                (t1 - f * (t1 - t0), t1)
            }
            RangeSpec::Between { from_us, to_us } => (from_us.unwrap_or(t0), to_us.unwrap_or(t1)),
        };
        if !(from.is_finite() && to.is_finite()) || from > to {
            return Err(Error::input(
                &ctx.input,
                format!("time range {from} to {to} µs is empty or reversed"),
            ));
        }
        let eps = 1e-9 * (1.0 + t1.abs());
        if from < t0 - eps || to > t1 + eps {
            return Err(Error::input(
                &ctx.input,
                format!(
                    "time range {from} to {to} µs is outside the run, which has samples from {t0} to {t1} µs"
                ),
            ));
        }
        Ok(TimeRange {
            from_us: from,
            to_us: to,
        })
    }
}

/// An Arrow schema of non-null columns.
pub fn schema(fields: &[(&str, DataType)]) -> SchemaRef {
    Arc::new(Schema::new(
        fields
            .iter()
            .map(|(n, t)| Field::new(*n, t.clone(), false))
            .collect::<Vec<_>>(),
    ))
}

/// A batch from columns that match `schema` by construction.
pub fn batch(schema: &SchemaRef, columns: Vec<ArrayRef>) -> RecordBatch {
    RecordBatch::try_new(schema.clone(), columns).expect("columns match the schema")
}

/// Writer properties of the output tables: snappy like every table of the
/// toolkit, but no dictionary encoding: derived columns are almost all
/// distinct floats, and trying a dictionary for them costs more than the
/// analysis itself.
pub fn output_properties() -> parquet::file::properties::WriterProperties {
    parquet::file::properties::WriterProperties::builder()
        .set_compression(parquet::basic::Compression::SNAPPY)
        .set_dictionary_enabled(false)
        .set_max_row_group_row_count(Some(1 << 20))
        .build()
}

/// This tool, as written into provenance.
pub fn tool() -> ToolInfo {
    ToolInfo::new("chain-analyze", env!("CARGO_PKG_VERSION"))
}

/// Streams `frames` through `analysis` without any file: returns the output
/// batches and the results. For callers that hold samples in memory.
pub fn run_in_memory<'a, A: Analysis + ?Sized>(
    analysis: &mut A,
    frames: impl IntoIterator<Item = Frame<'a>>,
) -> Result<(Vec<RecordBatch>, serde_json::Value)> {
    let mut out = Vec::new();
    for f in frames {
        analysis.push(&f)?;
        if analysis.buffered_rows() >= BATCH_ROWS
            && let Some(b) = analysis.take_batch()
        {
            out.push(b);
        }
    }
    let result = analysis.finish()?;
    if let Some(b) = analysis.take_batch() {
        out.push(b);
    }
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

/// Reads `input`, runs `analysis` over every sample and writes its table
/// to `target` (a file appears only when complete; for `-` the table is
/// spooled to a temporary file and copied to stdout only once complete, so
/// an error never leaves a partial table in a pipe). Returns the results.
pub fn run_to_table<A: Analysis + ?Sized>(
    reader: chain_io::TrajectoryReader,
    analysis: &mut A,
    target: &OutputTarget,
) -> Result<serde_json::Value> {
    let stage = StageRecord {
        tool: tool(),
        stage: analysis.name().to_owned(),
        input: reader.name().display().to_string(),
        parameters: analysis.parameters(),
    };
    let mut metadata = reader.table().carried_metadata(stage)?;
    let spool = match target {
        OutputTarget::Stdout => Some(tempfile::tempdir().map_err(|e| Error::Write {
            path: "-".into(),
            source: e,
        })?),
        OutputTarget::File(_) => None,
    };
    let file_target = match &spool {
        Some(dir) => OutputTarget::File(dir.path().join("out.parquet")),
        None => target.clone(),
    };
    let schema = analysis.schema();
    let mut writer = TableWriter::create(&file_target, schema, output_properties())?;
    let needs = analysis.needs();
    stream(reader, needs, |frame| {
        analysis.push(frame)?;
        if analysis.buffered_rows() >= BATCH_ROWS
            && let Some(b) = analysis.take_batch()
        {
            writer.write(&b)?;
        }
        Ok(())
    })?;
    let result = analysis.finish()?;
    if let Some(b) = analysis.take_batch() {
        writer.write(&b)?;
    }
    metadata.push((RESULT_KEY.to_owned(), result.to_string()));
    writer.finish(metadata)?;
    if let (Some(dir), OutputTarget::File(path)) = (&spool, &file_target) {
        let mut file = std::fs::File::open(path).map_err(|e| Error::Write {
            path: dir.path().display().to_string(),
            source: e,
        })?;
        let stdout = std::io::stdout();
        let mut lock = stdout.lock();
        std::io::copy(&mut file, &mut lock)
            .and_then(|_| lock.flush())
            .map_err(|e| Error::Write {
                path: "-".into(),
                source: e,
            })?;
    }
    Ok(result)
}
