//! One fit from points to a [`FitResult`]: select, envelope, check, solve
//! (Levenberg–Marquardt behind argmin, [`crate::solver`]), then the
//! statistics. A weighted fit (`Data::err`) minimises Σ((y − f)/err)² and
//! reports (JᵀWJ)⁻¹.

use std::borrow::Cow;
use std::collections::BTreeMap;

use crate::data::{Data, Range};
use crate::error::{Error, Result};
use crate::model::Model;
use crate::model::{ParamSpec, Start};
use crate::result::{
    CoarseStage, DerivedValue, FitResult, FittedRange, ParamValue, Provenance, SCHEMA,
    SolverReport, StartRecord, Statistics, StderrKind, Uncertainty,
};
use crate::solver::{self, ClosedForm, SolverOptions};
use crate::stats::{Goodness, invert_spd};

/// How to fit, apart from the model.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FitOptions {
    /// Keep only points with x in this range.
    pub range: Range,
    /// Fit the windowed envelope (max y per window of this width in x
    /// units) instead of every point.
    pub envelope: Option<f64>,
    /// The least-squares solver's settings.
    pub solver: SolverOptions,
}

/// The fitted points, for plotting a fit over its data: in the input's
/// units (`x`, `y`, `fitted`) and the fit-space residual y − f.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Curve {
    /// The fitted points' x.
    pub x: Vec<f64>,
    /// Their y.
    pub y: Vec<f64>,
    /// The model at each x.
    pub fitted: Vec<f64>,
    /// y − f in the fit's space.
    pub residual: Vec<f64>,
}

/// Fits `model` to `raw` (x in column `x_column`, y in `y_column`; the
/// names are for messages and units). Provenance is left empty for the
/// caller to fill.
pub fn fit(
    model: &dyn Model,
    raw: &Data,
    x_column: &str,
    y_column: &str,
    opts: &FitOptions,
) -> Result<FitResult> {
    fit_core(model, raw, x_column, y_column, opts, None, false).map(|(r, _)| r)
}

impl Curve {
    /// The column of the fitted values in a `--curve` table.
    pub const FITTED_COLUMN: &str = "fitted";
    /// The column of the fit-space residuals in a `--curve` table.
    pub const RESIDUAL_COLUMN: &str = "residual";
}

/// [`fit`], also returning the fitted points (sorted by x).
pub fn fit_with_curve(
    model: &dyn Model,
    raw: &Data,
    x_column: &str,
    y_column: &str,
    opts: &FitOptions,
) -> Result<(FitResult, Curve)> {
    fit_from(model, raw, x_column, y_column, opts, None)
}

/// [`fit`] from the given starts instead of the model's own (`None`: the
/// model's), without the fitted points.
pub fn fit_starting(
    model: &dyn Model,
    raw: &Data,
    x_column: &str,
    y_column: &str,
    opts: &FitOptions,
    starts: Option<Vec<Start>>,
) -> Result<FitResult> {
    fit_core(model, raw, x_column, y_column, opts, starts, false).map(|(r, _)| r)
}

/// The points a fit is made to: `raw` in the range, checked, through the
/// envelope if asked; and the number in the range.
fn points<'a>(
    raw: &'a Data,
    x_column: &str,
    y_column: &str,
    opts: &FitOptions,
) -> Result<(Cow<'a, Data>, usize)> {
    // Borrowed when every point is in the range (no copy of a large series).
    let selected: Cow<Data> = if opts.range == Range::default() {
        Cow::Borrowed(raw)
    } else {
        Cow::Owned(raw.select(&opts.range))
    };
    if selected.is_empty() {
        return Err(Error::data(
            &raw.input,
            format!(
                "no points with {x_column} in the range {} (the input has {} point(s){})",
                describe_range(&opts.range),
                raw.len(),
                span_text(raw)
            ),
        ));
    }
    selected.check_finite(x_column, y_column)?;
    let n_selected = selected.len();
    let points = match opts.envelope {
        Some(w) => {
            if !(w > 0.0 && w.is_finite()) {
                return Err(Error::Usage(format!(
                    "--envelope {w}: the window width must be a positive number (x units)"
                )));
            }
            let mut s = selected.into_owned();
            s.sort_by_x();
            Cow::Owned(s.envelope(w))
        }
        None => selected,
    };
    Ok((points, n_selected))
}

/// [`fit_with_curve`] from the given starts instead of the model's own
/// (`None`: the model's). A refit of a perturbed series (a jackknife)
/// starts from the full fit's optimum.
pub fn fit_from(
    model: &dyn Model,
    raw: &Data,
    x_column: &str,
    y_column: &str,
    opts: &FitOptions,
    starts: Option<Vec<Start>>,
) -> Result<(FitResult, Curve)> {
    fit_core(model, raw, x_column, y_column, opts, starts, true)
        .map(|(r, c)| (r, c.expect("asked for")))
}

/// The steps of a fit: the points, the solve, the covariance, the values
/// and the report, each below.
fn fit_core(
    model: &dyn Model,
    raw: &Data,
    x_column: &str,
    y_column: &str,
    opts: &FitOptions,
    starts: Option<Vec<Start>>,
    want_curve: bool,
) -> Result<(FitResult, Option<Curve>)> {
    let (points, n_selected) = points(raw, x_column, y_column, opts)?;
    let prepared = model.prepare(&points, x_column, y_column)?;
    let starts = match starts {
        Some(s) => s,
        None => model.starts(&prepared)?,
    };
    let solver_err = |problem: String| Error::Solver {
        path: raw.input.clone().into(),
        model: model.name().to_owned(),
        problem,
    };
    let specs = model.params();
    let names: Vec<String> = specs.iter().map(|s| s.name.clone()).collect();
    let weights: Option<Vec<f64>> = prepared
        .err
        .as_ref()
        .map(|e| e.iter().map(|e| 1.0 / e).collect());
    let w = weights.as_deref();
    // A straight line in the fit space is solved exactly; the solver (and
    // its starts) only for the rest.
    let closed = model.closed_form(&prepared, w);
    let (sol, p) =
        solved(model, &prepared, w, &starts, &opts.solver, closed.as_ref()).map_err(solver_err)?;
    let at =
        at_solution(model, &prepared, w, &sol, &p, want_curve, names.len()).map_err(solver_err)?;
    let inverse = closed.map(|c| c.inverse_normal);
    let errors =
        covariance(&at, inverse, prepared.err.is_some(), &names, &p).map_err(solver_err)?;
    let kind = errors.kind();
    let parameters = parameter_values(&specs, &p, &errors.se, kind);
    let derived = derived_values(model, &p, &errors.cov, &names, kind).map_err(solver_err)?;
    let mut warnings = model.warnings(&prepared, &p, &errors.se);
    if !sol.converged {
        warnings.push(format!("the solver did not converge: {}", sol.termination));
    }
    let curve = at
        .fitted
        .as_deref()
        .filter(|_| want_curve)
        .map(|fitted| fitted_curve(model, &points, &prepared, fitted));
    let result = FitResult {
        schema: SCHEMA.into(),
        model: model.name().into(),
        formula: model.formula(),
        fit_space: model.fit_space().into(),
        x_column: x_column.into(),
        y_column: y_column.into(),
        input: raw.input.clone(),
        selection: Vec::new(),
        parameter_order: names.clone(),
        parameters,
        covariance: errors.cov,
        derived,
        statistics: statistics(&at.good, names.len(), errors.chi_squared),
        range: fitted_range(opts, &points, n_selected),
        solver: solver_report(&sol, starts.len(), &names),
        uncertainty: errors.uncertainty,
        settings: model.settings(),
        warnings,
        provenance: Provenance::default(),
    };
    Ok((result, curve))
}

/// The solution of `model` on the prepared points `data` and its
/// parameters made canonical: the closed form where the model has one
/// (`closed`), else the best of the solver's runs from `starts`. An error
/// says why there is none.
fn solved(
    model: &dyn Model,
    data: &Data,
    w: Option<&[f64]>,
    starts: &[Start],
    opts: &SolverOptions,
    closed: Option<&ClosedForm>,
) -> std::result::Result<(solver::Solution, Vec<f64>), String> {
    let sol = match closed {
        Some(c) => solver::Solution::closed_form(c.params.clone()),
        None => solver::solve(model, data, w, starts, opts)?,
    };
    let mut p = sol.params.clone();
    model.canonical(&mut p);
    if p.iter().any(|v| !v.is_finite()) {
        return Err(format!(
            "the solution is not finite ({p:?}); the data do not determine this model"
        ));
    }
    Ok((sol, p))
}

/// The goodness of fit of `m` parameters, with χ² when the fit was weighted.
fn statistics(good: &Goodness, m: usize, chi_squared: Option<f64>) -> Statistics {
    let dof = good.dof();
    Statistics {
        n_points: good.n,
        n_parameters: m,
        dof,
        rss: good.rss,
        tss: good.tss,
        r_squared: good.r_squared(),
        residual_std: good.residual_std(),
        chi_squared,
        chi_squared_reduced: chi_squared.map(|c| c / dof as f64),
    }
}

/// The range asked for and the one the fitted points span.
fn fitted_range(opts: &FitOptions, points: &Data, n_selected: usize) -> FittedRange {
    let (x_first, x_last) = points
        .x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    FittedRange {
        requested_lo: opts.range.lo,
        requested_hi: opts.range.hi,
        x_first,
        x_last,
        n_selected,
        envelope_width: opts.envelope,
    }
}

/// The sums at the solution (JᵀWJ, RSS), the fitted values when they were
/// computed, and the goodness of fit.
struct AtSolution {
    sums: solver::Sums,
    fitted: Option<Vec<f64>>,
    good: Goodness,
}

/// [`AtSolution`] at `p`: the solver's last evaluation when it is at this
/// point and nothing more is needed, else one pass (which also gives the
/// fitted values).
fn at_solution(
    model: &dyn Model,
    prepared: &Data,
    w: Option<&[f64]>,
    sol: &solver::Solution,
    p: &[f64],
    want_curve: bool,
    m: usize,
) -> std::result::Result<AtSolution, String> {
    match &sol.sums {
        Some(s) if p == sol.params && w.is_none() && !want_curve => Ok(AtSolution {
            sums: s.clone(),
            fitted: None,
            good: Goodness::from_rss(&prepared.y, s.rss, m),
        }),
        _ => {
            let mut fitted = vec![0.0; prepared.len()];
            let sums = solver::accumulate(model, &prepared.x, &prepared.y, w, p, Some(&mut fitted))
                .ok_or_else(|| "the model is not finite at the solution".to_owned())?;
            let good = Goodness::new(&prepared.y, &fitted, m);
            Ok(AtSolution {
                sums,
                fitted: Some(fitted),
                good,
            })
        }
    }
}

/// The parameters' covariance, standard errors, what they mean, and χ²
/// (a weighted fit's).
struct Errors {
    cov: Vec<Vec<f64>>,
    se: Vec<f64>,
    uncertainty: Uncertainty,
    chi_squared: Option<f64>,
}

impl Errors {
    /// What these errors are, until a jackknife over members replaces them
    /// ([`crate::ensemble`]).
    fn kind(&self) -> StderrKind {
        if self.chi_squared.is_some() {
            StderrKind::Weights
        } else {
            StderrKind::Classical
        }
    }
}

/// (JᵀWJ)⁻¹: as it stands when errors were given (the errors taken as
/// exact), else scaled by the residual variance. `inverse`: (JᵀWJ)⁻¹ of a
/// closed-form solution, in centred terms; else JᵀWJ at the solution is
/// inverted.
fn covariance(
    at: &AtSolution,
    inverse: Option<Vec<Vec<f64>>>,
    weighted: bool,
    names: &[String],
    p: &[f64],
) -> std::result::Result<Errors, String> {
    let m = names.len();
    let inv = match inverse {
        Some(inv) => inv,
        None => {
            let jtj: Vec<Vec<f64>> = (0..m)
                .map(|a| at.sums.h[a * m..(a + 1) * m].to_vec())
                .collect();
            invert_spd(&jtj).ok_or_else(|| {
                format!(
                    "the parameters are not identifiable: JᵀJ is singular at the solution {}",
                    fmt_params(names, p)
                )
            })?
        }
    };
    let (cov_scale, uncertainty, chi_squared) = if weighted {
        (
            1.0,
            Uncertainty {
                method: "weights".into(),
                note: WEIGHTS_NOTE.into(),
                ..Uncertainty::classical()
            },
            Some(at.sums.rss),
        )
    } else {
        (at.good.residual_variance(), Uncertainty::classical(), None)
    };
    let cov: Vec<Vec<f64>> = inv
        .iter()
        .map(|r| r.iter().map(|v| v * cov_scale).collect())
        .collect();
    let se: Vec<f64> = (0..m).map(|k| cov[k][k].max(0.0).sqrt()).collect();
    Ok(Errors {
        cov,
        se,
        uncertainty,
        chi_squared,
    })
}

/// Each parameter's value and standard error, with its unit and meaning.
fn parameter_values(
    specs: &[ParamSpec],
    p: &[f64],
    se: &[f64],
    kind: StderrKind,
) -> BTreeMap<String, ParamValue> {
    specs
        .iter()
        .enumerate()
        .map(|(k, spec)| {
            (
                spec.name.clone(),
                ParamValue {
                    value: p[k],
                    stderr: se[k],
                    stderr_kind: kind,
                    stderr_classical: se[k],
                    unit: spec.unit.clone(),
                    description: spec.description.clone(),
                },
            )
        })
        .collect()
}

/// The model's derived quantities at `p`. One that is not a number is a
/// failed fit, not a result with a `null` in it.
fn derived_values(
    model: &dyn Model,
    p: &[f64],
    cov: &[Vec<f64>],
    names: &[String],
    kind: StderrKind,
) -> std::result::Result<BTreeMap<String, DerivedValue>, String> {
    let derived = model.derived(p, cov);
    if let Some(d) = derived.iter().find(|d| !d.value.is_finite()) {
        return Err(format!(
            "the derived {} is {} at the solution {}",
            d.name,
            d.value,
            fmt_params(names, p)
        ));
    }
    Ok(derived
        .into_iter()
        .map(|d| {
            let stderr = d.stderr.filter(|v| v.is_finite());
            (
                d.name,
                DerivedValue {
                    value: d.value,
                    stderr,
                    stderr_kind: kind,
                    stderr_classical: stderr,
                    unit: d.unit,
                    description: d.description,
                },
            )
        })
        .collect())
}

/// The fitted points in the input's units. The points as given, in the
/// prepared (x-sorted) order: every prepare() sorts stably by a monotone
/// map of x, so sorting the input points by x gives the same order (no
/// round trip through log10).
fn fitted_curve(model: &dyn Model, points: &Data, prepared: &Data, fitted: &[f64]) -> Curve {
    let mut sorted = points.clone();
    sorted.sort_by_x();
    let (cx, cy) = if sorted.rows == prepared.rows {
        (sorted.x, sorted.y)
    } else {
        (
            prepared
                .x
                .iter()
                .map(|&x| model.to_input(x, true))
                .collect(),
            prepared
                .y
                .iter()
                .map(|&y| model.to_input(y, false))
                .collect(),
        )
    };
    Curve {
        x: cx,
        y: cy,
        fitted: fitted.iter().map(|&f| model.to_input(f, false)).collect(),
        residual: prepared.y.iter().zip(fitted).map(|(y, f)| y - f).collect(),
    }
}

/// The solver's part of the result: the chosen start, the totals over
/// every start, and each start's record.
fn solver_report(sol: &solver::Solution, starts_tried: usize, names: &[String]) -> SolverReport {
    let named = |v: &[f64]| -> BTreeMap<String, f64> {
        names.iter().cloned().zip(v.iter().copied()).collect()
    };
    let starts = sol
        .starts
        .iter()
        .enumerate()
        .map(|(i, s)| StartRecord {
            name: s.name.clone(),
            start: named(&s.start),
            outcome: s.outcome.clone(),
            termination: s.termination.clone(),
            iterations: s.iterations,
            evaluations: s.evaluations,
            cost: s.cost.is_finite().then_some(s.cost),
            coarse: s.coarse.as_ref().map(|c| CoarseStage {
                outcome: c.outcome.clone(),
                iterations: c.iterations,
                evaluations: c.evaluations,
            }),
            chosen: i == sol.chosen,
        })
        .collect();
    SolverReport {
        method: solver::METHOD.into(),
        converged: sol.converged,
        termination: sol.termination.clone(),
        // Every start's together (on purpose: the chosen start's alone
        // hid the iterations the others spent); each start's are in
        // `starts`.
        iterations: sol.total_iterations(),
        cost_evaluations: sol.total_evaluations(),
        starts_tried,
        start: named(&sol.start),
        starts,
    }
}

/// What `stderr` of a weighted fit means.
pub const WEIGHTS_NOTE: &str = "a weighted fit: stderr = sqrt(diag((JᵀWJ)⁻¹)) with W = 1/err², the \
                                given errors taken as exact (not rescaled by χ²/dof)";

fn describe_range(r: &Range) -> String {
    let f = |v: Option<f64>| v.map(|v| v.to_string()).unwrap_or_default();
    format!("[{}:{}]", f(r.lo), f(r.hi))
}

fn span_text(d: &Data) -> String {
    if d.is_empty() {
        return String::new();
    }
    let (a, b) =
        d.x.iter()
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
    format!(", x from {a} to {b}")
}

fn fmt_params(names: &[String], p: &[f64]) -> String {
    names
        .iter()
        .zip(p)
        .map(|(n, v)| format!("{n} = {v:.6e}"))
        .collect::<Vec<_>>()
        .join(", ")
}
