//! Goodness of fit and parameter uncertainties.

// Matrix code indexes rows and columns by number on purpose.
#![allow(clippy::needless_range_loop)]

/// Inverts a symmetric positive-definite matrix (Cholesky after
/// equilibration by the diagonal). `None` if it is singular to working
/// precision (a relative pivot below `1e-13`).
pub fn invert_spd(a: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let n = a.len();
    let d: Vec<f64> = (0..n)
        .map(|i| {
            let v = a[i][i];
            if v > 0.0 && v.is_finite() {
                Some(1.0 / v.sqrt())
            } else {
                None
            }
        })
        .collect::<Option<_>>()?;
    // B = D A D has a unit diagonal.
    let b: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| a[i][j] * d[i] * d[j]).collect())
        .collect();
    let mut l = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..=i {
            let mut s = b[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            if i == j {
                if s <= 1e-13 || !s.is_finite() {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    // inv(B) = inv(L)ᵀ inv(L).
    let mut linv = vec![vec![0.0; n]; n];
    for i in 0..n {
        linv[i][i] = 1.0 / l[i][i];
        for j in 0..i {
            let mut s = 0.0;
            for k in j..i {
                s -= l[i][k] * linv[k][j];
            }
            linv[i][j] = s / l[i][i];
        }
    }
    let mut inv = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..n {
            let s: f64 = (i.max(j)..n).map(|k| linv[k][i] * linv[k][j]).sum();
            inv[i][j] = s * d[i] * d[j];
        }
    }
    Some(inv)
}

/// Sums over the fitted points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Goodness {
    pub n: usize,
    pub p: usize,
    pub rss: f64,
    pub tss: f64,
}

impl Goodness {
    pub fn new(y: &[f64], fitted: &[f64], p: usize) -> Self {
        let n = y.len();
        let mean = y.iter().sum::<f64>() / n as f64;
        let tss = y.iter().map(|v| (v - mean).powi(2)).sum();
        let rss = y.iter().zip(fitted).map(|(a, b)| (a - b).powi(2)).sum();
        Goodness { n, p, rss, tss }
    }
    /// From a residual sum of squares already known (TSS from `y`).
    pub fn from_rss(y: &[f64], rss: f64, p: usize) -> Self {
        let n = y.len();
        let mean = y.iter().sum::<f64>() / n as f64;
        let tss = y.iter().map(|v| (v - mean).powi(2)).sum();
        Goodness { n, p, rss, tss }
    }
    pub fn dof(&self) -> usize {
        self.n - self.p
    }
    /// s² = RSS / (n − p).
    pub fn residual_variance(&self) -> f64 {
        self.rss / self.dof() as f64
    }
    pub fn residual_std(&self) -> f64 {
        self.residual_variance().sqrt()
    }
    /// 1 − RSS/TSS.
    pub fn r_squared(&self) -> f64 {
        if self.tss > 0.0 {
            1.0 - self.rss / self.tss
        } else {
            f64::NAN
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_of_a_known_matrix() {
        let a = vec![
            vec![4.0, 2.0, 0.6],
            vec![2.0, 2.0, 0.5],
            vec![0.6, 0.5, 3.0],
        ];
        let inv = invert_spd(&a).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                let s: f64 = (0..3).map(|k| a[i][k] * inv[k][j]).sum();
                let e = if i == j { 1.0 } else { 0.0 };
                assert!((s - e).abs() < 1e-13, "{i}{j}: {s}");
            }
        }
        assert!(invert_spd(&[vec![1.0, 1.0], vec![1.0, 1.0]]).is_none());
    }

    #[test]
    fn r_squared_of_a_perfect_and_a_mean_fit() {
        let y = [1.0, 2.0, 3.0];
        assert_eq!(Goodness::new(&y, &y, 2).r_squared(), 1.0);
        assert_eq!(Goodness::new(&y, &[2.0; 3], 1).r_squared(), 0.0);
        assert_eq!(Goodness::new(&y, &[2.0; 3], 1).residual_variance(), 1.0);
    }
}
