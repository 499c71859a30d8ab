//! Reading the columns a fit needs from any Parquet table of the toolkit,
//! with row selection (`--where COL=VALUE`) and grouping (`--group-by`).

use std::collections::BTreeMap;

use arrow_array::{Array, RecordBatch, cast::AsArray, types};
use arrow_schema::DataType;
use chain_io::{RUN_KEY, STAGES_KEY, TableReader};

use crate::data::Data;
use crate::error::{Error, Result};
use crate::result::GroupKey;

/// A column's values, read as numbers or as text.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    Num(Vec<Option<f64>>),
    Text(Vec<Option<String>>),
}

impl Values {
    fn len(&self) -> usize {
        match self {
            Values::Num(v) => v.len(),
            Values::Text(v) => v.len(),
        }
    }

    /// The value of row `i` as text (numbers as Rust prints them:
    /// 19.0 → `19`); `None` for a null.
    pub fn text(&self, i: usize) -> Option<String> {
        match self {
            Values::Num(v) => v[i].map(|x| x.to_string()),
            Values::Text(v) => v[i].clone(),
        }
    }
}

/// `COL=VALUE`: keep the rows whose `COL` equals `VALUE`.
#[derive(Debug, Clone, PartialEq)]
pub struct Condition {
    pub column: String,
    pub value: String,
}

impl Condition {
    pub fn parse(s: &str) -> Result<Condition> {
        match s.split_once('=') {
            Some((c, v)) if !c.trim().is_empty() => Ok(Condition {
                column: c.trim().to_owned(),
                value: v.trim().to_owned(),
            }),
            _ => Err(Error::Usage(format!(
                "--where `{s}`: expected COLUMN=VALUE, e.g. --where grain=1"
            ))),
        }
    }

    fn matches(&self, values: &Values, i: usize) -> bool {
        match values {
            Values::Num(v) => match (v[i], self.value.parse::<f64>()) {
                (Some(x), Ok(want)) => {
                    x == want || (x - want).abs() <= 1e-12 * want.abs().max(x.abs())
                }
                _ => false,
            },
            Values::Text(v) => v[i].as_deref() == Some(self.value.as_str()),
        }
    }
}

/// The columns of one input, read once.
#[derive(Debug, Clone)]
pub struct Loaded {
    pub input: String,
    pub metadata: BTreeMap<String, String>,
    pub rows: usize,
    pub columns: BTreeMap<String, Values>,
}

fn numeric(col: &dyn Array) -> Option<Vec<Option<f64>>> {
    macro_rules! prim {
        ($t:ty) => {{
            let a = col.as_primitive::<$t>();
            Some(
                (0..a.len())
                    .map(|i| {
                        if a.is_null(i) {
                            None
                        } else {
                            Some(a.value(i) as f64)
                        }
                    })
                    .collect(),
            )
        }};
    }
    match col.data_type() {
        DataType::Float64 => prim!(types::Float64Type),
        DataType::Float32 => prim!(types::Float32Type),
        DataType::Int8 => prim!(types::Int8Type),
        DataType::Int16 => prim!(types::Int16Type),
        DataType::Int32 => prim!(types::Int32Type),
        DataType::Int64 => prim!(types::Int64Type),
        DataType::UInt8 => prim!(types::UInt8Type),
        DataType::UInt16 => prim!(types::UInt16Type),
        DataType::UInt32 => prim!(types::UInt32Type),
        DataType::UInt64 => prim!(types::UInt64Type),
        _ => None,
    }
}

fn textual(col: &dyn Array) -> Option<Vec<Option<String>>> {
    let get = |i: usize| -> bool { col.is_null(i) };
    match col.data_type() {
        DataType::Utf8 => {
            let a = col.as_string::<i32>();
            Some(
                (0..a.len())
                    .map(|i| (!get(i)).then(|| a.value(i).to_owned()))
                    .collect(),
            )
        }
        DataType::LargeUtf8 => {
            let a = col.as_string::<i64>();
            Some(
                (0..a.len())
                    .map(|i| (!get(i)).then(|| a.value(i).to_owned()))
                    .collect(),
            )
        }
        DataType::Boolean => {
            let a = col.as_boolean();
            Some(
                (0..a.len())
                    .map(|i| (!get(i)).then(|| a.value(i).to_string()))
                    .collect(),
            )
        }
        _ => None,
    }
}

impl Loaded {
    /// Opens `arg` (`-` for stdin) and reads the `required` columns
    /// (duplicates are fine) and those of `optional` that exist. A missing
    /// required column or an unsupported type is an error naming the file,
    /// the column and the columns it does have.
    pub fn read(arg: &str, required: &[&str], optional: &[&str]) -> Result<Loaded> {
        let reader = TableReader::open(arg)?;
        let input = reader.name().display().to_string();
        let schema = reader.schema().clone();
        let mut wanted: Vec<&str> = Vec::new();
        for c in required {
            if !wanted.contains(c) {
                wanted.push(c);
            }
        }
        for c in optional {
            if !wanted.contains(c) && schema.field_with_name(c).is_ok() {
                wanted.push(c);
            }
        }
        for c in &wanted {
            let field = schema.field_with_name(c).map_err(|_| Error::Column {
                input: input.clone(),
                column: (*c).to_owned(),
                problem: format!(
                    "missing; the file has: {}",
                    schema
                        .fields()
                        .iter()
                        .map(|f| f.name().as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            })?;
            let ok = matches!(
                field.data_type(),
                DataType::Float64
                    | DataType::Float32
                    | DataType::Int8
                    | DataType::Int16
                    | DataType::Int32
                    | DataType::Int64
                    | DataType::UInt8
                    | DataType::UInt16
                    | DataType::UInt32
                    | DataType::UInt64
                    | DataType::Utf8
                    | DataType::LargeUtf8
                    | DataType::Boolean
            );
            if !ok {
                return Err(Error::Column {
                    input: input.clone(),
                    column: (*c).to_owned(),
                    problem: format!(
                        "has type {}, expected a number, a string or a boolean",
                        field.data_type()
                    ),
                });
            }
        }
        let metadata = reader.metadata().clone();
        let mut out: BTreeMap<String, Values> = BTreeMap::new();
        let mut rows = 0usize;
        for batch in reader.batches(&wanted, 1 << 16)? {
            let batch: RecordBatch = batch?;
            rows += batch.num_rows();
            for c in &wanted {
                let col = batch.column_by_name(c).ok_or_else(|| Error::Column {
                    input: input.clone(),
                    column: (*c).to_owned(),
                    problem: "missing from a record batch".into(),
                })?;
                let entry = out.entry((*c).to_owned());
                if let Some(v) = numeric(col.as_ref()) {
                    match entry.or_insert_with(|| Values::Num(Vec::new())) {
                        Values::Num(all) => all.extend(v),
                        Values::Text(_) => unreachable!("a column keeps its type"),
                    }
                } else if let Some(v) = textual(col.as_ref()) {
                    match entry.or_insert_with(|| Values::Text(Vec::new())) {
                        Values::Text(all) => all.extend(v),
                        Values::Num(_) => unreachable!("a column keeps its type"),
                    }
                }
            }
        }
        for c in &wanted {
            out.entry((*c).to_owned())
                .or_insert_with(|| Values::Num(Vec::new()));
        }
        debug_assert!(out.values().all(|v| v.len() == rows));
        Ok(Loaded {
            input,
            metadata,
            rows,
            columns: out,
        })
    }

    /// `chain.run`, parsed (Null when absent).
    pub fn run_json(&self) -> Result<serde_json::Value> {
        match self.metadata.get(RUN_KEY) {
            None => Ok(serde_json::Value::Null),
            Some(raw) => serde_json::from_str(raw).map_err(|e| {
                Error::Io(chain_io::Error::Metadata {
                    path: self.input.clone().into(),
                    key: RUN_KEY.into(),
                    problem: format!("not valid JSON ({e})"),
                })
            }),
        }
    }

    /// `chain.stages`, parsed (empty when absent).
    pub fn stages_json(&self) -> Result<Vec<serde_json::Value>> {
        match self.metadata.get(STAGES_KEY) {
            None => Ok(Vec::new()),
            Some(raw) => serde_json::from_str(raw).map_err(|e| {
                Error::Io(chain_io::Error::Metadata {
                    path: self.input.clone().into(),
                    key: STAGES_KEY.into(),
                    problem: format!("not a JSON array ({e})"),
                })
            }),
        }
    }

    /// The metadata other than `chain.run`, `chain.stages` and the Arrow
    /// schema, each value parsed as JSON where it is JSON.
    pub fn other_metadata(&self) -> BTreeMap<String, serde_json::Value> {
        self.metadata
            .iter()
            .filter(|(k, _)| ![RUN_KEY, STAGES_KEY, "ARROW:schema"].contains(&k.as_str()))
            .map(|(k, v)| {
                let value = serde_json::from_str(v)
                    .unwrap_or_else(|_| serde_json::Value::String(v.clone()));
                (k.clone(), value)
            })
            .collect()
    }

    /// Row indices passing every condition.
    pub fn select(&self, conditions: &[Condition]) -> Vec<usize> {
        (0..self.rows)
            .filter(|&i| {
                conditions
                    .iter()
                    .all(|c| c.matches(&self.columns[&c.column], i))
            })
            .collect()
    }

    /// The distinct values of `column` over `rows`, in order of first
    /// appearance, each with its rows.
    pub fn groups(&self, column: &str, rows: &[usize]) -> Result<Vec<(GroupKey, Vec<usize>)>> {
        let values = &self.columns[column];
        let mut out: Vec<(GroupKey, Vec<usize>)> = Vec::new();
        for &i in rows {
            let v = values.text(i).ok_or_else(|| Error::Column {
                input: self.input.clone(),
                column: column.to_owned(),
                problem: format!("row {i}: null, cannot group by it"),
            })?;
            match out.iter_mut().find(|(k, _)| k.value == v) {
                Some((_, r)) => r.push(i),
                None => out.push((
                    GroupKey {
                        column: column.to_owned(),
                        value: v,
                    },
                    vec![i],
                )),
            }
        }
        Ok(out)
    }

    /// (x, y) of `rows` as fit data; a null or a text column is an error
    /// naming the row.
    pub fn data(&self, x: &str, y: &str, rows: &[usize]) -> Result<Data> {
        let col = |name: &str| -> Result<&Vec<Option<f64>>> {
            match &self.columns[name] {
                Values::Num(v) => Ok(v),
                Values::Text(_) => Err(Error::Column {
                    input: self.input.clone(),
                    column: name.to_owned(),
                    problem: "is text; a fit needs numbers".into(),
                }),
            }
        };
        let (xs, ys) = (col(x)?, col(y)?);
        let mut d = Data {
            input: self.input.clone(),
            x: Vec::with_capacity(rows.len()),
            y: Vec::with_capacity(rows.len()),
            rows: Vec::with_capacity(rows.len()),
        };
        for &i in rows {
            for (name, v) in [(x, xs[i]), (y, ys[i])] {
                if v.is_none() {
                    return Err(Error::Column {
                        input: self.input.clone(),
                        column: name.to_owned(),
                        problem: format!("row {i}: null, expected a number"),
                    });
                }
            }
            d.x.push(xs[i].unwrap());
            d.y.push(ys[i].unwrap());
            d.rows.push(i as u64);
        }
        Ok(d)
    }

    /// The first non-null number of an optional column (e.g. `mass_ref_mg`).
    pub fn first_number(&self, column: &str) -> Option<f64> {
        match self.columns.get(column)? {
            Values::Num(v) => v.iter().flatten().next().copied(),
            Values::Text(_) => None,
        }
    }
}
