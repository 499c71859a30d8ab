//! erfc and its slope in one call, for the erfc model's residuals and
//! Jacobian.
//!
//! The rational approximations are Cephes' `ndtr.c` (Cephes Math Library
//! Release 2.8, June 2000, copyright 1984, 1987, 1988, 1992, 2000 by
//! Stephen L. Moshier; distributed in SciPy under the BSD 3-clause
//! licence, `scipy/special/xsf/cephes/ndtr.h`), the decimal coefficients
//! unchanged:
//!
//! * |x| < 1: erfc(x) = 1 − erf(x), erf(x) = x·T(x²)/U(x²);
//! * 1 ≤ |x| < 8: erfc(|x|) = exp(−x²)·P(|x|)/Q(|x|);
//! * |x| ≥ 8: erfc(|x|) = exp(−x²)·R(|x|)/S(|x|);
//! * x < 0: erfc(x) = 2 − erfc(|x|); exp(−x²) underflows (x² > 708.4):
//!   0 or 2.
//!
//! Moshier's peak relative error is 5.7e-14 on [0, 26.64] (his exp(−x²)
//! included), what `scipy.special.erfc` computes. Beside fdlibm's erfc
//! (the `libm` crate's, correctly rounded to ~1 ulp but with two
//! exponentials and two rational functions per call) this costs one
//! exponential, and that exponential is the slope 2/√π·exp(−x²) too: the
//! erfc model's value and Jacobian cost one `exp` per point.

// The coefficients are Cephes', digit for digit.
#![allow(clippy::excessive_precision, clippy::unreadable_literal)]

const P: [f64; 9] = [
    2.46196981473530512524E-10,
    5.64189564831068821977E-1,
    7.46321056442269912687E0,
    4.86371970985681366614E1,
    1.96520832956077098242E2,
    5.26445194995477358631E2,
    9.34528527171957607540E2,
    1.02755188689515710272E3,
    5.57535335369399327526E2,
];
/// Leading 1 implicit (`p1evl`).
const Q: [f64; 8] = [
    1.32281951154744992508E1,
    8.67072140885989742329E1,
    3.54937778887819891062E2,
    9.75708501743205489753E2,
    1.82390916687909736289E3,
    2.24633760818710981792E3,
    1.65666309194161350182E3,
    5.57535340817727675546E2,
];
const R: [f64; 6] = [
    5.64189583547755073984E-1,
    1.27536670759978104416E0,
    5.01905042251180477414E0,
    6.16021097993053585195E0,
    7.40974269950448939160E0,
    2.97886665372100240670E0,
];
/// Leading 1 implicit.
const S: [f64; 6] = [
    2.26052863220117276590E0,
    9.39603524938001434673E0,
    1.20489539808096656605E1,
    1.70814450747565897222E1,
    9.60896809063285878198E0,
    3.36907645100081516050E0,
];
const T: [f64; 5] = [
    9.60497373987051638749E0,
    9.00260197203842689217E1,
    2.23200534594684319226E3,
    7.00332514112805075473E3,
    5.55923013010394962768E4,
];
/// Leading 1 implicit.
const U: [f64; 5] = [
    3.35617141647503099647E1,
    5.21357949780152679795E2,
    4.59432382970980127987E3,
    2.26290000613890934246E4,
    4.92673942608635921086E4,
];

/// Cephes' MAXLOG: exp(−x²) underflows for x² beyond it.
const MAXLOG: f64 = 7.09782712893383996843E2;
/// 2/√π.
const TWO_OVER_SQRT_PI: f64 = std::f64::consts::FRAC_2_SQRT_PI;

/// c[0]·x^(n−1) + … + c[n−1] (Cephes' `polevl`).
#[inline(always)]
fn polevl<const N: usize>(x: f64, c: &[f64; N]) -> f64 {
    let mut a = c[0];
    for &ci in &c[1..] {
        a = a * x + ci;
    }
    a
}

/// x^N + c[0]·x^(N−1) + … + c[N−1] (Cephes' `p1evl`).
#[inline(always)]
fn p1evl<const N: usize>(x: f64, c: &[f64; N]) -> f64 {
    let mut a = x + c[0];
    for &ci in &c[1..] {
        a = a * x + ci;
    }
    a
}

/// erfc(x).
pub fn erfc(x: f64) -> f64 {
    erfc_impl(x).0
}

/// erfc(x) and 2/√π·exp(−x²), the magnitude of its derivative.
pub fn erfc_and_slope(x: f64) -> (f64, f64) {
    erfc_impl(x)
}

#[inline(always)]
fn erfc_impl(a: f64) -> (f64, f64) {
    if a.is_nan() {
        return (a, a);
    }
    let x = a.abs();
    let z = -a * a;
    if z < -MAXLOG {
        return (if a < 0.0 { 2.0 } else { 0.0 }, 0.0);
    }
    let e = z.exp();
    if x < 1.0 {
        let erf = a * polevl(z.abs(), &T) / p1evl(z.abs(), &U);
        return (1.0 - erf, TWO_OVER_SQRT_PI * e);
    }
    let (p, q) = if x < 8.0 {
        (polevl(x, &P), p1evl(x, &Q))
    } else {
        (polevl(x, &R), p1evl(x, &S))
    };
    let y = e * p / q;
    (if a < 0.0 { 2.0 - y } else { y }, TWO_OVER_SQRT_PI * e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erfc_agrees_with_fdlibm_to_cephes_accuracy() {
        let mut worst: f64 = 0.0;
        let mut x = -7.0;
        while x < 27.0 {
            let (a, b) = (erfc(x), libm::erfc(x));
            if b > 1e-300 {
                worst = worst.max((a - b).abs() / b);
            } else {
                assert!(a < 1e-290, "{x}: {a} vs {b}");
            }
            x += 0.000_913;
        }
        assert!(worst < 6e-14, "{worst:e}");
        assert_eq!(erfc(0.0), 1.0);
        assert_eq!(erfc(30.0), 0.0);
        assert_eq!(erfc(f64::INFINITY), 0.0);
        assert_eq!(erfc(f64::NEG_INFINITY), 2.0);
        assert_eq!(erfc(-8.0), 2.0);
        assert!(erfc(f64::NAN).is_nan());
    }

    #[test]
    fn slope_is_two_over_root_pi_exp_minus_x_squared() {
        let mut x = -8.0;
        while x < 26.6 {
            let (e, g) = erfc_and_slope(x);
            let want = TWO_OVER_SQRT_PI * (-x * x).exp();
            assert_eq!(g, want, "{x}");
            assert_eq!(e, erfc(x));
            x += 0.00731;
        }
        // Beyond √MAXLOG both are 0 (2 for erfc of a negative x).
        assert_eq!(erfc_and_slope(26.7), (0.0, 0.0));
        assert_eq!(erfc_and_slope(-26.7), (2.0, 0.0));
    }
}
