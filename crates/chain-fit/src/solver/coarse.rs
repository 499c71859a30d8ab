//! The coarse stage of a large fit: each start solved first on the points
//! binned in x ([`coarsen`]), then refined on every point, a refinement
//! shared between starts that reach the same coarse optimum.

use super::lm::{Run, report, run};
use super::{SolverOptions, StartReport};
use crate::data::Data;
use crate::model::{Model, Start};

/// Fits with more points than this first solve each start on binned data
/// ([`COARSE_BINS`] bins), then refine on every point from there.
pub const COARSE_ABOVE: usize = 8192;
/// Bins of the coarse stage.
pub const COARSE_BINS: usize = 2048;
/// Two coarse optima closer than this many of the coarse fit's standard
/// errors are one minimum (each is within 1e-2 of its own).
pub const SAME_OPTIMUM: f64 = 0.1;

/// The points binned in x: each non-empty bin of equal width is one point
/// at the bin's weighted mean x and y, with weight √(Σ w²) (√count for an
/// unweighted fit), so that Σ over bins approximates Σ over points.
pub fn coarsen(data: &Data, w: Option<&[f64]>, bins: usize) -> Option<(Data, Vec<f64>)> {
    let (lo, hi) = data
        .x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let span = hi - lo;
    if !(span > 0.0 && span.is_finite()) || bins == 0 {
        return None;
    }
    let width = span / bins as f64;
    let (mut sw, mut sx, mut sy) = (vec![0.0; bins], vec![0.0; bins], vec![0.0; bins]);
    for i in 0..data.len() {
        let b = (((data.x[i] - lo) / width) as usize).min(bins - 1);
        let wi = w.map_or(1.0, |w| w[i] * w[i]);
        sw[b] += wi;
        sx[b] += wi * data.x[i];
        sy[b] += wi * data.y[i];
    }
    let mut out = Data::new(data.input.clone(), Vec::new(), Vec::new());
    let mut weights = Vec::new();
    for b in 0..bins {
        if sw[b] > 0.0 {
            out.x.push(sx[b] / sw[b]);
            out.y.push(sy[b] / sw[b]);
            out.rows.push(b as u64);
            weights.push(sw[b].sqrt());
        }
    }
    Some((out, weights))
}

/// The coarse stage of one fit: the binned points, the options they are
/// solved with (gtol 1e-6), and the starts refined so far (the index of
/// each one's report, its coarse run).
pub(super) struct Coarse {
    data: Data,
    w: Vec<f64>,
    opts: SolverOptions,
    refined: Vec<(usize, Run)>,
}

impl Coarse {
    /// The coarse stage of a fit of `data` with `opts`, if it has one: more
    /// than [`COARSE_ABOVE`] points and `opts.coarse`.
    pub(super) fn of(data: &Data, w: Option<&[f64]>, opts: &SolverOptions) -> Option<Coarse> {
        if !(opts.coarse && data.len() > COARSE_ABOVE) {
            return None;
        }
        let (cdata, cw) = coarsen(data, w, COARSE_BINS)?;
        Some(Coarse {
            data: cdata,
            w: cw,
            opts: SolverOptions {
                gtol: opts.gtol.max(1e-6),
                setol: opts.setol.max(1e-2),
                ..*opts
            },
            refined: Vec::new(),
        })
    }

    /// Start `s` on the binned points, then on every point from the coarse
    /// optimum (from `s` itself if the coarse stage did not converge); a
    /// coarse optimum within [`SAME_OPTIMUM`] of an earlier start's shares
    /// that start's refinement. `reports` are the earlier starts' reports.
    pub(super) fn solve_start(
        &mut self,
        model: &dyn Model,
        data: &Data,
        w: Option<&[f64]>,
        s: &Start,
        opts: &SolverOptions,
        reports: &[StartReport],
    ) -> StartReport {
        let c = run(model, &self.data, Some(&self.w), &s.params, &self.opts);
        if !c.converged {
            let full = run(model, data, w, &s.params, opts);
            return report(s, full, Some(&c));
        }
        let same = self
            .refined
            .iter()
            .find(|(_, r)| r.distance(&c.params) <= SAME_OPTIMUM);
        if let Some(&(j, _)) = same {
            return shared(s, j, &reports[j], &c);
        }
        let full = run(model, data, w, &c.params, opts);
        self.refined.push((reports.len(), c.clone()));
        report(s, full, Some(&c))
    }
}

/// The report of start `s`, whose coarse run `c` reached the coarse optimum
/// of start `j` (reported as `first`): that start's refinement, none of
/// its own.
fn shared(s: &Start, j: usize, first: &StartReport, c: &Run) -> StartReport {
    let mut r = report(
        s,
        Run {
            params: first.params.clone(),
            cost: first.cost,
            converged: first.converged,
            outcome: first.outcome.clone(),
            termination: format!(
                "the coarse optimum is start `{}`'s: its refinement is shared",
                first.name
            ),
            iterations: 0,
            evaluations: 0,
            metric: Vec::new(),
            sums: None,
        },
        Some(c),
    );
    r.same_as = Some(j);
    r
}
