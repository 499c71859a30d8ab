//! Least squares in closed form for the models that are a straight line in
//! their fit space (`line`; `powerlaw` in log space): y = a + b·x solved
//! from the centred normal equations, no iterations. The Levenberg–
//! Marquardt solver stops within 1e-6 standard errors of the optimum
//! (`setol`), which on such a fit left the parameters up to 2·10⁻⁷
//! relative from the exact solution; here they are the exact solution to
//! rounding (what `scipy.stats.linregress` computes, to 1e-12 relative,
//! `tests/closed_form.rs`).
//!
//! With weights W_i = w_i² (w = 1/err): x̄ = ΣWx/ΣW, ȳ = ΣWy/ΣW,
//! Sxx = ΣW(x − x̄)², Sxy = ΣW(x − x̄)(y − ȳ); b = Sxy/Sxx, a = ȳ − b·x̄.
//! Centring first keeps Sxx accurate when x sits far from 0 (x = 10⁶ + a
//! few units loses nothing), where the raw sums Σx² − (Σx)²/n cancel. The
//! inverse of the normal matrix JᵀWJ, in the same centred terms, is
//! [[1/ΣW + x̄²/Sxx, −x̄/Sxx], [−x̄/Sxx, 1/Sxx]]; the covariance is that
//! times s² (or as it stands for a weighted fit), as for every model.

/// A straight-line solution: the parameters (intercept, slope) and the
/// inverse of the normal matrix JᵀWJ (rows and columns in that order).
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedForm {
    /// Intercept and slope.
    pub params: Vec<f64>,
    /// (JᵀWJ)⁻¹, rows and columns in the parameters' order.
    pub inverse_normal: Vec<Vec<f64>>,
}

/// How a closed-form solution reports its one "start".
pub const CLOSED_FORM_START: &str = "closed-form";

/// What the result's `solver.termination` says for a closed-form solution.
pub const CLOSED_FORM_TERMINATION: &str =
    "closed form: the centred normal equations of a straight line (no iterations)";

/// Compensated (Neumaier) sum: the closed form's sums carry no more than
/// a rounding or two whatever the number of points.
fn sum(values: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut c) = (0.0f64, 0.0f64);
    for v in values {
        let t = s + v;
        c += if s.abs() >= v.abs() {
            (s - t) + v
        } else {
            (v - t) + s
        };
        s = t;
    }
    s + c
}

/// The least-squares line through (x, y), weighted by w² when `w` (1/err)
/// is given. `None` when x has no spread (Sxx = 0) or a sum is not finite:
/// the caller's checks refuse such data first, the solver's error stands.
pub fn straight_line(x: &[f64], y: &[f64], w: Option<&[f64]>) -> Option<ClosedForm> {
    let n = x.len().min(y.len());
    let weight = |i: usize| w.map_or(1.0, |w| w[i] * w[i]);
    let sw = sum((0..n).map(weight));
    let xm = sum((0..n).map(|i| weight(i) * x[i])) / sw;
    let ym = sum((0..n).map(|i| weight(i) * y[i])) / sw;
    let sxx = sum((0..n).map(|i| weight(i) * (x[i] - xm) * (x[i] - xm)));
    let sxy = sum((0..n).map(|i| weight(i) * (x[i] - xm) * (y[i] - ym)));
    if !(sxx > 0.0 && sxx.is_finite() && sxy.is_finite() && sw > 0.0) {
        return None;
    }
    let b = sxy / sxx;
    let a = ym - b * xm;
    let inverse_normal = vec![
        vec![1.0 / sw + xm * xm / sxx, -xm / sxx],
        vec![-xm / sxx, 1.0 / sxx],
    ];
    (a.is_finite() && b.is_finite()).then(|| ClosedForm {
        params: vec![a, b],
        inverse_normal,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Through three points by hand: x = 0, 1, 2; y = 1, 2, 4: x̄ = 1,
    /// ȳ = 7/3, Sxx = 2, Sxy = 3, so b = 3/2, a = 7/3 − 3/2 = 5/6; the
    /// inverse normal matrix [[1/3 + 1/2, −1/2], [−1/2, 1/2]].
    #[test]
    fn a_line_by_hand() {
        let c = straight_line(&[0.0, 1.0, 2.0], &[1.0, 2.0, 4.0], None).unwrap();
        assert_eq!(c.params[1], 1.5);
        assert!((c.params[0] - 5.0 / 6.0).abs() < 1e-15);
        assert!((c.inverse_normal[0][0] - 5.0 / 6.0).abs() < 1e-15);
        assert_eq!(c.inverse_normal[0][1], -0.5);
        assert_eq!(c.inverse_normal[1][1], 0.5);
        // Weights: the third point counted four times (w = 2) is the same
        // line as the points 0, 1, 2, 2, 2, 2 unweighted.
        let weighted =
            straight_line(&[0.0, 1.0, 2.0], &[1.0, 2.0, 4.0], Some(&[1.0, 1.0, 2.0])).unwrap();
        let repeated = straight_line(
            &[0.0, 1.0, 2.0, 2.0, 2.0, 2.0],
            &[1.0, 2.0, 4.0, 4.0, 4.0, 4.0],
            None,
        )
        .unwrap();
        for k in 0..2 {
            assert!((weighted.params[k] - repeated.params[k]).abs() < 1e-14);
        }
        // No spread in x: no line.
        assert!(straight_line(&[1.0, 1.0], &[1.0, 2.0], None).is_none());
    }
}
