//! What a run costs before it starts — the one home of it: steps,
//! grain-steps, rows and bytes from the trajectory's schema (the ensemble
//! schema, with its `member` column, when the run has members), the time at
//! the documented speed of its engine and kernel (or at a speed measured
//! elsewhere, [`Cost::at`]), the sizes past which `chain-sim run` refuses
//! to start without `--allow-large`, and how all of it is written.
//! `chain-sim run` and `check` print it ([`Cost::line`]); `chain-sim plan`
//! (`crate::plan`) costs every run and member shard of a sweep with it.
//!
//! The speeds are ns per grain-step (per member-grain-step for an
//! ensemble) measured by `make bench` on the 2-core development machine (a
//! Xeon at 2.6 GHz with AVX-512): whole process, output included, 32
//! members for the lanes engine. Other machines differ by a factor of
//! about two either way; the plan says which figure it used. The lanes
//! engine integrates members in groups of [`LANES`], so an ensemble of
//! K members costs as many steps as ⌈K/8⌉·8 members would
//! ([`EngineId::slots`]).
//!
//! ```
//! use chain_sim::cost::{Cost, EngineId};
//! use chain_sim::engine::kernel::Kernel;
//! let c = Cost::new(38, 1, 100_001, 339, 33_900_000, EngineId::for_members(1, Kernel::Avx512));
//! assert_eq!(c.rows, 38 * 100_001);
//! assert_eq!(c.grain_steps, 38 * 33_900_000);
//! assert_eq!(c.bytes_per_row, 28); // t_us, grain, x_mm, v_mm_per_us
//! assert!(!c.is_large());
//! // 32 members in lanes: the ensemble schema, 4 full groups of 8
//! let e = Cost::of_run(38, 32, 100_001, 33_900_000, EngineId::for_members(32, Kernel::Avx512), true);
//! assert_eq!(e.bytes_per_row, 32); // and `member`
//! assert_eq!(e.slots, 32);
//! assert_eq!(EngineId::for_members(5, Kernel::Avx512).slots(5), 8);
//! ```

use arrow_schema::Schema;

/// Members per SIMD group of the lanes engine
/// (`crate::integrator::ensemble`).
pub use crate::integrator::ensemble::LANES;

/// Which engine and kernel will run, for the time estimate.
pub use crate::engine::EngineId;

/// Bytes per trajectory row on disk, measured on N = 38 runs: 16.7 for one
/// member, 16.8 with the member column (x and v are stored plain, 16
/// bytes; t, grain and member snappy-compress to under one).
pub const DISK_BYTES_PER_ROW: u64 = 17;
pub const DISK_BYTES_PER_ENSEMBLE_ROW: u64 = 17;

/// Past this output on disk a run needs `--allow-large`.
pub const LARGE_OUTPUT_BYTES: u64 = 16 << 30;
/// Past this many (member-)grain-steps a run needs `--allow-large` (about
/// a day at the single-chain speed).
pub const LARGE_GRAIN_STEPS: u64 = 100_000_000_000_000;

/// Bytes per row of a schema, uncompressed: the widths of its fixed-width
/// columns (8 for any other).
pub fn schema_bytes(schema: &Schema) -> u64 {
    schema
        .fields()
        .iter()
        .map(|f| f.data_type().primitive_width().unwrap_or(8) as u64)
        .sum()
}

/// Bytes per trajectory row, uncompressed, from its schema: with the
/// `member` column for an ensemble's file.
pub fn trajectory_row_bytes(ensemble: bool) -> u64 {
    if ensemble {
        schema_bytes(&chain_io::trajectory::ensemble_trajectory_schema())
    } else {
        schema_bytes(&chain_io::trajectory_schema())
    }
}

/// The cost of one run (or of one shard of an ensemble's members).
#[derive(Debug, Clone, PartialEq)]
pub struct Cost {
    pub grains: u64,
    /// Members integrated (1 without an ensemble).
    pub members: u64,
    pub samples: u64,
    pub steps: u64,
    /// steps × N × K.
    pub grain_steps: u64,
    /// samples × N × K.
    pub rows: u64,
    /// Whether the trajectory has the `member` column.
    pub ensemble: bool,
    /// Uncompressed, from the trajectory's schema.
    pub bytes_per_row: u64,
    /// The estimate on disk: rows × [`DISK_BYTES_PER_ROW`] (or
    /// [`DISK_BYTES_PER_ENSEMBLE_ROW`]).
    pub bytes: u64,
    pub engine: EngineId,
    /// Members per step the engine integrates ([`EngineId::slots`]).
    pub slots: u64,
    pub ns_per_grain_step: f64,
    /// steps × N × slots × ns.
    pub seconds: f64,
}

impl Cost {
    /// The cost of a run of `members` members as `crate::Simulation` holds
    /// them; its file has the `member` column when more than one member
    /// runs (a rerun of one member of an ensemble is costed as a plain
    /// run: [`Cost::of_run`] says which).
    pub fn new(
        grains: u64,
        members: u64,
        samples: u64,
        steps_per_sample: u64,
        steps: u64,
        engine: EngineId,
    ) -> Cost {
        let _ = steps_per_sample;
        let ensemble = members > 1 || engine.kind == crate::engine::EngineKind::Lanes;
        Cost::of_run(grains, members, samples, steps, engine, ensemble)
    }

    /// The cost of a run of `members` members, at the engine's documented
    /// speed; `ensemble`: its trajectory is an ensemble's.
    pub fn of_run(
        grains: u64,
        members: u64,
        samples: u64,
        steps: u64,
        engine: EngineId,
        ensemble: bool,
    ) -> Cost {
        let per = grains.saturating_mul(members);
        let rows = samples.saturating_mul(per);
        let disk = if ensemble {
            DISK_BYTES_PER_ENSEMBLE_ROW
        } else {
            DISK_BYTES_PER_ROW
        };
        Cost {
            grains,
            members,
            samples,
            steps,
            grain_steps: steps.saturating_mul(per),
            rows,
            ensemble,
            bytes_per_row: trajectory_row_bytes(ensemble),
            bytes: rows.saturating_mul(disk),
            engine,
            slots: engine.slots(members),
            ns_per_grain_step: 0.0,
            seconds: 0.0,
        }
        .at(engine.ns_per_grain_step())
    }

    /// The same run at `ns` per (member-)grain-step (a calibrated or given
    /// speed), lane padding included.
    pub fn at(mut self, ns: f64) -> Cost {
        self.ns_per_grain_step = ns;
        self.seconds = self.steps as f64 * (self.grains * self.slots) as f64 * ns * 1e-9;
        self
    }

    /// rows × the schema's bytes per row.
    pub fn uncompressed_bytes(&self) -> u64 {
        self.rows.saturating_mul(self.bytes_per_row)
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
            count(self.steps),
            count(self.grain_steps),
            self.samples,
            count(self.rows),
            bytes(self.bytes),
            duration(self.seconds),
            crate::numfmt::significant(self.ns_per_grain_step, 3),
            if self.members > 1 { "member-" } else { "" }
        )
    }
}

/// A count as it is, or past 99 999 as 1.23e9 (three significant digits).
pub fn count(n: u64) -> String {
    if n < 100_000 {
        n.to_string()
    } else {
        format!("{:.2e}", n as f64)
    }
}

/// Three significant digits, without an exponent from 1e-4 to 1e9.
pub fn amount(x: f64) -> String {
    if (1000.0..1e9).contains(&x.abs()) {
        format!(
            "{:.0}",
            crate::numfmt::significant(x, 3).parse::<f64>().unwrap_or(x)
        )
    } else {
        crate::numfmt::significant(x, 3)
    }
}

/// Bytes as kB, MB, GB, TB, PB (powers of 1000, three significant digits).
pub fn bytes(b: u64) -> String {
    let b = b as f64;
    for (unit, scale) in [
        ("PB", 1e15),
        ("TB", 1e12),
        ("GB", 1e9),
        ("MB", 1e6),
        ("kB", 1e3),
    ] {
        if b >= scale {
            return format!("{} {unit}", crate::numfmt::significant(b / scale, 3));
        }
    }
    format!("{b} B")
}

/// Seconds as s, min, h or days (three significant digits).
pub fn duration(s: f64) -> String {
    let sig = |x: f64| crate::numfmt::significant(x, 3);
    if s < 120.0 {
        format!("{} s", sig(s))
    } else if s < 7200.0 {
        format!("{} min", sig(s / 60.0))
    } else if s < 3.0 * 86400.0 {
        format!("{} h", sig(s / 3600.0))
    } else {
        format!("{} days", sig(s / 86400.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::{EngineKind, kernel::Kernel};

    #[test]
    fn units() {
        assert_eq!(bytes(999), "999 B");
        assert_eq!(bytes(12_345_678), "12.3 MB");
        assert_eq!(bytes(3_400_000_000_000), "3.4 TB");
        assert_eq!(bytes(LARGE_OUTPUT_BYTES), "17.2 GB");
        assert_eq!(duration(30.0), "30 s");
        assert_eq!(duration(3600.0 * 30.0), "30 h");
        assert_eq!(duration(86400.0 * 10.0), "10 days");
        assert_eq!(amount(2063.7), "2060");
        assert_eq!(amount(0.000521), "0.000521");
        assert_eq!(amount(12.345), "12.3");
        assert_eq!(count(99_999), "99999");
        assert_eq!(count(100_000_000_000), "1.00e11");
    }

    #[test]
    fn widths_come_from_the_schemas() {
        assert_eq!(trajectory_row_bytes(false), 8 + 4 + 8 + 8);
        assert_eq!(trajectory_row_bytes(true), 8 + 4 + 4 + 8 + 8);
    }

    #[test]
    fn lanes_pad_to_whole_groups_and_time_follows() {
        let e = EngineId::for_members(12, Kernel::Avx512);
        assert_eq!(e.kind, EngineKind::Lanes);
        assert_eq!(e.slots(12), 16);
        assert_eq!(
            EngineId::for_members(1, Kernel::Exact).kind,
            EngineKind::Single
        );
        let c = Cost::of_run(10, 12, 11, 1000, e, true);
        assert_eq!(c.grain_steps, 1000 * 10 * 12);
        assert!((c.seconds - 1000.0 * 10.0 * 16.0 * 0.5e-9).abs() < 1e-15);
        let c = c.at(2.0);
        assert!((c.seconds - 1000.0 * 10.0 * 16.0 * 2e-9).abs() < 1e-15);
        assert_eq!(c.bytes, 11 * 10 * 12 * DISK_BYTES_PER_ENSEMBLE_ROW);
        assert_eq!(c.uncompressed_bytes(), 11 * 10 * 12 * 32);
    }

    #[test]
    fn the_limits() {
        let steps = LARGE_GRAIN_STEPS / 38 + 1;
        assert!(Cost::new(38, 1, 2, 1, steps, EngineId::for_members(1, Kernel::Avx512)).is_large());
        assert!(
            !Cost::new(
                38,
                1,
                2,
                1,
                steps - 1,
                EngineId::for_members(1, Kernel::Avx512)
            )
            .is_large()
        );
        let line = Cost::new(
            38,
            32,
            100_001,
            1,
            1e11 as u64,
            EngineId::for_members(32, Kernel::Exact),
        )
        .line();
        assert!(line.starts_with("38 grains × 32 members, 1.00e11 steps (1.22e14 grain-steps), 100001 samples → 1.22e8 rows, ≈ 2.07 GB on disk, ≈ "), "{line}");
        assert!(
            line.ends_with(" at ~1.9 ns per member-grain-step"),
            "{line}"
        );
    }
}
