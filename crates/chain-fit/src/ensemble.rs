//! Fits of ensembles: an input with a `member` column (K realisations of
//! one system, rows sorted by x then member, docs/analyses.md
//! "Ensembles") is fitted through its ensemble mean over the members at
//! every x, and the parameters' uncertainties come from the members'
//! scatter by a delete-one-member jackknife.
//!
//! Why the jackknife (and not a bootstrap over members): it is
//! deterministic (the same input gives the same errors, bit for bit), it
//! costs exactly K refits, each started at the full fit's optimum (a few
//! iterations), it has no resampling noise to add to an error estimated
//! from 32 members, and for the mean's linear part it is exact: for a
//! parameter that is a linear function of the mean series, the jackknife
//! variance (K−1)/K Σ (θ₍ₖ₎ − θ̄)² is the textbook s²/K of the members'
//! own estimates. The members are independent realisations, so their
//! scatter includes the correlation of each member's residuals in time,
//! which the classical s²(JᵀJ)⁻¹ ignores.
//!
//! ```
//! use chain_fit::Members;
//! use chain_fit::Data;
//!
//! // Two members at t = 0, 10: the mean is the fitted series.
//! let m = Members::from_columns("in", &[0.0, 0.0, 10.0, 10.0], &[1.0, 3.0, 2.0, 4.0],
//!     &[0, 1, 0, 1], "t_us").unwrap();
//! assert_eq!(m.len(), 2);
//! assert_eq!(m.mean().y, vec![2.0, 3.0]);
//! assert_eq!(m.leave_out(0).y, vec![3.0, 4.0]);
//! # let _: Data = m.mean();
//! ```

use crate::data::Data;
use crate::error::{Error, Result};
use crate::fit::{Curve, FitOptions, fit, fit_starting, fit_with_curve};
use crate::model::{Model, Start};
use crate::result::{CLASSICAL_NOTE, FitResult, Refits, StderrKind, Uncertainty};
use crate::table::Table;

/// What the errors of an ensemble fit mean.
pub const JACKKNIFE_NOTE: &str = "the fit is of the ensemble mean over the members at every x; \
    stderr (stderr_kind members-jackknife) = delete-one-member jackknife, \
    sqrt((K−1)/K Σ (θ₍ₖ₎ − θ̄)²) over the K refits of the mean without member k (each from the \
    full fit's optimum): the members' scatter, honest for correlated residuals; \
    stderr_classical = sqrt(diag(s²(JᵀJ)⁻¹)) of the mean series, which assumes independent \
    residuals of equal variance (optimistic for a chaotic run)";

/// What the errors of a fit of one member mean.
pub const ONE_MEMBER_NOTE: &str = "one member: no jackknife (the members' scatter needs at \
    least two); stderr = classical sqrt(diag(s²(JᵀJ)⁻¹)), which assumes \
    independent residuals of equal variance (optimistic for a chaotic run)";

/// One fit of `rows` of `table`: the series itself, or for an input with a
/// `member` column the ensemble mean with the jackknife over the members
/// ([`fit_members`]). `err` names the column of y's errors (a weighted fit;
/// refused for a table of several members).
#[allow(clippy::too_many_arguments)]
pub fn fit_rows(
    model: &dyn Model,
    table: &Table,
    x: &str,
    y: &str,
    err: Option<&str>,
    rows: &[usize],
    opts: &FitOptions,
    want_curve: bool,
) -> Result<(FitResult, Option<Curve>)> {
    let members = Members::from_table(table, x, y, rows)?;
    if let (Some(e), Some(m)) = (err, &members)
        && m.len() > 1
    {
        return Err(Error::Usage(format!(
            "--err {e}: {} has {} members; an ensemble is fitted through its members' \
             mean with jackknife errors, not weighted",
            table.input,
            m.len()
        )));
    }
    match members.filter(|_| err.is_none()) {
        Some(m) => fit_members(model, &m, x, y, opts, want_curve),
        None => {
            let data = table.data_with_err(x, y, err, rows)?;
            if want_curve {
                let (r, c) = fit_with_curve(model, &data, x, y, opts)?;
                Ok((r, Some(c)))
            } else {
                Ok((fit(model, &data, x, y, opts)?, None))
            }
        }
    }
}

/// The fit of the members' mean series, with `stderr` from the
/// delete-one-member jackknife (K ≥ 2; one member: the classical one, and
/// the result says why). A leave-one-out refit that fails or does not
/// converge leaves the jackknife out (`stderr` classical, its kind says so)
/// with a warning: an error from a subset of the members would understate
/// the scatter.
pub fn fit_members(
    model: &dyn Model,
    members: &Members,
    x: &str,
    y: &str,
    opts: &FitOptions,
    want_curve: bool,
) -> Result<(FitResult, Option<Curve>)> {
    let data = members.mean();
    let (mut result, curve) = if want_curve {
        let (r, c) = fit_with_curve(model, &data, x, y, opts)?;
        (r, Some(c))
    } else {
        (fit(model, &data, x, y, opts)?, None)
    };
    let k = members.len();
    if k < 2 {
        result.uncertainty = Uncertainty {
            method: "classical".into(),
            members: Some(k as u32),
            note: ONE_MEMBER_NOTE.into(),
            ..Uncertainty::classical()
        };
        return Ok((result, curve));
    }
    let refits = LeaveOneOut::refit(model, members, x, y, opts, &result);
    let mut uncertainty = Uncertainty {
        method: "jackknife".into(),
        members: Some(k as u32),
        refits: Some(Refits {
            count: k as u32,
            converged: refits.converged,
            iterations: refits.iterations,
        }),
        note: JACKKNIFE_NOTE.into(),
        ..Uncertainty::classical()
    };
    if !refits.failed.is_empty() {
        result.warnings.push(format!(
            "no jackknife (stderr classical): {} of the {k} leave-one-member-out refits failed \
             or did not converge ({})",
            refits.failed.len(),
            chain_io::clip(&refits.failed.join("; "))
        ));
        uncertainty.method = "classical".into();
        uncertainty.note = CLASSICAL_NOTE.into();
        result.uncertainty = uncertainty;
        return Ok((result, curve));
    }
    uncertainty.covariance_members = Some(refits.apply(&mut result));
    result.uncertainty = uncertainty;
    Ok((result, curve))
}

/// The delete-one-member refits of a fit: each refit's parameters and
/// derived quantities (in the fit's order), and how the refits went.
struct LeaveOneOut {
    /// The parameters' names, in the fit's order.
    names: Vec<String>,
    /// The derived quantities' names, in the fit's order.
    derived: Vec<String>,
    /// One row per refit that returned: its parameters.
    theta: Vec<Vec<f64>>,
    /// Likewise its derived quantities (NaN where one is undefined).
    theta_derived: Vec<Vec<f64>>,
    converged: u32,
    iterations: u64,
    /// "member M: why" for each refit that failed or did not converge.
    failed: Vec<String>,
}

impl LeaveOneOut {
    /// Refits the mean of all members but one, for each member in turn,
    /// starting from the full fit's optimum (`full`).
    fn refit(
        model: &dyn Model,
        members: &Members,
        x: &str,
        y: &str,
        opts: &FitOptions,
        full: &FitResult,
    ) -> LeaveOneOut {
        let k = members.len();
        let names = full.parameter_order.clone();
        let derived: Vec<String> = full.derived.keys().cloned().collect();
        let optimum: Vec<f64> = names.iter().map(|n| full.parameters[n].value).collect();
        let start = Start::new("optimum", optimum);
        let mut out = LeaveOneOut {
            names,
            derived,
            theta: Vec::with_capacity(k),
            theta_derived: Vec::with_capacity(k),
            converged: 0,
            iterations: 0,
            failed: Vec::new(),
        };
        for i in 0..k {
            let starts = Some(vec![start.clone()]);
            match fit_starting(model, &members.leave_out(i), x, y, opts, starts) {
                Ok(r) => out.record(&r, members.ids[i]),
                Err(e) => out.failed.push(format!("member {}: {e}", members.ids[i])),
            }
        }
        out
    }

    /// Adds a refit that returned (leaving out member `id`).
    fn record(&mut self, r: &FitResult, id: u32) {
        self.iterations += r.solver.iterations;
        if r.solver.converged {
            self.converged += 1;
        } else {
            self.failed
                .push(format!("member {id}: {}", r.solver.termination));
        }
        self.theta.push(
            self.names
                .iter()
                .map(|n| r.parameters[n].value)
                .collect::<Vec<f64>>(),
        );
        self.theta_derived.push(
            self.derived
                .iter()
                .map(|n| r.derived.get(n).map_or(f64::NAN, |d| d.value))
                .collect::<Vec<f64>>(),
        );
    }

    /// Puts the jackknife errors on the fit's parameters and derived
    /// quantities; returns the parameters' jackknife covariance.
    fn apply(&self, result: &mut FitResult) -> Vec<Vec<f64>> {
        let cov = jackknife_covariance(&self.theta);
        for (a, n) in self.names.iter().enumerate() {
            if let Some(p) = result.parameters.get_mut(n) {
                p.stderr = cov[a][a].max(0.0).sqrt();
                p.stderr_kind = StderrKind::MembersJackknife;
            }
        }
        let cov_d = jackknife_covariance(&self.theta_derived);
        for (a, n) in self.derived.iter().enumerate() {
            if let Some(d) = result.derived.get_mut(n) {
                // A derived quantity undefined in some refit keeps its
                // classical error (its kind says so).
                let v = cov_d[a][a];
                if v.is_finite() {
                    d.stderr = Some(v.max(0.0).sqrt());
                    d.stderr_kind = StderrKind::MembersJackknife;
                }
            }
        }
        cov
    }
}

/// The ensemble's member column (`chain_io::tables`' spelling).
pub const MEMBER_COLUMN: &str = "member";

/// The members of an input's selected rows, one series each on the same x.
#[derive(Debug, Clone, PartialEq)]
pub struct Members {
    /// The input's name in messages.
    pub input: String,
    /// The member numbers, in the file's order.
    pub ids: Vec<u32>,
    /// The distinct x, increasing.
    pub x: Vec<f64>,
    /// `y[k][j]`: member `ids[k]` at `x[j]`.
    pub y: Vec<Vec<f64>>,
    /// Σ over members at every x (for the leave-one-out means).
    sum: Vec<f64>,
}

impl Members {
    /// The members of `rows` of `table` (x, y and `member`), `None` when
    /// the table has no member column.
    pub fn from_table(table: &Table, x: &str, y: &str, rows: &[usize]) -> Result<Option<Members>> {
        if table.loaded.column(MEMBER_COLUMN).is_none() {
            return Ok(None);
        }
        let data = table.data(x, y, rows)?;
        let ids = table.data(x, MEMBER_COLUMN, rows)?;
        let ids: Vec<u32> = ids
            .y
            .iter()
            .zip(&ids.rows)
            .map(|(&m, &row)| {
                if m >= 0.0 && m <= f64::from(u32::MAX) && m.fract() == 0.0 {
                    Ok(m as u32)
                } else {
                    Err(Error::column(
                        &table.input,
                        MEMBER_COLUMN,
                        format!("row {row}: {m} is not a member number"),
                    ))
                }
            })
            .collect::<Result<_>>()?;
        let mut m = Members::from_columns(&table.input, &data.x, &data.y, &ids, x)?;
        m.input = table.input.clone();
        Ok(Some(m))
    }

    /// The members from parallel columns, sorted by x then member: every x
    /// must hold the same members in the same order.
    pub fn from_columns(
        input: &str,
        x: &[f64],
        y: &[f64],
        member: &[u32],
        x_name: &str,
    ) -> Result<Members> {
        let bad = |row: usize, what: String| {
            Error::column(input, MEMBER_COLUMN, format!("row {row}: {what}"))
        };
        if x.is_empty() {
            return Err(Error::data(input, "no rows to fit".to_owned()));
        }
        // The first x's members.
        let k = x
            .iter()
            .take_while(|&&v| v.to_bits() == x[0].to_bits())
            .count();
        let ids: Vec<u32> = member[..k].to_vec();
        if !x.len().is_multiple_of(k) {
            return Err(bad(
                x.len() - 1,
                format!(
                    "{} rows are not whole sets of the {k} members at {x_name} = {}",
                    x.len(),
                    x[0]
                ),
            ));
        }
        let n = x.len() / k;
        let mut xs = Vec::with_capacity(n);
        let mut ys = vec![Vec::with_capacity(n); k];
        for j in 0..n {
            let x0 = x[j * k];
            if let Some(&prev) = xs.last()
                && x0.partial_cmp(&prev) != Some(std::cmp::Ordering::Greater)
            {
                return Err(Error::column(
                    input,
                    x_name,
                    format!(
                        "row {}: {x_name} = {x0} after {prev}; an ensemble table must be sorted \
                         by {x_name}, then member",
                        j * k
                    ),
                ));
            }
            for (kk, want) in ids.iter().enumerate() {
                let i = j * k + kk;
                if x[i].to_bits() != x0.to_bits() || member[i] != *want {
                    return Err(bad(
                        i,
                        format!(
                            "member {} at {x_name} = {}, expected member {want} at {x_name} = \
                             {x0} (every {x_name} must hold members {}..={} in order)",
                            member[i],
                            x[i],
                            ids[0],
                            ids[k - 1]
                        ),
                    ));
                }
                ys[kk].push(y[i]);
            }
            xs.push(x0);
        }
        let sum = (0..n).map(|j| ys.iter().map(|s| s[j]).sum()).collect();
        Ok(Members {
            input: input.to_owned(),
            ids,
            x: xs,
            y: ys,
            sum,
        })
    }

    /// K.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// Whether there are no members.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// The ensemble mean at every x.
    pub fn mean(&self) -> Data {
        let k = self.len() as f64;
        Data::new(
            self.input.clone(),
            self.x.clone(),
            self.sum.iter().map(|s| s / k).collect(),
        )
    }

    /// The mean of every member but the `k`-th (index into `ids`).
    pub fn leave_out(&self, k: usize) -> Data {
        let rest = (self.len() - 1) as f64;
        Data::new(
            self.input.clone(),
            self.x.clone(),
            self.sum
                .iter()
                .zip(&self.y[k])
                .map(|(s, v)| (s - v) / rest)
                .collect(),
        )
    }
}

/// The delete-one jackknife of K estimates `theta[k][a]` (one row per
/// left-out member): the covariance (K−1)/K Σₖ (θ₍ₖ₎ − θ̄)(θ₍ₖ₎ − θ̄)ᵀ.
pub fn jackknife_covariance(theta: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let k = theta.len();
    let m = theta.first().map_or(0, Vec::len);
    if k < 2 {
        return vec![vec![f64::NAN; m]; m];
    }
    let mean: Vec<f64> = (0..m)
        .map(|a| theta.iter().map(|t| t[a]).sum::<f64>() / k as f64)
        .collect();
    let f = (k - 1) as f64 / k as f64;
    (0..m)
        .map(|a| {
            (0..m)
                .map(|b| {
                    f * theta
                        .iter()
                        .map(|t| (t[a] - mean[a]) * (t[b] - mean[b]))
                        .sum::<f64>()
                })
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// For the mean itself (a linear estimate) the jackknife variance is
    /// exactly s²/K of the members.
    #[test]
    fn jackknife_of_the_mean_is_the_standard_error_of_the_mean() {
        let v = [1.0, 4.0, 2.0, 8.0, 5.0];
        let k = v.len() as f64;
        let mean = v.iter().sum::<f64>() / k;
        let s2 = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (k - 1.0);
        let loo: Vec<Vec<f64>> = (0..v.len())
            .map(|i| vec![(v.iter().sum::<f64>() - v[i]) / (k - 1.0)])
            .collect();
        let c = jackknife_covariance(&loo);
        assert!(
            (c[0][0] - s2 / k).abs() < 1e-12 * s2,
            "{} vs {}",
            c[0][0],
            s2 / k
        );
    }

    #[test]
    fn unsorted_or_ragged_members_are_errors_naming_the_row() {
        let e = Members::from_columns("f", &[0.0, 0.0, 1.0], &[1.0; 3], &[0, 1, 0], "t_us")
            .unwrap_err()
            .to_string();
        assert!(e.contains("f") && e.contains("member"), "{e}");
        let e = Members::from_columns("f", &[0.0, 0.0, 1.0, 1.0], &[1.0; 4], &[0, 1, 1, 0], "t_us")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("row 2") && e.contains("expected member 0"),
            "{e}"
        );
        let e = Members::from_columns("f", &[1.0, 1.0, 0.0, 0.0], &[1.0; 4], &[0, 1, 0, 1], "t_us")
            .unwrap_err()
            .to_string();
        assert!(e.contains("sorted"), "{e}");
    }
}
