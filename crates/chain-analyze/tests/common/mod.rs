//! Hand-built trajectories for the tests: exact answers by construction.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use arrow_array::{Array, Float64Array, RecordBatch, UInt32Array, UInt64Array};
use chain_io::{EnergyRecord, KickRecord, OutputTarget, RunRecord, TableReader, TrajectoryWriter};

/// One sample: time, displacements, velocities.
pub type Sample = (f64, Vec<f64>, Vec<f64>);

/// A synthetic run record with its time span and (optionally) E(0).
pub fn run(masses: &[f64], a: &[f64], dt: f64, t_end: f64, e0: Option<f64>) -> RunRecord {
    let mut r = RunRecord::synthetic(masses, a, dt);
    r.t_end_us = t_end;
    if let Some(e) = e0 {
        r.initial_energy = EnergyRecord {
            kinetic_mg_mm2_per_us2: e,
            potential_mg_mm2_per_us2: 0.0,
            total_mg_mm2_per_us2: e,
        };
    }
    r
}

pub fn kick(run: &mut RunRecord, grain: u32, v: f64) {
    run.kicks.push(KickRecord {
        grain,
        v_mm_per_us: v,
    });
}

pub fn write(path: &Path, run: &RunRecord, samples: &[Sample]) {
    let n = run.grain_count as usize;
    let mut w = TrajectoryWriter::create(&OutputTarget::File(path.to_path_buf()), n).unwrap();
    for (t, x, v) in samples {
        w.push(*t, x, v).unwrap();
    }
    w.finish(vec![run.to_metadata()]).unwrap();
}

/// A temporary folder and a trajectory written into it.
pub fn traj(run: &RunRecord, samples: &[Sample]) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("traj.parquet");
    write(&path, run, samples);
    (dir, path)
}

/// Every batch of a table, concatenated per column.
pub struct Table {
    pub batches: Vec<RecordBatch>,
    pub metadata: std::collections::BTreeMap<String, String>,
    pub columns: Vec<String>,
}

pub fn read_table(path: &Path) -> Table {
    let r = TableReader::open(path.to_str().unwrap()).unwrap();
    let metadata = r.metadata().clone();
    let columns: Vec<String> = r
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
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
    }
}

impl Table {
    pub fn f64(&self, name: &str) -> Vec<f64> {
        f64s(&self.batches, name)
    }
    pub fn u32(&self, name: &str) -> Vec<u32> {
        u32s(&self.batches, name)
    }
    pub fn u64(&self, name: &str) -> Vec<u64> {
        u64s(&self.batches, name)
    }
    pub fn result(&self) -> serde_json::Value {
        serde_json::from_str(&self.metadata[chain_analyze::RESULT_KEY]).unwrap()
    }
}

pub fn f64s(batches: &[RecordBatch], name: &str) -> Vec<f64> {
    batches
        .iter()
        .flat_map(|b| {
            let c = b
                .column_by_name(name)
                .unwrap_or_else(|| panic!("no column {name}"));
            let c = c.as_any().downcast_ref::<Float64Array>().expect("f64");
            assert_eq!(c.null_count(), 0);
            c.values().to_vec()
        })
        .collect()
}

pub fn u32s(batches: &[RecordBatch], name: &str) -> Vec<u32> {
    batches
        .iter()
        .flat_map(|b| {
            let c = b
                .column_by_name(name)
                .unwrap_or_else(|| panic!("no column {name}"));
            c.as_any()
                .downcast_ref::<UInt32Array>()
                .expect("u32")
                .values()
                .to_vec()
        })
        .collect()
}

pub fn u64s(batches: &[RecordBatch], name: &str) -> Vec<u64> {
    batches
        .iter()
        .flat_map(|b| {
            let c = b
                .column_by_name(name)
                .unwrap_or_else(|| panic!("no column {name}"));
            c.as_any()
                .downcast_ref::<UInt64Array>()
                .expect("u64")
                .values()
                .to_vec()
        })
        .collect()
}

pub fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

#[track_caller]
pub fn assert_close(a: f64, b: f64, tol: f64) {
    assert!(close(a, b, tol), "{a} vs {b} (tol {tol})");
}
