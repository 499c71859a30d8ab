//! One run of the Levenberg–Marquardt solver from one start ([`run`]):
//! the problem in scaled variables, argmin's executor, and what the run
//! ended with ([`Run`], and the [`StartReport`] it becomes).

use argmin::core::{Executor, State, TerminationReason};

use super::{LevenbergMarquardt, Lsq};
use crate::data::Data;
use crate::model::{Model, Start};
use crate::solver::{CoarseReport, SolverOptions, StartReport, Sums};

/// Scales of the scaled variables: the model's, with a unit where it gives
/// none that makes sense.
fn scales_for(model: &dyn Model, data: &Data, start: &[f64]) -> Vec<f64> {
    model
        .scales(data, start)
        .into_iter()
        .map(|s| if s.is_finite() && s > 0.0 { s } else { 1.0 })
        .collect()
}

/// One run of the solver from one point.
#[derive(Debug, Clone, PartialEq)]
pub(in crate::solver) struct Run {
    pub(in crate::solver) params: Vec<f64>,
    pub(in crate::solver) cost: f64,
    pub(in crate::solver) converged: bool,
    pub(in crate::solver) outcome: String,
    pub(in crate::solver) termination: String,
    pub(in crate::solver) iterations: u64,
    pub(in crate::solver) evaluations: u64,
    /// (JᵀJ)/s² at the end in physical parameters (m × m): the metric in
    /// which a parameter difference is measured in standard errors.
    pub(in crate::solver) metric: Vec<f64>,
    /// The sums at the end point (what the statistics need).
    pub(in crate::solver) sums: Option<Sums>,
}

impl Run {
    /// The distance from `p` to this run's end point in its standard
    /// errors.
    pub(in crate::solver) fn distance(&self, p: &[f64]) -> f64 {
        let m = p.len();
        if self.metric.len() != m * m || self.params.len() != m {
            return f64::INFINITY;
        }
        let d: Vec<f64> = p.iter().zip(&self.params).map(|(a, b)| a - b).collect();
        let q: f64 = (0..m)
            .map(|a| {
                (0..m)
                    .map(|b| d[a] * self.metric[a * m + b] * d[b])
                    .sum::<f64>()
            })
            .sum();
        q.max(0.0).sqrt()
    }

    fn failed(why: String, evaluations: u64) -> Run {
        Run {
            metric: Vec::new(),
            sums: None,
            params: Vec::new(),
            cost: f64::INFINITY,
            converged: false,
            outcome: "error".into(),
            termination: why,
            iterations: 0,
            evaluations,
        }
    }
}

/// The typical |w y| the cost is scaled by: the largest, or 1 where that
/// is not a positive number.
fn y_scale(data: &Data, w: Option<&[f64]>) -> f64 {
    let m = match w {
        None => data.y.iter().map(|y| y.abs()).fold(0.0, f64::max),
        Some(w) => data
            .y
            .iter()
            .zip(w)
            .map(|(y, w)| (y * w).abs())
            .fold(0.0, f64::max),
    };
    if m > 0.0 && m.is_finite() { m } else { 1.0 }
}

/// How a run ended: the test that stopped it (the solver's own words for
/// convergence) and its outcome (`converged`, `max-iters`, `diverged` or
/// `stalled`).
fn ending(
    reason: Option<&TerminationReason>,
    solver: &LevenbergMarquardt,
) -> (String, &'static str) {
    let termination = match reason {
        Some(TerminationReason::SolverExit(s)) => s.clone(),
        Some(TerminationReason::SolverConverged) => solver
            .stop
            .as_ref()
            .map(|s| s.1.clone())
            .unwrap_or_else(|| "Solver converged".into()),
        Some(r) => r.text().to_owned(),
        None => "not terminated".to_owned(),
    };
    let outcome = match reason {
        Some(TerminationReason::SolverConverged) => "converged",
        Some(TerminationReason::MaxItersReached) => "max-iters",
        _ if termination.starts_with("diverged") => "diverged",
        _ => "stalled",
    };
    (termination, outcome)
}

/// Levenberg–Marquardt on (x, y, w) from `start`.
pub(in crate::solver) fn run(
    model: &dyn Model,
    data: &Data,
    w: Option<&[f64]>,
    start: &[f64],
    opts: &SolverOptions,
) -> Run {
    let problem = Lsq {
        model,
        x: &data.x,
        y: &data.y,
        w,
        p0: start.to_vec(),
        scale: scales_for(model, data, start),
        y_scale: y_scale(data, w),
    };
    let n = start.len();
    let res = match Executor::new(problem, LevenbergMarquardt::new(*opts))
        .configure(|s| s.param(vec![0.0; n]).max_iters(opts.max_iters))
        .timer(false)
        .run()
    {
        Ok(res) => res,
        Err(e) => return Run::failed(e.to_string(), 1),
    };
    let evaluations = res
        .problem()
        .counts
        .get("evaluation_count")
        .copied()
        .unwrap_or(0);
    let state = res.state();
    let Some(q) = state.get_param().cloned() else {
        return Run::failed("argmin returned no parameters".into(), evaluations);
    };
    let reason = state.get_termination_reason();
    let converged = matches!(reason, Some(TerminationReason::SolverConverged));
    let (termination, outcome) = ending(reason, res.solver());
    let Some(lsq) = res.problem().problem.as_ref() else {
        return Run::failed("argmin lost the problem".into(), evaluations);
    };
    let metric = match &res.solver().current {
        Some(nrm) if nrm.cost > 0.0 => {
            let s2 = 2.0 * nrm.cost / res.solver().dof;
            (0..n * n)
                .map(|k| nrm.h[k] / (lsq.scale[k / n] * lsq.scale[k % n] * s2))
                .collect()
        }
        _ => Vec::new(),
    };
    Run {
        metric,
        sums: res.solver().current.as_ref().map(|c| c.sums.clone()),
        params: lsq.physical(&q),
        cost: state.get_cost(),
        converged,
        outcome: outcome.into(),
        termination,
        iterations: state.get_iter(),
        evaluations,
    }
}

/// The report of a start `start` that ended as `r`, after the coarse
/// stage `coarse` if it had one.
pub(in crate::solver) fn report(start: &Start, r: Run, coarse: Option<&Run>) -> StartReport {
    StartReport {
        name: start.name.clone(),
        start: start.params.clone(),
        params: r.params,
        cost: r.cost,
        converged: r.converged,
        outcome: r.outcome,
        termination: r.termination,
        iterations: r.iterations,
        evaluations: r.evaluations,
        sums: r.sums,
        coarse: coarse.map(|c| CoarseReport {
            outcome: c.outcome.clone(),
            iterations: c.iterations,
            evaluations: c.evaluations,
        }),
        same_as: None,
    }
}
