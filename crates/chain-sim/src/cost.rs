//! What a run will cost before it starts: steps, grain-steps, rows, bytes
//! and an estimate of the time, and the sizes past which `chain-sim run`
//! refuses to start without `--allow-large`.
//!
//! The time is an estimate from ns per grain-step measured by `make bench`
//! on the 2-core development machine (a Xeon at 2.6 GHz with AVX-512):
//! whole process, output included. Other machines differ by a factor of
//! about two either way; the plan says which figure it used.
//!
//! ```
//! use chain_sim::cost::{Cost, Engine};
//! let c = Cost::new(38, 1, 100_001, 339, 33_900_000, Engine::Single { exact: false });
//! assert_eq!(c.rows, 38 * 100_001);
//! assert_eq!(c.grain_steps, 38 * 33_900_000);
//! assert!(!c.is_large());
//! ```

/// Which engine will run, for the time estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Engine {
    Single { exact: bool },
    Lanes { exact: bool },
}

impl Engine {
    /// ns per (member-)grain-step, whole process (see the module doc).
    pub fn ns_per_grain_step(self) -> f64 {
        match self {
            Engine::Single { exact: false } => 0.9,
            Engine::Single { exact: true } => 1.3,
            Engine::Lanes { exact: false } => 0.5,
            Engine::Lanes { exact: true } => 1.9,
        }
    }
}

/// Bytes per trajectory row on disk (snappy Parquet), measured: 12–13 for
/// one member, 16 with the member column.
pub const BYTES_PER_ROW: u64 = 13;
pub const BYTES_PER_ENSEMBLE_ROW: u64 = 16;

/// Past this output a run needs `--allow-large`.
pub const LARGE_OUTPUT_BYTES: u64 = 16 << 30;
/// Past this many (member-)grain-steps a run needs `--allow-large` (about
/// a day at the single-chain speed).
pub const LARGE_GRAIN_STEPS: u64 = 100_000_000_000_000;

/// The cost of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct Cost {
    pub grains: u64,
    pub members: u64,
    pub samples: u64,
    pub steps: u64,
    /// steps × N × K.
    pub grain_steps: u64,
    /// samples × N × K.
    pub rows: u64,
    pub bytes: u64,
    pub ns_per_grain_step: f64,
    pub seconds: f64,
}

impl Cost {
    pub fn new(
        grains: u64,
        members: u64,
        samples: u64,
        steps_per_sample: u64,
        steps: u64,
        engine: Engine,
    ) -> Cost {
        let _ = steps_per_sample;
        let per = grains.saturating_mul(members);
        let grain_steps = steps.saturating_mul(per);
        let rows = samples.saturating_mul(per);
        let bytes = rows.saturating_mul(if members > 1 || matches!(engine, Engine::Lanes { .. }) {
            BYTES_PER_ENSEMBLE_ROW
        } else {
            BYTES_PER_ROW
        });
        let ns = engine.ns_per_grain_step();
        Cost {
            grains,
            members,
            samples,
            steps,
            grain_steps,
            rows,
            bytes,
            ns_per_grain_step: ns,
            seconds: grain_steps as f64 * ns * 1e-9,
        }
    }

    /// Past the sizes that need `--allow-large`.
    pub fn is_large(&self) -> bool {
        self.bytes > LARGE_OUTPUT_BYTES || self.grain_steps > LARGE_GRAIN_STEPS
    }

    /// One line: the plan.
    pub fn line(&self) -> String {
        format!(
            "{} grains{}, {} steps ({} grain-steps), {} samples → {} rows, ≈ {} on disk, ≈ {} at ~{} ns per {}grain-step",
            self.grains,
            if self.members > 1 {
                format!(" × {} members", self.members)
            } else {
                String::new()
            },
            sci(self.steps as f64),
            sci(self.grain_steps as f64),
            self.samples,
            sci(self.rows as f64),
            bytes(self.bytes),
            duration(self.seconds),
            self.ns_per_grain_step,
            if self.members > 1 { "member-" } else { "" }
        )
    }
}

fn sci(v: f64) -> String {
    if v < 1e6 {
        format!("{v}")
    } else {
        format!("{v:.3e}")
    }
}

/// A byte count in B, kB, MB, GB, TB.
pub fn bytes(b: u64) -> String {
    let units = ["B", "kB", "MB", "GB", "TB", "PB"];
    let mut v = b as f64;
    let mut u = 0;
    while v >= 1000.0 && u + 1 < units.len() {
        v /= 1000.0;
        u += 1;
    }
    if u == 0 {
        format!("{b} B")
    } else {
        format!("{v:.1} {}", units[u])
    }
}

/// A duration in s, min, h or days.
pub fn duration(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.1} s")
    } else if s < 7200.0 {
        format!("{:.1} min", s / 60.0)
    } else if s < 172_800.0 {
        format!("{:.1} h", s / 3600.0)
    } else {
        format!("{:.1} days", s / 86_400.0)
    }
}
