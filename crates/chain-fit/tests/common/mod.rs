//! Helpers shared by the binary's tests.

#![allow(dead_code, unused_imports)] // each test file uses some of them

use std::path::Path;

use chain_io::{NullPolicy, RunRecord, TableReader};
use chain_testkit::{Ran, Tool};
use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::{RngCore, SeedableRng};
use serde_json::Value;

pub fn run(args: &[&str]) -> Ran {
    Tool::Fit.run(args)
}

/// Exit status 1 and exactly one line on stderr, `chain-fit: error: …`,
/// containing every one of `needles`.
#[track_caller]
pub fn fails(ran: &Ran, needles: &[&str]) -> String {
    ran.fails_with(1);
    ran.one_line_error(Tool::Fit, needles)
}

/// A table of f64 columns with the given key-value metadata.
pub use chain_testkit::synthetic::write_f64_table as write_table;

pub fn provenance() -> Vec<(String, String)> {
    let run = RunRecord::synthetic(&[7.0, 7.0, 7.0], &[1.0, 2.0, 2.0, 1.0], 10.0);
    let stage = serde_json::json!([{
        "tool": {"name": "chain-analyze", "version": "0"},
        "stage": "vmax", "input": "traj.parquet", "parameters": {}
    }]);
    vec![
        run.to_metadata(),
        ("chain.stages".into(), stage.to_string()),
        ("chain.analyze.result".into(), r#"{"samples": 600}"#.into()),
    ]
}

/// A noisy erfc series in `vmax` columns: τ* = 25 ms, σ = 6 ms.
pub fn erfc_series(sigma: f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let t: Vec<f64> = (0..600).map(|i| i as f64 * 100.0).collect();
    let mut state = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let y = t
        .iter()
        .map(|&x| {
            // A small LCG is enough for a test fixture's jitter.
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            3e-5 * chain_fit::models::erfc::erfc((x - 25_000.0) / sigma) + 2.8e-5 + 2e-6 * u
        })
        .collect();
    (t, y)
}

pub fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Numeric columns of a table, nulls as NaN.
pub fn columns(path: &Path, names: &[&str]) -> Vec<Vec<f64>> {
    TableReader::open(path.to_str().unwrap())
        .unwrap()
        .read_f64(names, NullPolicy::AsNan)
        .unwrap()
}

/// Standard normal deviates by Box–Muller from a seeded xoshiro256++.
pub struct Normal(Xoshiro256PlusPlus);

impl Normal {
    pub fn new(seed: u64) -> Self {
        Normal(Xoshiro256PlusPlus::seed_from_u64(seed))
    }
    pub fn uniform(&mut self) -> f64 {
        // 53 random bits in (0, 1].
        ((self.0.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }
    pub fn sample(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}
