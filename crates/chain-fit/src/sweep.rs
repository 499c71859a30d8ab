//! Sweep mode: one model over many inputs (or over the groups of one
//! table) → a Parquet table with one row per fit, ready for the next fit
//! (Fig. 4 is a power law through erfc fits).
//!
//! The fixed columns are named once, in [`col`]; between `residual_std`
//! and `run_name` come the model's parameters and derived quantities, each
//! with its standard error (`NAME_se`, classical) and the members'
//! (`NAME_se_members`, jackknife over an ensemble's members; null for one). The run columns come from the
//! input's typed `chain.run` ([`RunRecord`]).

use std::sync::Arc;

use arrow_array::{
    ArrayRef, BooleanArray, Float64Array, RecordBatch, StringArray, UInt32Array, UInt64Array,
};
use arrow_schema::{DataType, Field, Schema};
use chain_io::{OutputTarget, RunRecord, TableWriter, writer_properties};
use chain_physics::Side;

use crate::error::{Error, Result};
use crate::result::{DerivedValue, FitResult, GroupKey, ParamValue, StderrKind};

/// One number of a fitted parameter (its value or one of its errors).
type ParamField = fn(&ParamValue) -> Option<f64>;
/// One number of a derived quantity (its value or one of its errors).
type DerivedField = fn(&DerivedValue) -> Option<f64>;

/// The fixed columns of a sweep table, in order (docs/fit.md, "Sweep table").
#[allow(non_upper_case_globals)]
pub mod col {
    /// The input's name (text).
    pub const input: &str = "input";
    /// `COL=VALUE,…` of `--where` and `--group-by` (text, null if none).
    pub const selection: &str = "selection";
    /// `converged`, `not-converged` or `error` (text).
    pub const status: &str = "status";
    /// Whether the solver converged (bool).
    pub const converged: &str = "converged";
    /// The one-line message of a fit that failed (text, null if fitted).
    pub const error: &str = "error";
    /// The solver's iterations (u64, null if the fit failed).
    pub const iterations: &str = "iterations";
    /// The points fitted (u64).
    pub const n_points: &str = "n_points";
    /// The smallest x fitted (f64).
    pub const x_first: &str = "x_first";
    /// The largest x fitted (f64).
    pub const x_last: &str = "x_last";
    /// R² of the fit (f64).
    pub const r_squared: &str = "r_squared";
    /// The residual standard deviation (f64).
    pub const residual_std: &str = "residual_std";
    /// `chain.run.name`.
    pub const run_name: &str = "run_name";
    /// N, `chain.run.grain_count`.
    pub const grain_count: &str = "grain_count";
    /// The density of grain 1.
    pub const density_mg_per_mm3: &str = "density_mg_per_mm3";
    /// D of the grain–grain contacts ([`RunRecord::d_g`](chain_io::RunRecord::d_g)).
    pub const d_g_mm_us2_per_mg: &str = "d_g_mm_us2_per_mg";
    /// D_w of the left wall ([`RunRecord::d_w`](chain_io::RunRecord::d_w)).
    pub const d_w_left_mm_us2_per_mg: &str = "d_w_left_mm_us2_per_mg";
    /// D_w of the right wall.
    pub const d_w_right_mm_us2_per_mg: &str = "d_w_right_mm_us2_per_mg";
    /// ρD of the grains ([`RunRecord::rho_d`](chain_io::RunRecord::rho_d)).
    pub const rho_d_g_us2_per_mm2: &str = "rho_d_g_us2_per_mm2";
    /// ρD_w: [`RunRecord::rho_d_w`](chain_io::RunRecord::rho_d_w) of the
    /// right wall (the grain next to the far wall), as the value spec `rho-dw`.
    pub const rho_d_w_us2_per_mm2: &str = "rho_d_w_us2_per_mm2";
}

/// The suffix of a standard-error column (`sigma_us` → `sigma_us_se`).
pub const SE_SUFFIX: &str = "_se";
/// The suffix of the members' (jackknife) standard-error column
/// (`sigma_us` → `sigma_us_se_members`; null for a fit of one series).
pub const SE_MEMBERS_SUFFIX: &str = "_se_members";

/// The fixed columns before the model's, in order.
pub const LEADING: [&str; 11] = [
    col::input,
    col::selection,
    col::status,
    col::converged,
    col::error,
    col::iterations,
    col::n_points,
    col::x_first,
    col::x_last,
    col::r_squared,
    col::residual_std,
];

/// The run columns after the model's, in order.
pub const RUN_COLUMNS: [&str; 8] = [
    col::run_name,
    col::grain_count,
    col::density_mg_per_mm3,
    col::d_g_mm_us2_per_mg,
    col::d_w_left_mm_us2_per_mg,
    col::d_w_right_mm_us2_per_mg,
    col::rho_d_g_us2_per_mm2,
    col::rho_d_w_us2_per_mm2,
];

/// One fit of a sweep: its input, the rows it selected, and the result or
/// the one-line error that stopped it.
#[derive(Debug, Clone)]
pub struct SweepRow {
    /// The input's name.
    pub input: String,
    /// The `--where` conditions and the `--group-by` value that selected
    /// its rows.
    pub selection: Vec<GroupKey>,
    /// `--group-by` value of this row, if grouping.
    pub group: Option<GroupKey>,
    /// The input's `chain.run`, where it has one.
    pub run: Option<RunRecord>,
    /// The result, or the one-line error that stopped the fit.
    pub outcome: std::result::Result<FitResult, String>,
}

/// A material constant of the run, `None` where the record has no real
/// material (a synthetic record's density is 0).
fn material(v: Option<f64>) -> Option<f64> {
    v.filter(|v| *v > 0.0)
}

/// A number column; an undefined value (NaN, ±inf: a standard error of a
/// singular fit) is written as null, as readers refuse non-finite numbers.
fn f64_col(v: Vec<Option<f64>>) -> ArrayRef {
    Arc::new(Float64Array::from(
        v.into_iter()
            .map(|x| x.filter(|x| x.is_finite()))
            .collect::<Vec<_>>(),
    ))
}

fn str_col(v: Vec<Option<String>>) -> ArrayRef {
    Arc::new(StringArray::from(v))
}

/// The columns of a table being built, in order.
#[derive(Default)]
struct Columns {
    fields: Vec<Field>,
    arrays: Vec<ArrayRef>,
}

impl Columns {
    fn push(&mut self, name: &str, dt: DataType, nullable: bool, col: ArrayRef) {
        self.fields.push(Field::new(name, dt, nullable));
        self.arrays.push(col);
    }
}

/// Writes the sweep table. `params` are the model's parameter names (one
/// value column and one `_se` column each); the derived quantities of the
/// successful fits get columns too. Returns the number of rows whose fit
/// failed or did not converge.
pub fn write_sweep(
    target: &OutputTarget,
    params: &[String],
    rows: &[SweepRow],
    metadata: Vec<(String, String)>,
) -> Result<usize> {
    let results: Vec<Option<FitResult>> = rows
        .iter()
        .map(|r| r.outcome.as_ref().ok().cloned())
        .collect();
    let mut cols = Columns::default();
    cols.push(
        col::input,
        DataType::Utf8,
        false,
        str_col(rows.iter().map(|r| Some(r.input.clone())).collect()),
    );
    push_group(&mut cols, rows);
    push_outcome(&mut cols, rows, &results);
    push_statistics(&mut cols, &results);
    push_parameters(&mut cols, params, &results);
    push_derived(&mut cols, params, &results);
    push_run(&mut cols, rows);
    write_table(target, cols, rows.len(), metadata)?;
    Ok(results
        .iter()
        .filter(|r| !r.as_ref().is_some_and(|f| f.solver.converged))
        .count())
}

/// The group-by column under its own name: numbers if every value is one.
fn push_group(cols: &mut Columns, rows: &[SweepRow]) {
    let Some(group_col) = rows
        .iter()
        .find_map(|r| r.group.as_ref().map(|g| g.column.clone()))
    else {
        return;
    };
    let values: Vec<Option<String>> = rows
        .iter()
        .map(|r| r.group.as_ref().map(|g| g.value.clone()))
        .collect();
    let nums: Option<Vec<Option<f64>>> = values
        .iter()
        .map(|v| match v {
            Some(s) => s.parse::<f64>().ok().map(Some),
            None => Some(None),
        })
        .collect();
    match nums {
        Some(n) => cols.push(&group_col, DataType::Float64, true, f64_col(n)),
        None => cols.push(&group_col, DataType::Utf8, true, str_col(values)),
    }
}

/// What each fit selected and how it ended: selection, status, converged,
/// error, iterations.
fn push_outcome(cols: &mut Columns, rows: &[SweepRow], results: &[Option<FitResult>]) {
    cols.push(
        col::selection,
        DataType::Utf8,
        true,
        str_col(
            rows.iter()
                .map(|r| {
                    (!r.selection.is_empty()).then(|| {
                        r.selection
                            .iter()
                            .map(|k| format!("{}={}", k.column, k.value))
                            .collect::<Vec<_>>()
                            .join(",")
                    })
                })
                .collect(),
        ),
    );
    cols.push(
        col::status,
        DataType::Utf8,
        false,
        str_col(
            results
                .iter()
                .map(|r| {
                    Some(match r {
                        Some(f) if f.solver.converged => "converged".into(),
                        Some(_) => "not-converged".into(),
                        None => "error".into(),
                    })
                })
                .collect(),
        ),
    );
    cols.push(
        col::converged,
        DataType::Boolean,
        false,
        Arc::new(BooleanArray::from(
            results
                .iter()
                .map(|r| r.as_ref().is_some_and(|f| f.solver.converged))
                .collect::<Vec<bool>>(),
        )),
    );
    cols.push(
        col::error,
        DataType::Utf8,
        true,
        str_col(
            rows.iter()
                .map(|r| r.outcome.as_ref().err().cloned())
                .collect(),
        ),
    );
    cols.push(
        col::iterations,
        DataType::UInt64,
        true,
        Arc::new(UInt64Array::from(
            results
                .iter()
                .map(|r| r.as_ref().map(|f| f.solver.iterations))
                .collect::<Vec<_>>(),
        )),
    );
}

/// The fit's points, range and goodness: n_points, x_first, x_last,
/// r_squared, residual_std.
fn push_statistics(cols: &mut Columns, results: &[Option<FitResult>]) {
    cols.push(
        col::n_points,
        DataType::UInt64,
        true,
        Arc::new(UInt64Array::from(
            results
                .iter()
                .map(|r| r.as_ref().map(|f| f.statistics.n_points as u64))
                .collect::<Vec<_>>(),
        )),
    );
    type Get = fn(&FitResult) -> f64;
    let stats: [(&str, Get); 4] = [
        (col::x_first, |f| f.range.x_first),
        (col::x_last, |f| f.range.x_last),
        (col::r_squared, |f| f.statistics.r_squared),
        (col::residual_std, |f| f.statistics.residual_std),
    ];
    for (name, get) in stats {
        cols.push(
            name,
            DataType::Float64,
            true,
            f64_col(results.iter().map(|r| r.as_ref().map(get)).collect()),
        );
    }
}

/// Each parameter's value, classical s.e. and jackknife s.e., in that order.
fn push_parameters(cols: &mut Columns, params: &[String], results: &[Option<FitResult>]) {
    let per_parameter: [(&str, ParamField); 3] = [
        ("", |v| Some(v.value)),
        (SE_SUFFIX, |v| Some(v.stderr_classical)),
        (SE_MEMBERS_SUFFIX, |v| {
            (v.stderr_kind == StderrKind::MembersJackknife).then_some(v.stderr)
        }),
    ];
    for p in params {
        for (suffix, field) in per_parameter {
            cols.push(
                &format!("{p}{suffix}"),
                DataType::Float64,
                true,
                f64_col(
                    results
                        .iter()
                        .map(|r| r.as_ref().and_then(|f| f.parameters.get(p)).and_then(field))
                        .collect(),
                ),
            );
        }
    }
}

/// Each derived quantity of the successful fits (in the order first met,
/// none that is also a parameter): value, classical s.e. and jackknife
/// s.e., as the parameters'.
fn push_derived(cols: &mut Columns, params: &[String], results: &[Option<FitResult>]) {
    let mut derived: Vec<String> = Vec::new();
    for f in results.iter().flatten() {
        for k in f.derived.keys() {
            if !derived.contains(k) && !params.contains(k) {
                derived.push(k.clone());
            }
        }
    }
    let per_derived: [(&str, DerivedField); 3] = [
        ("", |v| Some(v.value)),
        (SE_SUFFIX, |v| v.stderr_classical),
        (SE_MEMBERS_SUFFIX, |v| {
            v.stderr
                .filter(|_| v.stderr_kind == StderrKind::MembersJackknife)
        }),
    ];
    for d in &derived {
        for (suffix, field) in per_derived {
            cols.push(
                &format!("{d}{suffix}"),
                DataType::Float64,
                true,
                f64_col(
                    results
                        .iter()
                        .map(|r| r.as_ref().and_then(|f| f.derived.get(d)).and_then(field))
                        .collect(),
                ),
            );
        }
    }
}

/// The run columns ([`RUN_COLUMNS`]) from each input's `chain.run`.
fn push_run(cols: &mut Columns, rows: &[SweepRow]) {
    let runs: Vec<Option<&RunRecord>> = rows.iter().map(|r| r.run.as_ref()).collect();
    cols.push(
        col::run_name,
        DataType::Utf8,
        true,
        str_col(
            runs.iter()
                .map(|r| r.and_then(|r| r.name.clone()))
                .collect(),
        ),
    );
    cols.push(
        col::grain_count,
        DataType::UInt32,
        true,
        Arc::new(UInt32Array::from(
            runs.iter()
                .map(|r| r.map(|r| r.grain_count))
                .collect::<Vec<_>>(),
        )),
    );
    type GetRun = fn(&RunRecord) -> Option<f64>;
    let run_cols: [(&str, GetRun); 6] = [
        (col::density_mg_per_mm3, |r| {
            material(Some(r.end_grain(Side::Left).material.density_mg_per_mm3))
        }),
        (col::d_g_mm_us2_per_mg, |r| r.d_g()),
        (col::d_w_left_mm_us2_per_mg, |r| r.d_w(Side::Left)),
        (col::d_w_right_mm_us2_per_mg, |r| r.d_w(Side::Right)),
        (col::rho_d_g_us2_per_mm2, |r| material(r.rho_d())),
        (col::rho_d_w_us2_per_mm2, |r| {
            material(r.rho_d_w(Side::Right))
        }),
    ];
    for (name, get) in run_cols {
        cols.push(
            name,
            DataType::Float64,
            true,
            f64_col(runs.iter().map(|r| r.and_then(get)).collect()),
        );
    }
}

/// Writes `cols` as one batch of `n_rows` rows with `metadata`.
fn write_table(
    target: &OutputTarget,
    cols: Columns,
    n_rows: usize,
    metadata: Vec<(String, String)>,
) -> Result<()> {
    let schema = Arc::new(Schema::new(cols.fields));
    let batch = RecordBatch::try_new(schema.clone(), cols.arrays).map_err(|e| Error::Output {
        path: target.display_name(),
        problem: format!("cannot build the sweep table ({e})"),
    })?;
    let mut w = TableWriter::create(target, schema, writer_properties(n_rows.max(1)))?;
    w.write(&batch)?;
    w.finish(metadata)?;
    Ok(())
}
