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

/// One sample of an ensemble: time, then every member's (x, v), in order.
pub type EnsembleSample = (f64, Vec<(Vec<f64>, Vec<f64>)>);

/// Makes `run` the record of an ensemble holding `members` (of `k` in
/// all), each with `run`'s initial energy and summary, perturbation `eps`.
pub fn make_ensemble(run: &mut RunRecord, members: &[u32], k: u32, eps: f64) {
    let per_member = members
        .iter()
        .map(|&m| chain_io::MemberRecord {
            member: m,
            initial_energy_mg_mm2_per_us2: run.initial_energy.total_mg_mm2_per_us2,
            final_energy_mg_mm2_per_us2: run.initial_energy.total_mg_mm2_per_us2,
            max_rel_energy_error: run.summary.max_rel_energy_error,
            wall_impulse_left_mg_mm_per_us: run.summary.wall_impulse_left_mg_mm_per_us,
            wall_impulse_right_mg_mm_per_us: run.summary.wall_impulse_right_mg_mm_per_us,
            dissipated_mg_mm2_per_us2: None,
            drive_work_mg_mm2_per_us2: None,
            later_kicks_energy_mg_mm2_per_us2: None,
        })
        .collect();
    let all: Vec<u32> = (0..k).collect();
    run.ensemble = Some(chain_io::EnsembleRecord {
        members: k,
        perturbation: eps,
        seed: 0,
        derivation: "synthetic".into(),
        only: (members != all.as_slice()).then(|| members.to_vec()),
        per_member,
    });
}

/// Writes an ensemble trajectory of `samples` (every sample holding the
/// members `run.ensemble` lists, in order).
pub fn write_ensemble(path: &Path, run: &RunRecord, samples: &[EnsembleSample]) {
    let n = run.grain_count as usize;
    let ids = run.ensemble.as_ref().expect("an ensemble").member_ids();
    let mut w = chain_io::TrajectoryWriter::create_ensemble(
        &chain_io::OutputTarget::File(path.to_path_buf()),
        n,
        ids.clone(),
    )
    .unwrap();
    for (t, members) in samples {
        assert_eq!(members.len(), ids.len());
        for (m, (x, v)) in ids.iter().zip(members) {
            w.push_member(*t, *m, x, v).unwrap();
        }
    }
    let mut run = run.clone();
    if run.summary.samples == 0 {
        run.summary.samples = samples.len() as u64;
    }
    w.finish(vec![run.to_metadata()]).unwrap();
}

/// Frames of an in-memory ensemble, as the reader lends them.
pub fn ensemble_frames<'a>(
    ids: &'a [u32],
    samples: &'a [EnsembleSample],
) -> impl Iterator<Item = chain_io::Frame<'a>> + 'a {
    samples
        .iter()
        .enumerate()
        .flat_map(move |(i, (t, members))| {
            members
                .iter()
                .zip(ids)
                .enumerate()
                .map(move |(slot, ((x, v), &m))| chain_io::Frame {
                    index: i as u64,
                    t_us: *t,
                    member: m,
                    slot,
                    x_mm: x,
                    v_mm_per_us: v,
                    scalars: Default::default(),
                    energies: None,
                })
        })
}

/// Eight steel grains between soft walls, kicked (the ensemble tests'
/// chain): contacts with the walls within the run, so every analysis has
/// something to measure.
pub const ENSEMBLE_CHAIN: &str = r#"{
  "grains": [{"count": 8, "radius_mm": 6.0, "material": "stainless-steel"}],
  "walls": {"left": {"d_w": 19.0}, "right": {"d_w": 19.0}},
  "kicks": [{"grain": 1, "v_mm_per_us": 9.899e-5}],
  "dt_us": "auto",
  "t_end_us": 4000.0,
  "sample_every_us": 2.0
}"#;
