//! Least squares: a Levenberg–Marquardt solver of our own behind argmin's
//! [`Solver`] trait.
//!
//! The cost is ½Σ r_i² with r_i = w_i (f(x_i; p) − y_i) / y_s (w_i = 1/err_i
//! for a weighted fit, else 1; y_s a typical |w y|, so that the cost is of
//! order one whatever the units). The solver works in scaled variables,
//! p = p_start + s ⊙ q (s: the model's typical size of each parameter).
//!
//! One iteration is one evaluation: the residuals, the cost, Jᵀr and JᵀJ at
//! the trial point, in one pass over the points ([`accumulate`]: the model
//! fills contiguous chunks of f and of the Jacobian's columns,
//! [`Model::eval_many`], and the sums are taken over the chunk). The step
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

use argmin::core::{
    Error as ArgminError, Executor, IterState, KV, Problem, Solver, State, TerminationReason,
    TerminationStatus,
};

use crate::data::Data;
use crate::model::{Model, Start};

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
    /// Solve large fits on binned points first ([`solve`]).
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

/// The largest Gauss–Newton step (in standard errors) at which a start
/// that cannot progress (ftol, xtol, no progress) counts as converged.
const FLOOR_DISTANCE: f64 = 1e-2;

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
    /// Iterations over every start.
    pub fn total_iterations(&self) -> u64 {
        self.starts.iter().map(|s| s.iterations).sum()
    }
    /// Evaluations over every start.
    pub fn total_evaluations(&self) -> u64 {
        self.starts.iter().map(|s| s.evaluations).sum()
    }
}

/// Points per chunk of [`accumulate`]: the model fills this many values of
/// f and of each Jacobian column at a time.
const CHUNK: usize = 256;

/// Sums over the points at one parameter vector, in physical parameters:
/// `rss` = Σ w²(f − y)², `g` = Σ w² (f − y) ∂f/∂p, `h` = Σ w² ∂f/∂p ∂f/∂pᵀ
/// (m × m, row-major).
#[derive(Debug, Clone, PartialEq)]
pub struct Sums {
    pub rss: f64,
    pub g: Vec<f64>,
    pub h: Vec<f64>,
}

/// Dot product with eight accumulators: lane j sums the products of the
/// elements i ≡ j (mod 8), the lanes are added pairwise, then the tail in
/// order. The order is fixed, so the result is the same on every machine:
/// on x86-64 the lanes are four SSE2 registers (SSE2 is part of the
/// x86-64 baseline), elsewhere eight scalars.
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let body = n - n % 8;
    let lanes = lanes8(&a[..body], &b[..body]);
    let mut s = ((lanes[0] + lanes[1]) + (lanes[2] + lanes[3]))
        + ((lanes[4] + lanes[5]) + (lanes[6] + lanes[7]));
    for (x, y) in a[body..].iter().zip(&b[body..]) {
        s += x * y;
    }
    s
}

/// The eight lane sums of [`dot`] over slices whose length is a multiple
/// of 8.
#[cfg(target_arch = "x86_64")]
#[inline]
fn lanes8(a: &[f64], b: &[f64]) -> [f64; 8] {
    use std::arch::x86_64::{_mm_add_pd, _mm_loadu_pd, _mm_mul_pd, _mm_setzero_pd, _mm_storeu_pd};
    debug_assert!(a.len() == b.len() && a.len().is_multiple_of(8));
    let mut out = [0.0f64; 8];
    // SAFETY: SSE2 is always present on x86-64; every load reads
    // a[i..i + 8] and b[i..i + 8] with i + 8 ≤ len, inside both slices; the
    // stores write the eight elements of `out`.
    unsafe {
        let (mut s0, mut s1, mut s2, mut s3) = (
            _mm_setzero_pd(),
            _mm_setzero_pd(),
            _mm_setzero_pd(),
            _mm_setzero_pd(),
        );
        let (pa, pb) = (a.as_ptr(), b.as_ptr());
        let mut i = 0;
        while i + 8 <= a.len() {
            s0 = _mm_add_pd(
                s0,
                _mm_mul_pd(_mm_loadu_pd(pa.add(i)), _mm_loadu_pd(pb.add(i))),
            );
            s1 = _mm_add_pd(
                s1,
                _mm_mul_pd(_mm_loadu_pd(pa.add(i + 2)), _mm_loadu_pd(pb.add(i + 2))),
            );
            s2 = _mm_add_pd(
                s2,
                _mm_mul_pd(_mm_loadu_pd(pa.add(i + 4)), _mm_loadu_pd(pb.add(i + 4))),
            );
            s3 = _mm_add_pd(
                s3,
                _mm_mul_pd(_mm_loadu_pd(pa.add(i + 6)), _mm_loadu_pd(pb.add(i + 6))),
            );
            i += 8;
        }
        let p = out.as_mut_ptr();
        _mm_storeu_pd(p, s0);
        _mm_storeu_pd(p.add(2), s1);
        _mm_storeu_pd(p.add(4), s2);
        _mm_storeu_pd(p.add(6), s3);
    }
    out
}

#[cfg(not(target_arch = "x86_64"))]
#[inline]
fn lanes8(a: &[f64], b: &[f64]) -> [f64; 8] {
    let mut acc = [0.0f64; 8];
    for (x, y) in a.chunks_exact(8).zip(b.chunks_exact(8)) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    acc
}

/// [`lanes8`] without SIMD (the reference the tests compare with).
#[cfg(test)]
fn lanes8_scalar(a: &[f64], b: &[f64]) -> [f64; 8] {
    let mut acc = [0.0f64; 8];
    for (x, y) in a.chunks_exact(8).zip(b.chunks_exact(8)) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    acc
}

/// One pass over the points: the residual sum of squares, Jᵀr and JᵀJ at
/// `p` (weighted by `w` = 1/err when given), and the fitted values into
/// `fitted` when asked. `None` when anything is not finite.
pub fn accumulate(
    model: &dyn Model,
    x: &[f64],
    y: &[f64],
    w: Option<&[f64]>,
    p: &[f64],
    mut fitted: Option<&mut [f64]>,
) -> Option<Sums> {
    let m = p.len();
    let mut sums = Sums {
        rss: 0.0,
        g: vec![0.0; m],
        h: vec![0.0; m * m],
    };
    let mut f = [0.0f64; CHUNK];
    let mut r = [0.0f64; CHUNK];
    let mut jac = vec![0.0f64; m * CHUNK];
    for start in (0..x.len()).step_by(CHUNK) {
        let end = (start + CHUNK).min(x.len());
        let len = end - start;
        let (xc, yc) = (&x[start..end], &y[start..end]);
        model.eval_many(xc, p, &mut f[..len], Some(&mut jac[..m * len]));
        if let Some(out) = fitted.as_deref_mut() {
            out[start..end].copy_from_slice(&f[..len]);
        }
        match w {
            None => {
                for i in 0..len {
                    r[i] = f[i] - yc[i];
                }
            }
            Some(w) => {
                let wc = &w[start..end];
                for i in 0..len {
                    r[i] = wc[i] * (f[i] - yc[i]);
                }
                for k in 0..m {
                    for (j, wi) in jac[k * len..(k + 1) * len].iter_mut().zip(wc) {
                        *j *= wi;
                    }
                }
            }
        }
        let r = &r[..len];
        sums.rss += dot(r, r);
        for a in 0..m {
            let ja = &jac[a * len..(a + 1) * len];
            sums.g[a] += dot(ja, r);
            for b in 0..=a {
                sums.h[a * m + b] += dot(ja, &jac[b * len..(b + 1) * len]);
            }
        }
    }
    for a in 0..m {
        for b in 0..a {
            sums.h[b * m + a] = sums.h[a * m + b];
        }
    }
    let finite = sums.rss.is_finite()
        && sums.g.iter().all(|v| v.is_finite())
        && sums.h.iter().all(|v| v.is_finite());
    finite.then_some(sums)
}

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
        // Solve (H + μD) h = −g, raising μ until the system is positive
        // definite (it is unless H is singular and μ tiny).
        let minus_g: Vec<f64> = cur.g.iter().map(|v| -v).collect();
        let mut step = None;
        for _ in 0..80 {
            let mut a = cur.h.clone();
            for k in 0..m {
                a[k * m + k] += self.mu * self.d[k];
            }
            if let Some(h) = cholesky_solve(&a, &minus_g) {
                step = Some(h);
                break;
            }
            self.mu *= self.nu;
            self.nu *= 2.0;
        }
        let Some(h) = step else {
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
        let q_now = state.get_param().expect("set");
        self.stop = if let Some(s) = self.stationary(cur, distance) {
            Some(s)
        } else if small_reduction {
            Some(stationary_or_stalled(&format!(
                "ftol: the cost fell by ≤ {:e} relative",
                self.opts.ftol
            )))
        } else if step_norm <= self.opts.xtol * (q_norm + self.opts.xtol) {
            Some(stationary_or_stalled(&format!(
                "xtol: the step is ≤ {:e} of the parameters",
                self.opts.xtol
            )))
        } else if q_now.iter().any(|v| v.abs() > 1e10) {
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
            if before - cur.cost <= 1e-7 * cur.cost.abs() {
                Some(stationary_or_stalled(&format!(
                    "no progress: the cost fell by < 1e-7 relative over {PROGRESS_WINDOW} iterations"
                )))
            } else {
                None
            }
        } else {
            None
        };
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
struct Run {
    params: Vec<f64>,
    cost: f64,
    converged: bool,
    outcome: String,
    termination: String,
    iterations: u64,
    evaluations: u64,
    /// (JᵀJ)/s² at the end in physical parameters (m × m): the metric in
    /// which a parameter difference is measured in standard errors.
    metric: Vec<f64>,
    /// The sums at the end point (what the statistics need).
    sums: Option<Sums>,
}

impl Run {
    /// The distance from `p` to this run's end point in its standard
    /// errors.
    fn distance(&self, p: &[f64]) -> f64 {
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

/// Levenberg–Marquardt on (x, y, w) from `start`.
fn run(
    model: &dyn Model,
    data: &Data,
    w: Option<&[f64]>,
    start: &[f64],
    opts: &SolverOptions,
) -> Run {
    let scale = scales_for(model, data, start);
    let y_scale = {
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
    };
    let problem = Lsq {
        model,
        x: &data.x,
        y: &data.y,
        w,
        p0: start.to_vec(),
        scale,
        y_scale,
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
    let termination = match reason {
        Some(TerminationReason::SolverExit(s)) => s.clone(),
        Some(TerminationReason::SolverConverged) => res
            .solver()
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

fn report(start: &Start, r: Run, coarse: Option<&Run>) -> StartReport {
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
    let coarse = if opts.coarse && data.len() > COARSE_ABOVE {
        coarsen(data, w, COARSE_BINS)
    } else {
        None
    };
    let coarse_opts = SolverOptions {
        gtol: opts.gtol.max(1e-6),
        setol: opts.setol.max(1e-2),
        ..*opts
    };
    let mut reports: Vec<StartReport> = Vec::new();
    // (index of the report, coarse run) of the starts refined so far.
    let mut refined: Vec<(usize, Run)> = Vec::new();
    for s in starts {
        let Some((cdata, cw)) = &coarse else {
            reports.push(solve_from(model, data, w, s, opts));
            continue;
        };
        let c = run(model, cdata, Some(cw), &s.params, &coarse_opts);
        if !c.converged {
            let full = run(model, data, w, &s.params, opts);
            reports.push(report(s, full, Some(&c)));
            continue;
        }
        let same = refined
            .iter()
            .find(|(_, r)| r.distance(&c.params) <= SAME_OPTIMUM);
        if let Some((j, _)) = same {
            let j = *j;
            let first = &reports[j];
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
                Some(&c),
            );
            r.same_as = Some(j);
            reports.push(r);
            continue;
        }
        let full = run(model, data, w, &c.params, opts);
        refined.push((reports.len(), c.clone()));
        reports.push(report(s, full, Some(&c)));
    }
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
    let Some(chosen) = best else {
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

    #[test]
    fn dot_matches_the_naive_sum_and_the_scalar_lanes_bit_for_bit() {
        for n in [0usize, 1, 7, 8, 11, 64, 257] {
            let a: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
            let b: Vec<f64> = (0..n).map(|i| 1.0 - (i as f64 * 0.11).cos()).collect();
            let naive: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            assert!((dot(&a, &b) - naive).abs() < 1e-12, "{n}");
            let body = n - n % 8;
            assert_eq!(
                lanes8(&a[..body], &b[..body]),
                lanes8_scalar(&a[..body], &b[..body])
            );
        }
    }
}
