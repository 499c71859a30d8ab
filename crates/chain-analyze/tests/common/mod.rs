//! What the analysis tests share beyond chain-testkit: a trajectory in its
//! own folder, and an analysis table read back column by column with its
//! typed result.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use arrow_array::{Array, Float64Array, RecordBatch, UInt32Array, UInt64Array};
use chain_io::{RunRecord, TableReader};
use chain_testkit::WorkDir;
use chain_testkit::synthetic::{Sample, write_trajectory};

/// A temporary folder and a trajectory `traj.parquet` written into it.
pub fn traj(run: &RunRecord, samples: &[Sample]) -> (WorkDir, PathBuf) {
    let dir = WorkDir::new();
    let path = dir.path("traj.parquet");
    write_trajectory(&path, run, samples);
    (dir, path)
}

/// Every batch of a table, with its metadata and column names.
pub struct Table {
    pub batches: Vec<RecordBatch>,
    pub metadata: std::collections::BTreeMap<String, String>,
    pub columns: Vec<String>,
    pub schema: arrow_schema::SchemaRef,
}

pub fn read_table(path: &Path) -> Table {
    let r = TableReader::open(path.to_str().unwrap()).unwrap();
    let metadata = r.metadata().clone();
    let schema = r.schema().clone();
    let columns: Vec<String> = schema.fields().iter().map(|f| f.name().clone()).collect();
    let cols: Vec<&str> = columns.iter().map(|s| s.as_str()).collect();
    let batches = r
        .batches(&cols, 1 << 16)
        .unwrap()
        .map(|b| b.unwrap())
        .collect();
    Table {
        batches,
        metadata,
        columns,
        schema,
    }
}

impl Table {
    pub fn rows(&self) -> usize {
        self.batches.iter().map(|b| b.num_rows()).sum()
    }
    pub fn f64(&self, name: &str) -> Vec<f64> {
        f64s(&self.batches, name)
    }
    pub fn u32(&self, name: &str) -> Vec<u32> {
        u32s(&self.batches, name)
    }
    pub fn u64(&self, name: &str) -> Vec<u64> {
        u64s(&self.batches, name)
    }
    /// Asserts that the columns are the contract's, names and types in order.
    #[track_caller]
    pub fn assert_contract(&self, spec: &chain_io::TableSpec) {
        assert_eq!(
            self.schema.fields(),
            spec.schema().fields(),
            "the columns of `{}`",
            spec.name
        );
    }
    /// `chain.analyze.result` as JSON.
    pub fn result(&self) -> serde_json::Value {
        serde_json::from_str(&self.metadata[chain_io::ANALYSIS_RESULT_KEY]).unwrap()
    }
    /// `chain.analyze.result` read as the consumers read it: typed.
    pub fn results<T: serde::de::DeserializeOwned>(&self) -> T {
        serde_json::from_str(&self.metadata[chain_io::ANALYSIS_RESULT_KEY])
            .expect("the result object reads as its typed contract")
    }
}

fn column<'a, T: 'static>(b: &'a RecordBatch, name: &str) -> &'a T {
    let c = b
        .column_by_name(name)
        .unwrap_or_else(|| panic!("no column {name}"));
    assert_eq!(c.null_count(), 0, "{name}: nulls");
    c.as_any()
        .downcast_ref::<T>()
        .unwrap_or_else(|| panic!("{name}: type {}", c.data_type()))
}

pub fn f64s(batches: &[RecordBatch], name: &str) -> Vec<f64> {
    batches
        .iter()
        .flat_map(|b| column::<Float64Array>(b, name).values().to_vec())
        .collect()
}

pub fn u32s(batches: &[RecordBatch], name: &str) -> Vec<u32> {
    batches
        .iter()
        .flat_map(|b| column::<UInt32Array>(b, name).values().to_vec())
        .collect()
}

pub fn u64s(batches: &[RecordBatch], name: &str) -> Vec<u64> {
    batches
        .iter()
        .flat_map(|b| column::<UInt64Array>(b, name).values().to_vec())
        .collect()
}

pub fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

#[track_caller]
pub fn assert_close(a: f64, b: f64, tol: f64) {
    assert!(close(a, b, tol), "{a} vs {b} (tol {tol})");
}
