//! The exact kernel, lane-wise over a group: plain IEEE operations in
//! the order of `velocity_verlet::exact::block_exact`, built for AVX-512, AVX2
//! or the baseline ISA alone (the portable kernel).

use chain_physics::hertz;

use super::group::GroupBlock;
use super::{HALF, LANES};

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
pub(super) unsafe fn block_exact_avx512(b: &mut GroupBlock<'_>, steps: u64, half: bool) {
    block_exact_of(b, steps, half)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(super) unsafe fn block_exact_avx2(b: &mut GroupBlock<'_>, steps: u64, half: bool) {
    block_exact_of(b, steps, half)
}

/// The exact kernel built for the baseline ISA alone (SSE2 on x86-64,
/// NEON on aarch64), no target feature:
/// [`Kernel::Portable`](crate::engine::kernel::Kernel::Portable). The lane
/// loops are plain Rust that the compiler vectorises (`sqrtpd`, `mulpd`:
/// bench/portable-asm.sh checks this function's assembly); per lane the
/// operations of the exact kernel, so its bits are the exact kernel's.
#[inline(never)]
pub(super) fn block_portable(b: &mut GroupBlock<'_>, steps: u64, half: bool) {
    block_exact_of(b, steps, half)
}

/// [`block_exact`] over a full group's 8 lanes, or a half group's low 4.
#[inline(always)]
fn block_exact_of(b: &mut GroupBlock<'_>, steps: u64, half: bool) {
    if half {
        block_exact::<HALF>(b, steps)
    } else {
        block_exact::<LANES>(b, steps)
    }
}

/// The exact kernel, lane-wise over lanes 0..W: forces, then half kick +
/// drift, then (steps − 1) × (forces, full kick + drift), then forces and
/// the closing half kick; per lane the operations of
/// `velocity_verlet::exact::block_exact`.
#[inline(always)]
fn block_exact<const W: usize>(b: &mut GroupBlock<'_>, steps: u64) {
    let dt = b.dt;
    let n = b.n;
    let right = n + 1;
    forces::<W>(b);
    let mut imp_left = *b.impulse_left;
    let mut imp_right = *b.impulse_right;
    for l in 0..W {
        imp_left.0[l] += 0.5 * dt * b.f[1].0[l];
        imp_right.0[l] -= 0.5 * dt * b.f[right].0[l];
    }
    kick_drift::<W>(b, false);
    for _ in 1..steps {
        forces::<W>(b);
        for l in 0..W {
            imp_left.0[l] += dt * b.f[1].0[l];
            imp_right.0[l] -= dt * b.f[right].0[l];
        }
        kick_drift::<W>(b, true);
    }
    forces::<W>(b);
    for l in 0..W {
        imp_left.0[l] += 0.5 * dt * b.f[1].0[l];
        imp_right.0[l] -= 0.5 * dt * b.f[right].0[l];
    }
    kick::<W>(b);
    *b.impulse_left = imp_left;
    *b.impulse_right = imp_right;
}

/// f[k+1] = c_k · δ^{3/2} for contacts k = 0..=N, δ = x_k − x_{k+1} when
/// above the floor, else 0.
#[inline(always)]
fn forces<const W: usize>(b: &mut GroupBlock<'_>) {
    let floor = b.floor.0;
    for k in 0..=b.n {
        let (x0, x1) = (b.x[k].0, b.x[k + 1].0);
        let c = b.c[k];
        let out = &mut b.f[k + 1].0;
        for l in 0..W {
            let d = hertz::overlap(x0[l], x1[l]);
            let d = if d > floor[l] { d } else { 0.0 };
            out[l] = hertz::closed_force(c, d);
        }
    }
}

/// v_i += w_i (f_i − f_{i+1}) (then + g_i with gravity); x_i += dt v_i
/// for the grains, with w the full (`full`) or half kick factors.
#[inline(always)]
fn kick_drift<const W: usize>(b: &mut GroupBlock<'_>, full: bool) {
    match b.gravity {
        Some((g_full, g_half)) => {
            kick_drift_with::<W, true>(b, full, if full { g_full } else { g_half })
        }
        None => kick_drift_with::<W, false>(b, full, &[]),
    }
}

#[inline(always)]
#[allow(clippy::needless_range_loop)] // i indexes x, v, f, w and g alike
fn kick_drift_with<const W: usize, const GRAVITY: bool>(
    b: &mut GroupBlock<'_>,
    full: bool,
    g: &[f64],
) {
    let dt = b.dt;
    let w = if full { b.full } else { b.half };
    for i in 1..=b.n {
        let (f0, f1) = (b.f[i].0, b.f[i + 1].0);
        let wi = w[i];
        let gi = if GRAVITY { g[i] } else { 0.0 };
        let (x, v) = (&mut b.x[i].0, &mut b.v[i].0);
        // Every lane's new v and x before any store, so that the compiler
        // need not prove x and v apart to build the lanes as vectors.
        let vi: [f64; W] = std::array::from_fn(|l| {
            let vi = v[l] + wi * (f0[l] - f1[l]);
            if GRAVITY { vi + gi } else { vi }
        });
        let xi: [f64; W] = std::array::from_fn(|l| x[l] + dt * vi[l]);
        v[..W].copy_from_slice(&vi);
        x[..W].copy_from_slice(&xi);
    }
}

/// The closing half kick v_i += w_i (f_i − f_{i+1}) (+ g_i with gravity,
/// summed first, as the single-chain kernel does).
#[inline(always)]
fn kick<const W: usize>(b: &mut GroupBlock<'_>) {
    match b.gravity {
        Some((_, g_half)) => kick_with::<W, true>(b, g_half),
        None => kick_with::<W, false>(b, &[]),
    }
}

#[inline(always)]
#[allow(clippy::needless_range_loop)] // i indexes v, f, w and g alike
fn kick_with<const W: usize, const GRAVITY: bool>(b: &mut GroupBlock<'_>, g: &[f64]) {
    for i in 1..=b.n {
        let (f0, f1) = (b.f[i].0, b.f[i + 1].0);
        let wi = b.half[i];
        let gi = if GRAVITY { g[i] } else { 0.0 };
        let v = &mut b.v[i].0;
        let vi: [f64; W] = std::array::from_fn(|l| {
            let kick = wi * (f0[l] - f1[l]);
            v[l] + if GRAVITY { kick + gi } else { kick }
        });
        v[..W].copy_from_slice(&vi);
    }
}
