//! One pass over the points at a parameter vector: the residual sum of
//! squares, Jᵀr and JᵀJ ([`accumulate`]), with a dot product of a fixed
//! summation order ([`dot`]).

use crate::model::Model;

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
/// elements i ≡ j (mod 8) in order, the lanes are added pairwise, then the
/// tail in order. The order is fixed (and Rust fuses no multiply-add), so
/// the result is the same on every machine; the compiler keeps the eight
/// lanes in vector registers (two per SSE2 register on x86-64).
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let body = n - n % 8;
    let mut lanes = [0.0f64; 8];
    for (x, y) in a[..body].chunks_exact(8).zip(b[..body].chunks_exact(8)) {
        for k in 0..8 {
            lanes[k] += x[k] * y[k];
        }
    }
    let mut s = ((lanes[0] + lanes[1]) + (lanes[2] + lanes[3]))
        + ((lanes[4] + lanes[5]) + (lanes[6] + lanes[7]));
    for (x, y) in a[body..].iter().zip(&b[body..]) {
        s += x * y;
    }
    s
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

#[cfg(test)]
mod tests {
    use super::*;

    /// [`dot`]'s order written out element by element: lane j sums
    /// a[j]·b[j], a[j + 8]·b[j + 8], … from zero.
    fn dot_in_order(a: &[f64], b: &[f64]) -> f64 {
        let n = a.len();
        let body = n - n % 8;
        let lane = |j: usize| (j..body).step_by(8).fold(0.0, |s, i| s + a[i] * b[i]);
        let mut s = ((lane(0) + lane(1)) + (lane(2) + lane(3)))
            + ((lane(4) + lane(5)) + (lane(6) + lane(7)));
        for i in body..n {
            s += a[i] * b[i];
        }
        s
    }

    #[test]
    fn dot_matches_the_naive_sum_and_its_order_bit_for_bit() {
        for n in [0usize, 1, 7, 8, 11, 64, 257] {
            let a: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
            let b: Vec<f64> = (0..n).map(|i| 1.0 - (i as f64 * 0.11).cos()).collect();
            let naive: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            assert!((dot(&a, &b) - naive).abs() < 1e-12, "{n}");
            assert_eq!(dot(&a, &b).to_bits(), dot_in_order(&a, &b).to_bits(), "{n}");
        }
    }
}
