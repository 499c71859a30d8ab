//! The exact kernel: two passes per step (forces, then kick and drift),
//! plain IEEE adds, multiplies and correctly rounded square roots, no
//! fused multiply-add, so its portable and AVX2 builds agree bit for bit.

use chain_physics::hertz;

use super::Block;

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(super) unsafe fn block_exact_avx2(k: &mut Block<'_>, steps: u64) {
    block_exact(k, steps)
}

/// Exact kernel: forces, then half kick + drift, then (steps − 1) ×
/// (forces, full kick + drift), then forces and the closing half kick;
/// with gravity, its increment after every kick.
#[inline(always)]
pub(super) fn block_exact(k: &mut Block<'_>, steps: u64) {
    match k.gravity {
        Some(g) => block_exact_with::<true>(k, steps, g),
        None => block_exact_with::<false>(k, steps, (&[], &[])),
    }
}

#[inline(always)]
fn block_exact_with<const GRAVITY: bool>(
    k: &mut Block<'_>,
    steps: u64,
    (g_full, g_half): (&[f64], &[f64]),
) {
    let lanes = k.lanes;
    let dt = k.dt;
    let right = k.n + 1;
    forces(k.x, k.f, k.c, k.floor, lanes);
    // Wall impulses, trapezoidal in the forces exactly as the kicks use them.
    let mut imp_left = k.impulse[0] + 0.5 * dt * k.f[1];
    let mut imp_right = k.impulse[1] - 0.5 * dt * k.f[right];
    kick_drift::<GRAVITY>(k.x, k.v, k.f, (k.half, g_half), dt, lanes);
    for _ in 1..steps {
        forces(k.x, k.f, k.c, k.floor, lanes);
        imp_left += dt * k.f[1];
        imp_right -= dt * k.f[right];
        kick_drift::<GRAVITY>(k.x, k.v, k.f, (k.full, g_full), dt, lanes);
    }
    forces(k.x, k.f, k.c, k.floor, lanes);
    imp_left += 0.5 * dt * k.f[1];
    imp_right -= 0.5 * dt * k.f[right];
    kick::<GRAVITY>(k.v, k.f, (k.half, g_half), lanes);
    k.impulse = [imp_left, imp_right];
}

/// f[k+1] = c_k · δ^{3/2}, δ = x_k − x_{k+1} when above the floor, else 0
/// ([`hertz::closed_force`]: the same expression, c·(δ·√δ)).
#[inline(always)]
fn forces(x: &[f64], f: &mut [f64], c: &[f64], floor: f64, lanes: usize) {
    let x0 = &x[..lanes];
    let x1 = &x[1..lanes + 1];
    let out = &mut f[1..lanes + 1];
    let c = &c[..lanes];
    for i in 0..lanes {
        let d = x0[i] - x1[i];
        let d = if d > floor { d } else { 0.0 };
        out[i] = hertz::closed_force(c[i], d);
    }
}

/// v_i += w_i (f_i − f_{i+1}) (then + g_i with `GRAVITY`); x_i += dt v_i.
#[inline(always)]
fn kick_drift<const GRAVITY: bool>(
    x: &mut [f64],
    v: &mut [f64],
    f: &[f64],
    (w, g): (&[f64], &[f64]),
    dt: f64,
    lanes: usize,
) {
    let x = &mut x[..lanes];
    let v = &mut v[..lanes];
    let f0 = &f[..lanes];
    let f1 = &f[1..lanes + 1];
    let w = &w[..lanes];
    let g = if GRAVITY { &g[..lanes] } else { g };
    for i in 0..lanes {
        let vi = v[i] + w[i] * (f0[i] - f1[i]);
        let vi = if GRAVITY { vi + g[i] } else { vi };
        v[i] = vi;
        x[i] += dt * vi;
    }
}

/// v_i += w_i (f_i − f_{i+1}) (+ g_i with `GRAVITY`, summed first: the
/// general engine's closing kick).
#[inline(always)]
fn kick<const GRAVITY: bool>(v: &mut [f64], f: &[f64], (w, g): (&[f64], &[f64]), lanes: usize) {
    let v = &mut v[..lanes];
    let f0 = &f[..lanes];
    let f1 = &f[1..lanes + 1];
    let w = &w[..lanes];
    let g = if GRAVITY { &g[..lanes] } else { g };
    for i in 0..lanes {
        let kick = w[i] * (f0[i] - f1[i]);
        v[i] += if GRAVITY { kick + g[i] } else { kick };
    }
}
