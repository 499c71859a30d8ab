//! `ensemble`: the reduction over the members of any per-member table.
//!
//! The input is a table of `chain-analyze` (or any table with a `member`
//! column of type u32) sorted by its key — every column before `member` —
//! then member. For every key value the output has one row: the key, the
//! number of members K, and for every numeric column C after `member` the
//! mean `C_mean`, the standard deviation `C_std` (ddof = 1) and the
//! standard error `C_sem` = `C_std`/√K over the members
//! (`chain_io::tables::ensemble` names the columns).
//!
//! Streaming: one key's K rows are held at a time. The members expected at
//! every key are those `chain.run.ensemble` lists (in file order), or,
//! without one, those of the first key. A key missing a member, holding one
//! twice or out of order, a key that does not increase on the previous one,
//! or a table of one member is an error naming the row; the output then
//! never appears.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::{Array, ArrayRef, Float64Array, RecordBatch, UInt32Array, UInt64Array};
use chain_io::tables::Spread;
use chain_io::tables::ensemble::{self, Columns, Results};
use chain_io::{
    ANALYSIS_RESULT_KEY, OutputTarget, RUN_KEY, StageRecord, TableReader, TableWriter,
    derived_properties,
};
use serde_json::json;

use crate::analysis::{BATCH_ROWS, result_json, tool};
use crate::error::{Error, Result};

/// One value of a key column.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Key {
    F(f64),
    U(u64),
}

impl Key {
    fn cmp(&self, other: &Key) -> Option<std::cmp::Ordering> {
        match (self, other) {
            (Key::F(a), Key::F(b)) => a.partial_cmp(b),
            (Key::U(a), Key::U(b)) => Some(a.cmp(b)),
            _ => None,
        }
    }
}

impl std::fmt::Display for Key {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Key::F(v) => write!(f, "{v}"),
            Key::U(v) => write!(f, "{v}"),
        }
    }
}

/// A numeric column of one batch, read without copying.
enum Col<'a> {
    F(&'a [f64]),
    U32(&'a [u32]),
    U64(&'a [u64]),
}

impl Col<'_> {
    #[inline]
    fn key(&self, i: usize) -> Key {
        match self {
            Col::F(v) => Key::F(v[i]),
            Col::U32(v) => Key::U(v[i] as u64),
            Col::U64(v) => Key::U(v[i]),
        }
    }
    #[inline]
    fn f64(&self, i: usize) -> f64 {
        match self {
            Col::F(v) => v[i],
            Col::U32(v) => v[i] as f64,
            Col::U64(v) => v[i] as f64,
        }
    }
}

/// Column `i` of a batch whose first row is row `first_row` of the file:
/// no nulls, and f64 values finite (the mean of a NaN is no statistic).
fn column<'a>(
    batch: &'a RecordBatch,
    i: usize,
    name: &str,
    path: &Path,
    first_row: u64,
) -> Result<Col<'a>> {
    let c = batch.column(i);
    if c.null_count() > 0 {
        let at = (0..c.len()).find(|&r| c.is_null(r)).unwrap_or(0);
        return Err(chain_io::Error::Column {
            path: path.to_path_buf(),
            column: name.into(),
            problem: format!("row {}: null, expected a number", first_row + at as u64),
        }
        .into());
    }
    let any = c.as_any();
    if let Some(a) = any.downcast_ref::<Float64Array>() {
        if let Some(i) = a.values().iter().position(|x| !x.is_finite()) {
            return Err(chain_io::Error::Column {
                path: path.to_path_buf(),
                column: name.into(),
                problem: format!(
                    "row {}: {} is not a finite number",
                    first_row + i as u64,
                    a.value(i)
                ),
            }
            .into());
        }
        Ok(Col::F(a.values()))
    } else if let Some(a) = any.downcast_ref::<UInt32Array>() {
        Ok(Col::U32(a.values()))
    } else if let Some(a) = any.downcast_ref::<UInt64Array>() {
        Ok(Col::U64(a.values()))
    } else {
        Err(chain_io::Error::Column {
            path: path.to_path_buf(),
            column: name.into(),
            problem: format!("has type {}, expected f64, u32 or u64", c.data_type()),
        }
        .into())
    }
}

/// The output's key columns, typed as the input's.
enum KeyOut {
    F(Vec<f64>),
    U32(Vec<u32>),
    U64(Vec<u64>),
}

impl KeyOut {
    fn push(&mut self, k: Key) {
        match (self, k) {
            (KeyOut::F(v), Key::F(x)) => v.push(x),
            (KeyOut::U32(v), Key::U(x)) => v.push(x as u32),
            (KeyOut::U64(v), Key::U(x)) => v.push(x),
            _ => unreachable!("a key column keeps its type"),
        }
    }
    fn take(&mut self) -> ArrayRef {
        match self {
            KeyOut::F(v) => Arc::new(Float64Array::from(std::mem::take(v))),
            KeyOut::U32(v) => Arc::new(UInt32Array::from(std::mem::take(v))),
            KeyOut::U64(v) => Arc::new(UInt64Array::from(std::mem::take(v))),
        }
    }
}

/// The rows of one key seen so far.
struct Group {
    key: Vec<Key>,
    first_row: u64,
    members: Vec<u32>,
    /// Per statistics column, the members' values.
    values: Vec<Vec<f64>>,
}

struct Reducer {
    path: PathBuf,
    key_names: Vec<String>,
    expected: Option<Vec<u32>>,
    group: Option<Group>,
    keys_out: Vec<KeyOut>,
    members_out: Vec<u32>,
    stats_out: Vec<Vec<f64>>,
    schema: arrow_schema::SchemaRef,
    keys_written: u64,
}

impl Reducer {
    fn describe(&self, key: &[Key]) -> String {
        let mut s = String::new();
        for (i, (name, k)) in self.key_names.iter().zip(key).enumerate() {
            if i > 0 {
                s.push_str(", ");
            }
            let _ = write!(s, "{name} = {k}");
        }
        s
    }

    fn row_error(&self, row: u64, problem: String) -> Error {
        chain_io::Error::Row {
            path: self.path.clone(),
            row,
            problem,
        }
        .into()
    }

    fn list(members: &[u32]) -> String {
        let text = members
            .iter()
            .map(|m| m.to_string())
            .collect::<Vec<_>>()
            .join(", ");
        chain_io::clip(&text)
    }

    /// One row of the input: its key, member and statistics.
    fn row(&mut self, row: u64, key: &[Key], member: u32, stats: &[f64]) -> Result<()> {
        if self.starts_key(row, key)? {
            self.open(row, key, stats.len())?;
        }
        self.check_member(row, member)?;
        let g = self.group.as_mut().expect("a group is open");
        g.members.push(member);
        for (v, &x) in g.values.iter_mut().zip(stats) {
            v.push(x);
        }
        Ok(())
    }

    /// Whether `key` starts a new key (the first, or one after the open
    /// key); an error names the row if it comes before the open key.
    fn starts_key(&self, row: u64, key: &[Key]) -> Result<bool> {
        match &self.group {
            None => Ok(true),
            Some(g) if g.key == key => Ok(false),
            Some(g) => {
                let order = g
                    .key
                    .iter()
                    .zip(key)
                    .map(|(a, b)| b.cmp(a))
                    .find(|o| o != &Some(std::cmp::Ordering::Equal));
                if order != Some(Some(std::cmp::Ordering::Greater)) {
                    return Err(self.row_error(
                        row,
                        format!(
                            "key ({}) does not come after the previous key ({}): rows must be \
                             sorted by key, then member",
                            self.describe(key),
                            self.describe(&g.key)
                        ),
                    ));
                }
                Ok(true)
            }
        }
    }

    /// Closes the open key (if any), which `row` ends, and opens `key` at
    /// `row` with `statistics` columns.
    fn open(&mut self, row: u64, key: &[Key], statistics: usize) -> Result<()> {
        let old = self.group.take();
        if let Some(g) = &old {
            self.close(g, Some(row))?;
        }
        // Reuse the buffers of the key just closed.
        let mut g = old.unwrap_or_else(|| Group {
            key: Vec::new(),
            first_row: row,
            members: Vec::new(),
            values: vec![Vec::new(); statistics],
        });
        g.key.clear();
        g.key.extend_from_slice(key);
        g.first_row = row;
        g.members.clear();
        g.values.iter_mut().for_each(Vec::clear);
        self.group = Some(g);
        Ok(())
    }

    /// Checks that `member` (at `row`) is the member the open key expects
    /// next, or, before the members are known, one the key does not hold.
    fn check_member(&self, row: u64, member: u32) -> Result<()> {
        let g = self.group.as_ref().expect("a group is open");
        let p = g.members.len();
        if let Some(expected) = &self.expected {
            if p >= expected.len() {
                return Err(self.row_error(
                    row,
                    format!(
                        "member {member} at key ({}), which already holds all {} members",
                        self.describe(&g.key),
                        expected.len()
                    ),
                ));
            }
            if member != expected[p] {
                let problem = if g.members.contains(&member) {
                    format!("member {member} twice at key ({})", self.describe(&g.key))
                } else if expected[p..].contains(&member) {
                    format!(
                        "expected member {} at key ({}), found member {member}: a member is \
                         missing or out of order (rows must be sorted by key, then member, \
                         every key holding each of the {} members)",
                        expected[p],
                        self.describe(&g.key),
                        expected.len()
                    )
                } else {
                    format!(
                        "member {member} at key ({}) is not one of the table's {} members ({})",
                        self.describe(&g.key),
                        expected.len(),
                        Self::list(expected)
                    )
                };
                return Err(self.row_error(row, problem));
            }
        } else if g.members.contains(&member) {
            return Err(self.row_error(
                row,
                format!("member {member} twice at key ({})", self.describe(&g.key)),
            ));
        }
        Ok(())
    }

    /// Checks a complete key and writes its row; `next_row` is the row
    /// that ended it (`None` at the end of the table).
    fn close(&mut self, g: &Group, next_row: Option<u64>) -> Result<()> {
        let expected = match &self.expected {
            Some(e) => e.clone(),
            None => g.members.clone(),
        };
        if expected.len() < 2 {
            return Err(self.row_error(
                g.first_row,
                format!(
                    "key ({}) holds one member ({}): the reduction needs an ensemble of 2 or \
                     more members",
                    self.describe(&g.key),
                    Self::list(&g.members)
                ),
            ));
        }
        if g.members.len() < expected.len() {
            let missing = expected[g.members.len()];
            let at = match next_row {
                Some(r) => format!("rows {} to {}", g.first_row, r - 1),
                None => format!("rows {} to the end", g.first_row),
            };
            return Err(self.row_error(
                g.first_row,
                format!(
                    "key ({}) holds {} of the {} members ({at}): member {missing} missing{}",
                    self.describe(&g.key),
                    g.members.len(),
                    expected.len(),
                    if next_row.is_none() {
                        "; is the table truncated?"
                    } else {
                        ""
                    }
                ),
            ));
        }
        self.expected = Some(expected);
        for (out, k) in self.keys_out.iter_mut().zip(&g.key) {
            out.push(*k);
        }
        self.members_out.push(g.members.len() as u32);
        for (i, v) in g.values.iter().enumerate() {
            let s = Spread::of(v).expect("2 or more members");
            self.stats_out[3 * i].push(s.mean);
            self.stats_out[3 * i + 1].push(s.std.expect("2 or more members"));
            self.stats_out[3 * i + 2].push(s.sem.expect("2 or more members"));
        }
        self.keys_written += 1;
        Ok(())
    }

    /// The reduction of `path`, whose `schema` has its key columns at
    /// `keys`, into `statistics` × (mean, std, sem) columns of `out_schema`;
    /// `expected`: the members the run record lists, if it does.
    fn new(
        path: PathBuf,
        schema: &arrow_schema::Schema,
        keys: &[usize],
        expected: Option<Vec<u32>>,
        statistics: usize,
        out_schema: arrow_schema::SchemaRef,
    ) -> Reducer {
        let keys_out = keys
            .iter()
            .map(|&i| match schema.field(i).data_type() {
                arrow_schema::DataType::Float64 => KeyOut::F(Vec::new()),
                arrow_schema::DataType::UInt32 => KeyOut::U32(Vec::new()),
                _ => KeyOut::U64(Vec::new()),
            })
            .collect();
        Reducer {
            path,
            key_names: keys
                .iter()
                .map(|&i| schema.field(i).name().clone())
                .collect(),
            expected,
            group: None,
            keys_out,
            members_out: Vec::new(),
            stats_out: vec![Vec::new(); 3 * statistics],
            schema: out_schema,
            keys_written: 0,
        }
    }

    /// Reduces every row of `batches` (columns `names`: the `nk` keys, the
    /// member, the statistics) and writes the output rows to `writer`
    /// every [`BATCH_ROWS`] keys, the last key and batch included.
    fn feed(
        &mut self,
        batches: impl Iterator<Item = chain_io::Result<RecordBatch>>,
        names: &[String],
        nk: usize,
        writer: &mut TableWriter,
    ) -> Result<()> {
        let ns = names.len() - nk - 1;
        let mut row: u64 = 0;
        let mut stats = vec![0.0; ns];
        let mut key: Vec<Key> = Vec::with_capacity(nk);
        for batch in batches {
            let batch = batch?;
            // The projection keeps the file's order, which `names` follows.
            let cols = (0..batch.num_columns())
                .map(|i| column(&batch, i, &names[i], &self.path, row))
                .collect::<Result<Vec<_>>>()?;
            let Col::U32(members) = &cols[nk] else {
                return Err(chain_io::Error::Column {
                    path: self.path.clone(),
                    column: ensemble::MEMBER.into(),
                    problem: "expected u32".into(),
                }
                .into());
            };
            for i in 0..batch.num_rows() {
                key.clear();
                key.extend(cols[..nk].iter().map(|c| c.key(i)));
                for (s, c) in stats.iter_mut().zip(&cols[nk + 1..]) {
                    *s = c.f64(i);
                }
                self.row(row, &key, members[i], &stats)?;
                row += 1;
                if self.members_out.len() >= BATCH_ROWS
                    && let Some(b) = self.take_batch()
                {
                    writer.write(&b)?;
                }
            }
        }
        if let Some(g) = self.group.take() {
            self.close(&g, None)?;
        }
        if let Some(b) = self.take_batch() {
            writer.write(&b)?;
        }
        Ok(())
    }

    fn take_batch(&mut self) -> Option<RecordBatch> {
        if self.members_out.is_empty() {
            return None;
        }
        let mut columns: Vec<ArrayRef> = self.keys_out.iter_mut().map(|k| k.take()).collect();
        columns.push(Arc::new(UInt32Array::from(std::mem::take(
            &mut self.members_out,
        ))));
        for s in &mut self.stats_out {
            columns.push(Arc::new(Float64Array::from(std::mem::take(s))));
        }
        Some(
            RecordBatch::try_new(self.schema.clone(), columns)
                .expect("the columns match the output schema by construction"),
        )
    }
}

/// Reduces the per-member table `input` (a path, `-` for stdin) over its
/// members into `target`; returns the reduction's result object.
pub fn reduce(input: &str, target: &OutputTarget) -> Result<Results> {
    let reader = TableReader::open(input)?;
    let path = reader.name().clone();
    let shown = path.display().to_string();
    let schema = reader.schema().clone();
    let Columns {
        keys,
        member,
        statistics,
        skipped,
        schema: out_schema,
    } = ensemble::output_columns(&schema).map_err(|p| Error::input(&shown, p))?;
    let name = |i: usize| schema.field(i).name().clone();
    if let Some(k) = reader
        .metadata_json(ANALYSIS_RESULT_KEY)?
        .and_then(|r| r.get("pooled_members").and_then(|v| v.as_u64()))
    {
        return Err(Error::input(
            &shown,
            format!(
                "a histogram pooled over {k} members has no per-member rows; make one \
                 histogram per member with `chain-analyze velocities --per-member`"
            ),
        ));
    }
    let expected = if reader.metadata().contains_key(RUN_KEY) {
        reader.run_record()?.ensemble.map(|e| e.member_ids())
    } else {
        None
    };
    let stages = reader.stages()?;
    let input_stage = stages.last().map(|s| s.stage.clone());
    let stage = StageRecord {
        tool: tool(),
        stage: ensemble::NAME.to_owned(),
        input: shown.clone(),
        parameters: json!({}),
    };
    let mut metadata = reader.carried_metadata(stage)?;
    if reader.num_rows() == 0 {
        return Err(Error::input(&shown, "the table has no rows"));
    }
    let mut writer = TableWriter::create(target, out_schema.clone(), derived_properties())?;
    let mut red = Reducer::new(path, &schema, &keys, expected, statistics.len(), out_schema);
    // Read the key, member and statistics columns (in the file's order).
    let mut wanted: Vec<usize> = keys.clone();
    wanted.push(member);
    wanted.extend(&statistics);
    let names: Vec<String> = wanted.iter().map(|&i| name(i)).collect();
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let batches = reader.batches(&refs, BATCH_ROWS)?;
    red.feed(batches, &names, keys.len(), &mut writer)?;
    let results = Results {
        input_stage,
        members: red.expected.as_ref().map_or(0, |e| e.len() as u32),
        member_ids: red.expected.clone().unwrap_or_default(),
        keys: red.keys_written,
        key_columns: red.key_names.clone(),
        statistics: statistics.iter().map(|&i| name(i)).collect(),
        skipped: skipped.iter().map(|&i| name(i)).collect(),
    };
    metadata.push((ensemble::RESULT_KEY.to_owned(), result_json(&results)));
    writer.finish(metadata)?;
    Ok(results)
}
