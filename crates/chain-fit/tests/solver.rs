//! The least-squares core on a whole run's worth of points: the bench's
//! synthetic |v_max|(t) (Eq. (4) + Gaussian noise, 10⁵ samples every
//! 10 µs). With the default tolerances the fit lands within 1e-6
//! (relative) of the optimum a tight, single-stage solve reaches; no start
//! wastes iterations; `solver.iterations` counts every start. (Its speed
//! against scipy is measured in `make bench-fit`, as a ratio, not here.)

use chain_fit::models::Erfc;
use chain_fit::{Data, FitOptions, SolverOptions, fit};
use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::{RngCore, SeedableRng};

fn normal(rng: &mut Xoshiro256PlusPlus) -> f64 {
    let u = |r: &mut Xoshiro256PlusPlus| ((r.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64;
    let (u1, u2) = (u(rng), u(rng));
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

fn series(n: usize, tau: f64, sigma: f64, seed: u64) -> Data {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 10.0).collect();
    let y = t
        .iter()
        .map(|&t| {
            2e-5 * chain_fit::models::erfc::erfc((t - tau) / sigma)
                + 2.8e-5
                + 5e-6 * normal(&mut rng)
        })
        .collect();
    Data::new("synthetic", t, y)
}

#[test]
fn a_whole_run_fits_to_the_tight_optimum_in_few_iterations() {
    let model = Erfc::new("t_us", "vmax_mm_per_us");
    let n = 100_000;
    for (tau, sigma, seed) in [(16_000.0, 8_000.0, 1), (500_000.0, 125_000.0, 2)] {
        let data = series(n, tau, sigma, seed);
        let r = fit(
            &model,
            &data,
            "t_us",
            "vmax_mm_per_us",
            &FitOptions::default(),
        )
        .unwrap();
        let tight = FitOptions {
            solver: SolverOptions {
                max_iters: 3000,
                gtol: 1e-14,
                ftol: 0.0,
                xtol: 0.0,
                setol: 0.0,
                coarse: false,
            },
            ..FitOptions::default()
        };
        let t = fit(&model, &data, "t_us", "vmax_mm_per_us", &tight).unwrap();
        assert!(r.solver.converged, "{}", r.solver.termination);
        for (name, p) in &r.parameters {
            let q = t.parameters[name].value;
            let rel = ((p.value - q) / q).abs();
            assert!(
                rel <= 1e-6,
                "τ* = {tau}: {name} {} against {q} ({rel:.1e})",
                p.value
            );
        }
        let each: u64 = r.solver.starts.iter().map(|s| s.iterations).sum();
        assert_eq!(r.solver.iterations, each);
        assert_eq!(r.solver.starts.len(), 2);
        for s in &r.solver.starts {
            let coarse = s.coarse.as_ref().map_or(0, |c| c.iterations);
            assert!(
                s.iterations <= 30 && coarse <= 60,
                "τ* = {tau}: start {} took {coarse} coarse + {} iterations ({})",
                s.name,
                s.iterations,
                s.termination
            );
        }
    }
}
