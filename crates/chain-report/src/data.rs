//! Reading the inputs of a figure: numeric columns of Parquet tables
//! (through `chain_io::TableReader`, which checks the file and gives its
//! key-value metadata) and single values from the metadata of a table or
//! from a JSON file (fit results), addressed by a [`ValueSpec`].

use std::path::{Path, PathBuf};

use arrow_array::{Array, ArrayRef, RecordBatch, cast::AsArray, types::*};
use arrow_schema::DataType;
use chain_io::{RUN_KEY, STAGES_KEY, TableReader};
use serde_json::Value;

use crate::error::{Error, Result};
use crate::render::InputRecord;

/// Key of the scalar results `chain-analyze` stores in a table's metadata.
pub const RESULT_KEY: &str = "chain.analyze.result";

/// What an input says about itself: the run record, the scalar results and
/// the stages. For a Parquet table these come from its key-value metadata;
/// for a JSON file (a fit result) the document itself is the result and the
/// first `chain.run` object found anywhere inside it is the run record.
#[derive(Debug, Clone)]
pub struct Source {
    pub path: PathBuf,
    pub run: Option<Value>,
    pub result: Option<Value>,
    pub stages: Option<Value>,
}

impl Source {
    /// Opens a Parquet table's footer, or parses a `.json` file.
    pub fn open(path: &Path) -> Result<Source> {
        if path.extension().and_then(|e| e.to_str()) == Some("json") {
            let text = std::fs::read_to_string(path).map_err(|e| Error::file(path, e))?;
            let doc: Value = serde_json::from_str(&text)
                .map_err(|e| Error::input(path, format!("not valid JSON ({e})")))?;
            // chain-fit keeps the run record at /provenance/run; other
            // tools may nest a `chain.run` object anywhere.
            let run = doc
                .pointer("/provenance/run")
                .filter(|v| v.is_object())
                .or_else(|| find_key(&doc, RUN_KEY))
                .cloned();
            let stages = doc
                .pointer("/provenance/stages")
                .or_else(|| find_key(&doc, STAGES_KEY))
                .cloned();
            return Ok(Source {
                path: path.to_path_buf(),
                run,
                result: Some(doc),
                stages,
            });
        }
        let reader = open_table(path)?;
        Ok(Source::from_reader(&reader))
    }

    pub fn from_reader(reader: &TableReader) -> Source {
        let meta = reader.metadata();
        let parse = |k: &str| meta.get(k).and_then(|s| serde_json::from_str(s).ok());
        Source {
            path: reader.name().clone(),
            run: parse(RUN_KEY),
            result: parse(RESULT_KEY),
            stages: parse(STAGES_KEY),
        }
    }

    /// For the provenance sidecar.
    pub fn record(&self) -> InputRecord {
        InputRecord {
            path: self.path.display().to_string(),
            run_name: self
                .run
                .as_ref()
                .and_then(|r| r.get("name"))
                .and_then(Value::as_str)
                .map(str::to_owned),
            stages: self.stages.clone(),
        }
    }

    fn run(&self, what: &str) -> Result<&Value> {
        self.run.as_ref().ok_or_else(|| {
            Error::input(
                &self.path,
                format!("no `{RUN_KEY}` record, which `{what}` needs"),
            )
        })
    }

    /// The label a legend or panel shows for this input.
    pub fn label(&self, from: LabelFrom) -> String {
        let stem = || {
            self.path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| self.path.display().to_string())
        };
        let name = || {
            self.run
                .as_ref()
                .and_then(|r| r.get("name"))
                .and_then(Value::as_str)
                .map(str::to_owned)
        };
        let got = match from {
            LabelFrom::File => None,
            LabelFrom::Name => name(),
            LabelFrom::Material => self
                .run
                .as_ref()
                .and_then(|r| r.pointer("/grains/0/material/name"))
                .and_then(Value::as_str)
                .map(str::to_owned),
            LabelFrom::Dw => ValueSpec::parse("dw")
                .ok()
                .and_then(|s| s.eval(self).ok())
                .map(|v| format!("D_w = {}", fmt_num(v))),
            LabelFrom::RhoD => ValueSpec::parse("rho-d")
                .ok()
                .and_then(|s| s.eval(self).ok())
                .map(|v| format!("ρD = {}", fmt_num(v))),
            LabelFrom::N => ValueSpec::parse("n")
                .ok()
                .and_then(|s| s.eval(self).ok())
                .map(|v| format!("N = {}", fmt_num(v))),
        };
        got.or_else(name).unwrap_or_else(stem)
    }
}

/// Where a default legend label comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LabelFrom {
    /// `chain.run` → `name`.
    Name,
    /// The grain material (Table I name).
    Material,
    /// "D_w = …" from the right-wall contact.
    Dw,
    /// "ρD = …" of the grains.
    RhoD,
    /// "N = …".
    N,
    /// The file name without extension.
    File,
}

/// First value under `key` in a depth-first walk of `doc`.
fn find_key<'a>(doc: &'a Value, key: &str) -> Option<&'a Value> {
    match doc {
        Value::Object(map) => map
            .get(key)
            .or_else(|| map.values().find_map(|v| find_key(v, key))),
        Value::Array(items) => items.iter().find_map(|v| find_key(v, key)),
        _ => None,
    }
}

/// Opens a Parquet table with `chain_io`, naming the file on error.
pub fn open_table(path: &Path) -> Result<TableReader> {
    let arg = path
        .to_str()
        .ok_or_else(|| Error::input(path, "file name is not UTF-8"))?;
    Ok(TableReader::open(arg)?)
}

/// Checks that every column exists with a numeric type; the error lists the
/// columns the file has.
pub fn check_columns(reader: &TableReader, columns: &[&str]) -> Result<()> {
    let schema = reader.schema();
    for c in columns {
        match schema.field_with_name(c) {
            Ok(f) if is_numeric(f.data_type()) => {}
            Ok(f) => {
                return Err(Error::Column {
                    path: reader.name().clone(),
                    column: (*c).into(),
                    problem: format!("has type {}, expected a number", f.data_type()),
                });
            }
            Err(_) => {
                let have: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
                return Err(Error::Column {
                    path: reader.name().clone(),
                    column: (*c).into(),
                    problem: format!(
                        "missing; the file has: {} (choose another with the column options)",
                        have.join(", ")
                    ),
                });
            }
        }
    }
    Ok(())
}

fn is_numeric(t: &DataType) -> bool {
    matches!(
        t,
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
    )
}

/// A numeric Arrow column as f64 values. A null is an error, or NaN with
/// `nulls_as_nan` (sweep tables of chain-fit leave failed fits null).
fn to_f64(arr: &ArrayRef, path: &Path, column: &str, nulls_as_nan: bool) -> Result<Vec<f64>> {
    if arr.null_count() > 0 && !nulls_as_nan {
        return Err(Error::Column {
            path: path.into(),
            column: column.into(),
            problem: "has null values".into(),
        });
    }
    macro_rules! conv {
        ($t:ty) => {
            arr.as_primitive::<$t>()
                .values()
                .iter()
                .map(|&v| v as f64)
                .collect()
        };
    }
    let mut out: Vec<f64> = match arr.data_type() {
        DataType::Float64 => arr.as_primitive::<Float64Type>().values().to_vec(),
        DataType::Float32 => conv!(Float32Type),
        DataType::Int8 => conv!(Int8Type),
        DataType::Int16 => conv!(Int16Type),
        DataType::Int32 => conv!(Int32Type),
        DataType::Int64 => conv!(Int64Type),
        DataType::UInt8 => conv!(UInt8Type),
        DataType::UInt16 => conv!(UInt16Type),
        DataType::UInt32 => conv!(UInt32Type),
        DataType::UInt64 => conv!(UInt64Type),
        other => {
            return Err(Error::Column {
                path: path.into(),
                column: column.into(),
                problem: format!("has type {other}, expected a number"),
            });
        }
    };
    if arr.null_count() > 0 {
        for (i, v) in out.iter_mut().enumerate() {
            if arr.is_null(i) {
                *v = f64::NAN;
            }
        }
    }
    Ok(out)
}

/// Streams `columns` of a table batch by batch as f64 vectors (in the
/// order asked for).
pub fn for_each_batch(
    reader: TableReader,
    columns: &[&str],
    f: impl FnMut(&[Vec<f64>]) -> Result<()>,
) -> Result<()> {
    for_each_batch_nulls(reader, columns, false, f)
}

/// [`for_each_batch`], nulls read as NaN when `nulls_as_nan`.
pub fn for_each_batch_nulls(
    reader: TableReader,
    columns: &[&str],
    nulls_as_nan: bool,
    mut f: impl FnMut(&[Vec<f64>]) -> Result<()>,
) -> Result<()> {
    check_columns(&reader, columns)?;
    let path = reader.name().clone();
    let batches = reader.batches(columns, 1 << 16)?;
    for batch in batches {
        let batch: RecordBatch = batch?;
        let mut cols = Vec::with_capacity(columns.len());
        for c in columns {
            let arr = batch.column_by_name(c).ok_or_else(|| Error::Column {
                path: path.clone(),
                column: (*c).into(),
                problem: "missing from a batch".into(),
            })?;
            cols.push(to_f64(arr, &path, c, nulls_as_nan)?);
        }
        f(&cols)?;
    }
    Ok(())
}

/// Reads whole columns of a table, with its [`Source`] description.
pub fn read_columns(path: &Path, columns: &[&str]) -> Result<(Source, Vec<Vec<f64>>)> {
    read_columns_nulls(path, columns, false)
}

/// [`read_columns`], nulls read as NaN when `nulls_as_nan`.
pub fn read_columns_nulls(
    path: &Path,
    columns: &[&str],
    nulls_as_nan: bool,
) -> Result<(Source, Vec<Vec<f64>>)> {
    let reader = open_table(path)?;
    let source = Source::from_reader(&reader);
    let mut out = vec![Vec::new(); columns.len()];
    for_each_batch_nulls(reader, columns, nulls_as_nan, |cols| {
        for (o, c) in out.iter_mut().zip(cols) {
            o.extend_from_slice(c);
        }
        Ok(())
    })?;
    Ok((source, out))
}

/// One number taken from an input: from its run record, its results, or a
/// JSON pointer into either, optionally made absolute or negated.
///
/// Grammar: `[abs:|neg:]BASE` with BASE one of
/// * `n` — number of grains;
/// * `dw` — D_w of the right-wall contact (mm µs²/mg);
/// * `d` — D of the grain–grain contacts (contact 1);
/// * `rho-dw` — density of grain N × D_w ((mm/µs)⁻²);
/// * `rho-d` — density of grain 1 × D;
/// * `run:/POINTER` — a JSON pointer into `chain.run`;
/// * `result:/POINTER` or `/POINTER` — into `chain.analyze.result` of a
///   table, or into the document of a JSON file (fit results).
#[derive(Debug, Clone, PartialEq)]
pub struct ValueSpec {
    pub text: String,
    base: Base,
    transform: Transform,
}

#[derive(Debug, Clone, PartialEq)]
enum Base {
    N,
    Dw,
    D,
    RhoDw,
    RhoD,
    Run(String),
    Result(String),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Transform {
    None,
    Abs,
    Neg,
}

impl ValueSpec {
    pub fn parse(text: &str) -> Result<ValueSpec> {
        let (transform, rest) = if let Some(r) = text.strip_prefix("abs:") {
            (Transform::Abs, r)
        } else if let Some(r) = text.strip_prefix("neg:") {
            (Transform::Neg, r)
        } else {
            (Transform::None, text)
        };
        let base = match rest {
            "n" => Base::N,
            "dw" => Base::Dw,
            "d" => Base::D,
            "rho-dw" => Base::RhoDw,
            "rho-d" => Base::RhoD,
            _ => {
                if let Some(p) = rest.strip_prefix("run:") {
                    Base::Run(check_pointer(text, p)?)
                } else if let Some(p) = rest.strip_prefix("result:") {
                    Base::Result(check_pointer(text, p)?)
                } else if rest.starts_with('/') {
                    Base::Result(rest.to_owned())
                } else {
                    return Err(Error::usage(format!(
                        "value `{text}`: expected n, dw, d, rho-dw, rho-d, run:/POINTER, result:/POINTER or /POINTER (optionally after abs: or neg:)"
                    )));
                }
            }
        };
        Ok(ValueSpec {
            text: text.to_owned(),
            base,
            transform,
        })
    }

    /// The value for one input; an error names the file and the spec.
    pub fn eval(&self, src: &Source) -> Result<f64> {
        let v = self.eval_base(src)?;
        if !v.is_finite() {
            return Err(Error::input(
                &src.path,
                format!("`{}` is {v}, expected a finite number", self.text),
            ));
        }
        Ok(match self.transform {
            Transform::None => v,
            Transform::Abs => v.abs(),
            Transform::Neg => -v,
        })
    }

    fn eval_base(&self, src: &Source) -> Result<f64> {
        let num = |v: Option<&Value>, what: &str| -> Result<f64> {
            v.and_then(Value::as_f64).ok_or_else(|| {
                Error::input(
                    &src.path,
                    format!("`{}`: {what} is missing or not a number", self.text),
                )
            })
        };
        match &self.base {
            Base::N => {
                let run = src.run(&self.text)?;
                num(run.get("grain_count"), "chain.run/grain_count")
            }
            Base::Dw => dw(src, &self.text),
            Base::D => {
                let run = src.run(&self.text)?;
                num(
                    run.pointer("/contacts/1/d_mm_us2_per_mg"),
                    "chain.run/contacts/1/d_mm_us2_per_mg (grain–grain D)",
                )
            }
            Base::RhoDw => {
                let run = src.run(&self.text)?;
                let rho = num(
                    run.get("grains")
                        .and_then(Value::as_array)
                        .and_then(|g| g.last())
                        .and_then(|g| g.pointer("/material/density_mg_per_mm3")),
                    "the density of grain N",
                )?;
                Ok(rho * dw(src, &self.text)?)
            }
            Base::RhoD => {
                let run = src.run(&self.text)?;
                let rho = num(
                    run.pointer("/grains/0/material/density_mg_per_mm3"),
                    "chain.run/grains/0/material/density_mg_per_mm3",
                )?;
                let d = num(
                    run.pointer("/contacts/1/d_mm_us2_per_mg"),
                    "chain.run/contacts/1/d_mm_us2_per_mg (grain–grain D)",
                )?;
                Ok(rho * d)
            }
            Base::Run(p) => {
                let run = src.run(&self.text)?;
                num(run.pointer(p), &format!("chain.run{p}"))
            }
            Base::Result(p) => {
                let res = src.result.as_ref().ok_or_else(|| {
                    Error::input(
                        &src.path,
                        format!("no `{RESULT_KEY}` metadata, which `{}` needs", self.text),
                    )
                })?;
                num(res.pointer(p), p)
            }
        }
    }
}

fn dw(src: &Source, text: &str) -> Result<f64> {
    let run = src.run(text)?;
    let contact = run
        .get("contacts")
        .and_then(Value::as_array)
        .and_then(|c| c.last())
        .and_then(|c| c.get("d_mm_us2_per_mg"))
        .and_then(Value::as_f64);
    contact
        .or_else(|| {
            run.pointer("/walls/right/d_w_mm_us2_per_mg")
                .and_then(Value::as_f64)
        })
        .ok_or_else(|| {
            Error::input(
                &src.path,
                format!("`{text}`: the right wall has no D_w in chain.run (a free end?)"),
            )
        })
}

fn check_pointer(text: &str, p: &str) -> Result<String> {
    if p.starts_with('/') {
        Ok(p.to_owned())
    } else {
        Err(Error::usage(format!(
            "value `{text}`: a JSON pointer starts with `/`"
        )))
    }
}

/// A number as a short label: 4 significant digits, trailing zeros dropped,
/// scientific notation outside 1e-3 ≤ |v| < 1e5.
pub fn fmt_num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        let s = format!("{v:.3e}");
        let (m, e) = s.split_once('e').expect("scientific");
        let m = trim_zeros(m);
        return format!("{m}e{e}");
    }
    let digits = (3 - a.log10().floor() as i32).max(0) as usize;
    trim_zeros(&format!("{v:.digits$}"))
}

fn trim_zeros(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        s.to_owned()
    }
}

/// Reduces a long series to at most about `max_points` points, keeping the
/// minimum and the maximum of each bucket (in x order) so that peaks stay.
pub fn decimate(x: &[f64], y: &[f64], max_points: usize) -> (Vec<f64>, Vec<f64>) {
    let n = x.len().min(y.len());
    if n <= max_points || max_points < 4 {
        return (x[..n].to_vec(), y[..n].to_vec());
    }
    let buckets = max_points / 2;
    let mut ox = Vec::with_capacity(buckets * 2);
    let mut oy = Vec::with_capacity(buckets * 2);
    for b in 0..buckets {
        let lo = b * n / buckets;
        let hi = ((b + 1) * n / buckets).max(lo + 1);
        let (mut imin, mut imax) = (lo, lo);
        for i in lo..hi {
            if y[i] < y[imin] {
                imin = i;
            }
            if y[i] > y[imax] {
                imax = i;
            }
        }
        for i in if imin <= imax {
            [imin, imax]
        } else {
            [imax, imin]
        } {
            ox.push(x[i]);
            oy.push(y[i]);
        }
    }
    (ox, oy)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_format_short() {
        assert_eq!(fmt_num(19.0), "19");
        assert_eq!(fmt_num(0.0071), "0.0071");
        assert_eq!(fmt_num(0.05), "0.05");
        assert_eq!(fmt_num(1234.6), "1235");
        assert_eq!(fmt_num(2.5e-5), "2.5e-5");
    }

    #[test]
    fn decimation_keeps_extremes() {
        let x: Vec<f64> = (0..10_000).map(f64::from).collect();
        let mut y = vec![0.0; 10_000];
        y[4321] = 5.0;
        y[777] = -3.0;
        let (dx, dy) = decimate(&x, &y, 100);
        assert!(dx.len() <= 100);
        assert!(dy.contains(&5.0) && dy.contains(&-3.0));
        assert!(dx.windows(2).all(|w| w[0] <= w[1]));
    }

    #[test]
    fn specs_parse_and_evaluate() {
        let run = serde_json::json!({
            "name": "steel-dw19",
            "grain_count": 38,
            "grains": [{"material": {"name": "stainless-steel", "density_mg_per_mm3": 7.82}},
                       {"material": {"name": "stainless-steel", "density_mg_per_mm3": 7.82}}],
            "contacts": [{"d_mm_us2_per_mg": 19.0}, {"d_mm_us2_per_mg": 0.0071}, {"d_mm_us2_per_mg": 19.0}]
        });
        let src = Source {
            path: "x.parquet".into(),
            run: Some(run),
            result: Some(serde_json::json!({"kappa_final": 0.15, "a": {"b": -2.0}})),
            stages: None,
        };
        let ev = |s: &str| ValueSpec::parse(s).unwrap().eval(&src).unwrap();
        assert_eq!(ev("n"), 38.0);
        assert_eq!(ev("dw"), 19.0);
        assert_eq!(ev("d"), 0.0071);
        assert!((ev("rho-dw") - 7.82 * 19.0).abs() < 1e-12);
        assert!((ev("rho-d") - 7.82 * 0.0071).abs() < 1e-12);
        assert_eq!(ev("/kappa_final"), 0.15);
        assert_eq!(ev("abs:result:/a/b"), 2.0);
        assert_eq!(ev("neg:/a/b"), 2.0);
        assert_eq!(ev("run:/grain_count"), 38.0);
        assert!(ValueSpec::parse("bogus").is_err());
        let err = ValueSpec::parse("/nope").unwrap().eval(&src).unwrap_err();
        assert!(err.to_string().contains("x.parquet"), "{err}");
        assert_eq!(src.label(LabelFrom::Dw), "D_w = 19");
        assert_eq!(src.label(LabelFrom::Material), "stainless-steel");
        assert_eq!(src.label(LabelFrom::Name), "steel-dw19");
    }
}
