//! Every analysis on hand-built trajectories whose answers are known
//! exactly, through the library and real Parquet files.

mod common;

use std::path::Path;

use chain_analyze::Contacts;
use chain_analyze::Energy;
use chain_analyze::Fluctuation;
use chain_analyze::Impulse;
use chain_analyze::Vmax;
use chain_analyze::{Analysis, Context, RangeSpec, run_to_table};
use chain_analyze::{KeDensity, Normalize};
use chain_analyze::{Scale, Velocities};
use chain_analyze::{Spectrum, dct2};
use chain_analyze::{SummaryOptions, summarize};
use chain_io::tables::{
    contacts, energy, fluctuation, impulse, ke_density, spectrum as dct, velocities, vmax,
};
use chain_io::{OutputTarget, TrajectoryReader};
use chain_testkit::synthetic::{self, Sample, kick, run};
use common::*;

/// Runs the analysis built by `make` on `traj` into a file and reads it
/// back; checks that the results returned are the ones stored.
fn analyze<A: Analysis>(traj: &Path, make: impl FnOnce(&Context) -> A) -> Table {
    let reader = TrajectoryReader::open(traj.to_str().unwrap()).unwrap();
    let ctx = Context::new(
        &reader.name().display().to_string(),
        reader.run(),
        reader.samples(),
    );
    let mut a = make(&ctx);
    let out = traj.with_file_name("out.parquet");
    let results = run_to_table(reader, &mut a, &OutputTarget::File(out.clone())).unwrap();
    let table = read_table(&out);
    assert_eq!(table.result(), serde_json::to_value(&results).unwrap());
    table
}

fn ctx_of(traj: &Path) -> Context {
    let r = TrajectoryReader::open(traj.to_str().unwrap()).unwrap();
    Context::new("t", r.run(), r.samples())
}

/// One grain of 4 mg flying at 0.5 mm/µs with free ends: K = 0.5 exactly,
/// V = 0, nothing touches.
fn constant_velocity() -> (chain_testkit::WorkDir, std::path::PathBuf) {
    let run = run(&[4.0], &[0.0, 0.0], 1.0, 9.0, None);
    let samples: Vec<Sample> = (0..10)
        .map(|i| (i as f64, vec![0.5 * i as f64], vec![0.5]))
        .collect();
    traj(&run, &samples)
}

#[test]
fn constant_velocity_grain() {
    let (_d, p) = constant_velocity();
    let e = analyze(&p, Energy::new);
    e.assert_contract(&energy::SPEC);
    assert_eq!(e.f64("t_us"), (0..10).map(|i| i as f64).collect::<Vec<_>>());
    assert!(e.f64("kinetic_mg_mm2_per_us2").iter().all(|&k| k == 0.5));
    assert!(e.f64("potential_mg_mm2_per_us2").iter().all(|&v| v == 0.0));
    assert!(e.f64("rel_energy_error").iter().all(|&v| v == 0.0));
    assert!(e.f64("kinetic_fraction").iter().all(|&v| v == 1.0));
    let r: energy::Results = e.results();
    assert_eq!(r.max_abs_rel_energy_error, 0.0);
    assert_eq!(r.mean_kinetic_fraction, Some(1.0));
    assert_eq!(r.e_ref_mg_mm2_per_us2, Some(0.5));
    assert_eq!(r.virial_kinetic_fraction, 5.0 / 9.0);

    let v = analyze(&p, |_| Vmax::new());
    v.assert_contract(&vmax::SPEC);
    assert_eq!(v.results::<vmax::Results>(), vmax::Results {});
    assert!(v.f64("vmax_mm_per_us").iter().all(|&s| s == 0.5));
    assert!(v.u32("grain").iter().all(|&g| g == 1));

    let c = analyze(&p, |c| {
        Contacts::new(c, RangeSpec::Whole.resolve(c).unwrap())
    });
    assert!(c.u32("grain_grain").iter().all(|&g| g == 0));
    assert!(c.u32("grain_wall").iter().all(|&g| g == 0));

    // Free ends: no force, no impulse, and no ⟨δ^{3/2}⟩ (a = 0).
    let i = analyze(&p, |c| {
        Impulse::new(c, RangeSpec::Whole.resolve(c).unwrap())
    });
    assert!(i.f64("impulse_left_mg_mm_per_us").iter().all(|&x| x == 0.0));
    let r: impulse::Results = i.results();
    assert_eq!((r.delta32_left_mm3_2, r.delta32_right_mm3_2), (None, None));
    assert!(i.result()["delta32_left_mm3_2"].is_null());
}

#[test]
fn outputs_carry_the_run_record_and_the_stage() {
    let (_d, p) = constant_velocity();
    let original = TrajectoryReader::open(p.to_str().unwrap())
        .unwrap()
        .table()
        .metadata()[chain_io::RUN_KEY]
        .clone();
    let t = analyze(&p, |c| Fluctuation::new(c, 3.0).unwrap());
    assert_eq!(
        t.metadata[chain_io::RUN_KEY],
        original,
        "chain.run unchanged"
    );
    let stages: Vec<chain_io::StageRecord> =
        serde_json::from_str(&t.metadata[chain_io::STAGES_KEY]).unwrap();
    assert_eq!(stages.len(), 1);
    assert_eq!(stages[0].tool.name, "chain-analyze");
    assert_eq!(stages[0].stage, "fluctuation");
    assert_eq!(stages[0].parameters["tau_us"], 3.0);
}

/// A hand-built chain of three grains, two samples: every overlap and
/// contact worked out by hand.
#[test]
fn two_sample_chain_contacts_and_overlaps() {
    // a_0..a_3 = 1, 2, 3, 4; masses 1, 1, 1.
    let run = run(&[1.0, 1.0, 1.0], &[1.0, 2.0, 3.0, 4.0], 1.0, 1.0, None);
    let samples: Vec<Sample> = vec![
        // δ_0 = 0.04 (left wall), δ_1 = −0.04 − 0 < 0, δ_2 = 0 − (−0.01) = 0.01, δ_3 = −0.01.
        (0.0, vec![-0.04, 0.0, -0.01], vec![1.0, 0.0, 0.0]),
        // δ_0 = −0.01, δ_1 = 0.01 − (−0.03) = 0.04, δ_2 = −0.03 − (−0.04) = 0.01, δ_3 = −0.04.
        (1.0, vec![0.01, -0.03, -0.04], vec![0.0, 0.5, -0.5]),
    ];
    let (_d, p) = traj(&run, &samples);
    let c = analyze(&p, |c| {
        Contacts::new(c, RangeSpec::Whole.resolve(c).unwrap())
    });
    c.assert_contract(&contacts::SPEC);
    assert_eq!(c.u32("grain_grain"), vec![1, 2]);
    assert_eq!(c.u32("grain_wall"), vec![1, 0]);
    let r: contacts::Results = c.results();
    assert_eq!(r.grain_grain_mean, 1.5);
    assert_eq!(r.grain_grain_std, 0.5);
    assert_eq!(r.grain_wall_mean, 0.5);
    assert_eq!(r.grain_wall_std, 0.5);
    assert_eq!(r.samples, 2);

    let e = analyze(&p, Energy::new);
    let v = e.f64("potential_mg_mm2_per_us2");
    let p52 = |d: f64| d.powf(2.5);
    assert_close(v[0], 1.0 * p52(0.04) + 3.0 * p52(0.01), 1e-14);
    assert_close(v[1], 2.0 * p52(0.04) + 3.0 * p52(0.01), 1e-14);
    let k = e.f64("kinetic_mg_mm2_per_us2");
    assert_eq!(k, vec![0.5, 0.25]);
    let e0 = 0.5 + v[0];
    assert_close(e.f64("rel_energy_error")[1], (0.25 + v[1] - e0) / e0, 1e-14);

    // Wall forces: 5/2·a·δ^{3/2}; the left wall touches in sample 0 only.
    let i = analyze(&p, |c| {
        Impulse::new(c, RangeSpec::Whole.resolve(c).unwrap())
    });
    i.assert_contract(&impulse::SPEC);
    let fl = i.f64("force_left_mg_mm_per_us2");
    assert_close(fl[0], 2.5 * 0.04f64.powf(1.5), 1e-14);
    assert_eq!(fl[1], 0.0);
    assert_eq!(i.f64("force_right_mg_mm_per_us2"), vec![0.0, 0.0]);
    // Trapezoid: (F0 + 0)/2 · 1 µs.
    assert_close(i.f64("impulse_left_mg_mm_per_us")[1], fl[0] / 2.0, 1e-14);
}

/// A grain held against each wall: constant forces, so I(t) = F·t exactly,
/// the mean force and the slope are F, and ⟨δ^{3/2}⟩ = δ^{3/2}.
#[test]
fn constant_wall_forces() {
    let (al, ar) = (3.0, 5.0);
    let mut run = run(&[1.0, 1.0], &[al, 0.0, ar], 0.5, 10.0, Some(1.0));
    // The simulator's impulses, reported beside the sampled ones.
    run.summary.wall_impulse_left_mg_mm_per_us = 1.0;
    run.summary.wall_impulse_right_mg_mm_per_us = -1.0;
    let samples: Vec<Sample> = (0..=20)
        .map(|i| (0.5 * i as f64, vec![-0.09, 0.04], vec![0.0, 0.0]))
        .collect();
    let (_d, p) = traj(&run, &samples);
    let i = analyze(&p, |c| {
        let r = RangeSpec::Between {
            from_us: Some(2.0),
            to_us: Some(8.0),
        }
        .resolve(c)
        .unwrap();
        Impulse::new(c, r)
    });
    let fl = 2.5 * al * 0.09f64.powf(1.5);
    let fr = -2.5 * ar * 0.04f64.powf(1.5);
    let il = i.f64("impulse_left_mg_mm_per_us");
    let ir = i.f64("impulse_right_mg_mm_per_us");
    for (k, t) in i.f64("t_us").iter().enumerate() {
        assert_close(il[k], fl * t, 1e-13);
        assert_close(ir[k], fr * t, 1e-13);
    }
    let r: impulse::Results = i.results();
    assert_eq!(r.samples, 13);
    assert_close(r.mean_force_left_mg_mm_per_us2, fl, 1e-13);
    assert_close(r.mean_force_right_mg_mm_per_us2, fr, 1e-13);
    assert_close(r.impulse_slope_left_mg_mm_per_us2.unwrap(), fl, 1e-10);
    assert_close(r.impulse_slope_right_mg_mm_per_us2.unwrap(), fr, 1e-10);
    assert_close(r.delta32_left_mm3_2.unwrap(), 0.09f64.powf(1.5), 1e-13);
    assert_close(r.delta32_right_mm3_2.unwrap(), 0.04f64.powf(1.5), 1e-13);
    assert_close(r.impulse_total_left_mg_mm_per_us, fl * 10.0, 1e-13);
    assert_eq!(r.reported_impulse_left_mg_mm_per_us, 1.0);
    assert_eq!(r.reported_impulse_right_mg_mm_per_us, -1.0);
    // Both walls touch: two grain–wall contacts; the grains are apart.
    let c = analyze(&p, |c| {
        Contacts::new(c, RangeSpec::Whole.resolve(c).unwrap())
    });
    assert!(c.u32("grain_wall").iter().all(|&n| n == 2));
    assert!(c.u32("grain_grain").iter().all(|&n| n == 0));
}

/// K equals the virial value 5/9·E in every sample: σ_K = 0. Then K = 5 ± 1
/// alternating: σ_K = 1/5 exactly, κ its running mean.
#[test]
fn fluctuation_is_zero_at_the_virial_value() {
    // Grain of 10 mg at 1 mm/µs: K = 5; held 1 mm into a wall of a = 4: V = 4.
    let run = run(&[10.0], &[4.0, 0.0], 1.0, 29.0, None);
    let samples: Vec<Sample> = (0..30).map(|i| (i as f64, vec![-1.0], vec![1.0])).collect();
    let (_d, p) = traj(&run, &samples);
    let f = analyze(&p, |c| Fluctuation::new(c, 10.0).unwrap());
    f.assert_contract(&fluctuation::SPEC);
    assert_eq!(f.u64("window"), vec![1, 2, 3]);
    assert_eq!(f.u64("samples"), vec![10, 10, 10]);
    assert_eq!(f.f64("t_start_us"), vec![0.0, 10.0, 20.0]);
    assert_eq!(f.f64("t_end_us"), vec![10.0, 20.0, 30.0]);
    for s in f.f64("sigma_k") {
        assert!(s.abs() < 1e-14, "σ_K = {s}");
    }

    // Recorded E = 9 (so ⟨K⟩_v = 5), K alternating 4 and 6: σ_K = 0.2.
    let run = synthetic::run(&[2.0], &[0.0, 0.0], 1.0, 24.0, Some(9.0));
    let samples: Vec<Sample> = (0..25)
        .map(|i| {
            let k: f64 = if i % 2 == 0 { 4.0 } else { 6.0 };
            (i as f64, vec![0.0], vec![k.sqrt()])
        })
        .collect();
    let (_d, p) = traj(&run, &samples);
    let f = analyze(&p, |c| Fluctuation::new(c, 10.0).unwrap());
    // Windows [0,10) and [10,20) are whole; [20,30) has 5 samples: dropped.
    assert_eq!(f.u64("window"), vec![1, 2]);
    for s in f.f64("sigma_k") {
        assert_close(s, 0.2, 1e-14);
    }
    for s in f.f64("kappa") {
        assert_close(s, 0.2, 1e-14);
    }
    let r: fluctuation::Results = f.results();
    assert_eq!((r.windows, r.tau_us), (2, 10.0));
    assert_close(r.kappa_final.unwrap(), 0.2, 1e-14);
    assert_eq!(r.k_virial_mg_mm2_per_us2, Some(5.0));
}

/// κ is the running mean of σ_K over windows of different σ.
#[test]
fn kappa_is_the_running_mean() {
    let run = run(&[2.0], &[0.0, 0.0], 1.0, 5.0, Some(9.0));
    // K per sample: 5, 5 | 4, 6 | 3, 7 (windows of 2 µs): σ = 0, 0.2, 0.4.
    let ks = [5.0f64, 5.0, 4.0, 6.0, 3.0, 7.0];
    let samples: Vec<Sample> = ks
        .iter()
        .enumerate()
        .map(|(i, k)| (i as f64, vec![0.0], vec![k.sqrt()]))
        .collect();
    let (_d, p) = traj(&run, &samples);
    let f = analyze(&p, |c| Fluctuation::new(c, 2.0).unwrap());
    let s = f.f64("sigma_k");
    let k = f.f64("kappa");
    for (got, want) in s.iter().zip([0.0, 0.2, 0.4]) {
        assert_close(*got, want, 1e-13);
    }
    for (got, want) in k.iter().zip([0.0, 0.1, 0.2]) {
        assert_close(*got, want, 1e-13);
    }
    // The late part, the last 80 % of [0, 5]: the windows starting at 2 and
    // 4 µs, σ = 0.2 and 0.4: mean 0.3, RMS √0.1; κ_eq for N = 1.
    let f = analyze(&p, |c| {
        Fluctuation::new(c, 2.0)
            .unwrap()
            .late_fraction(c, 0.8)
            .unwrap()
    });
    let r: fluctuation::Results = f.results();
    assert_eq!((r.late_windows, r.late_from_us), (2, Some(1.0)));
    assert_close(r.sigma_k_mean_late.unwrap(), 0.3, 1e-13);
    assert_close(r.sigma_k_rms_late.unwrap(), 0.1f64.sqrt(), 1e-13);
    assert_close(r.kappa_eq, (8.0f64 / 19.0).sqrt(), 1e-15);
}

/// Two grains of masses 1 and 4 with v = ±2 and ±1: the mass scaling maps
/// both onto |u| = 2·sqrt(1/2.5); the histogram integrates to 1 and
/// ⟨Σ m v²/2⟩ = 4.
#[test]
fn velocity_histogram_with_mixed_masses() {
    let run = run(&[1.0, 4.0], &[0.0, 0.0, 0.0], 1.0, 9.0, Some(4.0));
    let samples: Vec<Sample> = (0..10)
        .map(|i| {
            let s = if i % 2 == 0 { 1.0 } else { -1.0 };
            (i as f64, vec![0.0, 0.0], vec![2.0 * s, -s])
        })
        .collect();
    let (_d, p) = traj(&run, &samples);
    let h = analyze(&p, |c| {
        let r = RangeSpec::LastFraction(0.5).resolve(c).unwrap();
        Velocities::new(c, r, 4, Scale::Mass, None).unwrap()
    });
    h.assert_contract(&velocities::SPEC);
    let u = 2.0 * (1.0f64 / 2.5).sqrt();
    let lo = h.f64("v_lo_mm_per_us");
    let hi = h.f64("v_hi_mm_per_us");
    assert_close(lo[0], -u, 1e-14);
    assert_close(hi[3], u, 1e-14);
    // t = 4.5 … 9: samples 5..=9, 10 values, half at −u, half at +u.
    assert_eq!(h.u64("count"), vec![5, 0, 0, 5]);
    let d = h.f64("density_per_mm_per_us");
    let w = hi[0] - lo[0];
    assert_close(d.iter().sum::<f64>() * w, 1.0, 1e-14);
    let r: velocities::Results = h.results();
    assert_eq!((r.samples, r.values, r.outside), (5, 10, 0));
    assert_eq!(r.scale, Scale::Mass);
    assert_close(r.mean_kinetic_mg_mm2_per_us2, 4.0, 1e-14);
    assert_close(r.mass_ref_mg, 2.5, 1e-14);
    assert_close(r.span_mm_per_us, u, 1e-14);
    // Every value is ±u: ⟨u²⟩ = u² (and k_B T = m_ref⟨u²⟩ = 2.5·1.6 = 4:
    // each grain has m v² = 4).
    assert_close(r.mean_u2_mm2_per_us2, u * u, 1e-14);
    assert!(
        h.f64("mean_kinetic_mg_mm2_per_us2")
            .iter()
            .all(|&k| close(k, 4.0, 1e-14))
    );

    // Raw velocities: ±2 and ±1 in 4 bins over ±2.
    let h = analyze(&p, |c| {
        let r = RangeSpec::Whole.resolve(c).unwrap();
        Velocities::new(c, r, 4, Scale::None, None).unwrap()
    });
    assert_eq!(h.u64("count"), vec![5, 5, 0, 10]);
}

/// A pure cosine v² = 1 + cos(2π f t) at f = 1000 Hz, sampled at 1 µs for
/// 10 000 samples: DCT-II resolution 50 Hz; its only component above the cut
/// is k = 20 at exactly 1000 Hz with X_k = L/2.
#[test]
fn dct_of_a_pure_cosine_peaks_at_its_frequency() {
    let f_per_us = 1e-3; // 1000 Hz
    let len = 10_000usize;
    let run = run(
        &[1.0, 1.0],
        &[0.0, 0.0, 0.0],
        1.0,
        (len - 1) as f64,
        Some(1.0),
    );
    let samples: Vec<Sample> = (0..len)
        .map(|n| {
            // Phase at the DCT's half-sample points: an exact basis vector.
            let s2 = 1.0 + (2.0 * std::f64::consts::PI * f_per_us * (n as f64 + 0.5)).cos();
            (n as f64, vec![0.0, 0.0], vec![0.0, s2.sqrt()])
        })
        .collect();
    let (_d, p) = traj(&run, &samples);
    let s = analyze(&p, |c| {
        let r = RangeSpec::Whole.resolve(c).unwrap();
        Spectrum::new(c, 2, r, 200.0).unwrap()
    });
    s.assert_contract(&dct::SPEC);
    let f = s.f64("frequency_hz");
    let x = s.f64("dct_mm2_per_us2");
    let k = s.u32("k");
    // Cut: 0, 50, …, 150 Hz removed; the table starts at k = 4, 200 Hz.
    assert_eq!(k[0], 4);
    assert_close(f[0], 200.0, 1e-12);
    assert_eq!(f.len(), len - 4);
    let r: dct::Results = s.results();
    assert_eq!(r.peak_k, Some(20));
    assert_eq!((r.samples, r.grain, r.dt_us), (len as u64, 2, 1.0));
    assert_close(r.resolution_hz, 50.0, 1e-12);
    assert_close(r.peak_frequency_hz.unwrap(), 1000.0, 1e-12);
    for ((k, f), x) in k.iter().zip(&f).zip(&x) {
        if *k == 20 {
            assert_close(*f, 1000.0, 1e-12);
            assert_close(*x, len as f64 / 2.0, 1e-9);
        } else {
            assert!(x.abs() < 1e-7, "X_{k} = {x} at {f} Hz");
        }
    }
}

#[test]
fn dct_matches_the_naive_sum() {
    let s: Vec<f64> = (0..37).map(|i| ((i * i) % 11) as f64 - 3.0).collect();
    let x = dct2(&s);
    let l = s.len() as f64;
    for (k, xk) in x.iter().enumerate() {
        let naive: f64 = s
            .iter()
            .enumerate()
            .map(|(n, v)| {
                v * (std::f64::consts::PI * k as f64 * (2.0 * n as f64 + 1.0) / (2.0 * l)).cos()
            })
            .sum();
        assert_close(*xk, naive, 1e-11);
    }
}

/// Kinetic energy per grain over E_ref and over the kick energy; stride.
#[test]
fn ke_density_normalisations() {
    let mut r = run(&[2.0, 8.0], &[0.0, 1.0, 0.0], 1.0, 3.0, Some(1.0));
    kick(&mut r, 1, 0.5); // kick energy 0.25
    let samples: Vec<Sample> = (0..4)
        .map(|i| (i as f64, vec![0.0, 0.0], vec![0.5, 0.25]))
        .collect();
    let (_d, p) = traj(&r, &samples);
    let t = analyze(&p, |c| KeDensity::new(c, Normalize::Total, 1).unwrap());
    t.assert_contract(&ke_density::SPEC);
    assert_eq!(t.u32("grain"), vec![1, 2, 1, 2, 1, 2, 1, 2]);
    assert_eq!(t.f64("kinetic_mg_mm2_per_us2")[..2], [0.25, 0.25]);
    assert_eq!(t.f64("ke_norm")[..2], [0.25, 0.25]);
    let t = analyze(&p, |c| KeDensity::new(c, Normalize::Kick, 2).unwrap());
    assert_eq!(t.f64("t_us"), vec![0.0, 0.0, 2.0, 2.0]);
    assert_eq!(t.f64("ke_norm"), vec![1.0, 1.0, 1.0, 1.0]);
    let r: ke_density::Results = t.results();
    assert_eq!(r.normalize, Normalize::Kick);
    assert_eq!(r.normalizing_energy_mg_mm2_per_us2, Some(0.25));
}

#[test]
fn vmax_picks_the_fastest_grain_and_the_lowest_on_ties() {
    let r = run(&[1.0, 1.0, 1.0], &[0.0; 4], 1.0, 2.0, Some(1.0));
    let samples: Vec<Sample> = vec![
        (0.0, vec![0.0; 3], vec![0.1, -0.3, 0.2]),
        (1.0, vec![0.0; 3], vec![0.5, -0.5, 0.0]),
        (2.0, vec![0.0; 3], vec![0.0, 0.0, -0.7]),
    ];
    let (_d, p) = traj(&r, &samples);
    let t = analyze(&p, |_| Vmax::new());
    assert_eq!(t.f64("vmax_mm_per_us"), vec![0.3, 0.5, 0.7]);
    assert_eq!(t.u32("grain"), vec![2, 1, 3]);
}

#[test]
fn time_ranges_are_checked_against_the_run() {
    let (_d, p) = constant_velocity();
    let c = ctx_of(&p);
    let r = RangeSpec::LastFraction(0.1).resolve(&c).unwrap();
    assert_close(r.from_us, 8.1, 1e-12);
    assert_eq!(r.to_us, 9.0);
    let bad = [
        RangeSpec::Between {
            from_us: Some(5.0),
            to_us: Some(20.0),
        },
        RangeSpec::Between {
            from_us: Some(-1.0),
            to_us: None,
        },
        RangeSpec::Between {
            from_us: Some(6.0),
            to_us: Some(5.0),
        },
        RangeSpec::LastFraction(0.0),
        RangeSpec::LastFraction(1.5),
    ];
    for b in bad {
        let e = b.resolve(&c).unwrap_err().to_string();
        assert!(!e.contains('\n'), "one line: {e}");
        assert!(e.contains("range") || e.contains("fraction"), "{e}");
    }
    // Grain out of range for the spectrum.
    let whole = RangeSpec::Whole.resolve(&c).unwrap();
    let e = Spectrum::new(&c, 2, whole, 200.0)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("--grain 2") && e.contains("1 to 1"), "{e}");
}

#[test]
fn summary_in_one_pass() {
    let (_d, p) = constant_velocity();
    let reader = TrajectoryReader::open(p.to_str().unwrap()).unwrap();
    let opts = SummaryOptions {
        range: RangeSpec::Whole,
        ..SummaryOptions::default()
    };
    let report = summarize(reader, &opts).unwrap();
    let r = report.results.clone().one().expect("one member");
    assert_eq!((r.grains, r.samples), (1, 10));
    assert_eq!((r.t_first_us, r.t_last_us), (Some(0.0), 9.0));
    assert_eq!(r.energy.mean_kinetic_fraction, Some(1.0));
    assert_eq!(r.contacts.grain_grain_mean, 0.0);
    assert_eq!(r.impulse.impulse_total_left_mg_mm_per_us, 0.0);
    // σ_K with ⟨K⟩_v = 5/9 E and K = E: (4/9)/(5/9) = 0.8 — but no window
    // of 100 µs fits in 10 µs.
    assert_eq!(
        (r.fluctuation.windows, r.fluctuation.kappa_final),
        (0, None)
    );
    let s = report.to_value();
    assert_eq!(s["fluctuation"]["kappa_final"], serde_json::Value::Null);
    assert!(s["chain.run"]["grains"].is_array());
    assert_eq!(s["chain.stages"][0]["stage"], "summary");
}

/// Past the memory cap the span freezes at 1.25·max|u| seen so far; later
/// values beyond it are counted as `outside`, the rest still binned.
#[test]
fn velocity_histogram_freezes_its_span_past_the_cap() {
    use chain_analyze::run_in_memory;
    use chain_io::Frame;
    let r = run(&[1.0], &[0.0, 0.0], 1.0, 3.0, Some(1.0));
    let (_d, p) = traj(&r, &[(0.0, vec![0.0], vec![0.0])]);
    let c = ctx_of(&p);
    let c = Context {
        t_last_us: 3.0,
        ..c
    };
    let range = RangeSpec::Whole.resolve(&c).unwrap();
    let mut h = Velocities::new(&c, range, 5, Scale::None, None)
        .unwrap()
        .with_keep_limit(2);
    let x = [0.0];
    let vs = [[1.0], [-0.5], [2.0], [1.2]];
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
    let (batches, r) = run_in_memory(&mut h, frames).unwrap();
    let r = r.one().expect("one member");
    // Frozen after 2 values at 1.25·1.0: bins of 0.5 over ±1.25.
    assert_close(r.span_mm_per_us, 1.25, 1e-15);
    assert_eq!(r.outside, 1);
    assert_eq!(u64s(&batches, "count"), vec![0, 1, 0, 0, 2]);
}
