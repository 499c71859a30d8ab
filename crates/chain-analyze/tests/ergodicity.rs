//! The Thirumalai–Mountain metric on cases known by hand, and the grain
//! energies of a real run summing to its energy.

mod common;

use chain_analyze::{Context, run_in_memory};
use chain_analyze::{Ergodicity, ErgodicityOptions as Options, grain_energies};
use chain_io::{Frame, TrajectoryReader, tables};
use chain_testkit::synthetic::run;
use chain_testkit::{Tool, WorkDir};
use common::*;

/// Two free grains of mass 1 (no contact closes): e_i = v_i²/2. Samples
/// e = (2, 0), (0, 1/2), (0, 1): ē = (2, 0), (1, 1/4), (2/3, 1/2), so
/// Ω = 1, 9/64, 1/144 and Ω(t₀)/Ω = 1, 64/9, 144; with E_ref = 2, the
/// column holds Ω/4.
#[test]
fn omega_by_hand() {
    let r = run(&[1.0, 1.0], &[0.0, 0.0, 0.0], 1.0, 2.0, Some(2.0));
    let x = vec![0.0, 0.0];
    let vs = [vec![2.0, 0.0], vec![0.0, 1.0], vec![0.0, 2f64.sqrt()]];
    let ctx = Context::new("hand", &r, 3);
    let mut a = Ergodicity::new(&ctx, Options::default()).unwrap();
    let frames = vs.iter().enumerate().map(|(i, v)| Frame {
        index: i as u64,
        t_us: i as f64,
        member: 0,
        slot: 0,
        x_mm: &x,
        v_mm_per_us: v,
        scalars: Default::default(),
        energies: None,
    });
    let (batches, results) = run_in_memory(&mut a, frames).unwrap();
    let omega = f64s(&batches, "omega");
    let ratio = f64s(&batches, "omega_ratio");
    for (got, want) in omega.iter().zip([1.0, 9.0 / 64.0, 1.0 / 144.0]) {
        assert_close(*got, want / 4.0, 1e-14);
    }
    for (got, want) in ratio.iter().zip([1.0, 64.0 / 9.0, 144.0]) {
        assert_close(*got, want, 1e-13);
    }
    let r = results.one().unwrap();
    assert_eq!(
        (r.samples, r.from_us, r.ratio_final),
        (3, Some(0.0), Some(ratio[2]))
    );
    // The fit over [1, 2] has 2 samples: no line, no verdict.
    assert_eq!((r.fit_samples, r.ratio_slope_per_us), (2, None));
    assert!(!r.ratio_linear);
    assert_eq!(r.verdict, "not shown");
    assert!(r.reason.contains("one member"), "{}", r.reason);
}

/// Two members of the same two grains, mirrored: member 1's grain energies
/// are member 0's swapped. Over every sample (late fraction 1), grain 1's
/// time averages are 2/3 and 1/2 (mean 7/12, se 1/12) and its energies at
/// the last sample 0 and 1 (mean 1/2, se 1/2): z = (1/12)/√(1/144 + 1/4)
/// = 1/√37, the same for grain 2; relative difference 1/6.
#[test]
fn time_against_ensemble_by_hand() {
    let mut r = run(&[1.0, 1.0], &[0.0, 0.0, 0.0], 1.0, 2.0, Some(2.0));
    make_ensemble(&mut r, &[0, 1], 2, 0.0);
    let x = vec![0.0, 0.0];
    let s2 = 2f64.sqrt();
    let samples: Vec<EnsembleSample> = [
        ([2.0, 0.0], [0.0, 2.0]),
        ([0.0, 1.0], [1.0, 0.0]),
        ([0.0, s2], [s2, 0.0]),
    ]
    .iter()
    .enumerate()
    .map(|(i, (a, b))| {
        (
            i as f64,
            vec![(x.clone(), a.to_vec()), (x.clone(), b.to_vec())],
        )
    })
    .collect();
    let ctx = Context::new("hand", &r, 3);
    let opts = Options {
        late_fraction: 1.0,
        snapshots: 1,
        ..Options::default()
    };
    let mut a = Ergodicity::new(&ctx, opts).unwrap();
    let (_, results) = run_in_memory(&mut a, ensemble_frames(&[0, 1], &samples)).unwrap();
    let e = results.ensemble().unwrap();
    let p = e.pooled.unwrap();
    assert_eq!((p.members, p.grain_at_max_z), (2, 1));
    assert_eq!(p.snapshot_times_us, [2.0]);
    assert_close(p.max_abs_z, 1.0 / 37f64.sqrt(), 1e-13);
    assert_close(p.rel_diff_at_max_z, 1.0 / 6.0, 1e-13);
    assert_close(p.max_abs_rel_diff, 1.0 / 6.0, 1e-13);
    // Within 3.5 s.e., but the ratio has no line: not shown, and why.
    assert_eq!(e.mean.verdict, "not shown");
    assert!(
        e.mean.reason.contains("does not grow linearly"),
        "{}",
        e.mean.reason
    );
    assert!(
        !e.mean.reason.contains("standard errors"),
        "{}",
        e.mean.reason
    );
}

/// Σ_i e_i = E on every sample of a real N = 38 run (walls included), to
/// 1e-9 relative, and E stays the simulator's E(0) within its reported
/// error.
#[test]
fn grain_energies_sum_to_the_energy_of_a_real_run() {
    let dir = WorkDir::new();
    let path = dir.path("t.parquet");
    Tool::Sim
        .run(&[
            "run",
            "preset:steel-n38-dw-19",
            "--t-end-us",
            "3000",
            "--sample-every-us",
            "5",
            "-q",
            "-o",
            path.to_str().unwrap(),
        ])
        .ok();
    let reader = TrajectoryReader::open(path.to_str().unwrap()).unwrap();
    let chain = reader.run().chain();
    let e0 = reader.run().initial_energy.total_mg_mm2_per_us2;
    let err = reader.run().summary.max_rel_energy_error;
    let mut e = vec![0.0; chain.len()];
    let mut n = 0;
    let mut with_wall = 0;
    reader
        .for_each_frame(true, true, |f| {
            grain_energies(&chain, f.x_mm, f.v_mm_per_us, &mut e);
            let sum: f64 = e.iter().sum();
            let total = chain.energy(f.x_mm, f.v_mm_per_us);
            assert!(
                (sum / total - 1.0).abs() < 1e-9,
                "t = {}: {sum} vs {total}",
                f.t_us
            );
            assert!((sum / e0 - 1.0).abs() <= err + 1e-12, "t = {}", f.t_us);
            n += 1;
            with_wall += (f.x_mm[chain.len() - 1] > 0.0) as u32;
            Ok(())
        })
        .unwrap();
    assert_eq!(n, 601);
    assert!(with_wall > 100, "the right wall is pressed in many samples");
    let _ = tables::ergodicity::SPEC;
}

/// Two identical members of two free grains over 21 samples: the members'
/// mean ratio is each member's, so its fit is theirs; and the snapshots fall
/// on the samples asked for (late part [0, 20], S = 4: 5, 10, 15, 20).
#[test]
fn the_ensemble_fit_and_snapshots() {
    let mut r = run(&[1.0, 1.0], &[0.0, 0.0, 0.0], 1.0, 20.0, Some(1.0));
    make_ensemble(&mut r, &[0, 1], 2, 0.0);
    let x = vec![0.0, 0.0];
    let samples: Vec<EnsembleSample> = (0..=20)
        .map(|i| {
            let w = 0.7 * i as f64;
            let v = vec![w.cos(), 0.5 * w.sin() + 0.2];
            (i as f64, vec![(x.clone(), v.clone()), (x.clone(), v)])
        })
        .collect();
    let ctx = Context::new("same", &r, 21);
    let opts = Options {
        late_fraction: 1.0,
        snapshots: 4,
        ..Options::default()
    };
    let mut a = Ergodicity::new(&ctx, opts).unwrap();
    let (_, results) = run_in_memory(&mut a, ensemble_frames(&[0, 1], &samples)).unwrap();
    let e = results.ensemble().unwrap();
    let p = e.pooled.as_ref().unwrap();
    let own = &e.per_member[0].results;
    assert_eq!(own.fit_samples, 11, "the last half of [0, 20]");
    assert_close(
        p.mean_ratio_slope_per_us.unwrap(),
        own.ratio_slope_per_us.unwrap(),
        1e-12,
    );
    assert_close(p.mean_ratio_r2.unwrap(), own.ratio_r2.unwrap(), 1e-12);
    assert_eq!(p.snapshot_times_us, [5.0, 10.0, 15.0, 20.0]);
    assert_eq!(p.members, 2);
}
