//! Eq. (4) of the paper: |v_max|(t) = v_A·erfc((t − τ*)/σ) + v_B, the
//! relaxation of the fastest grain's speed from the solitary-wave level
//! (2v_A + v_B) to the quasi-equilibrium level v_B (Figs. 3 and 4).
//!
//! Starting values come from the data: the plateaus from the medians of
//! the first and last tenth of the points, τ* where a moving average
//! crosses the midpoint (the split that misclassifies the fewest smoothed
//! points), σ from the slope there (dy/dt = −2v_A/(√π σ) at t = τ*). A
//! coarse profile search over (τ*, σ), with v_A and v_B solved exactly for
//! each pair, gives a second start; the lower optimum wins. The search
//! costs about what two evaluations of the model do, whatever the number
//! of points ([`grid_start`]).

mod grid;

use std::f64::consts::PI;

use chain_io::tables::vmax;

use crate::data::{Data, median, moving_average};
use crate::error::Result;
use crate::model::{Derived, Model, ParamSpec, Start, unit_of};

pub use grid::{grid_start, grid_start_exhaustive};

/// The columns `chain-fit erfc` fits by default: `chain-analyze vmax`'s.
pub const DEFAULT_COLUMNS: (&str, &str) = (vmax::col::t_us, vmax::col::vmax_mm_per_us);

/// The erfc relaxation model. `x` is time in µs.
#[derive(Debug, Clone, PartialEq)]
pub struct Erfc {
    /// The unit of x, from the x column's name.
    pub x_unit: String,
    /// The unit of y, from the y column's name.
    pub y_unit: String,
}

impl Erfc {
    /// The model for x in `x_column` and y in `y_column` (their units from
    /// the names).
    pub fn new(x_column: &str, y_column: &str) -> Self {
        Erfc {
            x_unit: unit_of(x_column),
            y_unit: unit_of(y_column),
        }
    }
}

/// erfc (fdlibm's algorithm with the platform's exp: `crate::special`).
pub fn erfc(z: f64) -> f64 {
    crate::special::erfc(z)
}

/// erfc(z) and its slope's magnitude 2/√π·exp(−z²) in one call
/// (`crate::special::erfc_and_slope`), the tail where both vanish in f64
/// (z > 27.5) taken without one.
#[inline]
pub fn erfc_and_slope(z: f64) -> (f64, f64) {
    if z > 27.5 {
        (0.0, 0.0)
    } else {
        crate::special::erfc_and_slope(z)
    }
}

/// erfc(z) with the tails where it is a constant in f64 taken without a
/// call: 0 for z > 27.5, 2 to the last bit for z < −6 (erfc(6) = 2.2e-17 is
/// below half an ulp of 2).
#[inline]
pub(super) fn erfc_fast(z: f64) -> f64 {
    if z > 27.5 {
        0.0
    } else if z < -6.0 {
        2.0
    } else {
        erfc(z)
    }
}

/// The model function with p = [v_a, tau_star, sigma, v_b].
pub fn erfc_model(t: f64, p: &[f64]) -> f64 {
    p[0] * erfc((t - p[1]) / p[2]) + p[3]
}
/// The data-derived start (plateaus, smoothed midpoint crossing, slope).
pub fn data_start(data: &Data) -> [f64; 4] {
    let n = data.len();
    let x = &data.x;
    let span = (x[n - 1] - x[0]).max(f64::MIN_POSITIVE);
    let k = (n / 10).max(1);
    let hi = median(&data.y[..k]);
    let lo = median(&data.y[n - k..]);
    let smooth = moving_average(&data.y, (n / 40).max(1));
    let tau = midpoint_crossing(x, &smooth, 0.5 * (hi + lo), hi >= lo);
    let a = 0.5 * (hi - lo);
    // Slope of the smoothed curve around τ0 (least squares over ±span/20).
    let slope = slope_near(x, &smooth, tau, span / 20.0);
    let min_dx = x
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 0.0)
        .fold(f64::INFINITY, f64::min);
    let min_sigma = if min_dx.is_finite() {
        min_dx
    } else {
        span / n as f64
    };
    let sigma = if slope != 0.0 && a != 0.0 {
        (2.0 * a.abs() / (PI.sqrt() * slope.abs())).clamp(min_sigma, 2.0 * span)
    } else {
        span / 4.0
    };
    [a, tau, sigma, lo]
}

/// Where the smoothed series crosses `mid`: the split of the points that
/// puts the fewest of them on the wrong side of it (`falling`: the early
/// side above), at the midpoint between the two points it falls between.
fn midpoint_crossing(x: &[f64], smooth: &[f64], mid: f64, falling: bool) -> f64 {
    let n = x.len();
    // Split j: points [0, j) on the early side, [j, n) on the late side.
    let wrong_early = |s: f64| if falling { s < mid } else { s > mid };
    let wrong_late = |s: f64| if falling { s > mid } else { s < mid };
    let mut late_wrong: usize = smooth.iter().filter(|&&s| wrong_late(s)).count();
    let mut early_wrong = 0usize;
    let (mut best_j, mut best) = (0usize, usize::MAX);
    #[allow(clippy::needless_range_loop)] // j runs to n inclusive (the split after the last point)
    for j in 0..=n {
        let errors = early_wrong + late_wrong;
        if errors < best {
            best = errors;
            best_j = j;
        }
        if j < n {
            if wrong_early(smooth[j]) {
                early_wrong += 1;
            }
            if wrong_late(smooth[j]) {
                late_wrong -= 1;
            }
        }
    }
    match best_j {
        0 => x[0],
        j if j >= n => x[n - 1],
        j => 0.5 * (x[j - 1] + x[j]),
    }
}

/// The least-squares slope of the smoothed series over the points within
/// `w` of `tau`; 0 with fewer than three of them or no spread in x.
fn slope_near(x: &[f64], smooth: &[f64], tau: f64, w: f64) -> f64 {
    let (mut sx, mut sy, mut sxx, mut sxy, mut m) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for i in 0..x.len() {
        if (x[i] - tau).abs() <= w {
            let u = x[i] - tau;
            sx += u;
            sy += smooth[i];
            sxx += u * u;
            sxy += u * smooth[i];
            m += 1.0;
        }
    }
    if m >= 3.0 {
        let d = m * sxx - sx * sx;
        if d > 0.0 {
            (m * sxy - sx * sy) / d
        } else {
            0.0
        }
    } else {
        0.0
    }
}

impl Model for Erfc {
    fn name(&self) -> &'static str {
        "erfc"
    }

    fn formula(&self) -> String {
        format!(
            "y = v_a*erfc((x - tau_star_us)/sigma_us) + v_b  (Eq. 4; y in {}, x in {})",
            self.y_unit, self.x_unit
        )
    }

    fn fit_space(&self) -> &'static str {
        "linear"
    }

    fn legend(&self, r: &crate::result::FitResult) -> String {
        format!(
            "erfc fit: σ = {} µs, R² = {}",
            r.value_with_error("sigma_us"),
            chain_io::numfmt::short_number(r.statistics.r_squared)
        )
    }

    fn params(&self) -> Vec<ParamSpec> {
        vec![
            ParamSpec {
                name: "v_a".into(),
                unit: self.y_unit.clone(),
                description: "half the drop: the early level is 2 v_a + v_b".into(),
            },
            ParamSpec {
                name: "tau_star_us".into(),
                unit: "us".into(),
                description: "midpoint of the relaxation to quasi-equilibrium".into(),
            },
            ParamSpec {
                name: "sigma_us".into(),
                unit: "us".into(),
                description: "relaxation time (width of the erfc step), > 0".into(),
            },
            ParamSpec {
                name: "v_b".into(),
                unit: self.y_unit.clone(),
                description: "quasi-equilibrium level (late plateau)".into(),
            },
        ]
    }

    fn prepare(&self, data: &Data, x_name: &str, y_name: &str) -> Result<Data> {
        data.check_finite(x_name, y_name)?;
        data.check_count(4, "erfc")?;
        data.check_not_constant(y_name)?;
        data.check_x_spread(x_name, 4, "erfc")?;
        let mut d = data.clone();
        d.sort_by_x();
        Ok(d)
    }

    fn eval(&self, x: f64, p: &[f64]) -> f64 {
        erfc_model(x, p)
    }

    fn gradient(&self, x: f64, p: &[f64], out: &mut [f64]) {
        let z = (x - p[1]) / p[2];
        let (e, g) = erfc_and_slope(z);
        out[0] = e;
        out[1] = p[0] * g / p[2];
        out[2] = p[0] * g * z / p[2];
        out[3] = 1.0;
    }

    fn eval_many(&self, x: &[f64], p: &[f64], f: &mut [f64], jac: Option<&mut [f64]>) {
        let (a, tau, sigma, b) = (p[0], p[1], p[2], p[3]);
        let n = x.len();
        match jac {
            None => {
                for (fi, &xi) in f.iter_mut().zip(x) {
                    *fi = a * erfc_fast((xi - tau) / sigma) + b;
                }
            }
            Some(jac) => {
                let (j0, rest) = jac.split_at_mut(n);
                let (j1, rest) = rest.split_at_mut(n);
                let (j2, j3) = rest.split_at_mut(n);
                let a_over_s = a / sigma;
                let inv_sigma = 1.0 / sigma;
                for i in 0..n {
                    let z = (x[i] - tau) * inv_sigma;
                    let (e, g) = erfc_and_slope(z);
                    f[i] = a * e + b;
                    j0[i] = e;
                    j1[i] = a_over_s * g;
                    j2[i] = a_over_s * g * z;
                }
                j3[..n].fill(1.0);
            }
        }
    }

    fn starts(&self, data: &Data) -> Result<Vec<Start>> {
        let mut starts = vec![Start::new("data", data_start(data).to_vec())];
        if let Some(g) = grid_start(data) {
            starts.push(Start::new("grid", g.to_vec()));
        }
        Ok(starts)
    }

    fn scales(&self, data: &Data, start: &[f64]) -> Vec<f64> {
        let n = data.len();
        let span = data.x[n - 1] - data.x[0];
        let ys = data.y.iter().map(|y| y.abs()).fold(0.0, f64::max);
        vec![
            start[0].abs().max(1e-3 * ys),
            0.1 * span,
            start[2].abs().clamp(1e-3 * span, span),
            ys,
        ]
    }

    fn canonical(&self, p: &mut [f64]) {
        // erfc(−z) = 2 − erfc(z): (v_a, τ, −σ, v_b) ≡ (−v_a, τ, σ, v_b + 2v_a).
        if p[2] < 0.0 {
            p[2] = -p[2];
            p[3] += 2.0 * p[0];
            p[0] = -p[0];
        }
    }

    fn derived(&self, p: &[f64], cov: &[Vec<f64>]) -> Vec<Derived> {
        // Early level 2 v_a + v_b: var = 4 var(a) + var(b) + 4 cov(a, b).
        let var = 4.0 * cov[0][0] + cov[3][3] + 4.0 * cov[0][3];
        vec![Derived {
            name: "v_early".into(),
            value: 2.0 * p[0] + p[3],
            stderr: Some(var.max(0.0).sqrt()),
            unit: self.y_unit.clone(),
            description: "early (solitary-wave) level 2 v_a + v_b".into(),
        }]
    }

    fn warnings(&self, data: &Data, p: &[f64], _se: &[f64]) -> Vec<String> {
        let mut w = Vec::new();
        if self.x_unit != "us" {
            w.push(format!(
                "x is in `{}`, not µs: tau_star_us and sigma_us are in the units of x",
                self.x_unit
            ));
        }
        let (x0, x1) = (data.x[0], data.x[data.len() - 1]);
        if p[1] < x0 || p[1] > x1 {
            w.push(format!(
                "tau_star_us = {:.6e} lies outside the fitted x range [{x0}, {x1}]: the step is not \
                 inside the data; widen --range",
                p[1]
            ));
        }
        if p[2] > x1 - x0 {
            w.push(
                "sigma_us is larger than the fitted range: the relaxation is not resolved".into(),
            );
        }
        if p[0] < 0.0 {
            w.push("v_a < 0: the series rises instead of relaxing".into());
        }
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gradient_matches_finite_differences() {
        let m = Erfc::new("t_us", "vmax_mm_per_us");
        let p = [0.3, 2.0e4, 5.0e3, 0.1];
        let mut g = [0.0; 4];
        for &x in &[1.0e4, 2.1e4, 3.0e4] {
            m.gradient(x, &p, &mut g);
            for k in 0..4 {
                let h = 1e-6 * p[k].abs();
                let mut a = p;
                let mut b = p;
                a[k] += h;
                b[k] -= h;
                let fd = (erfc_model(x, &a) - erfc_model(x, &b)) / (2.0 * h);
                assert!(
                    (fd - g[k]).abs() <= 1e-6 * g[k].abs().max(1e-9),
                    "k={k}: {fd} vs {}",
                    g[k]
                );
            }
        }
    }

    #[test]
    fn canonical_flips_negative_sigma() {
        let m = Erfc::new("t_us", "y");
        let mut p = [0.3, 10.0, -2.0, 0.1];
        let before: Vec<f64> = (0..5).map(|i| erfc_model(i as f64 * 5.0, &p)).collect();
        m.canonical(&mut p);
        assert!(p[2] > 0.0);
        for (i, b) in before.iter().enumerate() {
            assert!((erfc_model(i as f64 * 5.0, &p) - b).abs() < 1e-14);
        }
    }

    #[test]
    fn data_start_finds_the_step() {
        let x: Vec<f64> = (0..600).map(|i| i as f64 * 100.0).collect();
        let p = [0.2, 25_000.0, 6_000.0, 0.05];
        let y: Vec<f64> = x.iter().map(|&t| erfc_model(t, &p)).collect();
        let s = data_start(&Data::new("t", x, y));
        assert!((s[1] - 25_000.0).abs() < 1_000.0, "{s:?}");
        assert!((s[2] / 6_000.0 - 1.0).abs() < 0.3, "{s:?}");
        assert!((s[0] / 0.2 - 1.0).abs() < 0.1, "{s:?}");
    }
}
