//! The Hertz overlap power δ^{3/2} of four contacts at once, as the AVX2
//! kernels take it (CPUs with AVX2 and FMA but no AVX-512, such as AMD
//! Zen 3): the single-chain sweep (`velocity_verlet`) and the ensemble
//! lanes (`ensemble`) call this one function and kick with
//! [`super::avx512::KickFactors`] alike, so that a member of an ensemble is
//! bit-identical to a single AVX2 run of it by construction.
//!
//! As in [`super::avx512`], the root comes from a reciprocal-root estimate
//! refined by a series in one go, because the hardware square root
//! (`vsqrtpd`, about 9 cycles per 4 doubles on Zen 3) is the bottleneck
//! of the exact kernel. AVX2 has no double-precision estimate, so r₀ is
//! the single-precision `vrsqrtps` (relative error below 1.5·2⁻¹²) of δ
//! brought into [1/2, 2) first: single precision cannot hold the overlaps
//! (down to 10⁻²⁰⁰; its smallest normal number is 1.2·10⁻³⁸). With E the
//! biased exponent of δ, δₙ = δ·4⁻ᵏ keeps δ's mantissa and the lowest bit
//! of E (exponent 1022 or 1023), k = ⌊E/2⌋ − 511, and r₀ = rsqrt(δₙ)·2⁻ᵏ,
//! both by integer operations on the exponent field, exact. Then with
//! e = 1 − δ r₀²,
//!
//! ```text
//! δ^{3/2} = z (1 + q) = z + (z e)(1/2 + e (3/8 + 5e/16)),
//!     z = δ (δ r₀),   q = e/2 + 3e²/8 + 5e³/16   (+ 35e⁴/128 + …)
//! ```
//!
//! |e| < 2⁻¹⁰ (measured on Zen 3: 5.2·10⁻⁴), so the terms left out come
//! to less than 35/128 · 2⁻⁴⁰ ≈ 2.5·10⁻¹³ of the force, within the
//! AVX-512 kernel's bound of 5.7·10⁻¹³ (tested over 10⁶ overlaps
//! log-spaced from 10⁻¹⁵⁰ to 1 and every mantissa: at most 2.0·10⁻¹⁴ on
//! Zen 3). The estimate is coarser than `vrsqrt14pd`'s 14 bits, so the
//! series takes one term more. The force stays a function of δ alone.
//! Every step commutes with scaling δ by a power of four (δₙ is the same,
//! r₀ halves exactly), so the Hertz scaling symmetry holds bit for bit.
//!
//! Where every overlap a block can see lies in single precision's normal
//! range, the split is not needed: r₀ = `vrsqrtps`(δ) rounded to single
//! precision gives the same bits ([`estimate_in_float_range`]). δ and δₙ
//! differ by a power of four, so they round to single precision alike,
//! and `vrsqrtps` looks its result up by the mantissa and the lowest bit of
//! the exponent, so it halves exactly when its input is multiplied by four
//! (tested over every single-precision mantissa and its roundings, at
//! twelve exponents of both parities from −124 to 124). That holds when
//! the block's floor is at least [`FLOAT_RANGE_FLOOR`]: the closed
//! overlaps are then above it, and the open ones are estimated at the
//! floor instead (finite, their force +0 either way). It saves six of the
//! estimate's eleven vector operations.

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

/// The constants of [`overlap_power`], set once per block.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
pub(crate) struct ForceConstants {
    /// Overlaps at or below this (per lane) are open contacts, with force
    /// exactly +0. At least 1e-200, so that z = δ^{3/2} stays a normal
    /// number (a subnormal costs a microcode assist).
    floor: __m256d,
    one: __m256d,
    half: __m256d,
    three_eighths: __m256d,
    five_sixteenths: __m256d,
    /// δ's mantissa and the lowest bit of its exponent.
    mantissa: __m256i,
    /// The exponent field of 1/2 (1022).
    half_exponent: __m256i,
    /// The exponent bits of ⌊E/2⌋ once δ's bits are shifted right by one.
    exponent: __m256i,
    /// 511 in the exponent field: k = ⌊E/2⌋ − 511.
    bias: __m256i,
    /// Whether every lane's floor is at least [`FLOAT_RANGE_FLOOR`], so
    /// that [`estimate_in_float_range`] gives the estimate.
    float_range: bool,
}

/// The smallest floor at which [`estimate_in_float_range`] is the
/// estimate: 2⁻¹²⁴, so that every overlap estimated (at least the floor)
/// is a normal single-precision number, and so is its root.
#[cfg(target_arch = "x86_64")]
pub(crate) const FLOAT_RANGE_FLOOR: f64 = 1.0 / (1u128 << 124) as f64;

#[cfg(target_arch = "x86_64")]
impl ForceConstants {
    /// `floor` per lane, raised to 1e-200 where it is smaller.
    ///
    /// # Safety
    /// AVX2 and FMA must be present.
    #[target_feature(enable = "avx2,fma")]
    pub(crate) unsafe fn new(floor: &[f64; 4]) -> ForceConstants {
        let mut f = *floor;
        for v in &mut f {
            *v = v.max(1e-200);
        }
        ForceConstants {
            // SAFETY: 4 doubles.
            floor: unsafe { _mm256_loadu_pd(f.as_ptr()) },
            one: _mm256_set1_pd(1.0),
            half: _mm256_set1_pd(0.5),
            three_eighths: _mm256_set1_pd(0.375),
            five_sixteenths: _mm256_set1_pd(0.3125),
            mantissa: _mm256_set1_epi64x(0x001F_FFFF_FFFF_FFFF),
            half_exponent: _mm256_set1_epi64x(0x3FE0_0000_0000_0000),
            exponent: _mm256_set1_epi64x(0x3FF0_0000_0000_0000),
            bias: _mm256_set1_epi64x(0x1FF0_0000_0000_0000),
            float_range: f.iter().all(|&v| v >= FLOAT_RANGE_FLOOR),
        }
    }

    /// Whether every lane's floor is at least [`FLOAT_RANGE_FLOOR`]: then
    /// `start::<true>` gives the same forces with fewer operations.
    pub(crate) fn float_range(&self) -> bool {
        self.float_range
    }
}

/// r₀ ≈ 1/√δ for δ > 0: `vrsqrtps` of δ brought into [1/2, 2) by a power
/// of four, scaled back by its root (the module doc). Exact under
/// δ → 4δ: r₀ → r₀/2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
pub(crate) fn estimate(k: &ForceConstants, d: __m256d) -> __m256d {
    let bits = _mm256_castpd_si256(d);
    let dn = _mm256_or_si256(_mm256_and_si256(bits, k.mantissa), k.half_exponent);
    let rn = _mm256_cvtps_pd(_mm_rsqrt_ps(_mm256_cvtpd_ps(_mm256_castsi256_pd(dn))));
    // 2⁻ᵏ's exponent offset, (511 − ⌊E/2⌋) in the exponent field.
    let shift = _mm256_sub_epi64(
        k.bias,
        _mm256_and_si256(_mm256_srli_epi64::<1>(bits), k.exponent),
    );
    _mm256_castsi256_pd(_mm256_add_epi64(_mm256_castpd_si256(rn), shift))
}

/// r₀ ≈ 1/√δ as [`estimate`] gives it, for δ in single precision's normal
/// range (from [`FLOAT_RANGE_FLOOR`] to 2¹²⁷): `vrsqrtps` of δ rounded to
/// single precision, the same bits (the module doc).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
pub(crate) fn estimate_in_float_range(d: __m256d) -> __m256d {
    _mm256_cvtps_pd(_mm_rsqrt_ps(_mm256_cvtpd_ps(d)))
}

/// An overlap on its way to δ^{3/2}: masked, with its estimate r₀
/// ([`start`]; [`finish`] completes it). The lanes sweep starts the next
/// contacts before it finishes this one, so that the estimate's long
/// chain of dependent operations overlaps the rest of the step.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
pub(crate) struct Started {
    d: __m256d,
    r0: __m256d,
}

/// The first half of [`overlap_power`]: the overlaps `raw` above the
/// floor, +0 for the others, and their estimates; `FLOAT`: by
/// [`estimate_in_float_range`] (only where [`ForceConstants::float_range`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
pub(crate) fn start<const FLOAT: bool>(k: &ForceConstants, raw: __m256d) -> Started {
    debug_assert!(!FLOAT || k.float_range);
    let closed = _mm256_cmp_pd::<_CMP_GT_OQ>(raw, k.floor);
    // Open contacts go on as δ = +0: r₀ is finite, y = z = +0, and the
    // force z + (z e) p is +0 exactly (no subnormal on the way).
    let d = _mm256_and_pd(raw, closed);
    let r0 = if FLOAT {
        // Open contacts are estimated at the floor: r₀ finite, the force +0.
        estimate_in_float_range(_mm256_max_pd(raw, k.floor))
    } else {
        estimate(k, d)
    };
    Started { d, r0 }
}

/// The second half of [`overlap_power`]: δ^{3/2} from δ and r₀.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
pub(crate) fn finish(k: &ForceConstants, Started { d, r0 }: Started) -> __m256d {
    let y = _mm256_mul_pd(d, r0);
    let e = _mm256_fnmadd_pd(y, r0, k.one);
    // z (1 + q) as z + (z e)(1/2 + e (3/8 + 5e/16)): z e is formed beside
    // the polynomial, so that the chain after e is three operations (the
    // kernels are bound by the latency of this chain as much as by the
    // operations' count).
    let z = _mm256_mul_pd(d, y);
    let ze = _mm256_mul_pd(z, e);
    let p = _mm256_fmadd_pd(e, k.five_sixteenths, k.three_eighths);
    let p = _mm256_fmadd_pd(p, e, k.half);
    _mm256_fmadd_pd(ze, p, z)
}

/// δ^{3/2} per lane for the overlaps `raw` (δ = x_k − x_{k+1}) above the
/// floor, exactly +0 for the others: [`start`] then [`finish`], as the
/// sweeps take them (here for the tests).
#[cfg(all(test, target_arch = "x86_64"))]
#[target_feature(enable = "avx2,fma")]
#[inline]
pub(crate) fn overlap_power(k: &ForceConstants, raw: __m256d) -> __m256d {
    if k.float_range {
        finish(k, start::<true>(k, raw))
    } else {
        finish(k, start::<false>(k, raw))
    }
}

/// v + A s_prev − B s, the kick, as `fmadd` with the previous contact's
/// force (ready first), then `fnmadd` with this one's.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
pub(crate) fn kick(v: __m256d, a: __m256d, s_prev: __m256d, b: __m256d, s: __m256d) -> __m256d {
    _mm256_fnmadd_pd(b, s, _mm256_fmadd_pd(a, s_prev, v))
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;

    fn has_avx2_fma() -> bool {
        let yes = std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma");
        if !yes {
            eprintln!("no AVX2 and FMA on this CPU: the AVX2 force is not run here");
        }
        yes
    }

    /// `overlap_power` on four overlaps, floor 0.
    fn d32(raw: [f64; 4]) -> [f64; 4] {
        assert!(has_avx2_fma());
        let mut out = [0.0; 4];
        // SAFETY: AVX2 and FMA present (asserted); 4 doubles each.
        unsafe {
            let k = ForceConstants::new(&[0.0; 4]);
            let g = overlap_power(&k, _mm256_loadu_pd(raw.as_ptr()));
            _mm256_storeu_pd(out.as_mut_ptr(), g);
        }
        out
    }

    /// The estimate r₀ the force starts from.
    fn r0(raw: [f64; 4]) -> [f64; 4] {
        let mut out = [0.0; 4];
        // SAFETY: AVX2 and FMA present (the callers check); 4 doubles each.
        unsafe {
            let k = ForceConstants::new(&[0.0; 4]);
            _mm256_storeu_pd(
                out.as_mut_ptr(),
                estimate(&k, _mm256_loadu_pd(raw.as_ptr())),
            );
        }
        out
    }

    fn ulps(a: f64, b: f64) -> u64 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    /// 10⁶ overlaps log-spaced from 1e-150 to 1, then 2¹⁸ spaced evenly
    /// over [1, 4) (every mantissa, both exponent parities). The force is
    /// the series to 5e³/16 of the module doc, to rounding (within 8 ulp
    /// of δ^{3/2} · √(1 − e) · (1 + e/2 + 3e²/8 + 5e³/16) from the lane's
    /// own estimate), and within 6·10⁻¹³ of δ·√δ.
    #[test]
    fn the_truncated_series_to_rounding_and_within_its_bound() {
        if !has_avx2_fma() {
            return;
        }
        const LOG: usize = 1_000_000;
        const EVEN: usize = 1 << 18;
        let overlap = |j: usize| {
            if j < LOG {
                10f64.powf(-150.0 * (1.0 - j as f64 / (LOG - 1) as f64))
            } else {
                1.0 + 3.0 * (j - LOG) as f64 / EVEN as f64
            }
        };
        let (mut worst_ulps, mut worst_rel, mut worst_e) = (0, 0.0f64, 0.0f64);
        let (mut smallest, mut largest) = (f64::INFINITY, 0.0f64);
        for i in 0..(LOG + EVEN) / 4 {
            let d: [f64; 4] = std::array::from_fn(|l| overlap(4 * i + l));
            let got = d32(d);
            let r = r0(d);
            for l in 0..4 {
                if 4 * i + l < LOG {
                    smallest = smallest.min(d[l]);
                    largest = largest.max(d[l]);
                }
                let exact = d[l] * d[l].sqrt();
                let e = 1.0 - d[l] * r[l] * r[l];
                worst_e = worst_e.max(e.abs());
                let series =
                    (1.0 - e).sqrt() * (1.0 + e / 2.0 + 3.0 * e * e / 8.0 + 5.0 * e * e * e / 16.0);
                worst_ulps = worst_ulps.max(ulps(got[l], exact * series));
                worst_rel = worst_rel.max((got[l] / exact - 1.0).abs());
            }
        }
        assert!(
            smallest <= 1.000001e-150 && largest == 1.0,
            "{smallest:e}..{largest}"
        );
        assert!(worst_e < 2f64.powi(-10), "|e| up to {worst_e:e}");
        assert!(
            worst_ulps <= 8,
            "{worst_ulps} ulp from the truncated series"
        );
        assert!(worst_rel <= 6e-13, "{worst_rel:e} from δ·√δ, over 6e-13");
        eprintln!(
            "worst: |e| {worst_e:.2e}, {worst_ulps} ulp from the series, {worst_rel:.2e} from δ·√δ"
        );
    }

    #[test]
    fn the_estimate_halves_exactly_when_the_overlap_is_scaled_by_four() {
        if !has_avx2_fma() {
            return;
        }
        let d = [3.7e-5, 1.1e-3, 0.5, 2.0e-190];
        let base = r0(d);
        for power in [-150, -40, -3, 1, 17, 60] {
            let scaled = r0(d.map(|x| x * 4f64.powi(power)));
            for l in 0..4 {
                assert_eq!(
                    scaled[l].to_bits(),
                    (base[l] * 0.5f64.powi(power)).to_bits()
                );
            }
        }
    }

    #[test]
    fn scaling_by_four_scales_the_force_by_eight_bit_for_bit() {
        if !has_avx2_fma() {
            return;
        }
        for d in [
            [3.7e-5, 1.1e-3, 0.5, 2.0e-9],
            [7.77e-7, 1.0, 0.3, 6.1e-12],
            [1e-150, 3e-100, 5e-60, 0.123],
        ] {
            let base = d32(d);
            for power in [-40, -3, 1, 17] {
                let s = 4f64.powi(power);
                let scaled = d32(d.map(|x| x * s));
                for l in 0..4 {
                    assert_eq!(scaled[l].to_bits(), (base[l] * 8f64.powi(power)).to_bits());
                }
            }
        }
    }

    #[test]
    fn open_contacts_have_exactly_zero_force() {
        if !has_avx2_fma() {
            return;
        }
        for d in [
            [0.0, -1.0, -1e-300, f64::NAN],
            [-0.0, 1e-201, 0.0, -5.0],
            [f64::NEG_INFINITY, -1e300, 5e-324, -5e-324],
        ] {
            let got = d32(d);
            for g in got {
                assert_eq!(g.to_bits(), 0.0f64.to_bits(), "{got:?}");
            }
        }
    }

    /// `overlap_power` on four overlaps with one floor for every lane.
    fn d32_floor(raw: [f64; 4], floor: f64) -> [f64; 4] {
        let mut out = [0.0; 4];
        // SAFETY: AVX2 and FMA present (the callers check); 4 doubles each.
        unsafe {
            let k = ForceConstants::new(&[floor; 4]);
            let g = overlap_power(&k, _mm256_loadu_pd(raw.as_ptr()));
            _mm256_storeu_pd(out.as_mut_ptr(), g);
        }
        out
    }

    /// The estimate without the exponent split gives the split's bits for
    /// every single-precision mantissa (all 2²³), each as four doubles that
    /// round to single precision down, to the even neighbour of a tie, up
    /// past the half, and down just below it (the mantissa of all ones
    /// rounding up into the next power of two), at twelve exponents from
    /// −124 to 124 of both parities: `vrsqrtps` halves exactly under ×4
    /// on this CPU, which the blocks at a floor of `FLOAT_RANGE_FLOOR` or
    /// more rely on.
    #[test]
    fn the_float_range_estimate_has_the_split_estimates_bits() {
        if !has_avx2_fma() {
            return;
        }
        // The double bits below single precision's 23-bit mantissa: the
        // rounding bit is bit 28.
        const LOW: [u64; 4] = [0, 1 << 28, (1 << 28) | 1, (1 << 28) - 1];
        let k = unsafe { ForceConstants::new(&[0.0; 4]) };
        let mut checked = 0u64;
        for exponent in [-124, -123, -77, -20, -1, 0, 1, 2, 33, 90, 123, 124] {
            let scale = 2f64.powi(exponent);
            for m in 0..1u64 << 23 {
                // Four doubles in [1, 2) with single-precision mantissa m.
                let d: [f64; 4] = std::array::from_fn(|l| {
                    f64::from_bits(0x3FF0_0000_0000_0000u64 | (m << 29) | LOW[l]) * scale
                });
                let mut split = [0.0; 4];
                let mut float = [0.0; 4];
                // SAFETY: AVX2 and FMA present (checked); 4 doubles each.
                unsafe {
                    let v = _mm256_loadu_pd(d.as_ptr());
                    _mm256_storeu_pd(split.as_mut_ptr(), estimate(&k, v));
                    _mm256_storeu_pd(float.as_mut_ptr(), estimate_in_float_range(v));
                }
                for l in 0..4 {
                    assert_eq!(split[l].to_bits(), float[l].to_bits(), "δ = {:e}", d[l]);
                }
                checked += 4;
            }
        }
        assert_eq!(checked, 12 << 25);
    }

    /// At a floor of `FLOAT_RANGE_FLOOR` (the estimate without the split)
    /// the force is the split's bit for bit over 10⁶ overlaps log-spaced
    /// from just above the floor to 1, and open contacts are +0.
    #[test]
    fn a_float_range_block_gives_the_same_forces() {
        if !has_avx2_fma() {
            return;
        }
        const COUNT: usize = 1_000_000;
        let low = FLOAT_RANGE_FLOOR.log10() + 1e-9;
        for i in 0..COUNT / 4 {
            let d: [f64; 4] = std::array::from_fn(|l| {
                let j = 4 * i + l;
                10f64.powf(low * (1.0 - j as f64 / (COUNT - 1) as f64))
            });
            let fast = d32_floor(d, FLOAT_RANGE_FLOOR);
            let split = d32_floor(d, 0.0);
            for l in 0..4 {
                assert_eq!(fast[l].to_bits(), split[l].to_bits(), "δ = {:e}", d[l]);
            }
        }
        let open = d32_floor([0.0, -1.0, FLOAT_RANGE_FLOOR, f64::NAN], FLOAT_RANGE_FLOOR);
        for g in open {
            assert_eq!(g.to_bits(), 0.0f64.to_bits(), "{open:?}");
        }
    }
}
