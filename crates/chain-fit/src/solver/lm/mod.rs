//! The Levenberg–Marquardt solver behind argmin's [`Solver`] trait (the
//! method and its stopping tests: the [`crate::solver`] docs), and one run
//! of it from one start ([`run`]).

mod run;

use argmin::core::{
    Error as ArgminError, IterState, KV, Problem, Solver, State, TerminationReason,
    TerminationStatus,
};

use super::{PROGRESS_WINDOW, SolverOptions, Sums, accumulate};
use crate::model::Model;

pub(super) use run::{Run, report, run};

/// The largest Gauss–Newton step (in standard errors) at which a start
/// that cannot progress (ftol, xtol, no progress) counts as converged.
const FLOOR_DISTANCE: f64 = 1e-2;

/// The least-squares problem of one start, in scaled variables.
pub struct Lsq<'a> {
    model: &'a dyn Model,
    x: &'a [f64],
    y: &'a [f64],
    w: Option<&'a [f64]>,
    p0: Vec<f64>,
    scale: Vec<f64>,
    y_scale: f64,
}

/// The cost, gradient and Gauss–Newton Hessian at a point, scaled.
#[derive(Debug, Clone, PartialEq)]
struct Normal {
    cost: f64,
    g: Vec<f64>,
    h: Vec<f64>,
    /// The same sums unscaled, in physical parameters.
    sums: Sums,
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

    fn evaluate(&self, q: &[f64]) -> Option<Normal> {
        let p = self.physical(q);
        let s = accumulate(self.model, self.x, self.y, self.w, &p, None)?;
        let m = p.len();
        let ys2 = self.y_scale * self.y_scale;
        let g = (0..m).map(|a| s.g[a] * self.scale[a] / ys2).collect();
        let h = (0..m * m)
            .map(|k| s.h[k] * self.scale[k / m] * self.scale[k % m] / ys2)
            .collect();
        Some(Normal {
            cost: 0.5 * s.rss / ys2,
            g,
            h,
            sums: s,
        })
    }
}

/// Solves the m × m symmetric positive-definite system a·h = b by Cholesky;
/// `None` if a is not positive definite to working precision.
fn cholesky_solve(a: &[f64], b: &[f64]) -> Option<Vec<f64>> {
    let m = b.len();
    let mut l = vec![0.0; m * m];
    for i in 0..m {
        for j in 0..=i {
            let mut s = a[i * m + j];
            for k in 0..j {
                s -= l[i * m + k] * l[j * m + k];
            }
            if i == j {
                if !(s > 1e-300 && s.is_finite()) {
                    return None;
                }
                l[i * m + i] = s.sqrt();
            } else {
                l[i * m + j] = s / l[j * m + j];
            }
        }
    }
    let mut z = vec![0.0; m];
    for i in 0..m {
        let s: f64 = (0..i).map(|k| l[i * m + k] * z[k]).sum();
        z[i] = (b[i] - s) / l[i * m + i];
    }
    let mut h = vec![0.0; m];
    for i in (0..m).rev() {
        let s: f64 = (i + 1..m).map(|k| l[k * m + i] * h[k]).sum();
        h[i] = (z[i] - s) / l[i * m + i];
    }
    h.iter().all(|v| v.is_finite()).then_some(h)
}

/// The length of the Gauss–Newton step −(JᵀJ)⁻¹Jᵀr in standard errors:
/// √(−gᵀh / s²) with s² = 2·cost/dof, the squared distance to the optimum
/// of the local linear model in units of the parameters' covariance. ∞
/// where JᵀJ is singular.
fn gn_distance(n: &Normal, dof: f64) -> f64 {
    if n.cost <= 0.0 {
        return 0.0;
    }
    let minus_g: Vec<f64> = n.g.iter().map(|v| -v).collect();
    match cholesky_solve(&n.h, &minus_g) {
        Some(h) => {
            let q: f64 = -(0..h.len()).map(|k| n.g[k] * h[k]).sum::<f64>();
            let s2 = 2.0 * n.cost / dof.max(1.0);
            (q.max(0.0) / s2).sqrt()
        }
        None => f64::INFINITY,
    }
}

/// Largest |cos| between a Jacobian column and the residual vector, from
/// g = Jᵀr, diag(JᵀJ) and cost = ½|r|².
fn max_cosine(n: &Normal) -> f64 {
    let m = n.g.len();
    let rnorm = (2.0 * n.cost).sqrt();
    (0..m)
        .map(|k| {
            let cn = n.h[k * m + k].sqrt();
            if cn == 0.0 || rnorm == 0.0 {
                0.0
            } else {
                n.g[k].abs() / (cn * rnorm)
            }
        })
        .fold(0.0, f64::max)
}

type St = IterState<Vec<f64>, (), (), (), (), f64>;

/// Levenberg–Marquardt as an argmin [`Solver`] (see the module docs).
#[derive(Debug, Clone)]
pub struct LevenbergMarquardt {
    opts: SolverOptions,
    current: Option<Normal>,
    /// Running maximum of diag(JᵀJ) (Moré's scaling D).
    d: Vec<f64>,
    mu: f64,
    nu: f64,
    /// Costs after each iteration (for the progress test).
    history: Vec<f64>,
    /// Set by `next_iter`, reported by `terminate`.
    stop: Option<(bool, String)>,
    /// Points − parameters, for the standard errors of `setol`.
    dof: f64,
    trace: bool,
}

impl LevenbergMarquardt {
    pub fn new(opts: SolverOptions) -> Self {
        LevenbergMarquardt {
            opts,
            current: None,
            d: Vec::new(),
            mu: 1e-3,
            nu: 2.0,
            history: Vec::new(),
            stop: None,
            dof: 1.0,
            trace: std::env::var_os("CHAIN_FIT_TRACE").is_some(),
        }
    }

    fn eval(problem: &mut Problem<Lsq<'_>>, q: &[f64]) -> Result<Option<Normal>, ArgminError> {
        problem.problem("evaluation_count", |p| Ok(p.evaluate(q)))
    }

    fn update_d(&mut self, n: &Normal) {
        let m = n.g.len();
        let biggest = (0..m).map(|k| n.h[k * m + k]).fold(0.0, f64::max);
        let floor = (1e-12 * biggest).max(1e-300);
        if self.d.is_empty() {
            self.d = vec![0.0; m];
        }
        for k in 0..m {
            self.d[k] = self.d[k].max(n.h[k * m + k]).max(floor);
        }
    }

    /// The stopping tests that do not need a step: an exact fit, gtol,
    /// setol.
    fn stationary(&self, n: &Normal, distance: f64) -> Option<(bool, String)> {
        if n.cost <= 1e-28 {
            return Some((true, "exact fit (cost ≈ 0)".into()));
        }
        if max_cosine(n) <= self.opts.gtol {
            return Some((
                true,
                format!("gtol: every gradient cosine ≤ {:e}", self.opts.gtol),
            ));
        }
        (distance <= self.opts.setol).then(|| {
            (
                true,
                format!(
                    "setol: the Gauss-Newton step is ≤ {:e} standard errors",
                    self.opts.setol
                ),
            )
        })
    }

    /// The step h solving (H + μD) h = −g, μ raised until the system is
    /// positive definite (it is unless H is singular and μ tiny); none if
    /// no damping makes it so.
    fn damped_step(&mut self, cur: &Normal) -> Option<Vec<f64>> {
        let m = cur.g.len();
        let minus_g: Vec<f64> = cur.g.iter().map(|v| -v).collect();
        for _ in 0..80 {
            let mut a = cur.h.clone();
            for k in 0..m {
                a[k * m + k] += self.mu * self.d[k];
            }
            if let Some(h) = cholesky_solve(&a, &minus_g) {
                return Some(h);
            }
            self.mu *= self.nu;
            self.nu *= 2.0;
        }
        None
    }

    /// The stopping tests after an iteration at `cur` (Gauss–Newton step
    /// `distance` standard errors, largest gradient cosine `cosine`), in
    /// order: stationary, ftol (`small_reduction`), xtol (`small_step`),
    /// diverged (`q`), damping run away, no progress. ftol, xtol and the
    /// last two converge only within [`FLOOR_DISTANCE`] of the optimum.
    fn stop_after(
        &self,
        cur: &Normal,
        distance: f64,
        cosine: f64,
        small_reduction: bool,
        small_step: bool,
        q: &[f64],
    ) -> Option<(bool, String)> {
        let stationary_or_stalled = |test: &str| {
            if distance <= FLOOR_DISTANCE {
                (true, test.to_owned())
            } else {
                (
                    false,
                    format!(
                        "stalled: {test} at a point that is not a minimum (the Gauss-Newton \
                         step is {distance:.2e} standard errors, largest gradient cosine \
                         {cosine:.2e})"
                    ),
                )
            }
        };
        if let Some(s) = self.stationary(cur, distance) {
            Some(s)
        } else if small_reduction {
            Some(stationary_or_stalled(&format!(
                "ftol: the cost fell by ≤ {:e} relative",
                self.opts.ftol
            )))
        } else if small_step {
            Some(stationary_or_stalled(&format!(
                "xtol: the step is ≤ {:e} of the parameters",
                self.opts.xtol
            )))
        } else if q.iter().any(|v| v.abs() > 1e10) {
            Some((
                false,
                "diverged: the parameters ran away from the start (> 1e10 scale units)".into(),
            ))
        } else if self.mu > 1e30 {
            Some(stationary_or_stalled(
                "every step rejected (the damping ran away)",
            ))
        } else if self.history.len() > PROGRESS_WINDOW {
            let before = self.history[self.history.len() - 1 - PROGRESS_WINDOW];
            (before - cur.cost <= 1e-7 * cur.cost.abs()).then(|| {
                stationary_or_stalled(&format!(
                    "no progress: the cost fell by < 1e-7 relative over {PROGRESS_WINDOW} iterations"
                ))
            })
        } else {
            None
        }
    }
}

impl<'a> Solver<Lsq<'a>, St> for LevenbergMarquardt {
    fn name(&self) -> &str {
        "Levenberg-Marquardt"
    }

    fn init(
        &mut self,
        problem: &mut Problem<Lsq<'a>>,
        state: St,
    ) -> Result<(St, Option<KV>), ArgminError> {
        let q = state
            .get_param()
            .cloned()
            .ok_or_else(|| ArgminError::msg("no starting point"))?;
        let Some(n) = Self::eval(problem, &q)? else {
            return Err(ArgminError::msg(
                "the model is not finite at this start (a residual or a derivative is NaN or ±inf)",
            ));
        };
        self.update_d(&n);
        self.dof = problem
            .problem
            .as_ref()
            .map_or(1.0, |p| (p.x.len() as f64 - q.len() as f64).max(1.0));
        self.stop = self.stationary(&n, gn_distance(&n, self.dof));
        let cost = n.cost;
        self.history.push(cost);
        self.current = Some(n);
        Ok((state.param(q).cost(cost), None))
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<Lsq<'a>>,
        state: St,
    ) -> Result<(St, Option<KV>), ArgminError> {
        let cur = self.current.clone().expect("init ran");
        let q = state.get_param().cloned().expect("init set the parameters");
        let m = q.len();
        let Some(h) = self.damped_step(&cur) else {
            self.stop = Some((false, "stalled: no damping makes the step defined".into()));
            return Ok((state, None));
        };
        let dh: f64 = (0..m).map(|k| self.d[k] * h[k] * h[k]).sum();
        let gh: f64 = (0..m).map(|k| cur.g[k] * h[k]).sum();
        // L(0) − L(h) = ½ hᵀ(μDh − g).
        let predicted = 0.5 * (self.mu * dh - gh);
        let trial: Vec<f64> = q.iter().zip(&h).map(|(a, b)| a + b).collect();
        let next = Self::eval(problem, &trial)?;
        let rho = match &next {
            Some(n) if predicted > 0.0 => (cur.cost - n.cost) / predicted,
            _ => f64::NEG_INFINITY,
        };
        let step_norm = dh.sqrt();
        let q_norm = (0..m).map(|k| self.d[k] * q[k] * q[k]).sum::<f64>().sqrt();
        // A step whose predicted reduction is below the cost's rounding
        // (a few ulps) is accepted unless it raises the cost beyond that:
        // the gradient, not the cost, then says how far the optimum is.
        let negligible = predicted <= 1e-14 * cur.cost
            && next
                .as_ref()
                .is_some_and(|n| n.cost <= cur.cost * (1.0 + 1e-14));
        let accepted = rho > 1e-4 || negligible;
        let mut state = state;
        let mut small_reduction = false;
        if accepted {
            let n = next.expect("accepted steps are finite");
            let actual_rel = (cur.cost - n.cost) / cur.cost;
            let predicted_rel = predicted / cur.cost;
            small_reduction = actual_rel <= self.opts.ftol
                && predicted_rel <= self.opts.ftol
                && (rho <= 2.0 || negligible);
            if rho > 1e-4 {
                self.mu *= (1.0 - (2.0 * rho - 1.0).powi(3)).max(1.0 / 3.0);
            }
            self.nu = 2.0;
            self.update_d(&n);
            state = state.param(trial.clone()).cost(n.cost);
            self.current = Some(n);
        } else {
            self.mu *= self.nu;
            self.nu *= 2.0;
        }
        let cur = self.current.as_ref().expect("set");
        self.history.push(cur.cost);
        let cosine = max_cosine(cur);
        let distance = gn_distance(cur, self.dof);
        if self.trace {
            eprintln!(
                "chain-fit trace: iter {} cost {:.9e} cos {cosine:.3e} gn-step {distance:.3e} SE \
                 mu {:.3e} rho {rho:.3e} {}",
                state.get_iter() + 1,
                cur.cost,
                self.mu,
                if accepted { "accepted" } else { "rejected" }
            );
        }
        let small_step = step_norm <= self.opts.xtol * (q_norm + self.opts.xtol);
        let q_now = state.get_param().expect("set");
        self.stop = self.stop_after(cur, distance, cosine, small_reduction, small_step, q_now);
        Ok((state, None))
    }

    fn terminate(&mut self, _state: &St) -> TerminationStatus {
        match &self.stop {
            None => TerminationStatus::NotTerminated,
            Some((true, _)) => TerminationStatus::Terminated(TerminationReason::SolverConverged),
            Some((false, why)) => {
                TerminationStatus::Terminated(TerminationReason::SolverExit(why.clone()))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_a_known_system() {
        let a = [4.0, 2.0, 0.6, 2.0, 2.0, 0.5, 0.6, 0.5, 3.0];
        let b = [1.0, -2.0, 0.5];
        let h = cholesky_solve(&a, &b).unwrap();
        for i in 0..3 {
            let s: f64 = (0..3).map(|k| a[i * 3 + k] * h[k]).sum();
            assert!((s - b[i]).abs() < 1e-14, "{s} vs {}", b[i]);
        }
        assert!(cholesky_solve(&[1.0, 1.0, 1.0, 1.0], &[1.0, 1.0]).is_none());
    }
}
