//! Synthetic data with known parameters and seeded Gaussian noise at three
//! noise levels per model: every parameter is recovered within 3 standard
//! errors, and the reported standard errors agree with the scatter of the
//! estimates over 200 seeded repeats within 20 %.

use chain_fit::models::{Erfc, Line, Maxwell, PowerLaw, Quadratic, Space};
use chain_fit::{Data, FitOptions, Model, fit};

mod common;
use common::Normal;

const REPEATS: usize = 200;

struct Summary {
    /// mean reported SE / scatter of the estimates, per parameter.
    ratios: Vec<f64>,
    /// fraction of (repeat, parameter) pairs within 3 SE of the truth.
    within3: f64,
}

/// Fits `REPEATS` noisy copies; `truth` is in the model's parameter order
/// and space; `make(rng)` gives one data set.
fn repeat_fits(
    label: &str,
    model: &dyn Model,
    truth: &[f64],
    mut make: impl FnMut(&mut Normal) -> Data,
) -> Summary {
    let names: Vec<String> = model.params().into_iter().map(|p| p.name).collect();
    let m = names.len();
    let mut est = vec![Vec::with_capacity(REPEATS); m];
    let mut ses = vec![Vec::with_capacity(REPEATS); m];
    let mut inside = 0usize;
    // Different seeds for every model and noise level.
    let base = label.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
    });
    for seed in 0..REPEATS as u64 {
        let mut rng = Normal::new(base.wrapping_add(seed));
        let data = make(&mut rng);
        let r = fit(model, &data, "x", "y", &FitOptions::default())
            .unwrap_or_else(|e| panic!("{label} seed {seed}: {e}"));
        assert!(
            r.solver.converged,
            "{label} seed {seed}: {}",
            r.solver.termination
        );
        for k in 0..m {
            let p = &r.parameters[&names[k]];
            est[k].push(p.value);
            ses[k].push(p.stderr);
            if (p.value - truth[k]).abs() <= 3.0 * p.stderr {
                inside += 1;
            }
            // The first repeat of every level must be within 3 SE outright.
            if seed == 0 {
                assert!(
                    (p.value - truth[k]).abs() <= 3.0 * p.stderr,
                    "{label}: {} = {} ± {}, truth {}",
                    names[k],
                    p.value,
                    p.stderr,
                    truth[k]
                );
            }
        }
    }
    let ratios: Vec<f64> = (0..m)
        .map(|k| {
            let n = REPEATS as f64;
            let mean = est[k].iter().sum::<f64>() / n;
            let scatter =
                (est[k].iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
            let se = ses[k].iter().sum::<f64>() / n;
            se / scatter
        })
        .collect();
    let within3 = inside as f64 / (REPEATS * m) as f64;
    println!(
        "{label}: SE/scatter {} ; within 3 SE {:.4}",
        names
            .iter()
            .zip(&ratios)
            .map(|(n, r)| format!("{n}={r:.3}"))
            .collect::<Vec<_>>()
            .join(" "),
        within3
    );
    Summary { ratios, within3 }
}

fn assert_summary(label: &str, s: &Summary) {
    for (k, r) in s.ratios.iter().enumerate() {
        assert!(
            (0.8..=1.2).contains(r),
            "{label}: parameter {k}: reported SE / scatter = {r:.3}, outside [0.8, 1.2]"
        );
    }
    // Expected 99.73 % for Gaussian estimates.
    assert!(
        s.within3 >= 0.98,
        "{label}: only {:.3} within 3 SE",
        s.within3
    );
}

#[test]
fn erfc_recovers_parameters_and_standard_errors() {
    let truth = [0.3, 25_000.0, 6_000.0, 0.05];
    let model = Erfc::new("t_us", "vmax_mm_per_us");
    let t: Vec<f64> = (0..300).map(|i| i as f64 * 200.0).collect();
    for noise in [0.005, 0.02, 0.06] {
        let label = format!("erfc noise {noise}");
        let s = repeat_fits(&label, &model, &truth, |rng| {
            let y = t
                .iter()
                .map(|&x| chain_fit::models::erfc::erfc_model(x, &truth) + noise * rng.sample())
                .collect();
            Data::new("synthetic", t.clone(), y)
        });
        assert_summary(&label, &s);
    }
}

#[test]
fn erfc_exact_data_is_fitted_exactly() {
    let truth = [0.21, 31_000.0, 4_500.0, 0.017];
    let t: Vec<f64> = (0..600).map(|i| i as f64 * 100.0).collect();
    let y: Vec<f64> = t
        .iter()
        .map(|&x| chain_fit::models::erfc::erfc_model(x, &truth))
        .collect();
    let r = fit(
        &Erfc::new("t_us", "vmax_mm_per_us"),
        &Data::new("exact", t, y),
        "t_us",
        "vmax_mm_per_us",
        &FitOptions::default(),
    )
    .unwrap();
    assert!(r.solver.converged, "{}", r.solver.termination);
    for (name, want) in ["v_a", "tau_star_us", "sigma_us", "v_b"].iter().zip(truth) {
        let got = r.parameters[*name].value;
        assert!((got / want - 1.0).abs() < 1e-8, "{name}: {got} vs {want}");
    }
    assert!(r.statistics.r_squared > 1.0 - 1e-12);
}

#[test]
fn erfc_rising_step_and_negative_sigma_are_canonical() {
    // A rising series: v_a < 0 with σ > 0 after canonicalisation.
    let truth = [-0.1, 500.0, 80.0, 0.4];
    let t: Vec<f64> = (0..200).map(|i| i as f64 * 5.0).collect();
    let mut rng = Normal::new(7);
    let y: Vec<f64> = t
        .iter()
        .map(|&x| chain_fit::models::erfc::erfc_model(x, &truth) + 0.003 * rng.sample())
        .collect();
    let r = fit(
        &Erfc::new("t_us", "y"),
        &Data::new("rising", t, y),
        "t_us",
        "y",
        &FitOptions::default(),
    )
    .unwrap();
    let sigma = &r.parameters["sigma_us"];
    assert!(sigma.value > 0.0);
    assert!((sigma.value - 80.0).abs() < 3.0 * sigma.stderr, "{sigma:?}");
    assert!((r.parameters["v_a"].value + 0.1).abs() < 3.0 * r.parameters["v_a"].stderr);
}

#[test]
fn erfc_envelope_of_a_gappy_series() {
    // Soft-wall-like data: the signal drops to ~0 for 30 % of the time in
    // bursts; the envelope over windows longer than the gaps recovers τ*.
    let truth = [0.3, 30_000.0, 8_000.0, 0.05];
    let t: Vec<f64> = (0..6000).map(|i| i as f64 * 10.0).collect();
    let mut rng = Normal::new(11);
    let y: Vec<f64> = t
        .iter()
        .map(|&x| {
            let base = chain_fit::models::erfc::erfc_model(x, &truth);
            let gap = (x / 700.0).fract() < 0.3;
            let v = if gap { 0.1 * base } else { base };
            (v * (1.0 + 0.05 * rng.sample())).abs()
        })
        .collect();
    let data = Data::new("gappy", t, y);
    let opts = FitOptions {
        envelope: Some(1_400.0),
        ..FitOptions::default()
    };
    let r = fit(&Erfc::new("t_us", "y"), &data, "t_us", "y", &opts).unwrap();
    assert!(r.solver.converged);
    assert_eq!(r.statistics.n_points, 43);
    let tau = r.parameters["tau_star_us"].value;
    let sigma = r.parameters["sigma_us"].value;
    assert!((tau - 30_000.0).abs() < 1_500.0, "tau {tau}");
    assert!((sigma / 8_000.0 - 1.0).abs() < 0.25, "sigma {sigma}");
    // The fit of every sample is worse (R² well below the envelope's).
    let all = fit(
        &Erfc::new("t_us", "y"),
        &data,
        "t_us",
        "y",
        &FitOptions::default(),
    )
    .unwrap();
    assert!(all.statistics.r_squared < r.statistics.r_squared);
}

#[test]
fn line_recovers_parameters_and_standard_errors() {
    let truth = [3.0, 0.7];
    let x: Vec<f64> = (0..40).map(|i| i as f64 * 1.25).collect();
    for noise in [0.05, 0.5, 3.0] {
        let label = format!("line noise {noise}");
        let s = repeat_fits(&label, &Line::new("x", "y"), &truth, |rng| {
            let y = x
                .iter()
                .map(|&x| truth[0] + truth[1] * x + noise * rng.sample())
                .collect();
            Data::new("synthetic", x.clone(), y)
        });
        assert_summary(&label, &s);
    }
}

#[test]
fn powerlaw_log_and_linear_recover_parameters() {
    // κ(∞) ~ N^-0.5 style: a = 2, b = −0.5.
    let x: Vec<f64> = (0..30).map(|i| 10f64.powf(i as f64 / 29.0 * 2.0)).collect();
    let truth_log = [2f64.log10(), -0.5];
    for noise in [0.01, 0.05, 0.2] {
        let label = format!("powerlaw log noise {noise}");
        let model = PowerLaw::new("x", "y", Space::Log);
        let s = repeat_fits(&label, &model, &truth_log, |rng| {
            let y = x
                .iter()
                .map(|&x| {
                    10f64.powf(truth_log[0] + truth_log[1] * x.log10() + noise * rng.sample())
                })
                .collect();
            Data::new("synthetic", x.clone(), y)
        });
        assert_summary(&label, &s);
    }
    let truth = [2.0, -0.5];
    for noise in [0.005, 0.02, 0.05] {
        let label = format!("powerlaw linear noise {noise}");
        let model = PowerLaw::new("x", "y", Space::Linear);
        let s = repeat_fits(&label, &model, &truth, |rng| {
            let y = x
                .iter()
                .map(|&x| truth[0] * x.powf(truth[1]) + noise * rng.sample())
                .collect();
            Data::new("synthetic", x.clone(), y)
        });
        assert_summary(&label, &s);
    }
}

#[test]
fn quadratic_loglog_recovers_parameters() {
    let truth = [-1.0, 0.5, 0.3];
    let x: Vec<f64> = (0..25)
        .map(|i| 10f64.powf(-3.0 + 5.0 * i as f64 / 24.0))
        .collect();
    for noise in [0.01, 0.05, 0.2] {
        let label = format!("quadratic noise {noise}");
        let model = Quadratic { space: Space::Log };
        let s = repeat_fits(&label, &model, &truth, |rng| {
            let y = x
                .iter()
                .map(|&x| {
                    let u = x.log10();
                    10f64.powf(truth[0] + truth[1] * u + truth[2] * u * u + noise * rng.sample())
                })
                .collect();
            Data::new("synthetic", x.clone(), y)
        });
        assert_summary(&label, &s);
    }
}

#[test]
fn maxwell_recovers_parameters_and_temperature() {
    let s_true = 0.01;
    let v: Vec<f64> = (0..61).map(|i| -0.045 + 0.0015 * i as f64).collect();
    let peak = 1.0 / ((2.0 * std::f64::consts::PI).sqrt() * s_true);
    for rel in [0.01, 0.03, 0.1] {
        let label = format!("maxwell noise {rel} of peak");
        let model = Maxwell::new("v_mid_mm_per_us", "density_per_mm_per_us", false);
        let truth = [1.0, 0.0, s_true];
        let s = repeat_fits(&label, &model, &truth, |rng| {
            let y = v
                .iter()
                .map(|&v| {
                    chain_fit::models::maxwell::gaussian(v, 1.0, 0.0, s_true)
                        + rel * peak * rng.sample()
                })
                .collect();
            Data::new("synthetic", v.clone(), y)
        });
        assert_summary(&label, &s);
    }
    // k_BT = m s² and N k_BT/2 against a measured mean kinetic energy.
    let mut model = Maxwell::new("v_mid_mm_per_us", "density_per_mm_per_us", true);
    model.mass_mg = Some(7.0);
    model.grains = Some(38);
    model.mean_kinetic = Some(38.0 * 7.0 * s_true * s_true / 2.0);
    let y: Vec<f64> = v
        .iter()
        .map(|&v| chain_fit::models::maxwell::gaussian(v, 1.0, 0.0, s_true))
        .collect();
    let r = fit(
        &model,
        &Data::new("exact", v, y),
        "v",
        "p",
        &FitOptions::default(),
    )
    .unwrap();
    let kbt = r.derived["kbt_mg_mm2_per_us2"].value;
    assert!((kbt / (7.0 * 1e-4) - 1.0).abs() < 1e-9, "{kbt}");
    assert!((r.derived["kinetic_ratio"].value - 1.0).abs() < 1e-9);
}
