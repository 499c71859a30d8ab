//! A column's values as the readers hand them out: numbers or text, with
//! the policy for nulls and for numbers that are not finite.

use arrow_array::{Array, ArrayRef, cast::AsArray, types};
use arrow_schema::DataType;

use crate::error::{Error, Result};

/// What to do with a null in a numeric column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NullPolicy {
    /// A null is an error naming the file and column.
    Refuse,
    /// A null reads as NaN (sweep tables leave failed fits null).
    AsNan,
}

/// A column's values, read as numbers or as text (booleans as `true` /
/// `false`); `None` is a null.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// Numbers (any integer or float column).
    Num(Vec<Option<f64>>),
    /// Text (strings, and booleans as `true` / `false`).
    Text(Vec<Option<String>>),
}

impl Values {
    /// The number of rows.
    pub fn len(&self) -> usize {
        match self {
            Values::Num(v) => v.len(),
            Values::Text(v) => v.len(),
        }
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The value of row `i` as text (numbers as Rust prints them:
    /// 19.0 → `19`); `None` for a null.
    pub fn text(&self, i: usize) -> Option<String> {
        match self {
            Values::Num(v) => v[i].map(|x| x.to_string()),
            Values::Text(v) => v[i].clone(),
        }
    }

    /// The value of row `i` as a number (`None` for a null or text).
    pub fn number(&self, i: usize) -> Option<f64> {
        match self {
            Values::Num(v) => v[i],
            Values::Text(_) => None,
        }
    }
}

/// Whether a column of this type reads as numbers.
pub fn is_numeric(t: &DataType) -> bool {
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

/// Whether a column of this type reads as text.
pub fn is_textual(t: &DataType) -> bool {
    matches!(t, DataType::Utf8 | DataType::LargeUtf8 | DataType::Boolean)
}

/// A numeric or text column's values (`None` for other types).
pub fn column_values(col: &dyn Array) -> Option<Values> {
    macro_rules! prim {
        ($t:ty) => {{
            let a = col.as_primitive::<$t>();
            Values::Num(
                (0..a.len())
                    .map(|i| (!a.is_null(i)).then(|| a.value(i) as f64))
                    .collect(),
            )
        }};
    }
    let text = |get: &dyn Fn(usize) -> String| {
        Values::Text(
            (0..col.len())
                .map(|i| (!col.is_null(i)).then(|| get(i)))
                .collect(),
        )
    };
    Some(match col.data_type() {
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
        DataType::Utf8 => {
            let a = col.as_string::<i32>();
            text(&|i| a.value(i).to_owned())
        }
        DataType::LargeUtf8 => {
            let a = col.as_string::<i64>();
            text(&|i| a.value(i).to_owned())
        }
        DataType::Boolean => {
            let a = col.as_boolean();
            text(&|i| a.value(i).to_string())
        }
        _ => return None,
    })
}

/// A numeric column as f64 values, nulls handled by `policy`; a NaN or an
/// infinity is an error naming the row (`first_row` is the row of the
/// column's first value in the file).
pub fn column_f64(
    arr: &ArrayRef,
    path: &std::path::Path,
    column: &str,
    policy: NullPolicy,
    first_row: u64,
) -> Result<Vec<f64>> {
    if arr.null_count() > 0 && policy == NullPolicy::Refuse {
        let row = (0..arr.len()).find(|&i| arr.is_null(i)).unwrap_or(0);
        return Err(Error::Column {
            path: path.into(),
            column: column.into(),
            problem: format!("row {}: null, expected a number", first_row + row as u64),
        });
    }
    if let DataType::Float64 = arr.data_type()
        && arr.null_count() == 0
    {
        let values = arr.as_primitive::<types::Float64Type>().values();
        if let Some(i) = values.iter().position(|x| !x.is_finite()) {
            return Err(not_finite(path, column, first_row + i as u64, values[i]));
        }
        return Ok(values.to_vec());
    }
    match column_values(arr.as_ref()) {
        Some(Values::Num(v)) => {
            finite(&v, path, column, first_row)?;
            // Only a null (NullPolicy::AsNan) reads as NaN.
            Ok(v.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect())
        }
        _ => Err(Error::Column {
            path: path.into(),
            column: column.into(),
            problem: format!("has type {}, expected a number", arr.data_type()),
        }),
    }
}

/// The policy for numbers read: NaN and ±inf are refused, naming the row.
pub(super) fn finite(
    v: &[Option<f64>],
    path: &std::path::Path,
    column: &str,
    first_row: u64,
) -> Result<()> {
    match v.iter().position(|x| x.is_some_and(|x| !x.is_finite())) {
        Some(i) => Err(not_finite(
            path,
            column,
            first_row + i as u64,
            v[i].unwrap_or_default(),
        )),
        None => Ok(()),
    }
}

fn not_finite(path: &std::path::Path, column: &str, row: u64, x: f64) -> Error {
    Error::Column {
        path: path.into(),
        column: column.into(),
        problem: format!("row {row}: {x} is not a finite number"),
    }
}
