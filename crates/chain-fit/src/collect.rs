//! `chain-fit collect`: one point per input (an analysis table or a fit
//! result) into an x–y table that `chain-fit powerlaw TABLE --x x --y y`
//! fits, e.g. σ of erfc fits against ρD (Fig. 4c), κ(∞) against N (Fig. 5b,
//! d), ⟨δ^{3/2}⟩ against ρD_w (Fig. 8). Each value is a
//! [`ValueSpec`] evaluated on the input's
//! provenance ([`Source`]).
//!
//! Inputs are ITEMS: file names, and tokens that apply to the files after
//! them: `series:LABEL` (the `series` column), `x:SPEC`, `y:SPEC`,
//! `err:SPEC` (instead of `--x`, `--y`, `--err`). An item starting with
//! `./` is always a file.
//!
//! ```
//! use chain_fit::collect::Collect;
//! use chain_io::RunRecord;
//!
//! let dir = tempfile::tempdir()?;
//! let mut paths = Vec::new();
//! for (n, kappa) in [(10, 0.3), (40, 0.15)] {
//!     let run = RunRecord::synthetic(&vec![1.0; n], &vec![1.0; n + 1], 1.0);
//!     let path = dir.path().join(format!("fluct-n{n}.parquet"));
//!     chain_testkit::synthetic::write_f64_table(
//!         &path,
//!         &[("kappa", vec![kappa])],
//!         vec![run.to_metadata(), ("chain.analyze.result".into(), format!("{{\"kappa_final\": {kappa}}}"))],
//!     );
//!     paths.push(path.to_str().unwrap().to_owned());
//! }
//! let out = dir.path().join("kappa-vs-n.parquet");
//! let points = Collect::new(paths, "n", Some("/kappa_final"), out.to_str().unwrap()).run()?;
//! assert_eq!(points.iter().map(|p| (p.x, p.y)).collect::<Vec<_>>(), vec![(10.0, 0.3), (40.0, 0.15)]);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::path::PathBuf;
use std::sync::Arc;

use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Schema};
use chain_io::pick::{Source, ValueSpec};
use chain_io::{OutputTarget, STAGES_KEY, StageRecord, TableWriter, writer_properties};
use serde_json::json;

use crate::error::{Error, Result};
use crate::job::{INPUTS_KEY, InputRecord, parquet_target, stage_record, to_json};

/// The columns of a collect table, in order.
#[allow(non_upper_case_globals)]
pub mod col {
    /// The x value (f64).
    pub const x: &str = "x";
    /// The y value (f64).
    pub const y: &str = "y";
    /// The error of y (f64; 0 without an err spec).
    pub const err: &str = "err";
    /// The `series:` label (text; empty without one).
    pub const series: &str = "series";
    /// The input the point came from (text).
    pub const input: &str = "input";
}

/// The columns of a collect table, in order.
pub const COLUMNS: [&str; 5] = [col::x, col::y, col::err, col::series, col::input];

/// The x spec when none is given: ρD_w, the abscissa of the soft-wall figures.
pub const DEFAULT_X: &str = "rho-dw";

/// The tokens of ITEMS (see the module docs).
const TOKENS: [&str; 4] = ["series", "x", "y", "err"];

/// One input file with the specs that apply to it.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// The file.
    pub path: PathBuf,
    /// Its `series:` label, if any.
    pub series: Option<String>,
    /// Its `x:` spec (`None`: the command line's).
    pub x: Option<ValueSpec>,
    /// Its `y:` spec (`None`: the command line's).
    pub y: Option<ValueSpec>,
    /// Its `err:` spec (`None`: the command line's).
    pub err: Option<ValueSpec>,
}

/// Splits ITEMS into input files with their tokens.
pub fn parse_items(items: &[String]) -> Result<Vec<Entry>> {
    let mut out = Vec::new();
    let (mut series, mut x, mut y, mut err) = (None, None, None, None);
    for item in items {
        match item.split_once(':') {
            Some((key, rest)) if TOKENS.contains(&key) => match key {
                "series" => series = Some(rest.to_owned()),
                "x" => x = Some(ValueSpec::parse(rest)?),
                "y" => y = Some(ValueSpec::parse(rest)?),
                _ => err = Some(ValueSpec::parse(rest)?),
            },
            _ => out.push(Entry {
                path: PathBuf::from(item),
                series: series.clone(),
                x: x.clone(),
                y: y.clone(),
                err: err.clone(),
            }),
        }
    }
    if out.is_empty() {
        return Err(Error::Usage("no input files among the ITEMS".into()));
    }
    Ok(out)
}

/// One collected point.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// The `series:` label, if any.
    pub series: Option<String>,
    /// The x value.
    pub x: f64,
    /// The y value.
    pub y: f64,
    /// The error of y, where an err spec gave one.
    pub err: Option<f64>,
    /// The input it came from.
    pub input: String,
}

/// The value specs of one point.
#[derive(Debug, Clone, PartialEq)]
pub struct PointSpec {
    /// The spec of x.
    pub x: ValueSpec,
    /// The spec of y.
    pub y: ValueSpec,
    /// The spec of y's error, if any.
    pub err: Option<ValueSpec>,
}

impl PointSpec {
    /// The point of one input; an error names the file and the spec.
    pub fn point(&self, src: &Source, series: Option<String>) -> Result<Point> {
        Ok(Point {
            series,
            x: self.x.eval(src)?,
            y: self.y.eval(src)?,
            err: self.err.as_ref().map(|s| s.eval(src)).transpose()?,
            input: src.path.display().to_string(),
        })
    }
}

/// `chain-fit collect`: ITEMS, the default specs, the output.
#[derive(Debug, Clone, PartialEq)]
pub struct Collect {
    /// ITEMS, as given.
    pub items: Vec<String>,
    /// The default x spec (`--x`).
    pub x: String,
    /// The default y spec (`--y`; `None`: every file needs a `y:` item).
    pub y: Option<String>,
    /// The default err spec (`--err`), if any.
    pub err: Option<String>,
    /// Parquet; `-` is standard output.
    pub output: String,
}

impl Collect {
    /// ITEMS with default specs `x` and `y`, no err spec, into `output`.
    pub fn new(items: Vec<String>, x: &str, y: Option<&str>, output: &str) -> Collect {
        Collect {
            items,
            x: x.to_owned(),
            y: y.map(str::to_owned),
            err: None,
            output: output.to_owned(),
        }
    }

    /// Evaluates every input, writes the table (sorted by x); the points.
    pub fn run(&self) -> Result<Vec<Point>> {
        let target = parquet_target(&self.output)?;
        let entries = parse_items(&self.items)?;
        let x = ValueSpec::parse(&self.x)?;
        let y = self.y.as_deref().map(ValueSpec::parse).transpose()?;
        let err = self.err.as_deref().map(ValueSpec::parse).transpose()?;
        let mut points = Vec::with_capacity(entries.len());
        let mut inputs = Vec::with_capacity(entries.len());
        for e in &entries {
            let spec = PointSpec {
                x: e.x.clone().unwrap_or_else(|| x.clone()),
                y: e.y.clone().or_else(|| y.clone()).ok_or_else(|| {
                    Error::Usage(
                        "no y value: give --y SPEC or a y:SPEC item before the files".into(),
                    )
                })?,
                err: e.err.clone().or_else(|| err.clone()),
            };
            let src = Source::open(&e.path)?;
            points.push(spec.point(&src, e.series.clone())?);
            inputs.push(InputRecord {
                input: e.path.display().to_string(),
                stages: stages_of(&src)?,
                run: src.run,
            });
        }
        points.sort_by(|p, q| p.x.total_cmp(&q.x));
        let stage = stage_record(
            "collect",
            &self.items.join(" "),
            json!({ "x": self.x, "y": self.y, "err": self.err, "items": self.items }),
        );
        write_table(&target, &points, &[stage], &inputs)?;
        Ok(points)
    }
}

/// The stages an input records (a table's `chain.stages`, a fit result's
/// `provenance.stages`).
fn stages_of(src: &Source) -> Result<Vec<StageRecord>> {
    match &src.stages {
        None => Ok(Vec::new()),
        Some(v) => serde_json::from_value(v.clone()).map_err(|e| {
            Error::Io(chain_io::Error::Metadata {
                path: src.path.clone(),
                key: STAGES_KEY.into(),
                problem: format!(
                    "not a list of stage records ({})",
                    chain_io::clip(&e.to_string())
                ),
            })
        }),
    }
}

/// Writes the points: [`COLUMNS`], err 0 and series empty where absent;
/// the metadata holds `chain.stages` (this stage) and `chain.fit.inputs`.
fn write_table(
    target: &OutputTarget,
    points: &[Point],
    stages: &[StageRecord],
    inputs: &[InputRecord],
) -> Result<()> {
    let f64s = |get: fn(&Point) -> f64| -> ArrayRef {
        Arc::new(Float64Array::from(
            points.iter().map(get).collect::<Vec<_>>(),
        ))
    };
    let texts = |get: fn(&Point) -> String| -> ArrayRef {
        Arc::new(StringArray::from(
            points.iter().map(get).collect::<Vec<_>>(),
        ))
    };
    let schema = Arc::new(Schema::new(vec![
        Field::new(col::x, DataType::Float64, false),
        Field::new(col::y, DataType::Float64, false),
        Field::new(col::err, DataType::Float64, false),
        Field::new(col::series, DataType::Utf8, false),
        Field::new(col::input, DataType::Utf8, false),
    ]));
    let columns = vec![
        f64s(|p| p.x),
        f64s(|p| p.y),
        f64s(|p| p.err.unwrap_or(0.0)),
        texts(|p| p.series.clone().unwrap_or_default()),
        texts(|p| p.input.clone()),
    ];
    let batch = RecordBatch::try_new(schema.clone(), columns).map_err(|e| Error::Output {
        path: target.display_name(),
        problem: format!("cannot build the collect table ({e})"),
    })?;
    let mut w = TableWriter::create(target, schema, writer_properties(1 << 20))?;
    w.write(&batch)?;
    w.finish(vec![
        (STAGES_KEY.into(), to_json(stages)),
        (INPUTS_KEY.into(), to_json(inputs)),
    ])?;
    Ok(())
}
