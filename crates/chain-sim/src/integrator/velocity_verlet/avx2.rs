//! The AVX2 kernel: two passes per step (δ^{3/2} of every contact from
//! [`crate::integrator::avx2`], then the fused kick and drift).

use super::Block;
use super::split::{self, SharedPtr, Turn};
use crate::integrator::avx2;

/// The AVX2 kernel: per sweep, δ^{3/2} of every contact from [`avx2`]
/// into the scratch `f` (s_k at `f[k]`), then the kick with the factors
/// `(A, B)` of
/// [`KickFactors`](crate::integrator::avx512::KickFactors) and the
/// drift; `steps + 1` sweeps as in
/// [`block_avx512`](super::avx512::block_avx512) (half kick + drift,
/// `steps − 1` × full kick + drift, closing half kick). Per contact and
/// grain it performs the operations of the lanes kernel
/// (`ensemble::sweep_avx2`) in the same order. Two passes rather than the
/// AVX-512 kernel's one: AVX2 has no single-instruction shift across a
/// vector's halves, and on Zen 3 one fused pass with the shifts was no
/// faster (docs/benchmarks.md; neither beats the exact kernel for a
/// single chain there).
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn block_avx2(k: &mut Block<'_>, steps: u64) {
    let n = k.n;
    // SAFETY: AVX2 and FMA are present (this function's contract).
    let constants = unsafe { avx2::ForceConstants::new(&[k.floor; 4]) };
    let (wall_left, wall_right) = (k.c[0], k.c[n]);
    let (mut imp_left, mut imp_right) = (0.0f64, 0.0f64);
    let half = (&k.kicks.half_a[..], &k.kicks.half_b[..]);
    let full = (&k.kicks.full_a[..], &k.kicks.full_b[..]);
    let (g_full, g_half) = k.gravity.unwrap_or((&[], &[]));
    let gravity = k.gravity.is_some();
    let mut sweep =
        |k: &mut Block<'_>, ab: (&[f64], &[f64]), g: &[f64], weight: f64, drift: bool| {
            // SAFETY (both): AVX2 and FMA are present; `x` holds lanes + 8
            // doubles, `f` lanes + 8, `v`, the factors and `g` (with
            // gravity) lanes.
            unsafe { powers_avx2(k.x, k.f, &constants, k.lanes) };
            // The wall contacts' weights as the lanes kernel forms them:
            // weight × c, then times δ^{3/2}, fused.
            imp_left = (weight * wall_left).mul_add(k.f[0], imp_left);
            imp_right = (weight * wall_right).mul_add(k.f[n], imp_right);
            // No contact left of the left wall.
            let before = std::arch::x86_64::_mm256_setzero_pd();
            let (x, v, f, lanes) = (&mut *k.x, &mut *k.v, &*k.f, k.lanes);
            if gravity {
                unsafe { kick_drift_avx2::<true>(x, v, f, before, ab, g, k.dt, lanes, drift) };
            } else {
                unsafe { kick_drift_avx2::<false>(x, v, f, before, ab, g, k.dt, lanes, drift) };
            }
        };
    let dt = k.dt;
    sweep(k, half, g_half, 0.5 * dt, true);
    for _ in 1..steps {
        sweep(k, full, g_full, dt, true);
    }
    sweep(k, half, g_half, 0.5 * dt, false);
    k.impulse[0] += imp_left;
    k.impulse[1] -= imp_right;
}

/// [`block_avx2`] with the slots split over `threads` threads
/// ([`split`]): per sweep each thread takes the powers of its contacts,
/// waits for its neighbours, kicks and drifts its slots and waits again. The
/// same operations on every contact and grain, so the same bits.
///
/// # Safety
/// AVX2 and FMA must be present.
pub(super) unsafe fn block_avx2_split(k: &mut Block<'_>, steps: u64, threads: usize) {
    let parts = Parts {
        x: SharedPtr(k.x.as_mut_ptr()),
        v: SharedPtr(k.v.as_mut_ptr()),
        f: SharedPtr(k.f.as_mut_ptr()),
        factors: [
            (&k.kicks.half_a[..], &k.kicks.half_b[..]),
            (&k.kicks.full_a[..], &k.kicks.full_b[..]),
        ],
        gravity: k.gravity.map(|(full, half)| [half, full]),
        walls: (k.c[0], k.c[k.n]),
        n: k.n,
        dt: k.dt,
        floor: k.floor,
    };
    let impulses = split::on_threads(k.lanes, threads, &parts, |own, _, range, turn| {
        // SAFETY: AVX2 and FMA are present (this function's contract); the
        // threads keep to the ranges of `split::ranges`.
        unsafe { range_avx2(own, range, turn, steps) }
    });
    for (left, right) in impulses {
        k.impulse[0] += left.unwrap_or(0.0);
        k.impulse[1] -= right.unwrap_or(0.0);
    }
}

/// What the threads of a split AVX2 block share.
#[derive(Clone)]
struct Parts<'a> {
    x: SharedPtr<f64>,
    v: SharedPtr<f64>,
    f: SharedPtr<f64>,
    /// The half and full kicks' factors (A, B).
    factors: [(&'a [f64], &'a [f64]); 2],
    /// Gravity's increments, half and full, when the chain has gravity.
    gravity: Option<[&'a [f64]; 2]>,
    /// The wall contacts' coefficients c₀ and c_N.
    walls: (f64, f64),
    n: usize,
    dt: f64,
    floor: f64,
}

/// One thread's part of a split AVX2 block: slots and contacts `lo..hi`.
/// Each pass ends in step with the neighbours ([`Turn::pass_done`]): the
/// powers pass reads x of `lo..hi + 4` and writes only its own contacts'
/// powers; the kick reads the powers of `lo − 4..hi` and writes only its
/// own slots. Returns the sums of the
/// wall impulses of the walls whose contacts it holds (the left wall's is
/// contact 0, the right wall's contact N).
///
/// # Safety
/// AVX2 and FMA must be present; every thread of the lock step must run
/// this with the same `p` and `steps`, on the ranges of
/// [`split::ranges`].
#[target_feature(enable = "avx2,fma")]
unsafe fn range_avx2(
    p: &Parts<'_>,
    range: std::ops::Range<usize>,
    mut turn: Turn<'_>,
    steps: u64,
) -> (Option<f64>, Option<f64>) {
    use std::arch::x86_64::*;
    let (lo, hi) = (range.start, range.end);
    // SAFETY: AVX2 and FMA are present (this function's contract).
    let constants = unsafe { avx2::ForceConstants::new(&[p.floor; 4]) };
    let holds_left = lo == 0;
    let holds_right = (lo..hi).contains(&p.n);
    let (mut imp_left, mut imp_right) = (0.0f64, 0.0f64);
    let mut sweep = |which: usize, weight: f64, drift: bool| {
        // SAFETY (every slice and load): within the buffers (x and f hold
        // lanes + 8 doubles, hi ≤ lanes); within a pass no thread writes
        // what another reads (this function's doc).
        let (x, out) = unsafe { (p.x.slice(lo..hi + 4), p.f.slice_mut(lo..hi)) };
        unsafe { powers_avx2(x, out, &constants, hi - lo) };
        if holds_left {
            imp_left = (weight * p.walls.0).mul_add(out[0], imp_left);
        }
        if holds_right {
            imp_right = (weight * p.walls.1).mul_add(out[p.n - lo], imp_right);
        }
        turn.pass_done();
        let before = if lo == 0 {
            _mm256_setzero_pd()
        } else {
            unsafe { _mm256_loadu_pd(p.f.0.add(lo - 4)) }
        };
        let (x, v, f) = unsafe {
            (
                p.x.slice_mut(lo..hi),
                p.v.slice_mut(lo..hi),
                p.f.slice(lo..hi),
            )
        };
        let (a, b) = p.factors[which];
        let ab = (&a[lo..hi], &b[lo..hi]);
        match p.gravity {
            Some(g) => unsafe {
                kick_drift_avx2::<true>(
                    x,
                    v,
                    f,
                    before,
                    ab,
                    &g[which][lo..hi],
                    p.dt,
                    hi - lo,
                    drift,
                )
            },
            None => unsafe {
                kick_drift_avx2::<false>(x, v, f, before, ab, &[], p.dt, hi - lo, drift)
            },
        }
        turn.pass_done();
    };
    sweep(0, 0.5 * p.dt, true);
    for _ in 1..steps {
        sweep(1, p.dt, true);
    }
    sweep(0, 0.5 * p.dt, false);
    (
        holds_left.then_some(imp_left),
        holds_right.then_some(imp_right),
    )
}

/// (a₁, a₂, a₃, b₀): `a` shifted one lane down, `b`'s first lane in. The
/// AVX2 passes shift in registers rather than load at an offset of one
/// lane: a load across two recent vector stores cannot be forwarded from
/// them and waits for both to reach the cache, which at N = 38 chained
/// the passes one after the other.
#[target_feature(enable = "avx2")]
#[inline]
fn shift_in(
    a: std::arch::x86_64::__m256d,
    b: std::arch::x86_64::__m256d,
) -> std::arch::x86_64::__m256d {
    use std::arch::x86_64::*;
    _mm256_shuffle_pd::<0b0101>(a, _mm256_permute2f128_pd::<0x21>(a, b))
}

/// s_k = δ_k^{3/2} of contacts k = 0..lanes into `f[k]` (δ_k =
/// x_k − x_{k+1}; +0 for open contacts).
///
/// # Safety
/// AVX2 and FMA must be present; `x` must hold `lanes + 4` doubles, `f`
/// `lanes`, `lanes` a multiple of 4.
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn powers_avx2(x: &[f64], f: &mut [f64], constants: &avx2::ForceConstants, lanes: usize) {
    // SAFETY: as this function's.
    unsafe {
        if constants.float_range() {
            powers_avx2_by::<true>(x, f, constants, lanes)
        } else {
            powers_avx2_by::<false>(x, f, constants, lanes)
        }
    }
}

/// [`powers_avx2`] with the estimate `FLOAT` picks (`avx2::start`).
///
/// # Safety
/// As [`powers_avx2`].
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn powers_avx2_by<const FLOAT: bool>(
    x: &[f64],
    f: &mut [f64],
    constants: &avx2::ForceConstants,
    lanes: usize,
) {
    use std::arch::x86_64::*;
    debug_assert!(x.len() >= lanes + 4 && f.len() >= lanes);
    let (x, f) = (x.as_ptr(), f.as_mut_ptr());
    // SAFETY (loads and stores): offsets below lanes + 4 ≤ the lengths.
    unsafe {
        let mut xo = _mm256_loadu_pd(x);
        for o in (0..lanes).step_by(4) {
            let xn = _mm256_loadu_pd(x.add(o + 4));
            let d = _mm256_sub_pd(xo, shift_in(xo, xn));
            let s = avx2::finish(constants, avx2::start::<FLOAT>(constants, d));
            _mm256_storeu_pd(f.add(o), s);
            xo = xn;
        }
    }
}

/// v_i += A_i s_{i−1} − B_i s_i (s_k = `f[k]`; `before` holds the four
/// contacts left of slot 0, zeros at the left wall), then + g_i with
/// `GRAVITY`, then x_i += dt v_i if `drift`, for slots 0..lanes.
///
/// # Safety
/// AVX2 and FMA must be present; `x`, `v`, `f`, both factor arrays and,
/// with `GRAVITY`, `g` must hold `lanes` doubles, `lanes` a multiple of 4.
#[target_feature(enable = "avx2,fma")]
#[inline]
#[allow(clippy::too_many_arguments)] // one kernel pass: every buffer it touches
unsafe fn kick_drift_avx2<const GRAVITY: bool>(
    x: &mut [f64],
    v: &mut [f64],
    f: &[f64],
    before: std::arch::x86_64::__m256d,
    (a, b): (&[f64], &[f64]),
    g: &[f64],
    dt: f64,
    lanes: usize,
    drift: bool,
) {
    use std::arch::x86_64::*;
    debug_assert!(x.len() >= lanes && v.len() >= lanes && f.len() >= lanes);
    debug_assert!(a.len() >= lanes && b.len() >= lanes && (!GRAVITY || g.len() >= lanes));
    let dtv = _mm256_set1_pd(dt);
    let (x, v, f, a, b, g) = (
        x.as_mut_ptr(),
        v.as_mut_ptr(),
        f.as_ptr(),
        a.as_ptr(),
        b.as_ptr(),
        g.as_ptr(),
    );
    // SAFETY (loads and stores): offsets below lanes ≤ the lengths.
    unsafe {
        // The contacts before this vector's: (s₋₄..s₋₁).
        let mut before = before;
        for o in (0..lanes).step_by(4) {
            let s = _mm256_loadu_pd(f.add(o));
            // (s_{o−1}, s_o, s_{o+1}, s_{o+2}).
            let sprev = _mm256_shuffle_pd::<0b0101>(_mm256_permute2f128_pd::<0x21>(before, s), s);
            let vo = avx2::kick(
                _mm256_loadu_pd(v.add(o)),
                _mm256_loadu_pd(a.add(o)),
                sprev,
                _mm256_loadu_pd(b.add(o)),
                s,
            );
            let vo = if GRAVITY {
                _mm256_add_pd(vo, _mm256_loadu_pd(g.add(o)))
            } else {
                vo
            };
            _mm256_storeu_pd(v.add(o), vo);
            if drift {
                let xo = _mm256_loadu_pd(x.add(o));
                _mm256_storeu_pd(x.add(o), _mm256_fmadd_pd(dtv, vo, xo));
            }
            before = s;
        }
    }
}
