//! One fit from points to a [`FitResult`]: select, envelope, check, solve
//! with argmin, then the statistics.

use std::collections::BTreeMap;

use crate::data::{Data, Range};
use crate::error::{Error, Result};
use crate::model::Model;
use crate::result::{
    DerivedValue, FitResult, FittedRange, ParamValue, Provenance, SCHEMA, SolverReport, Statistics,
};
use crate::solver::{self, SolverOptions};
use crate::stats::{Goodness, invert_spd, jtj};

/// How to fit, apart from the model.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FitOptions {
    /// Keep only points with x in this range.
    pub range: Range,
    /// Fit the windowed envelope (max y per window of this width in x
    /// units) instead of every point.
    pub envelope: Option<f64>,
    pub solver: SolverOptions,
}

/// The fitted points, for plotting a fit over its data: in the input's
/// units (`x`, `y`, `fitted`) and the fit-space residual y − f.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Curve {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub fitted: Vec<f64>,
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
    fit_with_curve(model, raw, x_column, y_column, opts).map(|(r, _)| r)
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
    let selected = raw.select(&opts.range);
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
            let mut s = selected.clone();
            s.sort_by_x();
            s.envelope(w)
        }
        None => selected,
    };
    let prepared = model.prepare(&points, x_column, y_column)?;
    let specs = model.params();
    let m = specs.len();
    let starts = model.starts(&prepared)?;
    let solver_err = |problem: String| Error::Solver {
        path: raw.input.clone().into(),
        model: model.name().to_owned(),
        problem,
    };
    let sol = solver::solve(model, &prepared, &starts, &opts.solver).map_err(solver_err)?;
    let mut p = sol.params.clone();
    model.canonical(&mut p);
    if p.iter().any(|v| !v.is_finite()) {
        return Err(solver_err(format!(
            "the solution is not finite ({p:?}); the data do not determine this model"
        )));
    }

    let mut rows = Vec::with_capacity(prepared.len());
    let mut fitted = Vec::with_capacity(prepared.len());
    let mut g = vec![0.0; m];
    for &x in &prepared.x {
        fitted.push(model.eval(x, &p));
        model.gradient(x, &p, &mut g);
        rows.push(g.clone());
    }
    let good = Goodness::new(&prepared.y, &fitted, m);
    let inv = invert_spd(&jtj(&rows)).ok_or_else(|| {
        solver_err(format!(
            "the parameters are not identifiable: JᵀJ is singular at the solution {}",
            fmt_params(
                &specs.iter().map(|s| s.name.clone()).collect::<Vec<_>>(),
                &p
            )
        ))
    })?;
    let s2 = good.residual_variance();
    let cov: Vec<Vec<f64>> = inv
        .iter()
        .map(|r| r.iter().map(|v| v * s2).collect())
        .collect();
    let se: Vec<f64> = (0..m).map(|k| cov[k][k].max(0.0).sqrt()).collect();

    let mut parameters = BTreeMap::new();
    for (k, spec) in specs.iter().enumerate() {
        parameters.insert(
            spec.name.clone(),
            ParamValue {
                value: p[k],
                stderr: se[k],
                unit: spec.unit.clone(),
                description: spec.description.clone(),
            },
        );
    }
    let derived = model
        .derived(&p, &cov)
        .into_iter()
        .map(|d| {
            (
                d.name,
                DerivedValue {
                    value: d.value,
                    stderr: d.stderr.filter(|v| v.is_finite()),
                    unit: d.unit,
                    description: d.description,
                },
            )
        })
        .collect();
    let mut warnings = model.warnings(&prepared, &p, &se);
    if !sol.converged {
        warnings.push(format!("the solver did not converge: {}", sol.termination));
    }
    let (x_first, x_last) = points
        .x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let names: Vec<String> = specs.iter().map(|s| s.name.clone()).collect();
    // The points as given, in the prepared (x-sorted) order: every
    // prepare() sorts stably by a monotone map of x, so sorting the input
    // points by x gives the same order (no round trip through log10).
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
    let curve = Curve {
        x: cx,
        y: cy,
        fitted: fitted.iter().map(|&f| model.to_input(f, false)).collect(),
        residual: prepared.y.iter().zip(&fitted).map(|(y, f)| y - f).collect(),
    };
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
        covariance: cov,
        derived,
        statistics: Statistics {
            n_points: good.n,
            n_parameters: m,
            dof: good.dof(),
            rss: good.rss,
            tss: good.tss,
            r_squared: good.r_squared(),
            residual_std: good.residual_std(),
        },
        range: FittedRange {
            requested_lo: opts.range.lo,
            requested_hi: opts.range.hi,
            x_first,
            x_last,
            n_selected,
            envelope_width: opts.envelope,
        },
        solver: SolverReport {
            method: "argmin 0.11 TrustRegion with the Steihaug subproblem on the Gauss-Newton \
                     model (Hessian JᵀJ), scaled variables"
                .into(),
            status: if sol.converged {
                "converged".into()
            } else {
                "not-converged".into()
            },
            converged: sol.converged,
            termination: sol.termination.clone(),
            iterations: sol.iterations,
            cost_evaluations: sol.cost_evaluations,
            starts_tried: starts.len(),
            start: names
                .iter()
                .cloned()
                .zip(sol.start.iter().copied())
                .collect(),
        },
        settings: model.settings(),
        warnings,
        provenance: Provenance::default(),
    };
    Ok((result, curve))
}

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
