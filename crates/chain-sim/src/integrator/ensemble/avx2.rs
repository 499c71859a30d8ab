//! The AVX2 sweep kernel over a group, as one or two vectors of 4 per
//! slot, with the single-chain AVX2 kernel's force and kick.

use super::LANES;
#[cfg(doc)]
use super::avx512::block_fast_avx512;
use super::group::GroupBlock;
use crate::integrator::avx2;

/// The AVX2 sweep kernel, lane-wise: the sweeps of [`block_fast_avx512`]
/// with the [`crate::integrator::avx2`] force, a group's lanes as `V`
/// vectors of 4 (two for a full group, independent, so that the two
/// halves' operations overlap; one for a half group, its low 4 lanes).
/// Per member
/// it performs the operations of `velocity_verlet::avx2::block_avx2` (the same
/// force, kick and drift, and the wall impulses formed alike) in the same
/// order, whichever `V`.
#[cfg(target_arch = "x86_64")]
#[allow(clippy::needless_range_loop)] // j indexes several vectors alike
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn block_fast_avx2<const V: usize>(b: &mut GroupBlock<'_>, steps: u64) {
    use std::arch::x86_64::*;
    let zero = _mm256_setzero_pd();
    // Left and right wall impulses, per vector.
    let mut imp = [[zero; V]; 2];
    // SAFETY: AVX2 and FMA are present (this function's contract).
    let constants: [avx2::ForceConstants; V] = std::array::from_fn(|j| unsafe {
        avx2::ForceConstants::new(b.floor.0[4 * j..4 * j + 4].try_into().unwrap())
    });
    let kicks = b.kicks;
    let (half, full) = (
        (&kicks.half_a[..], &kicks.half_b[..]),
        (&kicks.full_a[..], &kicks.full_b[..]),
    );
    // SAFETY (all): AVX2 and FMA are present and the slices hold N + 2
    // lanes.
    unsafe {
        let float = constants.iter().all(|c| c.float_range());
        let g = b.gravity.unwrap_or((&[], &[]));
        let factors = (half, full);
        match (b.gravity.is_some(), float) {
            (true, true) => steps_avx2::<V, true, true>(b, &constants, factors, g, steps, &mut imp),
            (true, false) => {
                steps_avx2::<V, true, false>(b, &constants, factors, g, steps, &mut imp)
            }
            (false, true) => {
                steps_avx2::<V, false, true>(b, &constants, factors, g, steps, &mut imp)
            }
            (false, false) => {
                steps_avx2::<V, false, false>(b, &constants, factors, g, steps, &mut imp)
            }
        }
        let mut left = [0.0; LANES];
        let mut right = [0.0; LANES];
        for j in 0..V {
            _mm256_storeu_pd(left.as_mut_ptr().add(4 * j), imp[0][j]);
            _mm256_storeu_pd(right.as_mut_ptr().add(4 * j), imp[1][j]);
        }
        for l in 0..4 * V {
            b.impulse_left.0[l] += left[l];
            b.impulse_right.0[l] -= right[l];
        }
    }
}

/// `steps` steps of velocity Verlet: a half kick and drift, whole kicks and
/// drifts, a last half kick (the kicks' factors `(half, full)`, gravity's
/// increments `(full, half)` with `GRAVITY`, the estimate `FLOAT` picks).
///
/// # Safety
/// As [`sweep_avx2`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[allow(clippy::type_complexity)] // the factors as the kicks hold them
unsafe fn steps_avx2<const V: usize, const GRAVITY: bool, const FLOAT: bool>(
    b: &mut GroupBlock<'_>,
    constants: &[avx2::ForceConstants; V],
    (half, full): ((&[f64], &[f64]), (&[f64], &[f64])),
    (g_full, g_half): (&[f64], &[f64]),
    steps: u64,
    imp: &mut [[std::arch::x86_64::__m256d; V]; 2],
) {
    let dt = b.dt;
    // SAFETY: as this function's.
    unsafe {
        sweep_avx2::<V, true, GRAVITY, FLOAT>(b, constants, half, g_half, 0.5 * dt, imp);
        for _ in 1..steps {
            sweep_avx2::<V, true, GRAVITY, FLOAT>(b, constants, full, g_full, dt, imp);
        }
        sweep_avx2::<V, false, GRAVITY, FLOAT>(b, constants, half, g_half, 0.5 * dt, imp);
    }
}

/// One AVX2 sweep over the contacts and grains of a group, as
/// `sweep_avx512`, each slot's first 4·`V` lanes as `V` vectors of 4
/// (`imp`: left then right wall, each per vector).
///
/// # Safety
/// AVX2 and FMA must be present; `b.x`, `b.v` hold N + 2 lanes, `ab`
/// N + 2 doubles each, `b.c` N + 1.
#[cfg(target_arch = "x86_64")]
#[allow(clippy::needless_range_loop)] // j indexes several vectors alike
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn sweep_avx2<const V: usize, const DRIFT: bool, const GRAVITY: bool, const FLOAT: bool>(
    b: &mut GroupBlock<'_>,
    constants: &[avx2::ForceConstants; V],
    (a, bk): (&[f64], &[f64]),
    g: &[f64],
    weight: f64,
    imp: &mut [[std::arch::x86_64::__m256d; V]; 2],
) {
    use std::arch::x86_64::*;
    type Vs<const V: usize> = [__m256d; V];
    let n = b.n;
    let x = b.x.as_mut_ptr().cast::<f64>();
    let v = b.v.as_mut_ptr().cast::<f64>();
    // SAFETY (loads and stores): slot s lives at 8s..8s+8, s ≤ N + 1.
    unsafe {
        let zero = _mm256_setzero_pd();
        let dtv = _mm256_set1_pd(b.dt);
        // The wall forces' weights as the single kernel forms them.
        let wall_left = _mm256_set1_pd(weight * *b.c.get_unchecked(0));
        let wall_right = _mm256_set1_pd(weight * *b.c.get_unchecked(n));
        let load = |k: usize| {
            let mut out = [zero; V];
            for (j, o) in out.iter_mut().enumerate() {
                *o = _mm256_loadu_pd(x.add(8 * k + 4 * j));
            }
            out
        };
        let start = |left: Vs<V>, right: Vs<V>| {
            let d = _mm256_sub_pd(left[0], right[0]);
            let mut out = [avx2::start::<FLOAT>(&constants[0], d); V];
            for j in 1..V {
                out[j] = avx2::start::<FLOAT>(&constants[j], _mm256_sub_pd(left[j], right[j]));
            }
            out
        };
        let finish = |started: [avx2::Started; V]| {
            let mut out = [zero; V];
            for j in 0..V {
                out[j] = avx2::finish(&constants[j], started[j]);
            }
            out
        };
        // Grain k (1 ≤ k ≤ N): kicked by contacts k − 1 and k, drifted.
        let grain = |k: usize, sprev: Vs<V>, s: Vs<V>, xk: Vs<V>| {
            let o = 8 * k;
            let ak = _mm256_set1_pd(*a.get_unchecked(k));
            let bk = _mm256_set1_pd(*bk.get_unchecked(k));
            let mut vk = [zero; V];
            for j in 0..V {
                vk[j] = avx2::kick(_mm256_loadu_pd(v.add(o + 4 * j)), ak, sprev[j], bk, s[j]);
            }
            if GRAVITY {
                let gk = _mm256_set1_pd(*g.get_unchecked(k));
                for vj in &mut vk {
                    *vj = _mm256_add_pd(*vj, gk);
                }
            }
            for j in 0..V {
                _mm256_storeu_pd(v.add(o + 4 * j), vk[j]);
            }
            if DRIFT {
                for j in 0..V {
                    _mm256_storeu_pd(x.add(o + 4 * j), _mm256_fmadd_pd(dtv, vk[j], xk[j]));
                }
            }
        };
        // Contact 0: the left wall (slot 0, x = 0) and grain 1.
        let mut xk = load(1);
        let mut sprev = finish(start(load(0), xk));
        for j in 0..V {
            imp[0][j] = _mm256_fmadd_pd(wall_left, sprev[j], imp[0][j]);
        }
        // Contact k + 1 is started before contact k is finished (the same
        // operations per lane, in an order with more of them in flight).
        // Two contacts ahead: k + 1 and k + 2 started (slot n + 2 is past
        // the right wall, so the last start reuses its slot: never finished).
        let slot = |k: usize| k.min(n + 1);
        let mut xn = load(2);
        let mut xnn = load(slot(3));
        let mut started = start(xk, xn);
        let mut started2 = start(xn, xnn);
        for k in 1..n {
            let x3 = load(slot(k + 3));
            let next = start(xnn, x3);
            let s = finish(started);
            grain(k, sprev, s, xk);
            sprev = s;
            xk = xn;
            xn = xnn;
            xnn = x3;
            started = started2;
            started2 = next;
        }
        // Contact N: grain N and the right wall (slot N + 1), started last.
        let s = finish(started);
        for j in 0..V {
            imp[1][j] = _mm256_fmadd_pd(wall_right, s[j], imp[1][j]);
        }
        grain(n, sprev, s, xk);
    }
}
