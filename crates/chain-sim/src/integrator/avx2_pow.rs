//! δ^p for any real exponent p, four contacts at once (AVX2 and FMA):
//! the general engine's force F = k δ^p with the `avx2` kernel for an
//! exponent that has no closed form of its own (p = 2.4, say), where the
//! `exact` kernel calls `powf` once per contact and step. A call is
//! about 25 cycles on AMD Zen 3 and no compiler vectorises it; this
//! computes four in one pass of about 40 vector operations.
//!
//! δ^p = exp(p ln δ), both from their series, with the exponents handled
//! exactly on the IEEE bit layout:
//!
//! * δ = 2^e m with m ∈ [1/√2, √2) (a subnormal δ is scaled by 2⁵⁴
//!   first), and ln m = 2 atanh s = 2s Σ_{j=0}^{11} s^{2j}/(2j + 1),
//!   s = (m − 1)/(m + 1), |s| ≤ 0.1716: the first term left out is below
//!   2·10⁻¹⁹ of ln m;
//! * ln δ = e ln 2 + ln m, ln 2 in two parts (the high one of 32
//!   significant bits, so e·ln2_hi is exact: fdlibm's split), and
//!   y = p ln δ;
//! * exp y = 2^n exp r, n = round(y/ln 2), r = y − n ln 2 (the same two
//!   parts), |r| ≤ 0.347, exp r = Σ_{j=0}^{13} r^j/j!: the first term
//!   left out is below 5·10⁻¹⁸;
//! * 2^n as the product of 2^⌊n/2⌋ and 2^{n−⌊n/2⌋}, each a normal number
//!   built from its exponent bits, so that results in the subnormal range
//!   round gradually and y is clamped to ±1400 only, where the result is
//!   already 0 or +∞.
//!
//! **Accuracy.** The series are accurate to rounding; what remains is the
//! rounding of ln δ and of y, which shifts the exponent by about |y|·2⁻⁵³
//! each. The relative error of δ^p is within (8 + 2|y|)·2⁻⁵³
//! (`relative_bound`): 6·10⁻¹⁵ at the overlaps of a chain (δ ≈ 10⁻⁴ mm,
//! p = 2.4, |y| ≈ 22) and below 4·10⁻¹³ for any δ from 10⁻¹⁵⁰ to 1 and
//! p ≤ 4 (tested over 10⁶ overlaps against `powf`, itself within an ulp;
//! the largest error measured on Zen 3 is 0.92 of the bound).
//! Open contacts (δ at or below the floor) give exactly +0, and the
//! result is a function of δ and p alone, the same on every CPU with AVX2
//! and FMA.

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

/// ln 2 in two parts (fdlibm's ln2_hi = 6.93147180369123816490e-1 and
/// ln2_lo = 1.90821492927058770002e-10, by their bits): LN2_HI has 32
/// significant bits, so n·LN2_HI is exact for |n| < 2²¹.
const LN2_HI: f64 = f64::from_bits(0x3FE6_2E42_FEE0_0000);
const LN2_LO: f64 = f64::from_bits(0x3DEA_39EF_3579_3C76);
/// |y| beyond this gives 0 or +∞ whatever δ is (e^{-1400} underflows,
/// e^{1400} overflows), and both halves of 2^n stay normal within it.
const Y_LIMIT: f64 = 1400.0;

/// 1/(2j + 1), j = 0..=11.
const ATANH: [f64; 12] = {
    let mut c = [0.0; 12];
    let mut j = 0;
    while j < c.len() {
        c[j] = 1.0 / (2 * j + 1) as f64;
        j += 1;
    }
    c
};

/// 1/(2j + 1), j = 1..=11: the sum after the leading term.
const ATANH_TAIL: [f64; 11] = {
    let mut c = [0.0; 11];
    let mut j = 0;
    while j < c.len() {
        c[j] = ATANH[j + 1];
        j += 1;
    }
    c
};

/// 1/j!, j = 0..=13, each the quotient of the last by j (within a few
/// ulps of 1/j!, far inside the bound).
const EXP: [f64; 14] = {
    let mut c = [1.0; 14];
    let mut j = 1;
    while j < c.len() {
        c[j] = c[j - 1] / j as f64;
        j += 1;
    }
    c
};

/// The bound on the relative error of δ^p from [`forces`]: (8 + 2|y|)·2⁻⁵³
/// with y = p ln δ (the module doc).
#[cfg(test)]
fn relative_bound(delta: f64, p: f64) -> f64 {
    (8.0 + 2.0 * (p * delta.ln()).abs()) * f64::EPSILON / 2.0
}

/// f_i = k_i δ_i^p with δ_i = x_i − x_{i+1} where that is above `floor`,
/// else +0 (an open contact): for every contact of `k` (`x` holds one slot
/// more than `k`, `f` as many as `k`), four at a time, the last partial
/// four padded.
///
/// # Safety
/// The CPU must have AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn forces(p: f64, x: &[f64], k: &[f64], f: &mut [f64], floor: f64) {
    let n = k.len();
    assert!(x.len() > n && f.len() >= n);
    let c = Constants::new(p, floor);
    let whole = n - n % 4;
    for i in (0..whole).step_by(4) {
        // SAFETY: i + 4 ≤ n ≤ f.len(), i + 5 ≤ n + 1 ≤ x.len().
        unsafe {
            let left = _mm256_loadu_pd(x.as_ptr().add(i));
            let right = _mm256_loadu_pd(x.as_ptr().add(i + 1));
            let ki = _mm256_loadu_pd(k.as_ptr().add(i));
            let fi = force4(&c, ki, _mm256_sub_pd(left, right));
            _mm256_storeu_pd(f.as_mut_ptr().add(i), fi);
        }
    }
    if whole < n {
        let (mut d, mut kk, mut out) = ([0.0; 4], [0.0; 4], [0.0; 4]);
        for j in whole..n {
            d[j - whole] = x[j] - x[j + 1];
            kk[j - whole] = k[j];
        }
        // SAFETY: four doubles each.
        unsafe {
            let fi = force4(
                &c,
                _mm256_loadu_pd(kk.as_ptr()),
                _mm256_loadu_pd(d.as_ptr()),
            );
            _mm256_storeu_pd(out.as_mut_ptr(), fi);
        }
        f[whole..n].copy_from_slice(&out[..n - whole]);
    }
}

/// The constants of one call of [`forces`].
#[cfg(target_arch = "x86_64")]
struct Constants {
    p: __m256d,
    floor: __m256d,
    one: __m256d,
}

#[cfg(target_arch = "x86_64")]
impl Constants {
    #[target_feature(enable = "avx2,fma")]
    fn new(p: f64, floor: f64) -> Constants {
        Constants {
            p: _mm256_set1_pd(p),
            floor: _mm256_set1_pd(floor),
            one: _mm256_set1_pd(1.0),
        }
    }
}

/// k δ^p where δ > floor, else +0, lane by lane.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn force4(c: &Constants, k: __m256d, d: __m256d) -> __m256d {
    let closed = _mm256_cmp_pd::<_CMP_GT_OQ>(d, c.floor);
    // Open lanes take δ = 1 (a finite power), masked to +0 at the end.
    let d = _mm256_blendv_pd(c.one, d, closed);
    let y = _mm256_mul_pd(c.p, ln(d));
    let y = _mm256_min_pd(
        _mm256_max_pd(y, _mm256_set1_pd(-Y_LIMIT)),
        _mm256_set1_pd(Y_LIMIT),
    );
    _mm256_and_pd(_mm256_mul_pd(k, exp(y)), closed)
}

/// ln d for positive finite d (subnormals included).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn ln(d: __m256d) -> __m256d {
    // A subnormal d is scaled into the normal range, its exponent offset.
    let subnormal = _mm256_cmp_pd::<_CMP_LT_OQ>(d, _mm256_set1_pd(f64::MIN_POSITIVE));
    let d = _mm256_blendv_pd(
        d,
        _mm256_mul_pd(d, _mm256_set1_pd(2f64.powi(54))),
        subnormal,
    );
    let offset = _mm256_and_pd(subnormal, _mm256_set1_pd(54.0));
    let bits = _mm256_castpd_si256(d);
    // m ∈ [1, 2) from the mantissa, the biased exponent as a double:
    // E + 2⁵² has E in its low mantissa bits.
    let m = _mm256_castsi256_pd(_mm256_or_si256(
        _mm256_and_si256(bits, _mm256_set1_epi64x(0x000F_FFFF_FFFF_FFFF)),
        _mm256_set1_epi64x(0x3FF0_0000_0000_0000),
    ));
    let two_52 = _mm256_set1_pd(4_503_599_627_370_496.0);
    let biased = _mm256_sub_pd(
        _mm256_castsi256_pd(_mm256_or_si256(
            _mm256_srli_epi64::<52>(bits),
            _mm256_castpd_si256(two_52),
        )),
        two_52,
    );
    // m into [1/√2, √2): halved (exactly) where above √2, E one more.
    let high = _mm256_cmp_pd::<_CMP_GT_OQ>(m, _mm256_set1_pd(std::f64::consts::SQRT_2));
    let m = _mm256_blendv_pd(m, _mm256_mul_pd(m, _mm256_set1_pd(0.5)), high);
    let one = _mm256_set1_pd(1.0);
    let e = _mm256_sub_pd(
        _mm256_add_pd(biased, _mm256_and_pd(high, one)),
        _mm256_add_pd(_mm256_set1_pd(1023.0), offset),
    );
    let s = _mm256_div_pd(_mm256_sub_pd(m, one), _mm256_add_pd(m, one));
    let z = _mm256_mul_pd(s, s);
    // ln m = 2s + 2s·z·Σ_{j≥1} z^{j−1}/(2j + 1): the leading term kept
    // out of the sum's rounding.
    let sum = estrin(z, &ATANH_TAIL);
    let two_s = _mm256_add_pd(s, s);
    let ln_m = _mm256_fmadd_pd(_mm256_mul_pd(two_s, z), sum, two_s);
    // e ln 2 + ln m: the exact high product, then the small parts.
    let low = _mm256_fmadd_pd(e, _mm256_set1_pd(LN2_LO), ln_m);
    _mm256_fmadd_pd(e, _mm256_set1_pd(LN2_HI), low)
}

/// e^y for |y| ≤ [`Y_LIMIT`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn exp(y: __m256d) -> __m256d {
    let n = _mm256_round_pd::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(_mm256_mul_pd(
        y,
        _mm256_set1_pd(std::f64::consts::LOG2_E),
    ));
    let r = _mm256_fnmadd_pd(n, _mm256_set1_pd(LN2_HI), y);
    let r = _mm256_fnmadd_pd(n, _mm256_set1_pd(LN2_LO), r);
    let sum = estrin(r, &EXP);
    // 2^n = 2^h · 2^(n − h), h = ⌊n/2⌋: both in [−1011, 1011].
    let h = _mm256_floor_pd(_mm256_mul_pd(n, _mm256_set1_pd(0.5)));
    let scaled = _mm256_mul_pd(sum, power_of_two(h));
    _mm256_mul_pd(scaled, power_of_two(_mm256_sub_pd(n, h)))
}

/// Σ_{j<N} c_j t^j by Estrin's scheme: pairs c_{2i} + c_{2i+1} t, then
/// pairs of those with t², t⁴, t⁸. The same terms as Horner's rule, in a
/// dependency chain of four fused multiply-adds instead of N − 1, so
/// that successive contacts' powers overlap in the CPU. N ≤ 16, spelled
/// out per level (an array indexed in loops would live on the stack).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn estrin<const N: usize>(t: __m256d, c: &[f64; N]) -> __m256d {
    const { assert!(N >= 1 && N <= 16) };
    let coefficient = |j: usize| _mm256_set1_pd(if j < N { c[j] } else { 0.0 });
    let pair = |j: usize| {
        if j + 1 < N {
            _mm256_fmadd_pd(coefficient(j + 1), t, coefficient(j))
        } else {
            coefficient(j)
        }
    };
    let t2 = _mm256_mul_pd(t, t);
    let t4 = _mm256_mul_pd(t2, t2);
    let t8 = _mm256_mul_pd(t4, t4);
    let quad = |j: usize| {
        if j + 2 < N {
            _mm256_fmadd_pd(pair(j + 2), t2, pair(j))
        } else {
            pair(j)
        }
    };
    let eight = |j: usize| {
        if j + 4 < N {
            _mm256_fmadd_pd(quad(j + 4), t4, quad(j))
        } else {
            quad(j)
        }
    };
    if N > 8 {
        _mm256_fmadd_pd(eight(8), t8, eight(0))
    } else {
        eight(0)
    }
}

/// 2^j for an integer j (as a double) in [−1022, 1023], exactly: j + 1023
/// in the exponent field (j + 1023 + 2⁵² holds it in its low bits).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn power_of_two(j: __m256d) -> __m256d {
    let biased = _mm256_add_pd(j, _mm256_set1_pd(4_503_599_627_370_496.0 + 1023.0));
    _mm256_castsi256_pd(_mm256_slli_epi64::<52>(_mm256_castpd_si256(biased)))
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::engine::cpu::has_avx2_fma;

    /// k δ^p through [`forces`], one contact (slots at δ and 0).
    fn one(p: f64, k: f64, d: f64, floor: f64) -> f64 {
        let mut f = [f64::NAN];
        // SAFETY: the callers check AVX2 and FMA.
        unsafe { forces(p, &[d, 0.0], &[k], &mut f, floor) };
        f[0]
    }

    fn skip() -> bool {
        let skip = !has_avx2_fma();
        if skip {
            eprintln!("skipped: this CPU lacks AVX2 or FMA");
        }
        skip
    }

    #[test]
    fn powers_are_within_the_bound_of_powf_over_the_whole_range() {
        if skip() {
            return;
        }
        let mut worst = 0.0f64;
        for p in [0.5, 1.2, 2.4, 3.7, 4.0] {
            for i in 0..200_000u32 {
                // log-spaced from 1e-150 to 1, with every mantissa pattern.
                let d = 10f64.powf(-150.0 * f64::from(i) / 200_000.0)
                    * (1.0 + f64::from(i % 97) / 97.0);
                let (fast, exact) = (one(p, 1.0, d, 0.0), d.powf(p));
                // Results in the subnormal range hold fewer digits: one
                // unit of their last place more.
                let allowed = relative_bound(d, p) * exact + 2.0 * f64::from_bits(1);
                let error = (fast - exact).abs();
                assert!(
                    error <= allowed,
                    "δ = {d:e}, p = {p}: {fast:e} against {exact:e}"
                );
                if exact >= f64::MIN_POSITIVE {
                    worst = worst.max(error / exact / relative_bound(d, p));
                }
            }
        }
        // The bound is not loose by orders of magnitude either.
        eprintln!("largest error: {worst:.3} of the bound");
        assert!(worst > 0.01, "{worst}");
    }

    #[test]
    fn the_chains_overlaps_are_within_1e_14() {
        if skip() {
            return;
        }
        for i in 0..100_000u32 {
            let d = 1e-6 + 1e-3 * f64::from(i) / 100_000.0;
            let (fast, exact) = (one(2.4, 1e4, d, 0.0), 1e4 * d.powf(2.4));
            assert!((fast - exact).abs() <= 1e-14 * exact, "δ = {d:e}");
        }
    }

    #[test]
    fn open_contacts_and_the_floor_give_exactly_plus_zero() {
        if skip() {
            return;
        }
        for d in [0.0, -0.0, -1.0, -1e-300, 1e-30, f64::NEG_INFINITY] {
            assert_eq!(one(2.4, 7.0, d, 1e-30).to_bits(), 0.0f64.to_bits(), "{d:e}");
        }
        assert!(one(2.4, 7.0, 2e-30, 1e-30) > 0.0);
    }

    #[test]
    fn extremes_underflow_to_zero_and_overflow_to_infinity_and_subnormals_are_powers() {
        if skip() {
            return;
        }
        assert_eq!(one(4.0, 1.0, 1e-200, 0.0), 0.0);
        let (fast, exact) = (one(0.25, 1.0, 1e300, 0.0), 1e300f64.powf(0.25));
        assert!((fast - exact).abs() <= relative_bound(1e300, 0.25) * exact);
        assert_eq!(one(8.0, 1.0, 1e300, 0.0), f64::INFINITY);
        let tiny = 5e-320; // subnormal
        let (fast, exact) = (one(0.5, 1.0, tiny, 0.0), tiny.powf(0.5));
        assert!((fast - exact).abs() <= relative_bound(tiny, 0.5) * exact);
        // A result in the subnormal range rounds gradually.
        let (fast, exact) = (one(2.0, 1.0, 1e-160, 0.0), 1e-160f64.powf(2.0));
        assert!((fast - exact).abs() <= 1e-3 * exact, "{fast:e} {exact:e}");
    }

    #[test]
    fn the_two_parts_of_ln_2_are_fdlibms() {
        assert_eq!(LN2_HI, 6.931_471_803_691_238e-1);
        assert_eq!(LN2_LO, 1.908_214_929_270_587_7e-10);
        assert!(
            LN2_HI.to_bits().trailing_zeros() >= 21,
            "32 significant bits"
        );
        assert!((LN2_HI + LN2_LO - std::f64::consts::LN_2).abs() <= f64::EPSILON * 0.5);
    }

    #[test]
    fn every_length_gives_each_contacts_own_force() {
        if skip() {
            return;
        }
        for n in 1..=11 {
            let x: Vec<f64> = (0..=n)
                .map(|i| 1e-3 * ((n - i) as f64).powi(2) * 0.1)
                .collect();
            let k: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
            let mut f = vec![f64::NAN; n];
            // SAFETY: AVX2 and FMA checked.
            unsafe { forces(2.4, &x, &k, &mut f, 0.0) };
            for i in 0..n {
                assert_eq!(
                    f[i].to_bits(),
                    one(2.4, k[i], x[i] - x[i + 1], 0.0).to_bits()
                );
            }
        }
    }
}
