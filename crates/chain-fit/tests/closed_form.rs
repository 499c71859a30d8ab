//! The straight-line fits (`line`, `powerlaw` in log space) are solved in
//! closed form: equal to the exact least-squares solution to 1e-12
//! relative (what `scipy.stats.linregress` computes), standard errors and
//! R² included. The iterative solver these fits used before stopped up to
//! 2·10⁻⁷ relative from it.
//!
//! The reference numbers (rounded to the nearest f64) were computed once, outside this crate, in exact
//! rational arithmetic (Python's `fractions`) on the exact binary values
//! of the inputs below, log10 in 60-digit decimal arithmetic:
//! x̄, ȳ, Sxx = Σ(x − x̄)², Sxy = Σ(x − x̄)(y − ȳ), b = Sxy/Sxx,
//! a = ȳ − b·x̄, s² = RSS/(n − 2), se(b) = √(s²/Sxx),
//! se(a) = √(s²(1/n + x̄²/Sxx)) — linregress's formulas.

use chain_fit::models::{Line, PowerLaw, powerlaw::Space};
use chain_fit::{Data, FitOptions, fit};

fn close(name: &str, got: f64, want: f64) {
    let rel = ((got - want) / want).abs();
    assert!(
        rel <= 1e-12,
        "{name}: {got:e} against {want:e} (relative {rel:.1e})"
    );
}

/// x far from 0 (10⁶ + 0.5k): the raw sums Σx² − (Σx)²/n would lose 12
/// digits here, the centred ones nothing.
#[test]
fn line_equals_the_exact_least_squares_line() {
    let x: Vec<f64> = (0..12).map(|k| 1_000_000.0 + 0.5 * f64::from(k)).collect();
    let y = vec![
        3.25, 3.31, 3.29, 3.42, 3.40, 3.51, 3.49, 3.62, 3.58, 3.71, 3.69, 3.80,
    ];
    let r = fit(
        &Line::new("x_us", "y_mm"),
        &Data::new("line", x, y),
        "x_us",
        "y_mm",
        &FitOptions::default(),
    )
    .unwrap();
    close(
        "intercept",
        r.parameters["intercept"].value,
        -96849.90736596736,
    );
    close("slope", r.parameters["slope"].value, 0.09685314685314685);
    close(
        "se intercept",
        r.parameters["intercept"].stderr,
        6376.908878033445,
    );
    close(
        "se slope",
        r.parameters["slope"].stderr,
        0.006376891341572757,
    );
    close("r2", r.statistics.r_squared, 0.9584510090619125);
    assert!(r.solver.converged);
    assert_eq!(r.solver.iterations, 0);
    assert_eq!(r.solver.starts[0].name, "closed-form");
}

/// σ-against-ρD-like points: log10 y = log10_a + b·log10 x.
#[test]
fn log_space_powerlaw_equals_the_exact_line_in_log_log() {
    let x = vec![3100.0, 5200.0, 8900.0, 13500.0, 22000.0, 37000.0, 61000.0];
    let y = vec![52.1, 63.0, 78.4, 92.0, 112.5, 138.0, 168.9];
    let r = fit(
        &PowerLaw::new("rho_us2_per_mm2", "sigma_us", Space::Log),
        &Data::new("powerlaw", x, y),
        "rho_us2_per_mm2",
        "sigma_us",
        &FitOptions::default(),
    )
    .unwrap();
    close("log10_a", r.parameters["log10_a"].value, 0.3291663657758498);
    close("b", r.parameters["b"].value, 0.39639657022754327);
    close(
        "se log10_a",
        r.parameters["log10_a"].stderr,
        0.009283358361088683,
    );
    close("se b", r.parameters["b"].stderr, 0.002230279775064935);
    close("r2", r.statistics.r_squared, 0.9998417439998117);
    close("a", r.derived["a"].value, 2.1338621780781026);
    assert_eq!(r.solver.iterations, 0);
}

/// A weighted line is the unweighted line of the points repeated w²
/// times: weights 1, 1, 2 (W = 1, 1, 4) against the third point four times.
#[test]
fn weighted_lines_are_exact_too() {
    let opts = FitOptions::default();
    let mut weighted = Data::new("w", vec![0.0, 1.0, 2.0, 3.0], vec![1.0, 2.2, 3.9, 6.1]);
    weighted.err = Some(vec![1.0, 1.0, 0.5, 1.0]);
    let rw = fit(&Line::new("x", "y"), &weighted, "x", "y", &opts).unwrap();
    let repeated = Data::new(
        "r",
        vec![0.0, 1.0, 2.0, 2.0, 2.0, 2.0, 3.0],
        vec![1.0, 2.2, 3.9, 3.9, 3.9, 3.9, 6.1],
    );
    let rr = fit(&Line::new("x", "y"), &repeated, "x", "y", &opts).unwrap();
    for name in ["intercept", "slope"] {
        close(name, rw.parameters[name].value, rr.parameters[name].value);
    }
    // By hand: W = 1, 1, 4, 1; ΣW = 7, x̄ = 12/7, ȳ = 24.9/7;
    // Sxx = ΣWx² − ΣW·x̄² = 26 − 144/7 = 38/7; Sxy = ΣWxy − ΣW·x̄·ȳ
    // = 51.7 − 12·24.9/7 = 63.1/7; b = 63.1/38.
    close("slope by hand", rw.parameters["slope"].value, 63.1 / 38.0);
    assert_eq!(rw.parameters["slope"].stderr_kind.as_str(), "weights");
}
