//! What `chain-fit MODEL IN…` runs: one model over one or more input
//! tables, to one JSON result ([`FitResult`](crate::FitResult)) or to a sweep table (one row
//! per input or group, [`crate::sweep`]). The binary only turns its options
//! into a [`FitJob`].
//!
//! ```
//! use chain_fit::FitJob;
//! use chain_fit::models::ModelChoice;
//! use chain_io::tables::vmax;
//!
//! let dir = tempfile::tempdir()?;
//! let input = dir.path().join("vmax.parquet");
//! let t: Vec<f64> = (0..400).map(|i| f64::from(i) * 100.0).collect();
//! let v: Vec<f64> = t.iter().map(|&t| 0.3 * libm::erfc((t - 20_000.0) / 5_000.0) + 0.1).collect();
//! chain_testkit::synthetic::write_f64_table(
//!     &input,
//!     &[(vmax::col::t_us, t), (vmax::col::vmax_mm_per_us, v)],
//!     vec![],
//! );
//! let output = dir.path().join("fit.json");
//! let job = FitJob::new(
//!     ModelChoice::Erfc,
//!     vec![input.to_str().unwrap().to_owned()],
//!     output.to_str().unwrap(),
//! );
//! let done = job.run()?;
//! assert!(done.converged && done.notices.is_empty());
//! let result = chain_fit::FitResult::read(&output)?;
//! assert!((result.value("sigma_us").unwrap() / 5_000.0 - 1.0).abs() < 1e-6);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::sync::Arc;

use arrow_array::{ArrayRef, Float64Array, RecordBatch};
use arrow_schema::{DataType, Field, Schema};
use chain_io::{OutputTarget, RunRecord, STAGES_KEY, StageRecord, TableWriter, ToolInfo};
use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::data::Range;
use crate::ensemble::{MEMBER_COLUMN, fit_rows};
use crate::error::{Error, Result};
use crate::fit::{Curve, FitOptions};
use crate::model::Model;
use crate::models::ModelChoice;
use crate::result::{GroupKey, Provenance};
use crate::solver::SolverOptions;
use crate::sweep::{SweepRow, write_sweep};
use crate::table::{Condition, Table};

/// The tool as it names itself in stage records.
pub const TOOL: &str = "chain-fit";

/// The metadata key of a table made from several inputs (a sweep table,
/// a `collect` table): a JSON array of [`InputRecord`]s.
pub const INPUTS_KEY: &str = "chain.fit.inputs";

/// One input of a table made from several: its name, run and stages.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InputRecord {
    pub input: String,
    pub run: Option<RunRecord>,
    pub stages: Vec<StageRecord>,
}

/// Where a Parquet table goes: `-` is standard output, refused when that is
/// a terminal (binary data there helps no one), before any work is done.
pub fn parquet_target(output: &str) -> Result<OutputTarget> {
    let target = OutputTarget::parse(output);
    if target == OutputTarget::Stdout && std::io::IsTerminal::is_terminal(&std::io::stdout()) {
        return Err(Error::Usage(
            "-o -: stdout is a terminal; the output is a Parquet table: pipe it into the next \
             stage or give a file name"
                .into(),
        ));
    }
    Ok(target)
}

/// This tool's stage record.
pub fn stage_record(stage: &str, input: &str, parameters: serde_json::Value) -> StageRecord {
    StageRecord {
        tool: ToolInfo::new(TOOL, env!("CARGO_PKG_VERSION")),
        stage: stage.to_owned(),
        input: input.to_owned(),
        parameters,
    }
}

/// One model over one or more inputs, with the options of the command line.
#[derive(Debug, Clone, PartialEq)]
pub struct FitJob {
    /// The model and its options.
    pub model: ModelChoice,
    /// Input tables; `-` (at most once) is standard input.
    pub inputs: Vec<String>,
    /// JSON for one fit, Parquet for a sweep; `-` is standard output.
    pub output: String,
    /// The x and y columns (`None`: the model's default).
    pub x: Option<String>,
    /// The y column (`None`: the model's default).
    pub y: Option<String>,
    /// `LO:HI`, `LO:` or `:HI` of x, as given.
    pub range: Option<String>,
    /// `COL=VALUE` conditions, as given; all must hold.
    pub conditions: Vec<String>,
    /// Window width of the running envelope (x units).
    pub envelope: Option<f64>,
    /// One fit per distinct value of this column (a sweep).
    pub group_by: Option<String>,
    /// A sweep table even for one fit.
    pub sweep: bool,
    /// Also write the fitted points of a single fit to this Parquet file.
    pub curve: Option<String>,
    /// Most solver iterations per start.
    pub max_iters: u64,
    /// The column of y's standard errors: a weighted fit (e.g. the `err`
    /// column of a `chain-fit collect` table).
    pub err: Option<String>,
}

/// How a job ended, when it wrote its output.
#[derive(Debug, Clone, PartialEq)]
pub struct Done {
    /// Every fit converged.
    pub converged: bool,
    /// One line per fit that did not converge or failed in a sweep (for
    /// stderr; the output says the same).
    pub notices: Vec<String>,
}

impl FitJob {
    /// A job with the command line's defaults: the model's columns, every
    /// row, 500 iterations per start.
    pub fn new(model: ModelChoice, inputs: Vec<String>, output: &str) -> FitJob {
        FitJob {
            model,
            inputs,
            output: output.to_owned(),
            x: None,
            y: None,
            range: None,
            conditions: Vec::new(),
            envelope: None,
            group_by: None,
            sweep: false,
            curve: None,
            max_iters: SolverOptions::default().max_iters,
            err: None,
        }
    }

    fn columns(&self) -> Result<(String, String)> {
        let defaults = self.model.default_columns();
        let x = self.x.clone().or(defaults.map(|d| d.0.to_owned()));
        let y = self.y.clone().or(defaults.map(|d| d.1.to_owned()));
        match (x, y) {
            (Some(x), Some(y)) => Ok((x, y)),
            _ => Err(Error::Usage(format!(
                "the {} model has no default columns: give --x COL and --y COL",
                self.model.name()
            ))),
        }
    }

    fn is_sweep(&self) -> bool {
        self.inputs.len() > 1 || self.group_by.is_some() || self.sweep
    }

    /// Checks the options, fits, writes the output; an error writes nothing.
    pub fn run(&self) -> Result<Done> {
        let (x, y) = self.columns()?;
        let range = match &self.range {
            Some(r) => Range::parse(r)?,
            None => Range::default(),
        };
        let conditions: Vec<Condition> = self
            .conditions
            .iter()
            .map(|c| Condition::parse(c))
            .collect::<Result<_>>()?;
        if self.inputs.is_empty() {
            return Err(Error::Usage("no input table given".into()));
        }
        if self.inputs.iter().filter(|i| *i == "-").count() > 1 {
            return Err(Error::Usage(
                "`-` (standard input) can be given only once".into(),
            ));
        }
        if let Some(w) = self.envelope
            && !(w > 0.0 && w.is_finite())
        {
            return Err(Error::Usage(format!(
                "--envelope {w}: the window width must be a positive number (x units)"
            )));
        }
        if self.max_iters == 0 {
            return Err(Error::Usage("--max-iters must be at least 1".into()));
        }
        self.model.check()?;
        if self.is_sweep() && self.curve.is_some() {
            return Err(Error::Usage(
                "--curve writes the points of one fit; it does not go with a sweep".into(),
            ));
        }
        if let Some(c) = &self.curve
            && (c == "-" || c == &self.output)
        {
            return Err(Error::Usage(
                "--curve needs a file of its own (not `-`, not the -o output)".into(),
            ));
        }
        let opts = FitOptions {
            range,
            envelope: self.envelope,
            solver: SolverOptions {
                max_iters: self.max_iters,
                ..SolverOptions::default()
            },
        };
        let mut required: Vec<&str> = vec![&x, &y];
        required.extend(conditions.iter().map(|c| c.column.as_str()));
        if let Some(g) = &self.group_by {
            required.push(g);
        }
        if let Some(e) = &self.err {
            required.push(e);
        }
        // An ensemble's member column, when there is one (fitted through
        // the members' mean; docs/fit.md "Ensembles").
        let mut optional: Vec<&str> = self.model.optional_columns().to_vec();
        if ![x.as_str(), y.as_str()].contains(&MEMBER_COLUMN) {
            optional.push(MEMBER_COLUMN);
        }
        let read = |input: &str| Table::read(input, &required, &optional);
        if self.is_sweep() {
            let target = parquet_target(&self.output)?;
            self.run_sweep(&x, &y, &conditions, &opts, read, &target)
        } else {
            self.run_one(&x, &y, &conditions, &opts, read(&self.inputs[0])?)
        }
    }

    fn stage(&self, input: &str, x: &str, y: &str, model: &dyn Model) -> StageRecord {
        stage_record(
            self.model.name(),
            input,
            json!({
                "model": self.model.name(),
                "x": x,
                "y": y,
                "range": self.range,
                "where": self.conditions,
                "group_by": self.group_by,
                "envelope": self.envelope,
                "max_iters": self.max_iters,
                "err": self.err,
                "settings": model.settings(),
            }),
        )
    }

    fn run_one(
        &self,
        x: &str,
        y: &str,
        conditions: &[Condition],
        opts: &FitOptions,
        table: Table,
    ) -> Result<Done> {
        let model = self.model.build(x, y, Some(&table));
        let rows = table.select(conditions);
        let (mut result, curve) = fit_rows(
            model.as_ref(),
            &table,
            x,
            y,
            self.err.as_deref(),
            &rows,
            opts,
            self.curve.is_some(),
        )?;
        result.selection = selection_keys(conditions);
        let stage = self.stage(&table.input, x, y, model.as_ref());
        if let (Some(path), Some(curve)) = (&self.curve, &curve) {
            write_curve(
                &OutputTarget::parse(path),
                x,
                y,
                curve,
                table.carried_metadata(stage.clone())?,
            )?;
        }
        let mut stages = table.stages.clone();
        stages.push(stage);
        result.provenance = Provenance {
            input: table.input.clone(),
            metadata: table.other_metadata(),
            run: table.run,
            stages,
        };
        result.write(&OutputTarget::parse(&self.output))?;
        let mut notices = Vec::new();
        if !result.solver.converged {
            notices.push(format!(
                "{}: the {} fit did not converge ({} after {} iterations); \
                 the result is written with solver.converged = false",
                result.input, result.model, result.solver.termination, result.solver.iterations
            ));
        }
        Ok(Done {
            converged: result.solver.converged,
            notices,
        })
    }

    /// One row per (input, group). A fit that fails is a row with its
    /// error; an input that cannot be read stops the sweep.
    fn run_sweep(
        &self,
        x: &str,
        y: &str,
        conditions: &[Condition],
        opts: &FitOptions,
        read: impl Fn(&str) -> Result<Table>,
        target: &OutputTarget,
    ) -> Result<Done> {
        let mut rows_out: Vec<SweepRow> = Vec::new();
        let mut inputs: Vec<InputRecord> = Vec::new();
        let mut single: Option<Table> = None;
        let mut param_names: Vec<String> = Vec::new();
        let mut notices = Vec::new();
        for input in &self.inputs {
            let table = read(input)?;
            let model = self.model.build(x, y, Some(&table));
            for p in model.params() {
                if !param_names.contains(&p.name) {
                    param_names.push(p.name);
                }
            }
            for (group, rows) in self.groups(&table, conditions)? {
                let fit = GroupFit {
                    table: &table,
                    model: model.as_ref(),
                    x,
                    y,
                    opts,
                };
                let row = self.fit_group(&fit, conditions, group, &rows);
                if let Some(notice) = sweep_notice(&table, &row) {
                    notices.push(notice);
                }
                rows_out.push(row);
            }
            inputs.push(InputRecord {
                input: table.input.clone(),
                run: table.run.clone(),
                stages: table.stages.clone(),
            });
            if self.inputs.len() == 1 {
                single = Some(table);
            }
        }
        let options_model = self.model.build(x, y, None);
        let own = self.stage(&self.inputs.join(" "), x, y, options_model.as_ref());
        let metadata = match single {
            Some(table) => table.carried_metadata(own)?,
            None => vec![
                (STAGES_KEY.into(), to_json(&[own])),
                (INPUTS_KEY.into(), to_json(&inputs)),
            ],
        };
        let failed = write_sweep(target, &param_names, &rows_out, metadata)?;
        Ok(Done {
            converged: failed == 0,
            notices,
        })
    }

    /// The table's rows that `conditions` select, split by `--group-by`
    /// (one group of them all without it).
    fn groups(
        &self,
        table: &Table,
        conditions: &[Condition],
    ) -> Result<Vec<(Option<GroupKey>, Vec<usize>)>> {
        let selected = table.select(conditions);
        Ok(match &self.group_by {
            Some(g) => table
                .groups(g, &selected)?
                .into_iter()
                .map(|(k, r)| (Some(k), r))
                .collect(),
            None => vec![(None, selected)],
        })
    }

    /// The sweep's row for one group's rows: the fit with its selection and
    /// provenance, or the fit's error.
    fn fit_group(
        &self,
        fit: &GroupFit<'_>,
        conditions: &[Condition],
        group: Option<GroupKey>,
        rows: &[usize],
    ) -> SweepRow {
        let (table, model, x, y) = (fit.table, fit.model, fit.x, fit.y);
        let mut selection = selection_keys(conditions);
        selection.extend(group.clone());
        let mut stages = table.stages.clone();
        stages.push(self.stage(&table.input, x, y, model));
        let err = self.err.as_deref();
        let outcome = fit_rows(model, table, x, y, err, rows, fit.opts, false)
            .map(|(mut r, _)| {
                r.selection = selection.clone();
                r.provenance = Provenance {
                    input: table.input.clone(),
                    run: table.run.clone(),
                    stages,
                    metadata: table.other_metadata(),
                };
                r
            })
            .map_err(|e| e.to_string());
        SweepRow {
            input: table.input.clone(),
            selection,
            group,
            run: table.run.clone(),
            outcome,
        }
    }
}

/// One input's fit of a sweep: the table, the model built for it, the
/// columns and the options.
struct GroupFit<'a> {
    table: &'a Table,
    model: &'a dyn Model,
    x: &'a str,
    y: &'a str,
    opts: &'a FitOptions,
}

/// What a sweep says of a row on standard error: its fit's error, or that
/// its fit did not converge; nothing for a converged fit.
fn sweep_notice(table: &Table, row: &SweepRow) -> Option<String> {
    let group_text = row
        .group
        .as_ref()
        .map(|g| format!(" [{}={}]", g.column, g.value))
        .unwrap_or_default();
    match &row.outcome {
        Err(e) => Some(format!("{e}{group_text} (its row has status error)")),
        Ok(r) if !r.solver.converged => Some(format!(
            "{}{group_text}: the {} fit did not converge ({})",
            table.input, r.model, r.solver.termination
        )),
        Ok(_) => None,
    }
}

pub(crate) fn to_json<T: Serialize + ?Sized>(value: &T) -> String {
    serde_json::to_string(value).expect("records serialise")
}

fn selection_keys(conditions: &[Condition]) -> Vec<GroupKey> {
    conditions
        .iter()
        .map(|c| GroupKey {
            column: c.column.clone(),
            value: c.value.clone(),
        })
        .collect()
}

/// Writes the fitted points as a Parquet table: the x and y columns under
/// their input names (y as `Y_y` when both are one column),
/// [`Curve::FITTED_COLUMN`] and [`Curve::RESIDUAL_COLUMN`], with `metadata` (the input's, this fit's stage last).
fn write_curve(
    target: &OutputTarget,
    x: &str,
    y: &str,
    curve: &Curve,
    metadata: Vec<(String, String)>,
) -> Result<()> {
    let y_name = if x == y {
        format!("{y}_y")
    } else {
        y.to_owned()
    };
    let schema = Arc::new(Schema::new(vec![
        Field::new(x, DataType::Float64, false),
        Field::new(y_name, DataType::Float64, false),
        Field::new(Curve::FITTED_COLUMN, DataType::Float64, false),
        Field::new(Curve::RESIDUAL_COLUMN, DataType::Float64, false),
    ]));
    let cols: Vec<ArrayRef> = [&curve.x, &curve.y, &curve.fitted, &curve.residual]
        .iter()
        .map(|v| Arc::new(Float64Array::from((*v).clone())) as ArrayRef)
        .collect();
    let batch = RecordBatch::try_new(schema.clone(), cols).map_err(|e| Error::Output {
        path: target.display_name(),
        problem: format!("cannot build the curve table ({e})"),
    })?;
    let mut w = TableWriter::create(
        target,
        schema,
        chain_io::writer_properties(curve.x.len().max(1)),
    )?;
    w.write(&batch)?;
    w.finish(metadata)?;
    Ok(())
}
