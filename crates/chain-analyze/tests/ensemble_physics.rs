//! The physics check of ensembles: homogeneous chains of two
//! materials are exact time-rescalings of each other (the clock goes as
//! (ρD)^{2/5} at a fixed kick), so |v_max|(t) of steel and of PTFE, compared
//! on the steel clock, must agree — in the ensemble means within their
//! standard errors, where single runs, each one realisation of a chaotic
//! system, do not.
//!
//! Setup: presets homogeneous-n38-stainless-steel and homogeneous-n38-teflon,
//! K = 8 members each (seed 1, the exact kernel: the numbers below are the
//! same on every machine), 50 ms on the steel clock (the PTFE run's length
//! and sample interval stretched by `chain-sim clock`'s factor, so that PTFE's
//! sample k is steel's sample k), 5000 samples in 50 bins of 1 ms.
//!
//! Per bin b and member m the mean a_mb of |v_max| over the bin's samples;
//! per material the mean over the members and its standard error (std over
//! the members, ddof 1, /√K); the combined error s_b = √(sem_steel² +
//! sem_ptfe²).
//!
//! Criterion ("agree"): |Δ_b| / s_b < 2 in at least 90 % of the bins, with
//! Δ_b the difference of the ensemble means. Asserted:
//!
//! * the ensembles agree, and their mean (Δ_b/s_b)² is at most 2 (≈ 1 for
//!   agreement within the errors);
//! * single runs (member m of steel against member m of PTFE, every m) do
//!   not agree on the same s_b: under 80 % of their bins are within 2, and
//!   their mean (Δ/s)² is at least 3 (≈ K after decorrelation: one run
//!   scatters √K times the sem);
//! * the criterion is sharp enough to fail: the PTFE ensemble scaled by
//!   1.05 (a 5 % bias) does not agree.
//!
//! The ensemble means computed here from the per-member table also equal
//! those of `chain-analyze ensemble` (`vmax_mm_per_us_mean`) binned.

mod common;

use chain_testkit::{Tool, WorkDir};
use common::*;

const K: usize = 8;
const SAMPLES: usize = 5000;
const BINS: usize = 50;

/// |v_max| of every sample, member by member (`[sample][member]`), and the
/// ensemble reduction's mean at every sample.
fn run(dir: &WorkDir, preset: &str, factor: f64, name: &str) -> (Vec<Vec<f64>>, Vec<f64>) {
    let every = 10.0 * factor;
    let t_end = SAMPLES as f64 * every;
    let traj = format!("{name}.parquet");
    Tool::Sim
        .run_in(
            dir.root(),
            &[
                "run",
                &format!("preset:{preset}"),
                "--members",
                &K.to_string(),
                "--seed",
                "1",
                "--exact",
                "-q",
                "--t-end-us",
                &t_end.to_string(),
                "--sample-every-us",
                &every.to_string(),
                "-o",
                &traj,
            ],
        )
        .ok();
    let vmax = format!("{name}-vmax.parquet");
    let mean = format!("{name}-mean.parquet");
    Tool::Analyze
        .run_in(dir.root(), &["vmax", &traj, "-o", &vmax])
        .ok();
    Tool::Analyze
        .run_in(dir.root(), &["ensemble", &vmax, "-o", &mean])
        .ok();
    let t = read_table(&dir.path(&vmax));
    let v = t.f64("vmax_mm_per_us");
    assert_eq!(v.len(), (SAMPLES + 1) * K, "{name}: samples × members");
    let per_sample = v.chunks(K).map(<[f64]>::to_vec).collect();
    let m = read_table(&dir.path(&mean));
    assert_eq!(m.u32("members"), vec![K as u32; SAMPLES + 1]);
    (per_sample, m.f64("vmax_mm_per_us_mean"))
}

/// a[b][m]: member m's mean over bin b.
fn bin_means(v: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let per = SAMPLES / BINS;
    (0..BINS)
        .map(|b| {
            (0..K)
                .map(|m| (0..per).map(|i| v[b * per + i][m]).sum::<f64>() / per as f64)
                .collect()
        })
        .collect()
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

fn sem(x: &[f64]) -> f64 {
    let m = mean(x);
    let var = x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (x.len() - 1) as f64;
    (var / x.len() as f64).sqrt()
}

/// The fraction of |z| < 2 and the mean z².
fn verdict(z: &[f64]) -> (f64, f64) {
    let within = z.iter().filter(|z| z.abs() < 2.0).count() as f64 / z.len() as f64;
    (
        within,
        z.iter().map(|z| z * z).sum::<f64>() / z.len() as f64,
    )
}

#[test]
fn vmax_of_steel_and_ptfe_agree_on_the_steel_clock_in_ensembles_not_in_single_runs() {
    let dir = WorkDir::new();
    let factor: f64 = Tool::Sim
        .run(&["clock", "preset:homogeneous-n38-teflon"])
        .ok()
        .stdout()
        .trim()
        .parse()
        .unwrap();
    assert!(
        factor > 3.0,
        "PTFE's clock is slower than steel's: {factor}"
    );
    let (steel, steel_mean) = run(&dir, "homogeneous-n38-stainless-steel", 1.0, "steel");
    let (ptfe, ptfe_mean) = run(&dir, "homogeneous-n38-teflon", factor, "ptfe");
    let (a_s, a_p) = (bin_means(&steel), bin_means(&ptfe));

    // The reduction's means, binned, are the means of the members' bins.
    let per = SAMPLES / BINS;
    for (b, (s, p)) in a_s.iter().zip(&a_p).enumerate() {
        let red = |m: &[f64]| mean(&m[b * per..(b + 1) * per]);
        assert_close(red(&steel_mean), mean(s), 1e-12);
        assert_close(red(&ptfe_mean), mean(p), 1e-12);
    }

    let s: Vec<f64> = a_s
        .iter()
        .zip(&a_p)
        .map(|(s, p)| (sem(s).powi(2) + sem(p).powi(2)).sqrt())
        .collect();
    let z = |d: f64, s: f64| {
        if s > 0.0 {
            d / s
        } else if d == 0.0 {
            0.0
        } else {
            f64::INFINITY
        }
    };
    let ensemble: Vec<f64> = (0..BINS)
        .map(|b| z(mean(&a_s[b]) - mean(&a_p[b]), s[b]))
        .collect();
    let single: Vec<f64> = (0..BINS)
        .flat_map(|b| (0..K).map(move |m| (b, m)))
        .map(|(b, m)| z(a_s[b][m] - a_p[b][m], s[b]))
        .collect();
    let biased: Vec<f64> = (0..BINS)
        .map(|b| z(mean(&a_s[b]) - 1.05 * mean(&a_p[b]), s[b]))
        .collect();
    let (e_within, e_chi2) = verdict(&ensemble);
    let (s_within, s_chi2) = verdict(&single);
    let (b_within, _) = verdict(&biased);
    let mean_rel_sem = mean(&(0..BINS).map(|b| s[b] / mean(&a_s[b])).collect::<Vec<_>>());
    eprintln!(
        "clock factor {factor}; {BINS} bins of 1 ms, K = {K}, combined sem {:.2} % of |v_max| \
         on average: ensembles within 2 sem in {:.0} % of bins (mean z² {e_chi2:.2}); single runs \
         in {:.0} % (mean z² {s_chi2:.2}); a 5 % bias in {:.0} %",
        100.0 * mean_rel_sem,
        100.0 * e_within,
        100.0 * s_within,
        100.0 * b_within
    );
    assert!(
        e_within >= 0.9 && e_chi2 <= 2.0,
        "the ensemble means should agree within their errors: {:.0} % of bins, mean z² {e_chi2:.2}",
        100.0 * e_within
    );
    assert!(
        s_within < 0.8 && s_chi2 >= 3.0,
        "single runs should not agree: {:.0} % of bins within 2 sem, mean z² {s_chi2:.2}",
        100.0 * s_within
    );
    assert!(
        b_within < 0.9,
        "a 5 % bias should fail the criterion: {:.0} % of bins within 2 sem",
        100.0 * b_within
    );
}
