//! Fits of ensembles: K members of a known erfc, each with a member-to-
//! member offset of τ* and σ (what a chaotic run's realisations differ by:
//! a correlated error, the same for every sample of a member) plus
//! independent white noise. Over repeated experiments the jackknife
//! standard error of the ensemble-mean fit matches the spread of the
//! estimates; the classical one, which assumes independent residuals,
//! does not.

use chain_fit::models::Erfc;
use chain_fit::result::StderrKind;
use chain_fit::{FitOptions, FitResult, Members, fit_members};
use chain_io::numfmt::short_number;
use chain_testkit::WorkDir;

mod common;
use common::{Normal, read_json, run, write_table};

const TAU: f64 = 25_000.0;
const SIGMA: f64 = 6_000.0;
/// Member-to-member scatter of τ* and σ (µs).
const TAU_SPREAD: f64 = 800.0;
const SIGMA_SPREAD: f64 = 400.0;

/// (t, y, member) rows sorted by t then member: K members of 1500 samples.
fn ensemble(k: usize, rng: &mut Normal) -> (Vec<f64>, Vec<f64>, Vec<u32>) {
    let n = 1500;
    let members: Vec<(f64, f64)> = (0..k)
        .map(|_| {
            (
                TAU + TAU_SPREAD * rng.sample(),
                SIGMA + SIGMA_SPREAD * rng.sample(),
            )
        })
        .collect();
    let (mut t, mut y, mut m) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..n {
        let ti = i as f64 * 40.0;
        for (j, (tau, sigma)) in members.iter().enumerate() {
            t.push(ti);
            y.push(
                3e-5 * chain_fit::models::erfc::erfc((ti - tau) / sigma)
                    + 2.8e-5
                    + 2e-6 * rng.sample(),
            );
            m.push(j as u32);
        }
    }
    (t, y, m)
}

/// 40 experiments of K = 16 members: the median jackknife standard error
/// of τ* and σ is within a factor 1.4 of the spread of the 40 estimates
/// (the jackknife's own relative scatter at K = 16 is about 18 %); the
/// classical one is below half of it (it sees only the white noise).
#[test]
fn jackknife_matches_the_spread_of_repeated_experiments() {
    let (k, experiments) = (16, 40);
    let model = Erfc::new("t_us", "vmax_mm_per_us");
    let names = ["tau_star_us", "sigma_us"];
    let mut est = vec![Vec::new(); 2];
    let mut jack = vec![Vec::new(); 2];
    let mut classical = vec![Vec::new(); 2];
    for e in 0..experiments {
        let mut rng = Normal::new(0x5eed_0000 + e);
        let (t, y, m) = ensemble(k, &mut rng);
        let members = Members::from_columns("synthetic", &t, &y, &m, "t_us").unwrap();
        let (r, _) = fit_members(
            &model,
            &members,
            "t_us",
            "vmax_mm_per_us",
            &FitOptions::default(),
            false,
        )
        .unwrap();
        assert!(r.solver.converged);
        assert_eq!(r.uncertainty.method, "jackknife");
        assert_eq!(r.uncertainty.members, Some(k as u32));
        let refits = r.uncertainty.refits.as_ref().unwrap();
        assert_eq!((refits.count, refits.converged), (k as u32, k as u32));
        for (i, n) in names.iter().enumerate() {
            let p = &r.parameters[*n];
            est[i].push(p.value);
            assert_eq!(p.stderr_kind, StderrKind::MembersJackknife, "{n}");
            jack[i].push(p.stderr);
            classical[i].push(p.stderr_classical);
        }
    }
    let median = |v: &[f64]| {
        let mut s = v.to_vec();
        s.sort_by(f64::total_cmp);
        s[s.len() / 2]
    };
    for (i, n) in names.iter().enumerate() {
        let mean = est[i].iter().sum::<f64>() / experiments as f64;
        let spread = (est[i].iter().map(|v| (v - mean).powi(2)).sum::<f64>()
            / (experiments as f64 - 1.0))
            .sqrt();
        let (j, c) = (median(&jack[i]), median(&classical[i]));
        let ratio = j / spread;
        eprintln!("{n}: spread {spread:.1}, jackknife {j:.1} (ratio {ratio:.2}), classical {c:.1}");
        assert!(
            (1.0 / 1.4..=1.4).contains(&ratio),
            "{n}: jackknife s.e. {j:.1} against the spread {spread:.1} of {experiments} \
             experiments (ratio {ratio:.2})"
        );
        assert!(
            c < 0.5 * spread,
            "{n}: the classical s.e. {c:.1} should miss the members' scatter {spread:.1}"
        );
        // The truth within 3 spreads/√experiments of the mean estimate.
        let truth = if i == 0 { TAU } else { SIGMA };
        assert!(
            (mean - truth).abs() < 3.0 * spread,
            "{n}: {mean} vs {truth}"
        );
    }
}

/// Through the binary: a per-member vmax table gives the ensemble fit with
/// the jackknife as `stderr`; one member gives the classical one and says why; a ragged table is
/// one error line naming the file and the member column.
#[test]
fn member_tables_through_the_binary() {
    let dir = WorkDir::new();
    let mut rng = Normal::new(7);
    let (t, y, m) = ensemble(4, &mut rng);
    let mf: Vec<f64> = m.iter().map(|&v| f64::from(v)).collect();
    let four = dir.path("vmax4.parquet");
    write_table(
        &four,
        &[
            ("t_us", t.clone()),
            ("member", mf.clone()),
            ("vmax_mm_per_us", y.clone()),
        ],
        vec![],
    );
    let out = dir.path("fit4.json");
    run(&["erfc", four.to_str().unwrap(), "-o", out.to_str().unwrap()]).ok();
    let r = read_json(&out);
    assert_eq!(r["uncertainty"]["method"], "jackknife");
    assert_eq!(r["uncertainty"]["members"], 4);
    assert_eq!(r["statistics"]["n_points"], 1500);
    let tau = &r["parameters"]["tau_star_us"];
    assert_eq!(tau["stderr_kind"], "members-jackknife");
    assert!(tau["stderr"].as_f64().unwrap() > tau["stderr_classical"].as_f64().unwrap());
    assert!((tau["value"].as_f64().unwrap() - TAU).abs() < 3000.0);
    // The legend a figure draws shows the jackknife, not the classical error.
    let sigma = &r["parameters"]["sigma_us"];
    let (jack, classical) = (
        sigma["stderr"].as_f64().unwrap(),
        sigma["stderr_classical"].as_f64().unwrap(),
    );
    let legend = FitResult::read(&out).unwrap().legend();
    assert!(
        legend.contains(&format!("± {} µs", short_number(jack))),
        "{legend}"
    );
    assert!(!legend.contains(&short_number(classical)), "{legend}");

    // Member 0 alone.
    let keep: Vec<usize> = (0..t.len()).filter(|&i| m[i] == 0).collect();
    let one = dir.path("vmax1.parquet");
    let pick = |v: &[f64]| keep.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    write_table(
        &one,
        &[
            ("t_us", pick(&t)),
            ("member", pick(&mf)),
            ("vmax_mm_per_us", pick(&y)),
        ],
        vec![],
    );
    let out1 = dir.path("fit1.json");
    run(&["erfc", one.to_str().unwrap(), "-o", out1.to_str().unwrap()]).ok();
    let r1 = read_json(&out1);
    assert_eq!(r1["uncertainty"]["members"], 1);
    let tau1 = &r1["parameters"]["tau_star_us"];
    assert_eq!(tau1["stderr_kind"], "classical");
    assert_eq!(tau1["stderr"], tau1["stderr_classical"]);
    assert!(
        r1["uncertainty"]["note"]
            .as_str()
            .unwrap()
            .contains("no jackknife")
    );

    // A member missing at one t.
    let ragged = dir.path("ragged.parquet");
    let cut = |v: &[f64]| v[..v.len() - 1].to_vec();
    write_table(
        &ragged,
        &[
            ("t_us", cut(&t)),
            ("member", cut(&mf)),
            ("vmax_mm_per_us", cut(&y)),
        ],
        vec![],
    );
    let ran = run(&[
        "erfc",
        ragged.to_str().unwrap(),
        "-o",
        dir.path("x.json").to_str().unwrap(),
    ]);
    common::fails(&ran, &["ragged.parquet", "member"]);

    // A sweep of both: the members' standard error column, null for one.
    let sweep = dir.path("sweep.parquet");
    run(&[
        "erfc",
        four.to_str().unwrap(),
        one.to_str().unwrap(),
        "-o",
        sweep.to_str().unwrap(),
    ])
    .ok();
    let cols = common::columns(&sweep, &["tau_star_us_se_members", "tau_star_us_se"]);
    assert!(cols[0][0] > cols[1][0] && cols[0][1].is_nan(), "{cols:?}");
}

/// κ(t) = κ∞ + A·t^(−b) through the running mean of K = 8 members' σ_K
/// (each the running mean of white noise about κ∞, so its residuals are
/// strongly correlated in t), plus the known tail: κ∞, A and b come back
/// within 3 jackknife standard errors, b within 5 % of 1, through the
/// binary.
#[test]
fn kappa_tail_recovers_plateau_amplitude_and_exponent() {
    let (kappa_inf, a, b) = (0.15, 2000.0, 1.0);
    let (k, windows, tau) = (8usize, 2000usize, 100.0);
    let mut rng = Normal::new(11);
    let mut running = vec![0.0; k];
    let (mut t, mut m, mut y) = (Vec::new(), Vec::new(), Vec::new());
    for w in 1..=windows {
        let t_end = w as f64 * tau;
        for (j, sum) in running.iter_mut().enumerate() {
            *sum += 0.02 * rng.sample();
            t.push(t_end);
            m.push(j as f64);
            y.push(kappa_inf + a * t_end.powf(-b) + *sum / w as f64);
        }
    }
    let dir = WorkDir::new();
    let input = dir.path("fluct.parquet");
    write_table(
        &input,
        &[("t_end_us", t), ("member", m), ("kappa", y)],
        vec![],
    );
    let out = dir.path("tail.json");
    run(&[
        "kappa-tail",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ])
    .ok();
    let r = read_json(&out);
    assert_eq!(r["model"], "kappa-tail");
    assert_eq!(r["uncertainty"]["method"], "jackknife");
    // The late part: t ≥ 0.1 × 2·10⁵ µs, 1801 windows.
    assert_eq!(r["statistics"]["n_points"], 1801);
    for (name, truth) in [("kappa_inf", kappa_inf), ("a", a), ("b", b)] {
        let p = &r["parameters"][name];
        let (v, se) = (p["value"].as_f64().unwrap(), p["stderr"].as_f64().unwrap());
        assert_eq!(p["stderr_kind"], "members-jackknife", "{name}");
        eprintln!(
            "{name}: {v} ± {se} (classical {}) against {truth}",
            p["stderr_classical"]
        );
        assert!(
            (v - truth).abs() < 3.0 * se,
            "{name}: {v} ± {se} against {truth}"
        );
        assert!(se > 0.0 && se < 0.2 * truth.abs(), "{name}: {se}");
    }
    let b_fit = r["parameters"]["b"]["value"].as_f64().unwrap();
    assert!((b_fit - 1.0).abs() < 0.05, "b = {b_fit}");
}

/// A running κ that drifts like log t has no plateau: one error line
/// saying the tail is not identifiable, not a solver crawling for 500
/// iterations per start.
#[test]
fn kappa_tail_without_a_plateau_is_an_error() {
    let t: Vec<f64> = (1..=500).map(|w| w as f64 * 100.0).collect();
    let y: Vec<f64> = t.iter().map(|&t| 0.1 + 0.01 * t.ln()).collect();
    let dir = WorkDir::new();
    let input = dir.path("drift.parquet");
    write_table(&input, &[("t_end_us", t), ("kappa", y)], vec![]);
    let ran = run(&[
        "kappa-tail",
        input.to_str().unwrap(),
        "-o",
        dir.path("x.json").to_str().unwrap(),
    ]);
    common::fails(&ran, &["drift.parquet", "not identifiable", "b → 0"]);
}

/// The exponent through the runs' honest errors: a weighted power law
/// (`--err`) of points whose errors differ by a factor 10 gives the exact
/// exponent's neighbourhood with χ²/dof about 1 and an exponent error
/// from the given errors; `--err` on a table of several members is an
/// error (an ensemble is fitted through its mean).
#[test]
fn weighted_powerlaw_takes_the_given_errors() {
    let mut rng = Normal::new(3);
    let x: Vec<f64> = (0..40).map(|i| 10f64.powf(0.5 + i as f64 * 0.05)).collect();
    let rel: Vec<f64> = (0..40)
        .map(|i| if i % 2 == 0 { 0.01 } else { 0.1 })
        .collect();
    let y: Vec<f64> = x
        .iter()
        .zip(&rel)
        .map(|(x, r)| 3.0 * x.powf(0.4) * (1.0 + r * rng.sample()))
        .collect();
    let err: Vec<f64> = y.iter().zip(&rel).map(|(y, r)| y * r).collect();
    let dir = WorkDir::new();
    let input = dir.path("points.parquet");
    write_table(&input, &[("x", x), ("y", y), ("err", err)], vec![]);
    let out = dir.path("pl.json");
    run(&[
        "powerlaw",
        input.to_str().unwrap(),
        "--x",
        "x",
        "--y",
        "y",
        "--err",
        "err",
        "-o",
        out.to_str().unwrap(),
    ])
    .ok();
    let r = read_json(&out);
    assert_eq!(r["uncertainty"]["method"], "weights");
    let b = &r["parameters"]["b"];
    let (v, se) = (b["value"].as_f64().unwrap(), b["stderr"].as_f64().unwrap());
    assert!((v - 0.4).abs() < 3.0 * se, "b = {v} ± {se}");
    let chi2 = r["statistics"]["chi_squared_reduced"].as_f64().unwrap();
    assert!((0.5..2.0).contains(&chi2), "χ²/dof = {chi2}");

    let (t, yv, m) = ensemble(2, &mut rng);
    let members = dir.path("two.parquet");
    let e = vec![1e-6; t.len()];
    let mf: Vec<f64> = m.iter().map(|&v| f64::from(v)).collect();
    write_table(
        &members,
        &[
            ("t_us", t),
            ("member", mf),
            ("vmax_mm_per_us", yv),
            ("e", e),
        ],
        vec![],
    );
    let ran = run(&[
        "erfc",
        members.to_str().unwrap(),
        "--err",
        "e",
        "-o",
        dir.path("y.json").to_str().unwrap(),
    ]);
    common::fails(&ran, &["two.parquet", "2 members"]);
}
