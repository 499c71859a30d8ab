//! A chain from a table: an entry `{"table": "beads.csv"}` of a config's
//! `grains` stands for the grains the table lists, one row each, left to
//! right.
//!
//! ```text
//! grain,radius_mm,material,mass_mg
//! 1,6.0,stainless-steel,
//! 2,6.0,stainless-steel,
//! 3,4.5,boron-carbide,
//! 4,6.0,,                         <- needs a material or Y, ν, ρ
//! ```
//!
//! Columns (a header row names them, in any order; blank lines and lines
//! starting with `#` are skipped; CSV cells are plain, without quotes):
//!
//! * `grain`: 1, 2, …, N in order (so a row is found by its grain);
//! * `radius_mm` > 0;
//! * `material`: a Table I slug (`chain-sim materials`), or instead all
//!   three of `youngs_gpa`, `poisson`, `density_mg_per_mm3` (an inline
//!   material, as a segment takes it);
//! * `mass_mg` (optional, empty for none): the grain's mass instead of
//!   ρ·(4/3)πR³.
//!
//! A Parquet file (`.parquet`) holds the same columns: `grain` an integer,
//! the numbers floating point or integer, `material` a string, a null for
//! an empty cell. The path is taken as given (relative to the working
//! directory), as `initial_state.from` is.
//!
//! [`read`] checks every row (one line naming the file, the grain and the
//! column) and turns runs of equal rows into segments, which the chain is
//! then built from as from segments written out, bit for bit (tested).
//! `chain.run` records every grain's radius, mass and material, so the run
//! is rerun from its record without the table.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::config::{InlineMaterial, MaterialSpec, Segment};

/// The largest table read: far above 20 million grains' rows.
pub const TABLE_LIMIT: u64 = 2 << 30;

/// `{"table": PATH}` of `grains`, with the segments its rows make (read
/// when the config is parsed, not written back).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ChainTable {
    /// A CSV or Parquet file of the columns `grain`, `radius_mm`,
    /// `material` (or `youngs_gpa`, `poisson`, `density_mg_per_mm3`) and,
    /// optionally, `mass_mg`.
    pub table: String,
    #[serde(skip)]
    #[schemars(skip)]
    pub segments: Vec<Segment>,
}

/// One row, as read.
#[derive(Debug, Clone, Default, PartialEq)]
struct Row {
    grain: Option<i64>,
    radius_mm: Option<f64>,
    material: Option<String>,
    youngs_gpa: Option<f64>,
    poisson: Option<f64>,
    density_mg_per_mm3: Option<f64>,
    mass_mg: Option<f64>,
}

/// The columns a table may have.
const COLUMNS: [&str; 7] = [
    "grain",
    "radius_mm",
    "material",
    "youngs_gpa",
    "poisson",
    "density_mg_per_mm3",
    "mass_mg",
];

/// The segments of the table at `path`, or the line that says what is
/// wrong (the file, the grain or line, the column).
pub fn read(path: &str) -> Result<Vec<Segment>, String> {
    let file = Path::new(path);
    let meta = std::fs::metadata(file).map_err(|e| format!("{path}: {e}"))?;
    if !meta.is_file() {
        return Err(format!("{path}: not a regular file"));
    }
    if meta.len() > TABLE_LIMIT {
        return Err(format!("{path}: larger than 2 GiB: not a chain table"));
    }
    let rows = if path.ends_with(".parquet") {
        parquet_rows(path)?
    } else {
        csv_rows(path)?
    };
    if rows.is_empty() {
        return Err(format!("{path}: no rows (a header and one row per grain)"));
    }
    if rows.len() as u64 > crate::chain::MAX_GRAINS {
        return Err(format!(
            "{path}: {} rows; this tool handles up to {} grains",
            rows.len(),
            crate::chain::MAX_GRAINS
        ));
    }
    let mut segments: Vec<Segment> = Vec::new();
    for (i, row) in rows.iter().enumerate() {
        let grain = i as i64 + 1;
        let at =
            |column: &str, problem: String| format!("{path}, grain {grain}: {column}: {problem}");
        if row.grain != Some(grain) {
            return Err(format!(
                "{path}: row {grain}: grain: expected {grain} (the grains 1, 2, … in order), got {}",
                row.grain.map_or("nothing".into(), |g| g.to_string())
            ));
        }
        let segment = segment_of(row, &at)?;
        match segments.last_mut() {
            Some(last) if same_grain(last, &segment) => last.count += 1,
            _ => segments.push(segment),
        }
    }
    Ok(segments)
}

/// The one-grain segment of a checked row.
fn segment_of(row: &Row, at: &dyn Fn(&str, String) -> String) -> Result<Segment, String> {
    let positive = |column: &str, v: Option<f64>| match v {
        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
        Some(x) => Err(at(column, format!("expected a number > 0, got {x}"))),
        None => Err(at(column, "missing".into())),
    };
    let radius_mm = positive("radius_mm", row.radius_mm)?;
    let constants = [row.youngs_gpa, row.poisson, row.density_mg_per_mm3];
    let material = match (&row.material, constants) {
        (Some(name), [None, None, None]) => MaterialSpec::Named(name.clone()),
        (None, [Some(y), Some(nu), Some(rho)]) => MaterialSpec::Inline(InlineMaterial {
            youngs_gpa: y,
            poisson: nu,
            density_mg_per_mm3: rho,
        }),
        (Some(_), _) => {
            return Err(at(
                "material",
                "give a material or youngs_gpa, poisson and density_mg_per_mm3, not both".into(),
            ));
        }
        (None, _) => {
            return Err(at(
                "material",
                "missing: a Table I slug, or youngs_gpa, poisson and density_mg_per_mm3".into(),
            ));
        }
    };
    match crate::config::resolve_material(&material, "", "") {
        Ok(_) => {}
        Err(crate::SimError::Config { problem, .. }) => return Err(at("material", problem)),
        Err(other) => return Err(at("material", other.to_string())),
    }
    let mass_mg = match row.mass_mg {
        None => None,
        m => Some(positive("mass_mg", m)?),
    };
    Ok(Segment {
        count: 1,
        radius_mm,
        material,
        exponent: None,
        stiffness: None,
        taper: None,
        mass_mg,
        intruders: Vec::new(),
        disorder: None,
    })
}

/// Whether `next` is one more grain of the segment `last`.
fn same_grain(last: &Segment, next: &Segment) -> bool {
    last.radius_mm.to_bits() == next.radius_mm.to_bits()
        && last.material == next.material
        && last.mass_mg.map(f64::to_bits) == next.mass_mg.map(f64::to_bits)
}

/// The rows of a CSV table.
fn csv_rows(path: &str) -> Result<Vec<Row>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (_, header) = lines
        .next()
        .ok_or_else(|| format!("{path}: empty (a header and one row per grain)"))?;
    let columns: Vec<&str> = header.split(',').map(str::trim).collect();
    check_columns(path, &columns)?;
    let mut rows = Vec::new();
    for (line, text) in lines {
        let cells: Vec<&str> = text.split(',').map(str::trim).collect();
        if cells.len() != columns.len() {
            return Err(format!(
                "{path}, line {line}: {} cells, the header has {}",
                cells.len(),
                columns.len()
            ));
        }
        let mut row = Row::default();
        for (column, cell) in columns.iter().zip(&cells) {
            if cell.is_empty() {
                continue;
            }
            let number = || {
                cell.parse::<f64>().map_err(|_| {
                    format!(
                        "{path}, line {line}: {column}: expected a number, got `{}`",
                        chain_io::clip(cell)
                    )
                })
            };
            match *column {
                "grain" => {
                    row.grain = Some(cell.parse::<i64>().map_err(|_| {
                        format!(
                            "{path}, line {line}: grain: expected a whole number, got `{}`",
                            chain_io::clip(cell)
                        )
                    })?)
                }
                "radius_mm" => row.radius_mm = Some(number()?),
                "material" => row.material = Some((*cell).to_owned()),
                "youngs_gpa" => row.youngs_gpa = Some(number()?),
                "poisson" => row.poisson = Some(number()?),
                "density_mg_per_mm3" => row.density_mg_per_mm3 = Some(number()?),
                _ => row.mass_mg = Some(number()?),
            }
        }
        rows.push(row);
    }
    Ok(rows)
}

/// Every column known, none twice, `grain` and `radius_mm` present.
fn check_columns(path: &str, columns: &[&str]) -> Result<(), String> {
    for (i, c) in columns.iter().enumerate() {
        if !COLUMNS.contains(c) {
            return Err(format!(
                "{path}: column `{}` is none of {}",
                chain_io::clip(c),
                COLUMNS.join(", ")
            ));
        }
        if columns[..i].contains(c) {
            return Err(format!("{path}: column `{c}` twice"));
        }
    }
    for needed in ["grain", "radius_mm"] {
        if !columns.contains(&needed) {
            return Err(format!("{path}: no column `{needed}`"));
        }
    }
    Ok(())
}

/// The rows of a Parquet table.
fn parquet_rows(path: &str) -> Result<Vec<Row>, String> {
    use arrow_array::{Array, RecordBatch};
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    let file = std::fs::File::open(path).map_err(|e| format!("{path}: {e}"))?;
    let reader = ParquetRecordBatchReaderBuilder::try_new(file)
        .and_then(|b| b.build())
        .map_err(|e| {
            format!(
                "{path}: not a Parquet file ({})",
                chain_io::clip(&e.to_string())
            )
        })?;
    let mut rows = Vec::new();
    for batch in reader {
        let batch: RecordBatch =
            batch.map_err(|e| format!("{path}: {}", chain_io::clip(&e.to_string())))?;
        let schema = batch.schema();
        let names: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
        check_columns(path, &names)?;
        let start = rows.len();
        rows.resize(start + batch.num_rows(), Row::default());
        for (name, column) in names.iter().zip(batch.columns()) {
            let bad = || {
                format!(
                    "{path}: column `{name}`: expected numbers (or strings for material), got {}",
                    column.data_type()
                )
            };
            for (i, row) in rows[start..].iter_mut().enumerate() {
                if column.is_null(i) {
                    continue;
                }
                if *name == "material" {
                    row.material = Some(string_at(column.as_ref(), i).ok_or_else(bad)?);
                    continue;
                }
                let x = number_at(column.as_ref(), i).ok_or_else(bad)?;
                match *name {
                    "grain" => {
                        row.grain = Some(x as i64).filter(|g| *g as f64 == x).or(Some(-1));
                    }
                    "radius_mm" => row.radius_mm = Some(x),
                    "youngs_gpa" => row.youngs_gpa = Some(x),
                    "poisson" => row.poisson = Some(x),
                    "density_mg_per_mm3" => row.density_mg_per_mm3 = Some(x),
                    _ => row.mass_mg = Some(x),
                }
            }
        }
    }
    Ok(rows)
}

/// Element `i` of a numeric column as f64.
fn number_at(column: &dyn arrow_array::Array, i: usize) -> Option<f64> {
    use arrow_array::cast::AsArray;
    use arrow_array::types::{
        Float32Type, Float64Type, Int32Type, Int64Type, UInt32Type, UInt64Type,
    };
    use arrow_schema::DataType;
    Some(match column.data_type() {
        DataType::Float64 => column.as_primitive::<Float64Type>().value(i),
        DataType::Float32 => f64::from(column.as_primitive::<Float32Type>().value(i)),
        DataType::Int64 => column.as_primitive::<Int64Type>().value(i) as f64,
        DataType::Int32 => f64::from(column.as_primitive::<Int32Type>().value(i)),
        DataType::UInt64 => column.as_primitive::<UInt64Type>().value(i) as f64,
        DataType::UInt32 => f64::from(column.as_primitive::<UInt32Type>().value(i)),
        _ => return None,
    })
}

/// Element `i` of a string column.
fn string_at(column: &dyn arrow_array::Array, i: usize) -> Option<String> {
    use arrow_array::cast::AsArray;
    use arrow_schema::DataType;
    match column.data_type() {
        DataType::Utf8 => Some(column.as_string::<i32>().value(i).to_owned()),
        DataType::LargeUtf8 => Some(column.as_string::<i64>().value(i).to_owned()),
        DataType::Utf8View => Some(column.as_string_view().value(i).to_owned()),
        _ => None,
    }
}
