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

use std::f64::consts::PI;

use chain_io::tables::vmax;

use crate::data::{Data, median, moving_average};
use crate::error::Result;
use crate::model::{Derived, Model, ParamSpec, Start, unit_of};
use crate::solver::dot;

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

/// erfc (fdlibm's algorithm with the platform's exp: [`crate::special`]).
pub fn erfc(z: f64) -> f64 {
    crate::special::erfc(z)
}

/// erfc(z) and its slope's magnitude 2/√π·exp(−z²) in one call
/// ([`crate::special::erfc_and_slope`]), the tail where both vanish in f64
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
fn erfc_fast(z: f64) -> f64 {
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

/// Least-squares (v_a, v_b) for fixed τ*, σ, and the residual sum of
/// squares, in two passes over the points (the reference that
/// [`grid_start_exhaustive`] uses).
fn profile(data: &Data, tau: f64, sigma: f64) -> Option<(f64, f64, f64)> {
    let n = data.len() as f64;
    let (mut se, mut see, mut sy, mut sey) = (0.0, 0.0, 0.0, 0.0);
    for (&x, &y) in data.x.iter().zip(&data.y) {
        let e = erfc((x - tau) / sigma);
        se += e;
        see += e * e;
        sy += y;
        sey += e * y;
    }
    let det = n * see - se * se;
    if det.abs() <= 1e-12 * n * see.max(1e-300) {
        return None;
    }
    let a = (n * sey - se * sy) / det;
    let b = (sy - a * se) / n;
    let rss: f64 = data
        .x
        .iter()
        .zip(&data.y)
        .map(|(&x, &y)| {
            let r = y - a * erfc((x - tau) / sigma) - b;
            r * r
        })
        .sum();
    Some((a, b, rss))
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
    let mid = 0.5 * (hi + lo);
    let falling = hi >= lo;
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
    let tau = match best_j {
        0 => x[0],
        j if j >= n => x[n - 1],
        j => 0.5 * (x[j - 1] + x[j]),
    };
    let a = 0.5 * (hi - lo);
    // Slope of the smoothed curve around τ0 (least squares over ±span/20).
    let w = span / 20.0;
    let (mut sx, mut sy, mut sxx, mut sxy, mut m) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for i in 0..n {
        if (x[i] - tau).abs() <= w {
            let u = x[i] - tau;
            sx += u;
            sy += smooth[i];
            sxx += u * u;
            sxy += u * smooth[i];
            m += 1.0;
        }
    }
    let slope = if m >= 3.0 {
        let d = m * sxx - sx * sx;
        if d > 0.0 {
            (m * sxy - sx * sy) / d
        } else {
            0.0
        }
    } else {
        0.0
    };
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

/// τ* steps of the grid: τ* = x0 + span·i/GRID_TAUS, i = 0..=GRID_TAUS.
const GRID_TAUS: usize = 40;
/// σ values of the grid: σ = span·10^(−3 + 3j/GRID_SIGMAS), j = 0..=GRID_SIGMAS.
const GRID_SIGMAS: usize = 12;
/// Bins of the approximate search (a multiple of [`GRID_TAUS`]): their
/// width, span/2000, is half the smallest σ of the grid.
const GRID_BINS: usize = 2000;
/// Cells of the lattice search re-ranked at the bins' mean x, at most.
const GRID_RERANK: usize = 3;
/// Cells whose lattice RSS is within this fraction of the best are
/// re-ranked. The lattice RSS of the competitive cells is within 2.2e-3 of
/// the exact one on every series of the study (56 whole and first-200-ms
/// |v_max| series, the QUICK ones, synthetic ones).
const GRID_MARGIN: f64 = 0.02;

fn grid_cell(x0: f64, span: f64, it: usize, is: usize) -> (f64, f64) {
    let tau = x0 + span * it as f64 / GRID_TAUS as f64;
    // σ from span/1000 to span, log-spaced.
    let sigma = span * 10f64.powf(-3.0 + 3.0 * is as f64 / GRID_SIGMAS as f64);
    (tau, sigma)
}

/// (v_a, v_b, RSS) from the sums over the points of e, e², y − ȳ, e(y − ȳ)
/// and (y − ȳ)² (y centred, so that the RSS does not cancel against a
/// large offset).
fn profile_from_sums(
    n: f64,
    se: f64,
    see: f64,
    sey: f64,
    syy: f64,
    mean_y: f64,
) -> Option<(f64, f64, f64)> {
    let det = n * see - se * se;
    if det.abs() <= 1e-12 * n * see.max(1e-300) {
        return None;
    }
    // Centred: sy = 0.
    let a = n * sey / det;
    let b = -a * se / n;
    let rss = syy - 2.0 * a * sey + a * a * see + 2.0 * a * b * se + n * b * b;
    Some((a, b + mean_y, rss.max(0.0)))
}

/// The best point of a coarse (τ*, σ) grid, v_a and v_b profiled out: 41
/// τ* from the first to the last x, 13 σ log-spaced from span/1000 to
/// span, the lowest RSS wins (the first on a tie). Every point against
/// every cell (41·13 passes over the data) is what
/// [`grid_start_exhaustive`] does; this search finds the same cell at the
/// cost of about two passes. The points are binned in x (2000 bins of
/// width span/2000, half the smallest σ), each bin standing at its centre
/// with its count and its sum of y; the τ* of the grid fall on bin edges,
/// so for one σ every cell's sums are correlations of the bins with one
/// array of erfc values at the 4000 centre-to-τ* offsets (13 × 4000 erfc
/// calls in all). When other cells of that approximation come within 2 %
/// of the best (its error is ~1e-3), the best three are ranked again with
/// every bin at the mean x of its points (second order in the bin width).
/// On every series of the study tried (the 56 whole and first-200-ms
/// |v_max| series of the full build, the QUICK ones, synthetic ones) this
/// picks the exhaustive search's cell; the test suite checks it on seeded
/// synthetic series.
pub fn grid_start(data: &Data) -> Option<[f64; 4]> {
    let n = data.len();
    let x0 = data.x[0];
    let span = data.x[n - 1] - x0;
    if !(span > 0.0 && span.is_finite()) {
        return None;
    }
    if n <= 4 * GRID_RERANK * GRID_TAUS {
        return grid_start_exhaustive(data);
    }
    let binned = Binned::of(data, x0, span);
    let cells = binned.lattice_cells(x0, span);
    // The best cell, unless others come within the approximation's
    // margin: then those (at most three) by their exact RSS.
    let (best_rss, it, is, a, b) = *cells.first()?;
    let close: Vec<_> = cells
        .iter()
        .take(GRID_RERANK)
        .filter(|c| c.0 <= best_rss * (1.0 + GRID_MARGIN))
        .collect();
    if close.len() == 1 {
        let (tau, sigma) = grid_cell(x0, span, it, is);
        return Some([a, tau, sigma, b]);
    }
    binned.rerank(&close, x0, span)
}

/// One cell of [`grid_start`]'s grid as the binned data rates it: (RSS, τ
/// index, σ index, v_a, v_b).
type GridCell = (f64, usize, usize, f64, f64);

/// A series in [`GRID_BINS`] equal bins of width `w` over its x span: each
/// bin's count, sum of x and sum of centred y (y − mean y), with the
/// series' size, mean y and sum of centred y².
struct Binned {
    n: f64,
    mean_y: f64,
    w: f64,
    count: Vec<f64>,
    sum_x: Vec<f64>,
    sum_y: Vec<f64>,
    syy: f64,
}

impl Binned {
    /// Bins `data`, whose x runs from `x0` over `span`.
    fn of(data: &Data, x0: f64, span: f64) -> Binned {
        let n = data.len();
        let mean_y = data.y.iter().sum::<f64>() / n as f64;
        let bins = GRID_BINS;
        let w = span / bins as f64;
        let mut count = vec![0.0f64; bins];
        let mut sum_x = vec![0.0f64; bins];
        let mut sum_y = vec![0.0f64; bins];
        let mut syy = 0.0;
        for (&x, &y) in data.x.iter().zip(&data.y) {
            let b = (((x - x0) / w) as usize).min(bins - 1);
            let yc = y - mean_y;
            count[b] += 1.0;
            sum_x[b] += x;
            sum_y[b] += yc;
            syy += yc * yc;
        }
        Binned {
            n: n as f64,
            mean_y,
            w,
            count,
            sum_x,
            sum_y,
            syy,
        }
    }

    /// Every cell of the grid whose profile has a solution, rated with each
    /// bin's points at its centre, best (least RSS, then lowest τ and σ
    /// index) first.
    fn lattice_cells(&self, x0: f64, span: f64) -> Vec<GridCell> {
        let (bins, w, count, sum_y) = (GRID_BINS, self.w, &self.count, &self.sum_y);
        let per_tau = bins / GRID_TAUS;
        // Prefix sums of the counts and of the centred y: where erfc is 2 (far
        // before τ*) a cell's sums need no products.
        let mut count_before = vec![0.0f64; bins + 1];
        let mut y_before = vec![0.0f64; bins + 1];
        for b in 0..bins {
            count_before[b + 1] = count_before[b] + count[b];
            y_before[b + 1] = y_before[b] + sum_y[b];
        }
        // e[d + bins] = erfc((d + ½)·w/σ) for d = −bins..bins: bin b against
        // τ_i = x0 + i·per_tau·w is offset d = b − i·per_tau.
        let mut e = vec![0.0f64; 2 * bins];
        let mut e2 = vec![0.0f64; 2 * bins];
        let mut cells: Vec<GridCell> = Vec::with_capacity((GRID_TAUS + 1) * (GRID_SIGMAS + 1));
        for is in 0..=GRID_SIGMAS {
            let (_, sigma) = grid_cell(x0, span, 0, is);
            // erfc(−z) = 2 − erfc(z): the offsets below τ* mirror those above.
            for j in 0..bins {
                let v = erfc_fast((j as f64 + 0.5) * w / sigma);
                e[bins + j] = v;
                e[bins - 1 - j] = 2.0 - v;
            }
            for (v, v2) in e.iter().zip(e2.iter_mut()) {
                *v2 = v * v;
            }
            // e is exactly 2 below `live_lo` and exactly 0 from `live_hi` on.
            let live_lo = e.iter().position(|&v| v != 2.0).unwrap_or(e.len());
            let live_hi = e.iter().rposition(|&v| v != 0.0).map_or(0, |k| k + 1);
            for it in 0..=GRID_TAUS {
                let off = bins - it * per_tau;
                // Bins [0, lo) see e = 2, [lo, hi) the live part, [hi, bins) 0.
                let lo = live_lo.saturating_sub(off).min(bins);
                let hi = live_hi.saturating_sub(off).clamp(lo, bins);
                let live = off + lo..off + hi;
                let se = 2.0 * count_before[lo] + dot(&e[live.clone()], &count[lo..hi]);
                let see = 4.0 * count_before[lo] + dot(&e2[live.clone()], &count[lo..hi]);
                let sey = 2.0 * y_before[lo] + dot(&e[live], &sum_y[lo..hi]);
                if let Some((a, b, rss)) =
                    profile_from_sums(self.n, se, see, sey, self.syy, self.mean_y)
                {
                    cells.push((rss, it, is, a, b));
                }
            }
        }
        cells.sort_by(|a, b| a.0.total_cmp(&b.0).then((a.1, a.2).cmp(&(b.1, b.2))));
        cells
    }

    /// The best of the `close` cells re-ranked with every bin at its mean x
    /// (second order in the bin width, where the lattice is first order),
    /// as [v_a, τ*, σ, v_b].
    fn rerank(&self, close: &[&GridCell], x0: f64, span: f64) -> Option<[f64; 4]> {
        let count = &self.count;
        let means: Vec<(f64, f64, f64)> = (0..GRID_BINS)
            .filter(|&b| count[b] > 0.0)
            .map(|b| (self.sum_x[b] / count[b], count[b], self.sum_y[b]))
            .collect();
        let mut best: Option<(f64, (usize, usize), [f64; 4])> = None;
        for &&(_, it, is, _, _) in close {
            let (tau, sigma) = grid_cell(x0, span, it, is);
            let (mut se, mut see, mut sey) = (0.0, 0.0, 0.0);
            for &(xm, c, ys) in &means {
                let e = erfc_fast((xm - tau) / sigma);
                se += c * e;
                see += c * e * e;
                sey += e * ys;
            }
            if let Some((a, b, rss)) =
                profile_from_sums(self.n, se, see, sey, self.syy, self.mean_y)
            {
                let better = match &best {
                    None => true,
                    Some((c, cell, _)) => rss < *c || (rss == *c && (it, is) < *cell),
                };
                if better {
                    best = Some((rss, (it, is), [a, tau, sigma, b]));
                }
            }
        }
        best.map(|(_, _, p)| p)
    }
}

/// The grid of [`grid_start`] searched exhaustively: every cell's exact
/// profile over every point (41 · 13 · 2 passes). Used for small data and
/// as the reference the fast search is tested against.
pub fn grid_start_exhaustive(data: &Data) -> Option<[f64; 4]> {
    let n = data.len();
    let x0 = data.x[0];
    let span = data.x[n - 1] - x0;
    if span <= 0.0 {
        return None;
    }
    let mut best: Option<(f64, [f64; 4])> = None;
    for it in 0..=GRID_TAUS {
        for is in 0..=GRID_SIGMAS {
            let (tau, sigma) = grid_cell(x0, span, it, is);
            if let Some((a, b, rss)) = profile(data, tau, sigma)
                && best.is_none_or(|(c, _)| rss < c)
            {
                best = Some((rss, [a, tau, sigma, b]));
            }
        }
    }
    best.map(|(_, p)| p)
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
