//! Least squares with argmin.
//!
//! The solver is argmin's trust-region method with the Steihaug–CG
//! subproblem on the Gauss–Newton model of the cost
//! ½Σ r_i² (gradient Jᵀr, Hessian JᵀJ): a Levenberg–Marquardt-style
//! method (the trust radius plays the role of the damping). It works in
//! scaled variables, p = p_start + s ⊙ q, with residuals divided by a
//! typical |y|, so that every q and the cost are of order one whatever the
//! units. argmin's trust region has no stopping test of its own; the
//! [`Converging`] wrapper adds MINPACK-style ones.

use argmin::core::{
    CostFunction, Error as ArgminError, Executor, Gradient, Hessian, IterState, KV, Problem,
    Solver, State, TerminationReason, TerminationStatus,
};
use argmin::solver::trustregion::{Steihaug, TrustRegion};

use crate::data::Data;
use crate::model::Model;

/// Options of the least-squares solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverOptions {
    /// Most trust-region iterations per start.
    pub max_iters: u64,
    /// Converged when every |cos| between a Jacobian column and the
    /// residual vector is below this (MINPACK's gtol).
    pub gtol: f64,
}

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            max_iters: 500,
            gtol: 1e-8,
        }
    }
}

/// What came out of one solve.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    pub params: Vec<f64>,
    /// ½Σ r² in scaled units.
    pub cost: f64,
    pub converged: bool,
    /// argmin's termination reason, or ours.
    pub termination: String,
    pub iterations: u64,
    /// Cost-function evaluations counted by argmin.
    pub cost_evaluations: u64,
    pub start: Vec<f64>,
}

type St = IterState<Vec<f64>, Vec<f64>, (), Vec<Vec<f64>>, (), f64>;

/// The least-squares problem in scaled variables.
struct Lsq<'a> {
    model: &'a dyn Model,
    x: &'a [f64],
    y: &'a [f64],
    p0: Vec<f64>,
    scale: Vec<f64>,
    y_scale: f64,
}

impl Lsq<'_> {
    fn physical(&self, q: &[f64]) -> Vec<f64> {
        self.p0
            .iter()
            .zip(&self.scale)
            .zip(q)
            .map(|((p, s), q)| p + s * q)
            .collect()
    }

    /// Residuals r and scaled Jacobian J (rows), or None if not finite.
    fn residuals_jacobian(&self, q: &[f64], want_j: bool) -> Option<(Vec<f64>, Vec<Vec<f64>>)> {
        let p = self.physical(q);
        let m = p.len();
        let mut r = Vec::with_capacity(self.x.len());
        let mut jac = Vec::new();
        let mut g = vec![0.0; m];
        for (&x, &y) in self.x.iter().zip(self.y) {
            let f = self.model.eval(x, &p);
            let ri = (f - y) / self.y_scale;
            if !ri.is_finite() {
                return None;
            }
            r.push(ri);
            if want_j {
                self.model.gradient(x, &p, &mut g);
                let row: Vec<f64> = g
                    .iter()
                    .zip(&self.scale)
                    .map(|(g, s)| g * s / self.y_scale)
                    .collect();
                if row.iter().any(|v| !v.is_finite()) {
                    return None;
                }
                jac.push(row);
            }
        }
        Some((r, jac))
    }
}

impl CostFunction for Lsq<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, q: &Vec<f64>) -> Result<f64, ArgminError> {
        Ok(match self.residuals_jacobian(q, false) {
            Some((r, _)) => 0.5 * r.iter().map(|r| r * r).sum::<f64>(),
            None => f64::INFINITY,
        })
    }
}

impl Gradient for Lsq<'_> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;
    fn gradient(&self, q: &Vec<f64>) -> Result<Vec<f64>, ArgminError> {
        let m = q.len();
        let mut g = vec![0.0; m];
        if let Some((r, j)) = self.residuals_jacobian(q, true) {
            for (ri, row) in r.iter().zip(&j) {
                for k in 0..m {
                    g[k] += row[k] * ri;
                }
            }
        }
        Ok(g)
    }
}

impl Hessian for Lsq<'_> {
    type Param = Vec<f64>;
    type Hessian = Vec<Vec<f64>>;
    fn hessian(&self, q: &Vec<f64>) -> Result<Vec<Vec<f64>>, ArgminError> {
        let m = q.len();
        let mut h = vec![vec![0.0; m]; m];
        match self.residuals_jacobian(q, true) {
            Some((_, j)) => {
                for row in &j {
                    for a in 0..m {
                        for b in 0..m {
                            h[a][b] += row[a] * row[b];
                        }
                    }
                }
            }
            // Outside the domain: a unit Hessian keeps the subproblem sane;
            // the step from here is rejected anyway (infinite cost).
            None => (0..m).for_each(|k| h[k][k] = 1.0),
        }
        Ok(h)
    }
}

type Tr = TrustRegion<Steihaug<Vec<f64>, f64>, f64>;

fn trust_region(n: usize, radius: f64) -> Result<Tr, ArgminError> {
    let subproblem: Steihaug<Vec<f64>, f64> = Steihaug::new()
        .with_epsilon(1e-15)?
        .with_max_iters(4 * n as u64 + 4);
    TrustRegion::new(subproblem)
        .with_radius(radius)?
        .with_max_radius(MAX_RADIUS)
}

const MAX_RADIUS: f64 = 1e6;

/// argmin's trust region with convergence tests added, and with the
/// radius growth argmin 0.11 misses: it doubles the radius only when the
/// step lies on the boundary to 10·ε *absolute*, which a Steihaug boundary
/// step rarely does, so a radius once shrunk never grows and the solver
/// crawls. After a very successful step (ρ > 3/4) on the boundary this
/// wrapper restarts argmin's trust region from the current point with
/// twice the radius.
#[derive(Clone)]
pub struct Converging {
    inner: Tr,
    n: usize,
    gtol: f64,
    radius: f64,
    rejected: u32,
    tiny_decrease: bool,
    /// How many times the radius was regrown.
    pub regrown: u32,
}

impl Converging {
    pub fn new(n: usize, gtol: f64) -> Result<Self, ArgminError> {
        Ok(Converging {
            inner: trust_region(n, 1.0)?,
            n,
            gtol,
            radius: 1.0,
            rejected: 0,
            tiny_decrease: false,
            regrown: 0,
        })
    }
}

/// Largest |cos| between a Jacobian column and the residual vector, from
/// g = Jᵀr, H = JᵀJ and cost = ½|r|².
fn max_cosine(g: &[f64], h: &[Vec<f64>], cost: f64) -> f64 {
    let rnorm = (2.0 * cost).sqrt();
    g.iter()
        .enumerate()
        .map(|(k, gk)| {
            let cn = h[k][k].sqrt();
            if cn == 0.0 || rnorm == 0.0 {
                0.0
            } else {
                gk.abs() / (cn * rnorm)
            }
        })
        .fold(0.0, f64::max)
}

impl<O> Solver<O, St> for Converging
where
    Tr: Solver<O, St>,
{
    fn name(&self) -> &str {
        "argmin TrustRegion(Steihaug) on the Gauss-Newton model"
    }

    fn init(
        &mut self,
        problem: &mut Problem<O>,
        state: St,
    ) -> Result<(St, Option<KV>), ArgminError> {
        self.inner.init(problem, state)
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<O>,
        state: St,
    ) -> Result<(St, Option<KV>), ArgminError> {
        let before = state.get_param().cloned();
        let cost_before = state.get_cost();
        let g = state.get_gradient().cloned();
        let h = state.get_hessian().cloned();
        let (state, kv) = self.inner.next_iter(problem, state)?;
        if let Some(r) = kv
            .as_ref()
            .and_then(|kv| kv.get("radius"))
            .and_then(|v| v.get_float())
        {
            self.radius = r;
        }
        let cost_after = state.get_cost();
        let accepted = before.as_ref() != state.get_param();
        let drop = cost_before - cost_after;
        self.tiny_decrease = accepted && drop >= 0.0 && drop <= 1e-13 * cost_after.abs();
        if accepted {
            self.rejected = 0;
        } else {
            self.rejected += 1;
        }
        // ρ of an accepted step, from the model at the previous point.
        if let (true, Some(q0), Some(q1), Some(g), Some(h)) =
            (accepted, before.as_ref(), state.get_param(), g, h)
        {
            let p: Vec<f64> = q1.iter().zip(q0).map(|(a, b)| a - b).collect();
            let pnorm = p.iter().map(|v| v * v).sum::<f64>().sqrt();
            let gp: f64 = g.iter().zip(&p).map(|(a, b)| a * b).sum();
            let php: f64 = (0..p.len())
                .map(|i| p[i] * h[i].iter().zip(&p).map(|(a, b)| a * b).sum::<f64>())
                .sum();
            let predicted = -(gp + 0.5 * php);
            let rho = if predicted > 0.0 {
                drop / predicted
            } else {
                0.0
            };
            if rho > 0.75 && pnorm >= 0.99 * self.radius && self.radius < MAX_RADIUS {
                let r = (2.0 * self.radius).min(MAX_RADIUS);
                self.inner = trust_region(self.n, r)?;
                self.radius = r;
                self.regrown += 1;
                let (state, _) = self.inner.init(problem, state)?;
                return Ok((state, kv));
            }
        }
        Ok((state, kv))
    }

    fn terminate(&mut self, state: &St) -> TerminationStatus {
        let cost = state.get_cost();
        let (Some(g), Some(h)) = (state.get_gradient(), state.get_hessian()) else {
            return TerminationStatus::NotTerminated;
        };
        // An exact fit (noise-free data): nothing left to reduce.
        if cost <= 1e-28 || g.iter().all(|g| g.abs() <= 1e-14) {
            return TerminationStatus::Terminated(TerminationReason::SolverConverged);
        }
        let cosine = max_cosine(g, h, cost);
        if std::env::var_os("CHAIN_FIT_TRACE").is_some() {
            eprintln!(
                "chain-fit trace: iter {} cost {cost:.9e} cos {cosine:.3e} radius {:.3e} rejected {}",
                state.get_iter(),
                self.radius,
                self.rejected
            );
        }
        // An accepted step that lowered the cost by a relative 1e-13 or
        // less, near a stationary point (MINPACK's ftol).
        if self.tiny_decrease && cosine <= 1e-5 {
            return TerminationStatus::Terminated(TerminationReason::SolverConverged);
        }
        if cosine <= self.gtol {
            return TerminationStatus::Terminated(TerminationReason::SolverConverged);
        }
        // Steps keep failing and the trust region has collapsed: the cost
        // cannot be lowered in floating point from here.
        let qnorm = state
            .get_param()
            .map(|q| q.iter().map(|v| v * v).sum::<f64>().sqrt())
            .unwrap_or(0.0);
        // (When the step is so small that the predicted reduction rounds to
        // zero, argmin's ratio is 0/0 and the radius stops shrinking: ten
        // rejections in a row count as a collapse too.)
        if (self.rejected >= 3 && self.radius <= 1e-10 * (1.0 + qnorm)) || self.rejected >= 10 {
            return if cosine <= 1e-5 {
                TerminationStatus::Terminated(TerminationReason::SolverConverged)
            } else {
                TerminationStatus::Terminated(TerminationReason::SolverExit(format!(
                    "stalled: the trust region collapsed at a point that is not a minimum \
                     (largest gradient cosine {cosine:.2e})"
                )))
            };
        }
        TerminationStatus::NotTerminated
    }
}

/// Fits `model` to prepared `data` from one start.
pub fn solve_from(
    model: &dyn Model,
    data: &Data,
    start: &[f64],
    opts: &SolverOptions,
) -> Result<Solution, String> {
    let scale: Vec<f64> = model
        .scales(data, start)
        .into_iter()
        .map(|s| if s.is_finite() && s > 0.0 { s } else { 1.0 })
        .collect();
    let y_scale = {
        let m = data.y.iter().map(|y| y.abs()).fold(0.0, f64::max);
        if m > 0.0 && m.is_finite() { m } else { 1.0 }
    };
    let problem = Lsq {
        model,
        x: &data.x,
        y: &data.y,
        p0: start.to_vec(),
        scale,
        y_scale,
    };
    let n = start.len();
    let solver = Converging::new(n, opts.gtol).map_err(|e| e.to_string())?;
    let q0 = vec![0.0; n];
    let res = Executor::new(problem, solver)
        .configure(|s| s.param(q0).max_iters(opts.max_iters).counting(true))
        .timer(false)
        .run()
        .map_err(|e| e.to_string())?;
    let state = res.state();
    let q = state
        .get_best_param()
        .or(state.get_param())
        .cloned()
        .ok_or("argmin returned no parameters")?;
    let reason = state.get_termination_reason();
    let converged = matches!(reason, Some(TerminationReason::SolverConverged));
    let termination = match reason {
        Some(TerminationReason::SolverExit(s)) => s.clone(),
        Some(r) => r.text().to_owned(),
        None => "not terminated".to_owned(),
    };
    let cost_evaluations = state
        .get_func_counts()
        .get("cost_count")
        .copied()
        .unwrap_or(0);
    let lsq = res
        .problem()
        .problem
        .as_ref()
        .ok_or("argmin lost the problem")?;
    let params = lsq.physical(&q);
    Ok(Solution {
        params,
        cost: state.get_best_cost(),
        converged,
        termination,
        iterations: state.get_iter(),
        cost_evaluations,
        start: start.to_vec(),
    })
}

/// Fits from each start and keeps the lowest cost (a converged solution is
/// preferred over a lower non-converged one only if within 1e-9).
pub fn solve(
    model: &dyn Model,
    data: &Data,
    starts: &[Vec<f64>],
    opts: &SolverOptions,
) -> Result<Solution, String> {
    let mut best: Option<Solution> = None;
    let mut last_err = None;
    for s in starts {
        match solve_from(model, data, s, opts) {
            Ok(sol) => {
                let better = match &best {
                    None => true,
                    Some(b) => {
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
                    best = Some(sol);
                }
            }
            Err(e) => last_err = Some(e),
        }
    }
    best.ok_or_else(|| last_err.unwrap_or_else(|| "no starting values".into()))
}
