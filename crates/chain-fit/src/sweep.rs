//! Sweep mode: one model over many inputs (or over the groups of one
//! table) → a Parquet table with one row per fit, ready for the next fit
//! (Fig. 4 is a power law through erfc fits).

use std::sync::Arc;

use arrow_array::{
    ArrayRef, BooleanArray, Float64Array, RecordBatch, StringArray, UInt32Array, UInt64Array,
};
use arrow_schema::{DataType, Field, Schema};
use chain_io::{OutputTarget, TableWriter, writer_properties};
use serde_json::Value;

use crate::error::{Error, Result};
use crate::result::{FitResult, GroupKey};

/// One fit of a sweep: its input, the rows it selected, and the result or
/// the one-line error that stopped it.
#[derive(Debug, Clone)]
pub struct SweepRow {
    pub input: String,
    pub selection: Vec<GroupKey>,
    /// `--group-by` value of this row, if grouping.
    pub group: Option<GroupKey>,
    pub run: Value,
    pub outcome: std::result::Result<FitResult, String>,
}

/// What a run record says about the system, for fits of fits.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunDescriptors {
    pub name: Option<String>,
    pub grain_count: Option<u32>,
    /// Density of grain 1.
    pub density: Option<f64>,
    /// D of contact 1 (grain 1 – grain 2).
    pub d_g: Option<f64>,
    /// D_w of the left (contact 0) and right (contact N) walls.
    pub d_w_left: Option<f64>,
    pub d_w_right: Option<f64>,
}

impl RunDescriptors {
    /// Reads what it can from a `chain.run` JSON (missing fields → None).
    pub fn from_run(run: &Value) -> RunDescriptors {
        let contacts = run.get("contacts").and_then(Value::as_array);
        let d_of = |k: usize| -> Option<f64> { contacts?.get(k)?.get("d_mm_us2_per_mg")?.as_f64() };
        let n = run.get("grain_count").and_then(Value::as_u64);
        RunDescriptors {
            name: run.get("name").and_then(Value::as_str).map(str::to_owned),
            grain_count: n.map(|n| n as u32),
            density: run
                .get("grains")
                .and_then(Value::as_array)
                .and_then(|g| g.first())
                .and_then(|g| g.get("material"))
                .and_then(|m| m.get("density_mg_per_mm3"))
                .and_then(Value::as_f64)
                .filter(|d| *d > 0.0),
            d_g: if n.unwrap_or(0) >= 2 { d_of(1) } else { None },
            d_w_left: d_of(0),
            d_w_right: n.and_then(|n| d_of(n as usize)),
        }
    }
}

fn f64_col(v: Vec<Option<f64>>) -> ArrayRef {
    Arc::new(Float64Array::from(v))
}

fn str_col(v: Vec<Option<String>>) -> ArrayRef {
    Arc::new(StringArray::from(v))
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
    let mut fields: Vec<Field> = Vec::new();
    let mut cols: Vec<ArrayRef> = Vec::new();
    let mut push = |name: &str, dt: DataType, nullable: bool, col: ArrayRef| {
        fields.push(Field::new(name, dt, nullable));
        cols.push(col);
    };
    let ok = |r: &SweepRow| r.outcome.as_ref().ok().cloned();
    let results: Vec<Option<FitResult>> = rows.iter().map(ok).collect();
    push(
        "input",
        DataType::Utf8,
        false,
        str_col(rows.iter().map(|r| Some(r.input.clone())).collect()),
    );
    // The group-by column under its own name: numbers if every value is one.
    if let Some(col) = rows
        .iter()
        .find_map(|r| r.group.as_ref().map(|g| g.column.clone()))
    {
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
            Some(n) => push(&col, DataType::Float64, true, f64_col(n)),
            None => push(&col, DataType::Utf8, true, str_col(values)),
        }
    }
    push(
        "selection",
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
    push(
        "status",
        DataType::Utf8,
        false,
        str_col(
            results
                .iter()
                .map(|r| {
                    Some(match r {
                        Some(f) => f.solver.status.clone(),
                        None => "error".into(),
                    })
                })
                .collect(),
        ),
    );
    push(
        "converged",
        DataType::Boolean,
        false,
        Arc::new(BooleanArray::from(
            results
                .iter()
                .map(|r| r.as_ref().is_some_and(|f| f.solver.converged))
                .collect::<Vec<bool>>(),
        )),
    );
    push(
        "error",
        DataType::Utf8,
        true,
        str_col(
            rows.iter()
                .map(|r| r.outcome.as_ref().err().cloned())
                .collect(),
        ),
    );
    push(
        "iterations",
        DataType::UInt64,
        true,
        Arc::new(UInt64Array::from(
            results
                .iter()
                .map(|r| r.as_ref().map(|f| f.solver.iterations))
                .collect::<Vec<_>>(),
        )),
    );
    push(
        "n_points",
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
        ("x_first", |f| f.range.x_first),
        ("x_last", |f| f.range.x_last),
        ("r_squared", |f| f.statistics.r_squared),
        ("residual_std", |f| f.statistics.residual_std),
    ];
    for (name, get) in stats {
        push(
            name,
            DataType::Float64,
            true,
            f64_col(results.iter().map(|r| r.as_ref().map(get)).collect()),
        );
    }
    for p in params {
        push(
            p,
            DataType::Float64,
            true,
            f64_col(
                results
                    .iter()
                    .map(|r| {
                        r.as_ref()
                            .and_then(|f| f.parameters.get(p))
                            .map(|v| v.value)
                    })
                    .collect(),
            ),
        );
        push(
            &format!("{p}_se"),
            DataType::Float64,
            true,
            f64_col(
                results
                    .iter()
                    .map(|r| {
                        r.as_ref()
                            .and_then(|f| f.parameters.get(p))
                            .map(|v| v.stderr)
                    })
                    .collect(),
            ),
        );
    }
    let mut derived: Vec<String> = Vec::new();
    for f in results.iter().flatten() {
        for k in f.derived.keys() {
            if !derived.contains(k) && !params.contains(k) {
                derived.push(k.clone());
            }
        }
    }
    for d in &derived {
        push(
            d,
            DataType::Float64,
            true,
            f64_col(
                results
                    .iter()
                    .map(|r| r.as_ref().and_then(|f| f.derived.get(d)).map(|v| v.value))
                    .collect(),
            ),
        );
        push(
            &format!("{d}_se"),
            DataType::Float64,
            true,
            f64_col(
                results
                    .iter()
                    .map(|r| {
                        r.as_ref()
                            .and_then(|f| f.derived.get(d))
                            .and_then(|v| v.stderr)
                    })
                    .collect(),
            ),
        );
    }
    let desc: Vec<RunDescriptors> = rows
        .iter()
        .map(|r| RunDescriptors::from_run(&r.run))
        .collect();
    push(
        "run_name",
        DataType::Utf8,
        true,
        str_col(desc.iter().map(|d| d.name.clone()).collect()),
    );
    push(
        "grain_count",
        DataType::UInt32,
        true,
        Arc::new(UInt32Array::from(
            desc.iter().map(|d| d.grain_count).collect::<Vec<_>>(),
        )),
    );
    type GetD = fn(&RunDescriptors) -> Option<f64>;
    let run_cols: [(&str, GetD); 6] = [
        ("density_mg_per_mm3", |d| d.density),
        ("d_g_mm_us2_per_mg", |d| d.d_g),
        ("d_w_left_mm_us2_per_mg", |d| d.d_w_left),
        ("d_w_right_mm_us2_per_mg", |d| d.d_w_right),
        ("rho_d_g_us2_per_mm2", |d| Some(d.density? * d.d_g?)),
        ("rho_d_w_us2_per_mm2", |d| Some(d.density? * d.d_w_left?)),
    ];
    for (name, get) in run_cols {
        push(
            name,
            DataType::Float64,
            true,
            f64_col(desc.iter().map(get).collect()),
        );
    }
    let schema = Arc::new(Schema::new(fields));
    let batch = RecordBatch::try_new(schema.clone(), cols).map_err(|e| Error::Output {
        path: target.display_name().display().to_string(),
        problem: format!("cannot build the sweep table ({e})"),
    })?;
    let mut w = TableWriter::create(target, schema, writer_properties(rows.len().max(1)))?;
    w.write(&batch)?;
    w.finish(metadata)?;
    Ok(results
        .iter()
        .filter(|r| !r.as_ref().is_some_and(|f| f.solver.converged))
        .count())
}
