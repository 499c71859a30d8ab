//! The coarse (τ*, σ) grid that gives Eq. (4) its second start: v_A and
//! v_B profiled out exactly for each cell, the best cell found from binned
//! points ([`grid_start`]) at the cost of about two evaluations of the
//! model, checked against every cell over every point
//! ([`grid_start_exhaustive`]).

use super::{erfc, erfc_fast};
use crate::data::Data;
use crate::solver::dot;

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
