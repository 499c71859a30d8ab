//! The AVX-512 kernel: one fused pass per step, the neighbours shifted in
//! registers (`valignq`), δ^{3/2} from [`crate::integrator::avx512`].

use super::Block;
use crate::integrator::avx512::{self, ForceConstants};

/// The AVX-512 kernel: `steps + 1` fused sweeps (half kick + drift,
/// `steps − 1` × full kick + drift, closing half kick). In each sweep,
/// vector j of contacts needs slots 8j..8j+8 of x (its own vector and the
/// first lane of the next, shifted in with `valignq`), and vector j of
/// grains needs contacts 8j−1..8j+7 (the last lane of the previous force
/// vector, carried in a register). The next vector's x is loaded before
/// this one's is drifted, so one left-to-right pass is a whole step.
#[target_feature(enable = "avx512f")]
pub(super) unsafe fn block_avx512(k: &mut Block<'_>, steps: u64) {
    use std::arch::x86_64::*;

    let vectors = k.lanes / 8;
    let right_vector = k.n / 8;
    let right_lane = k.n % 8;
    let x = k.x.as_mut_ptr();
    let v = k.v.as_mut_ptr();
    let c = k.c.as_ptr();
    let zero = _mm512_setzero_pd();
    let mut imp_left = zero;
    let mut imp_right = zero;

    let p = Sweep {
        x,
        v,
        c,
        vectors,
        right_vector,
        dt: k.dt,
        floor: k.floor,
    };
    let half = (k.kicks.half_a.as_ptr(), k.kicks.half_b.as_ptr());
    let full = (k.kicks.full_a.as_ptr(), k.kicks.full_b.as_ptr());
    let gravity = k.gravity.is_some();
    let (g_full, g_half) = k
        .gravity
        .map_or((std::ptr::null(), std::ptr::null()), |(full, half)| {
            (full.as_ptr(), half.as_ptr())
        });
    let mut sweep_once = |ab: (*const f64, *const f64), g: *const f64, weight: f64, drift: bool| {
        let impulses = (&mut imp_left, &mut imp_right);
        // SAFETY (both): AVX-512F is present (this function's contract) and
        // the buffers have the layout `sweep` reads.
        if gravity {
            unsafe { sweep::<true>(&p, ab, g, weight, drift, impulses) };
        } else {
            unsafe { sweep::<false>(&p, ab, g, weight, drift, impulses) };
        }
    };
    let dt = k.dt;
    sweep_once(half, g_half, 0.5 * dt, true);
    for _ in 1..steps {
        sweep_once(full, g_full, dt, true);
    }
    sweep_once(half, g_half, 0.5 * dt, false);

    let mut left = [0.0; 8];
    let mut right = [0.0; 8];
    // SAFETY: 8 doubles each.
    unsafe {
        _mm512_storeu_pd(left.as_mut_ptr(), imp_left);
        _mm512_storeu_pd(right.as_mut_ptr(), imp_right);
    }
    k.impulse[0] += left[0];
    k.impulse[1] -= right[right_lane];
}

struct Sweep {
    x: *mut f64,
    v: *mut f64,
    c: *const f64,
    vectors: usize,
    right_vector: usize,
    dt: f64,
    floor: f64,
}

/// One sweep: δ^{3/2} at the current x, the kick with the factors
/// `(A, B)` of [`avx512::KickFactors`] (then + g with `GRAVITY`), the
/// drift if asked; `weight` × the wall forces is added to the impulse accumulators
/// (left, right).
///
/// # Safety
/// AVX-512F must be present; `x` must hold `8·vectors + 8` doubles and
/// `v`, `c`, both factor arrays and, with `GRAVITY`, `g` `8·vectors`.
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn sweep<const GRAVITY: bool>(
    p: &Sweep,
    (a, b): (*const f64, *const f64),
    g: *const f64,
    weight: f64,
    drift: bool,
    (imp_left, imp_right): (
        &mut std::arch::x86_64::__m512d,
        &mut std::arch::x86_64::__m512d,
    ),
) {
    use std::arch::x86_64::*;
    let zero = _mm512_setzero_pd();
    // SAFETY: AVX-512F is present (this function's contract).
    let constants = unsafe { ForceConstants::new(&[p.floor; 8]) };
    let dtv = _mm512_set1_pd(p.dt);
    let weight = _mm512_set1_pd(weight);
    let (x, v, c) = (p.x, p.v, p.c);
    let mut carry = zero;
    // SAFETY (all loads and stores): offsets stay below the lengths above.
    let mut xj = unsafe { _mm512_loadu_pd(x) };
    for j in 0..p.vectors {
        let o = 8 * j;
        let xn = unsafe { _mm512_loadu_pd(x.add(o + 8)) };
        let xs = _mm512_castsi512_pd(_mm512_alignr_epi64::<1>(
            _mm512_castpd_si512(xn),
            _mm512_castpd_si512(xj),
        ));
        let s = avx512::overlap_power(&constants, _mm512_sub_pd(xj, xs));
        let sprev = _mm512_castsi512_pd(_mm512_alignr_epi64::<7>(
            _mm512_castpd_si512(s),
            _mm512_castpd_si512(carry),
        ));
        let vj = unsafe {
            avx512::kick(
                _mm512_loadu_pd(v.add(o)),
                _mm512_loadu_pd(a.add(o)),
                sprev,
                _mm512_loadu_pd(b.add(o)),
                s,
            )
        };
        let vj = if GRAVITY {
            _mm512_add_pd(vj, unsafe { _mm512_loadu_pd(g.add(o)) })
        } else {
            vj
        };
        unsafe { _mm512_storeu_pd(v.add(o), vj) };
        if drift {
            unsafe { _mm512_storeu_pd(x.add(o), _mm512_fmadd_pd(dtv, vj, xj)) };
        }
        // The wall contacts' weights as the lanes kernel forms them:
        // weight × c, then times δ^{3/2}.
        if j == 0 {
            let wc = _mm512_mul_pd(weight, unsafe { _mm512_loadu_pd(c) });
            *imp_left = _mm512_fmadd_pd(wc, s, *imp_left);
        }
        if j == p.right_vector {
            let wc = _mm512_mul_pd(weight, unsafe { _mm512_loadu_pd(c.add(o)) });
            *imp_right = _mm512_fmadd_pd(wc, s, *imp_right);
        }
        carry = s;
        xj = xn;
    }
}
