//! The tail of the running κ(t) (Eq. (6), the mean of σ_K over windows
//! 1..m): κ(t) = κ∞ + A·t^(−b), fitted over the late part of a
//! `chain-analyze fluctuation` table (x = `t_end_us`, y = `kappa`). The
//! paper's κ ∼ 1/t is b = 1: the running mean approaching its plateau κ∞
//! as the early windows' weight falls off as 1/t.
//!
//! Successive points of a running mean are strongly correlated, so the
//! classical standard errors mean little here; a table of several members
//! is fitted through the members' mean with the jackknife over members
//! (its `stderr`, [`crate::fit_members`]).
//!
//! Start: b profiled: for each b, κ∞ and A by linear least squares on
//! (1, t^(−b)); the profile RSS(b) is scanned on 81 log-spaced b from
//! 0.01 to 10 and its minimum refined by golden section. A minimum at
//! either end of the scan means the tail is not identifiable over the
//! fitted range (b → 0: κ(t) drifts like log t with no plateau in sight;
//! b → ∞: no tail): an error saying so, instead of a solver crawling
//! along the valley.

use chain_io::tables::fluctuation;

use crate::data::Data;
use crate::error::{Error, Result};
use crate::model::{Model, ParamSpec, Start};

/// x = the window's end t_m + τ, y = the running mean κ of Eq. (6).
pub const DEFAULT_COLUMNS: (&str, &str) = (fluctuation::col::t_end_us, fluctuation::col::kappa);

/// The part of the run fitted by default: t ≥ this fraction of the last t.
pub const DEFAULT_LATE_FRACTION: f64 = 0.1;

/// The scan of b for the start: `B_SCAN` log-spaced values over
/// [`B_LO`, `B_HI`].
const B_LO: f64 = 0.01;
const B_HI: f64 = 10.0;
const B_SCAN: usize = 81;

/// The κ(t) tail model.
#[derive(Debug, Clone, PartialEq)]
pub struct KappaTail {
    /// Points with x < this fraction of the largest x are not fitted.
    pub late_fraction: f64,
}

impl Default for KappaTail {
    fn default() -> Self {
        KappaTail {
            late_fraction: DEFAULT_LATE_FRACTION,
        }
    }
}

/// (κ∞, A, RSS) of the linear fit y = κ∞ + A·x^(−b).
fn profile(x: &[f64], y: &[f64], b: f64) -> Option<(f64, f64, f64)> {
    let n = x.len() as f64;
    let (mut su, mut suu, mut sy, mut suy) = (0.0, 0.0, 0.0, 0.0);
    for (&xi, &yi) in x.iter().zip(y) {
        let u = xi.powf(-b);
        su += u;
        suu += u * u;
        sy += yi;
        suy += u * yi;
    }
    let det = n * suu - su * su;
    if det.abs() <= 1e-300 * n * suu || !det.is_finite() {
        return None;
    }
    let a = (n * suy - su * sy) / det;
    let k = (sy - a * su) / n;
    let rss: f64 = x
        .iter()
        .zip(y)
        .map(|(&xi, &yi)| (yi - k - a * xi.powf(-b)).powi(2))
        .sum();
    rss.is_finite().then_some((k, a, rss))
}

impl Model for KappaTail {
    fn name(&self) -> &'static str {
        "kappa-tail"
    }
    fn formula(&self) -> String {
        "kappa = kappa_inf + a*t^(-b)".into()
    }
    fn fit_space(&self) -> &'static str {
        "linear"
    }
    fn legend(&self, r: &crate::result::FitResult) -> String {
        format!(
            "κ tail: κ∞ = {}, b = {}",
            r.value_with_error("kappa_inf"),
            r.value_with_error("b")
        )
    }
    fn params(&self) -> Vec<ParamSpec> {
        vec![
            ParamSpec {
                name: "kappa_inf".into(),
                unit: "1".into(),
                description: "the plateau κ∞ of the running κ(t)".into(),
            },
            ParamSpec {
                name: "a".into(),
                unit: "us^b".into(),
                description: "amplitude A of the tail A·t^(−b), t in µs".into(),
            },
            ParamSpec {
                name: "b".into(),
                unit: "1".into(),
                description: "tail exponent (the paper's κ ∼ 1/t: b = 1)".into(),
            },
        ]
    }
    fn prepare(&self, data: &Data, x_name: &str, y_name: &str) -> Result<Data> {
        data.check_finite(x_name, y_name)?;
        data.check_positive(x_name, true, "kappa-tail")?;
        if !(self.late_fraction >= 0.0 && self.late_fraction < 1.0) {
            return Err(Error::Usage(format!(
                "--late-fraction {}: must be in [0, 1)",
                self.late_fraction
            )));
        }
        let last = data.x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let keep: Vec<usize> = (0..data.len())
            .filter(|&i| data.x[i] >= self.late_fraction * last)
            .collect();
        let mut late = Data::new(
            data.input.clone(),
            keep.iter().map(|&i| data.x[i]).collect(),
            keep.iter().map(|&i| data.y[i]).collect(),
        );
        late.rows = keep.iter().map(|&i| data.rows[i]).collect();
        if let Some(e) = &data.err {
            late.err = Some(keep.iter().map(|&i| e[i]).collect());
        }
        super::line::checked(&late, x_name, y_name, 3, "kappa-tail")
    }
    fn eval(&self, x: f64, p: &[f64]) -> f64 {
        p[0] + p[1] * x.powf(-p[2])
    }
    fn gradient(&self, x: f64, p: &[f64], out: &mut [f64]) {
        let u = x.powf(-p[2]);
        out[0] = 1.0;
        out[1] = u;
        out[2] = -p[1] * u * x.ln();
    }
    fn eval_many(&self, x: &[f64], p: &[f64], f: &mut [f64], jac: Option<&mut [f64]>) {
        let n = x.len();
        match jac {
            None => {
                for (fi, &xi) in f.iter_mut().zip(x) {
                    *fi = p[0] + p[1] * xi.powf(-p[2]);
                }
            }
            Some(jac) => {
                let (j0, rest) = jac.split_at_mut(n);
                let (j1, j2) = rest.split_at_mut(n);
                for i in 0..n {
                    let l = x[i].ln();
                    let u = (-p[2] * l).exp();
                    f[i] = p[0] + p[1] * u;
                    j0[i] = 1.0;
                    j1[i] = u;
                    j2[i] = -p[1] * u * l;
                }
            }
        }
    }
    fn starts(&self, data: &Data) -> Result<Vec<Start>> {
        let rss = |b: f64| profile(&data.x, &data.y, b).map_or(f64::INFINITY, |(_, _, r)| r);
        let bs: Vec<f64> = (0..B_SCAN)
            .map(|i| B_LO * (B_HI / B_LO).powf(i as f64 / (B_SCAN - 1) as f64))
            .collect();
        let scan: Vec<f64> = bs.iter().map(|&b| rss(b)).collect();
        let best = (0..B_SCAN)
            .filter(|&i| scan[i].is_finite())
            .min_by(|&i, &j| scan[i].total_cmp(&scan[j]))
            .ok_or_else(|| {
                Error::data(
                    &data.input,
                    "kappa-tail: no start: t^(−b) is not finite on these points",
                )
            })?;
        if best == 0 || best == B_SCAN - 1 {
            return Err(Error::data(
                &data.input,
                format!(
                    "kappa-tail: not identifiable over t = {}..{} µs ({}, the edge of \
                     [{B_LO}, {B_HI}]); try a longer run or a later part (--late-fraction, --range)",
                    data.x[0],
                    data.x[data.len() - 1],
                    if best == 0 { "b → 0" } else { "b → ∞" }
                ),
            ));
        }
        // Golden section on log b between the neighbours of the best.
        let (mut lo, mut hi) = (bs[best - 1].ln(), bs[best + 1].ln());
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let (mut c, mut d) = (hi - g * (hi - lo), lo + g * (hi - lo));
        let (mut fc, mut fd) = (rss(c.exp()), rss(d.exp()));
        for _ in 0..40 {
            if fc < fd {
                hi = d;
                d = c;
                fd = fc;
                c = hi - g * (hi - lo);
                fc = rss(c.exp());
            } else {
                lo = c;
                c = d;
                fc = fd;
                d = lo + g * (hi - lo);
                fd = rss(d.exp());
            }
        }
        let b = (0.5 * (lo + hi)).exp();
        let (k, a, _) = profile(&data.x, &data.y, b).ok_or_else(|| {
            Error::data(&data.input, "kappa-tail: the profile start is not finite")
        })?;
        Ok(vec![Start::new("profile", vec![k, a, b])])
    }
    fn scales(&self, data: &Data, start: &[f64]) -> Vec<f64> {
        let ys = data
            .y
            .iter()
            .map(|y| y.abs())
            .fold(0.0, f64::max)
            .max(1e-300);
        // A: the size that makes the tail at the first point 1e-3 of y at
        // least.
        let a = start[1]
            .abs()
            .max(1e-3 * ys * data.x[0].powf(start[2]))
            .max(f64::MIN_POSITIVE);
        vec![ys, a, 0.1]
    }
    fn warnings(&self, _data: &Data, p: &[f64], se: &[f64]) -> Vec<String> {
        let mut w = Vec::new();
        if p[2] <= 0.0 {
            w.push(format!(
                "b = {} ≤ 0: κ(t) does not approach a plateau over the fitted range",
                p[2]
            ));
        }
        if se[2].is_finite() && se[2] > p[2].abs() {
            w.push("b is not determined (its standard error exceeds it)".into());
        }
        w
    }
    fn settings(&self) -> serde_json::Value {
        serde_json::json!({ "late_fraction": self.late_fraction })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_analytic_jacobian_matches_finite_differences() {
        let m = KappaTail::default();
        let p = [0.15, 40.0, 0.9];
        let x = [1.0e3, 5.0e4, 2.0e5];
        let mut f = [0.0; 3];
        let mut jac = [0.0; 9];
        m.eval_many(&x, &p, &mut f, Some(&mut jac));
        for (i, &xi) in x.iter().enumerate() {
            assert!((f[i] - m.eval(xi, &p)).abs() < 1e-15);
            for k in 0..3 {
                let h = 1e-6 * p[k].abs();
                let (mut up, mut dn) = (p, p);
                up[k] += h;
                dn[k] -= h;
                let fd = (m.eval(xi, &up) - m.eval(xi, &dn)) / (2.0 * h);
                let an = jac[k * 3 + i];
                assert!(
                    (fd - an).abs() <= 1e-6 * an.abs().max(1e-12),
                    "{k} {i}: {fd} {an}"
                );
            }
        }
    }
}
