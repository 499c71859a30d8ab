//! Hand-built trajectories and tables: exact answers by construction.

use std::path::Path;
use std::sync::Arc;

use arrow_array::{ArrayRef, Float64Array, RecordBatch};
use arrow_schema::{DataType, Field, Schema};
use chain_io::{
    EnergyRecord, KickRecord, OutputTarget, RunRecord, TableWriter, TrajectoryWriter,
    writer_properties,
};

/// One sample: time, displacements, velocities (grains 1..=N).
pub type Sample = (f64, Vec<f64>, Vec<f64>);

/// A synthetic run record (see [`RunRecord::synthetic`]) with its time span
/// and, optionally, E(0).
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

/// Adds an initial kick to a record.
pub fn kick(run: &mut RunRecord, grain: u32, v: f64) {
    run.kicks.push(KickRecord {
        grain,
        v_mm_per_us: v,
    });
}

/// Writes a trajectory of `samples` with `run` as its `chain.run`; a
/// record of 0 samples (as [`RunRecord::synthetic`] makes it) gets the
/// count written, as chain-sim records it.
pub fn write_trajectory(path: &Path, run: &RunRecord, samples: &[Sample]) {
    let n = run.grain_count as usize;
    let mut w = TrajectoryWriter::create(&OutputTarget::File(path.to_path_buf()), n).unwrap();
    for (t, x, v) in samples {
        w.push(*t, x, v).unwrap();
    }
    let mut run = run.clone();
    if run.summary.samples == 0 {
        run.summary.samples = samples.len() as u64;
    }
    w.finish(vec![run.to_metadata()]).unwrap();
}

/// Writes a table of f64 columns with the given key-value metadata.
pub fn write_f64_table(path: &Path, columns: &[(&str, Vec<f64>)], metadata: Vec<(String, String)>) {
    let schema = Arc::new(Schema::new(
        columns
            .iter()
            .map(|(n, _)| Field::new(*n, DataType::Float64, false))
            .collect::<Vec<_>>(),
    ));
    let arrays: Vec<ArrayRef> = columns
        .iter()
        .map(|(_, v)| Arc::new(Float64Array::from(v.clone())) as ArrayRef)
        .collect();
    let rows = columns.first().map_or(0, |(_, v)| v.len());
    let mut w = TableWriter::create(
        &OutputTarget::File(path.to_path_buf()),
        schema.clone(),
        writer_properties(rows.max(1)),
    )
    .unwrap();
    w.write(&RecordBatch::try_new(schema, arrays).unwrap())
        .unwrap();
    w.finish(metadata).unwrap();
}
