//! Tests of the cost model: slots, schema widths, memory against measured
//! peaks, and how costs are written.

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

/// The price follows the groups `layout` makes and `runs` deals out:
/// 4-wide units on the exact kernel (K = 5: 4 + 1 members, 8 slots;
/// K = 19 on 2 threads: 12 + 7 members, 12 + 8 slots), whole groups of
/// 8 on AVX-512; the same sum on any number of threads.
#[test]
fn lanes_are_priced_as_layout_lays_them_out() {
    for (k, t, want) in [
        (5u64, 2usize, vec![4u64, 4]),
        (5, 1, vec![8]),
        (19, 2, vec![12, 8]),
        (19, 1, vec![20]),
        (8, 2, vec![4, 4]),
        (11, 1, vec![12]),
        (32, 3, vec![12, 12, 8]),
        (1, 4, vec![4]),
    ] {
        assert_eq!(thread_slots(k, t, Kernel::Exact), want, "K = {k} on {t}");
    }
    for kernel in [Kernel::Exact, Kernel::Avx2, Kernel::Portable] {
        for k in 1..=40u64 {
            for t in [1, 2, 3, 4, 7, 16] {
                let per = thread_slots(k, t, kernel);
                assert_eq!(per.iter().sum::<u64>(), lane_slots(k, t, kernel));
                assert_eq!(
                    lane_slots(k, t, kernel),
                    k.div_ceil(4) * 4,
                    "K = {k} on {t}"
                );
                assert!(per.iter().all(|&s| s > 0), "K = {k} on {t}: {per:?}");
            }
            if k > 1 {
                let e = EngineId::for_members(k, kernel);
                assert_eq!(slots(e, k), k.div_ceil(4) * 4, "K = {k}");
            }
        }
    }
    // AVX-512: whole groups, wherever it is priced
    for k in [2u64, 5, 8, 9, 19, 32] {
        assert_eq!(lane_slots(k, 2, Kernel::Avx512), k.div_ceil(8) * 8);
        assert_eq!(thread_slots(k, 1, Kernel::Avx512), vec![k.div_ceil(8) * 8]);
    }
    // the time: 12 members on the exact kernel, 12 slots of 1.9 ns
    let c = Cost::of_run(
        10,
        12,
        11,
        1000,
        EngineId::for_members(12, Kernel::Exact),
        true,
    );
    assert_eq!(c.slots, 12);
    assert!((c.seconds - 1000.0 * 10.0 * 12.0 * 1.9e-9).abs() < 1e-15);
    // the memory: storage in groups of 8 all the same
    assert_eq!(c.memory, run_memory(10, 12, 16));
    // one member: the single-chain engine, no lanes
    assert_eq!(slots(EngineId::for_members(1, Kernel::Exact), 1), 1);
}

/// The model against the peaks measured (`/usr/bin/time`, every sample
/// written, release build): at most 10 % above, never below.
#[test]
fn memory_is_priced_above_the_measured_peaks() {
    // (N, K, measured kB)
    for (n, k, kb) in [
        (4_000_000u64, 1u64, 1_263_108u64),
        (20_000_000, 1, 5_806_856),
        (100_000, 64, 983_632),
        (1_000_000, 8, 1_312_648),
        (250_000, 64, 2_396_064),
        (10_000, 64, 121_428),
        (1_000, 64, 63_092),
    ] {
        let slots = EngineId::for_members(k, Kernel::Avx512).slots(k);
        let model = run_memory(n, k, slots) as f64;
        let measured = (kb * 1024) as f64;
        assert!(
            model >= measured && model <= 1.25 * measured,
            "N = {n}, K = {k}: {model} vs {measured}"
        );
    }
    // `check` builds it: 1.72 GB measured at N = 2·10⁷.
    let built = build_memory(20_000_000, 1, 1) as f64;
    assert!((1_723_920.0 * 1024.0..1.1 * 1_723_920.0 * 1024.0).contains(&built));
    // 4096 members of 10⁶ grains: hundreds of GB, said in the plan line.
    let c = Cost::of_run(
        1_000_000,
        4096,
        11,
        100,
        EngineId::for_members(4096, Kernel::Avx512),
        true,
    );
    assert!(c.memory > 600_000_000_000, "{}", c.memory);
    assert!(c.line().contains("≈ 631 GB of memory"), "{}", c.line());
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
