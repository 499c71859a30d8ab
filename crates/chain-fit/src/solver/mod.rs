//! Least squares: a Levenberg–Marquardt solver of our own behind argmin's
//! [`Solver`](argmin::core::Solver) trait (`lm.rs`), the one pass over the
//! points that each of its iterations evaluates (`sums.rs`), large fits
//! solved on binned points first (`coarse.rs`), and the fit from several
//! starts, the best kept (`multistart.rs`: [`solve`]).
//!
//! The cost is ½Σ r_i² with r_i = w_i (f(x_i; p) − y_i) / y_s (w_i = 1/err_i
//! for a weighted fit, else 1; y_s a typical |w y|, so that the cost is of
//! order one whatever the units). The solver works in scaled variables,
//! p = p_start + s ⊙ q (s: the model's typical size of each parameter).
//!
//! One iteration is one evaluation: the residuals, the cost, Jᵀr and JᵀJ at
//! the trial point, in one pass over the points ([`accumulate`]: the model
//! fills contiguous chunks of f and of the Jacobian's columns,
//! [`Model::eval_many`](crate::model::Model::eval_many), and the sums are taken over the chunk). The step
//! solves (JᵀJ + μ·D) h = −Jᵀr with D the running maximum of diag(JᵀJ)
//! (Moré's scaling); μ follows Nielsen's update (×max(1/3, 1 − (2ρ − 1)³)
//! after an accepted step, ×ν with ν doubling after a rejected one), ρ the
//! ratio of the actual to the predicted reduction. Stopping tests, after
//! MINPACK:
//!
//! * **gtol**: every |cos| between a Jacobian column and r is ≤ `gtol`
//!   (1e-8): converged;
//! * **ftol**: an accepted step lowered the cost by ≤ `ftol` (1e-12)
//!   relative, and the model predicted no more: converged;
//! * **xtol**: the step is ≤ `xtol` (1e-12) relative to q in the D-norm:
//!   converged;
//! * an exact fit (cost ≤ 1e-28): converged.
//!
//! ftol and xtol mean "no further progress is possible"; they count as
//! convergence only near a stationary point (largest cosine ≤ 1e-5), else
//! the start has **stalled**. A start also stops early, not converged, when
//! it makes no progress (the cost fell by < 1e-7 relative over the last
//! [`PROGRESS_WINDOW`] iterations), when μ runs away (every step rejected),
//! or when the parameters **diverge** (|q| > 1e10 scale units): a bad start
//! costs a few dozen evaluations, not hundreds.

pub mod closed;
mod coarse;
mod lm;
mod multistart;
mod sums;

pub use closed::{ClosedForm, straight_line};
pub use multistart::solve;
pub use sums::{Sums, accumulate, dot};

/// Options of the least-squares solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverOptions {
    /// Most iterations (= evaluations after the first) per start.
    pub max_iters: u64,
    /// Converged when every |cos| between a Jacobian column and the
    /// residual vector is at most this (MINPACK's gtol).
    pub gtol: f64,
    /// Converged when an accepted step's actual and predicted relative
    /// reductions of the cost are at most this (MINPACK's ftol).
    pub ftol: f64,
    /// Converged when the step is at most this relative to q (D-norm;
    /// MINPACK's xtol).
    pub xtol: f64,
    /// Converged when the Gauss–Newton step is at most this many standard
    /// errors (the distance to the optimum that matters for the result).
    pub setol: f64,
    /// Solve large fits on binned points first (`solve`).
    pub coarse: bool,
}

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            max_iters: 500,
            gtol: 1e-10,
            ftol: 1e-18,
            xtol: 1e-15,
            setol: 1e-6,
            coarse: true,
        }
    }
}

/// The method as a result names it.
pub const METHOD: &str = "Levenberg-Marquardt (chain-fit's own, behind argmin 0.11's Solver \
                          trait): analytic Jacobian, one evaluation of r, Jᵀr and JᵀJ per \
                          iteration, Moré's scaling, Nielsen's damping, scaled variables";

/// Iterations over which a start must lower the cost by 1e-7 relative.
pub const PROGRESS_WINDOW: usize = 25;

/// How one start ended.
#[derive(Debug, Clone, PartialEq)]
pub struct StartReport {
    /// The start's name (`data`, `grid`, …; [`Start::name`]).
    pub name: String,
    /// Its parameter values.
    pub start: Vec<f64>,
    /// Where it ended (physical parameters; empty for an error).
    pub params: Vec<f64>,
    /// ½Σr² in scaled units (comparable between starts of one fit).
    pub cost: f64,
    pub converged: bool,
    /// `converged`, `stalled`, `diverged`, `max-iters` or `error`.
    pub outcome: String,
    /// The test that stopped it (`gtol`, `ftol`, …), or what went wrong.
    pub termination: String,
    /// Iterations: each one evaluation of r, Jᵀr and JᵀJ at a trial point.
    pub iterations: u64,
    /// Evaluations of r, Jᵀr and JᵀJ: the iterations plus the one at the
    /// start.
    pub evaluations: u64,
    /// The coarse stage on binned points, when there was one.
    pub coarse: Option<CoarseReport>,
    /// The earlier start whose refinement this one shares (same coarse
    /// optimum).
    pub same_as: Option<usize>,
    /// [`accumulate`]'s sums at `params` (none for an error or a shared
    /// refinement).
    pub sums: Option<Sums>,
}

/// How the coarse stage of a start (on binned points) ended.
#[derive(Debug, Clone, PartialEq)]
pub struct CoarseReport {
    pub outcome: String,
    pub iterations: u64,
    pub evaluations: u64,
}

/// What came out of a fit's solves: the chosen start's solution and every
/// start's report.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    pub params: Vec<f64>,
    /// ½Σ r² in scaled units.
    pub cost: f64,
    pub converged: bool,
    /// The chosen start's termination.
    pub termination: String,
    /// The chosen start's iterations.
    pub iterations: u64,
    /// The chosen start's evaluations.
    pub evaluations: u64,
    pub start: Vec<f64>,
    /// Index of the chosen start in `starts`.
    pub chosen: usize,
    /// [`accumulate`]'s sums at `params`, from the solver's last
    /// evaluation.
    pub sums: Option<Sums>,
    pub starts: Vec<StartReport>,
}

impl Solution {
    /// The report of a solution in closed form ([`closed`]): converged, no
    /// iterations, one "start" named `closed-form` at the solution.
    pub fn closed_form(params: Vec<f64>) -> Solution {
        let termination = closed::CLOSED_FORM_TERMINATION.to_owned();
        Solution {
            params: params.clone(),
            cost: f64::NAN,
            converged: true,
            termination: termination.clone(),
            iterations: 0,
            evaluations: 0,
            start: params.clone(),
            chosen: 0,
            sums: None,
            starts: vec![StartReport {
                name: closed::CLOSED_FORM_START.into(),
                start: params.clone(),
                params,
                cost: f64::NAN,
                converged: true,
                outcome: "converged".into(),
                termination,
                iterations: 0,
                evaluations: 0,
                coarse: None,
                same_as: None,
                sums: None,
            }],
        }
    }

    /// Iterations over every start.
    pub fn total_iterations(&self) -> u64 {
        self.starts.iter().map(|s| s.iterations).sum()
    }
    /// Evaluations over every start.
    pub fn total_evaluations(&self) -> u64 {
        self.starts.iter().map(|s| s.evaluations).sum()
    }
}
