//! The fit from several starts: each solved (through the coarse stage
//! when the fit is large), the best kept ([`solve`]).

use super::coarse::Coarse;
use super::lm::{report, run};
use super::{Solution, SolverOptions, StartReport};
use crate::data::Data;
use crate::model::{Model, Start};

/// Fits `model` to prepared `data` (weights `w` = 1/err in the fit space,
/// or none) from one start, on every point.
pub fn solve_from(
    model: &dyn Model,
    data: &Data,
    w: Option<&[f64]>,
    start: &Start,
    opts: &SolverOptions,
) -> StartReport {
    report(start, run(model, data, w, &start.params, opts), None)
}

/// Fits from each start and keeps the lowest cost (a converged solution is
/// preferred over a lower non-converged one only if within 1e-9; on a tie
/// the earlier start wins). An error only if every start failed.
///
/// With more than [`COARSE_ABOVE`] points (and `opts.coarse`), each start
/// is first solved on the binned points ([`coarsen`], gtol 1e-6), then on
/// every point from the coarse optimum (from the start itself if the
/// coarse stage did not converge). A start whose coarse optimum is an
/// earlier start's (within [`SAME_OPTIMUM`] of its standard errors) shares
/// that start's refinement instead of repeating it.
pub fn solve(
    model: &dyn Model,
    data: &Data,
    w: Option<&[f64]>,
    starts: &[Start],
    opts: &SolverOptions,
) -> Result<Solution, String> {
    let mut coarse = Coarse::of(data, w, opts);
    let mut reports: Vec<StartReport> = Vec::new();
    for s in starts {
        let r = match &mut coarse {
            None => solve_from(model, data, w, s, opts),
            Some(c) => c.solve_start(model, data, w, s, opts, &reports),
        };
        reports.push(r);
    }
    let Some(chosen) = best(&reports) else {
        return Err(reports
            .last()
            .map(|r| r.termination.clone())
            .unwrap_or_else(|| "no starting values".into()));
    };
    let b = &reports[chosen];
    Ok(Solution {
        params: b.params.clone(),
        cost: b.cost,
        converged: b.converged,
        termination: b.termination.clone(),
        iterations: b.iterations,
        evaluations: b.evaluations,
        start: b.start.clone(),
        chosen,
        sums: b.sums.clone(),
        starts: reports,
    })
}

/// The index of the best report ([`solve`]'s rule), none if every start
/// failed.
fn best(reports: &[StartReport]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (i, sol) in reports.iter().enumerate() {
        if sol.outcome == "error" {
            continue;
        }
        let better = match best {
            None => true,
            Some(b) => {
                let b = &reports[b];
                let tol = 1e-9 * b.cost.abs().max(1e-300);
                if sol.converged != b.converged {
                    if sol.converged {
                        sol.cost <= b.cost + tol
                    } else {
                        sol.cost < b.cost - tol
                    }
                } else {
                    sol.cost < b.cost
                }
            }
        };
        if better {
            best = Some(i);
        }
    }
    best
}
