//! One input table of a fit: its columns (read by
//! [`chain_io::TableReader::load`]), its typed provenance, row selection
//! (`--where COL=VALUE`), grouping (`--group-by`) and the (x, y) points.
//!
//! ```
//! use chain_fit::{Condition, Table};
//! use chain_io::tables::vmax;
//!
//! let dir = tempfile::tempdir()?;
//! let path = dir.path().join("vmax.parquet");
//! chain_testkit::synthetic::write_f64_table(
//!     &path,
//!     &[(vmax::col::t_us, vec![0.0, 10.0, 20.0]), (vmax::col::vmax_mm_per_us, vec![3.0, 2.0, 1.0])],
//!     vec![],
//! );
//! let table = Table::read(path.to_str().unwrap(), &[vmax::col::t_us, vmax::col::vmax_mm_per_us], &[])?;
//! assert!(table.run.is_none());
//! let rows = table.select(&[Condition::parse("t_us=10")?]);
//! let data = table.data(vmax::col::t_us, vmax::col::vmax_mm_per_us, &rows)?;
//! assert_eq!((data.x, data.y, data.rows), (vec![10.0], vec![2.0], vec![1]));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::collections::BTreeMap;

use chain_io::{
    ARROW_SCHEMA_KEY, Loaded, RUN_KEY, RunRecord, STAGES_KEY, StageRecord, TableReader, Values,
    carry_metadata,
};

use crate::data::Data;
use crate::error::{Error, Result};
use crate::result::GroupKey;

/// `COL=VALUE`: keep the rows whose `COL` equals `VALUE`.
#[derive(Debug, Clone, PartialEq)]
pub struct Condition {
    /// The column.
    pub column: String,
    /// The value its rows must hold, as given.
    pub value: String,
}

impl Condition {
    /// Parses `COL=VALUE` (a `--where` argument).
    pub fn parse(s: &str) -> Result<Condition> {
        match s.split_once('=') {
            Some((c, v)) if !c.trim().is_empty() => Ok(Condition {
                column: c.trim().to_owned(),
                value: v.trim().to_owned(),
            }),
            _ => Err(Error::Usage(format!(
                "--where `{}`: expected COLUMN=VALUE, e.g. --where grain=1",
                chain_io::clip(s)
            ))),
        }
    }

    /// Numbers compare as numbers (to 1e-12 relative), text and booleans
    /// (`true`/`false`) as text; a null never matches.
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

/// One input, read once.
#[derive(Debug, Clone)]
pub struct Table {
    /// The name in messages and results (a path, or `-`).
    pub input: String,
    /// The columns asked for, and the key-value metadata.
    pub loaded: Loaded,
    /// `chain.run`, when the input carries one.
    pub run: Option<RunRecord>,
    /// `chain.stages` (empty when absent).
    pub stages: Vec<StageRecord>,
}

impl Table {
    /// Opens `arg` (`-` for stdin) and reads the `required` columns
    /// (duplicates are fine) and those of `optional` that exist. A missing
    /// required column, an unsupported type or a malformed `chain.run` /
    /// `chain.stages` is an error naming the file.
    pub fn read(arg: &str, required: &[&str], optional: &[&str]) -> Result<Table> {
        let reader = TableReader::open(arg)?;
        let run = match reader.metadata().contains_key(RUN_KEY) {
            true => Some(reader.run_record()?),
            false => None,
        };
        let stages = reader.stages()?;
        let loaded = reader.load(required, optional)?;
        Ok(Table {
            input: loaded.name.display().to_string(),
            loaded,
            run,
            stages,
        })
    }

    /// The metadata other than `chain.run`, `chain.stages` and the Arrow
    /// schema, each value parsed as JSON where it is JSON.
    pub fn other_metadata(&self) -> BTreeMap<String, serde_json::Value> {
        self.loaded
            .metadata
            .iter()
            .filter(|(k, _)| ![RUN_KEY, STAGES_KEY, ARROW_SCHEMA_KEY].contains(&k.as_str()))
            .map(|(k, v)| {
                let value = serde_json::from_str(v)
                    .unwrap_or_else(|_| serde_json::Value::String(v.clone()));
                (k.clone(), value)
            })
            .collect()
    }

    /// The metadata a table derived from this one carries: all of it, with
    /// `stage` appended to `chain.stages`.
    pub fn carried_metadata(&self, stage: StageRecord) -> Result<Vec<(String, String)>> {
        Ok(carry_metadata(
            &self.loaded.metadata,
            self.stages.clone(),
            stage,
        )?)
    }

    fn column(&self, name: &str) -> &Values {
        self.loaded
            .column(name)
            .expect("every column a fit names was read by Table::read")
    }

    /// Row indices passing every condition.
    pub fn select(&self, conditions: &[Condition]) -> Vec<usize> {
        (0..self.loaded.rows)
            .filter(|&i| {
                conditions
                    .iter()
                    .all(|c| c.matches(self.column(&c.column), i))
            })
            .collect()
    }

    /// The distinct values of `column` over `rows`, in order of first
    /// appearance, each with its rows.
    pub fn groups(&self, column: &str, rows: &[usize]) -> Result<Vec<(GroupKey, Vec<usize>)>> {
        let values = self.column(column);
        let mut out: Vec<(GroupKey, Vec<usize>)> = Vec::new();
        for &i in rows {
            let v = values.text(i).ok_or_else(|| {
                Error::column(
                    &self.input,
                    column,
                    format!("row {i}: null, cannot group by it"),
                )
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
    /// naming the row (a fit refuses nulls: select rows with `--where`).
    pub fn data(&self, x: &str, y: &str, rows: &[usize]) -> Result<Data> {
        self.data_with_err(x, y, None, rows)
    }

    /// [`Table::data`] with the standard error of each y from column `err`
    /// (a weighted fit), when given.
    pub fn data_with_err(
        &self,
        x: &str,
        y: &str,
        err: Option<&str>,
        rows: &[usize],
    ) -> Result<Data> {
        let col = |name: &str| -> Result<&Vec<Option<f64>>> {
            match self.column(name) {
                Values::Num(v) => Ok(v),
                Values::Text(_) => Err(Error::column(
                    &self.input,
                    name,
                    "is text; a fit needs numbers",
                )),
            }
        };
        let (xs, ys) = (col(x)?, col(y)?);
        let es = err.map(col).transpose()?;
        let mut d = Data::new(
            self.input.clone(),
            Vec::with_capacity(rows.len()),
            Vec::with_capacity(rows.len()),
        );
        let mut e = Vec::with_capacity(if es.is_some() { rows.len() } else { 0 });
        for &i in rows {
            let value = |name: &str, v: Option<f64>| {
                v.ok_or_else(|| {
                    Error::column(
                        &self.input,
                        name,
                        format!("row {i}: null, expected a number"),
                    )
                })
            };
            let (xv, yv) = (value(x, xs[i])?, value(y, ys[i])?);
            if let (Some(name), Some(es)) = (err, es) {
                e.push(value(name, es[i])?);
            }
            d.x.push(xv);
            d.y.push(yv);
            d.rows.push(i as u64);
        }
        if es.is_some() {
            d.err = Some(e);
        }
        Ok(d)
    }

    /// The first non-null number of an optional column (e.g. `mass_ref_mg`).
    pub fn first_number(&self, column: &str) -> Option<f64> {
        self.loaded.first_number(column)
    }
}
