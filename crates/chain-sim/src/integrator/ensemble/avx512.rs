//! The AVX-512 sweep kernel over a group of 8 members, one vector per
//! slot, with the single-chain AVX-512 kernel's force and kick.

use super::LANES;
use super::group::GroupBlock;
#[cfg(doc)]
use crate::integrator::avx512::KickFactors;
use crate::integrator::avx512::{self, ForceConstants};

/// The AVX-512 sweep kernel, lane-wise: `steps + 1` single-pass sweeps
/// (half kick + drift, `steps − 1` × full kick + drift, closing half kick).
/// Per member it performs the operations of `velocity_verlet::avx512::sweep` in
/// the same order (the same [`crate::integrator::avx512`] overlap power
/// and kick).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
pub(super) unsafe fn block_fast_avx512(b: &mut GroupBlock<'_>, steps: u64) {
    use std::arch::x86_64::*;
    let zero = _mm512_setzero_pd();
    let mut imp = [zero, zero];
    // SAFETY: AVX-512F is present (this function's contract).
    let constants = unsafe { ForceConstants::new(&b.floor.0) };
    let dt = b.dt;
    let kicks = b.kicks;
    let (half, full) = (
        (&kicks.half_a[..], &kicks.half_b[..]),
        (&kicks.full_a[..], &kicks.full_b[..]),
    );
    // SAFETY (all): AVX-512F is present and the slices hold N + 2 lanes.
    unsafe {
        match b.gravity {
            Some((g_full, g_half)) => {
                sweep_avx512::<true, true>(b, &constants, half, g_half, 0.5 * dt, &mut imp);
                for _ in 1..steps {
                    sweep_avx512::<true, true>(b, &constants, full, g_full, dt, &mut imp);
                }
                sweep_avx512::<false, true>(b, &constants, half, g_half, 0.5 * dt, &mut imp);
            }
            None => {
                sweep_avx512::<true, false>(b, &constants, half, &[], 0.5 * dt, &mut imp);
                for _ in 1..steps {
                    sweep_avx512::<true, false>(b, &constants, full, &[], dt, &mut imp);
                }
                sweep_avx512::<false, false>(b, &constants, half, &[], 0.5 * dt, &mut imp);
            }
        }
        let mut left = [0.0; LANES];
        let mut right = [0.0; LANES];
        _mm512_storeu_pd(left.as_mut_ptr(), imp[0]);
        _mm512_storeu_pd(right.as_mut_ptr(), imp[1]);
        for l in 0..LANES {
            b.impulse_left.0[l] += left[l];
            b.impulse_right.0[l] -= right[l];
        }
    }
}

/// One sweep over the contacts and grains of a group: contact k's δ^{3/2}
/// from the (not yet drifted) x_k and x_{k+1}, then grain k's kick with
/// contacts k − 1 and k (factors `(A, B)` of [`KickFactors`]) and, with
/// `DRIFT`, its drift; `weight` × the wall forces is added to `imp` (left,
/// right). The wall contacts 0 and N are taken outside the loop, so that
/// its body has no branch (the kernel is bound by its instructions).
///
/// # Safety
/// AVX-512F must be present; `b.x`, `b.v` hold N + 2 lanes, `ab` N + 2
/// doubles each, `b.c` N + 1.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn sweep_avx512<const DRIFT: bool, const GRAVITY: bool>(
    b: &mut GroupBlock<'_>,
    constants: &ForceConstants,
    (a, bk): (&[f64], &[f64]),
    g: &[f64],
    weight: f64,
    imp: &mut [std::arch::x86_64::__m512d; 2],
) {
    use std::arch::x86_64::*;
    let n = b.n;
    let x = b.x.as_mut_ptr().cast::<f64>();
    let v = b.v.as_mut_ptr().cast::<f64>();
    // SAFETY (loads and stores): slot s lives at 8s..8s+8, s ≤ N + 1.
    unsafe {
        let dtv = _mm512_set1_pd(b.dt);
        // The wall forces' weights as the single kernel forms them.
        let wall_left = _mm512_set1_pd(weight * *b.c.get_unchecked(0));
        let wall_right = _mm512_set1_pd(weight * *b.c.get_unchecked(n));
        // Grain k (1 ≤ k ≤ N): kicked by contacts k − 1 and k, drifted.
        let grain = |k: usize, sprev: __m512d, s: __m512d, xk: __m512d| {
            let o = 8 * k;
            let vk = avx512::kick(
                _mm512_loadu_pd(v.add(o)),
                _mm512_set1_pd(*a.get_unchecked(k)),
                sprev,
                _mm512_set1_pd(*bk.get_unchecked(k)),
                s,
            );
            let vk = if GRAVITY {
                _mm512_add_pd(vk, _mm512_set1_pd(*g.get_unchecked(k)))
            } else {
                vk
            };
            _mm512_storeu_pd(v.add(o), vk);
            if DRIFT {
                _mm512_storeu_pd(x.add(o), _mm512_fmadd_pd(dtv, vk, xk));
            }
        };
        // Contact 0: the left wall (slot 0, x = 0) and grain 1.
        let mut xk = _mm512_loadu_pd(x.add(8));
        let mut sprev = avx512::overlap_power(constants, _mm512_sub_pd(_mm512_loadu_pd(x), xk));
        imp[0] = _mm512_fmadd_pd(wall_left, sprev, imp[0]);
        for k in 1..n {
            let xn = _mm512_loadu_pd(x.add(8 * (k + 1)));
            let s = avx512::overlap_power(constants, _mm512_sub_pd(xk, xn));
            grain(k, sprev, s, xk);
            sprev = s;
            xk = xn;
        }
        // Contact N: grain N and the right wall (slot N + 1).
        let s = avx512::overlap_power(
            constants,
            _mm512_sub_pd(xk, _mm512_loadu_pd(x.add(8 * (n + 1)))),
        );
        imp[1] = _mm512_fmadd_pd(wall_right, s, imp[1]);
        grain(n, sprev, s, xk);
    }
}
