//! The exact kernel: two passes per step (forces, then kick and drift),
//! plain IEEE adds, multiplies and correctly rounded square roots, no
//! fused multiply-add, so its portable and AVX2 builds agree bit for bit.

use chain_physics::hertz;

use super::Block;
use super::split::{self, SharedPtr, Turn};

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
    let (x, v, f) = (
        &mut k.x[..lanes + 1],
        &mut k.v[..lanes],
        &mut k.f[..lanes + 1],
    );
    forces(x, &mut f[1..], k.c, k.floor);
    // Wall impulses, trapezoidal in the forces exactly as the kicks use them.
    let mut imp_left = k.impulse[0] + 0.5 * dt * f[1];
    let mut imp_right = k.impulse[1] - 0.5 * dt * f[right];
    kick_drift::<GRAVITY>(&mut x[..lanes], v, f, (k.half, g_half), dt);
    for _ in 1..steps {
        forces(x, &mut f[1..], k.c, k.floor);
        imp_left += dt * f[1];
        imp_right -= dt * f[right];
        kick_drift::<GRAVITY>(&mut x[..lanes], v, f, (k.full, g_full), dt);
    }
    forces(x, &mut f[1..], k.c, k.floor);
    imp_left += 0.5 * dt * f[1];
    imp_right -= 0.5 * dt * f[right];
    kick::<GRAVITY>(v, f, (k.half, g_half));
    k.impulse = [imp_left, imp_right];
}

/// [`block_exact`] with the slots split over `threads` threads
/// ([`split`]), the AVX2 build where the CPU has AVX2: the same
/// operations on every contact and grain, so the same bits.
#[cfg(target_arch = "x86_64")]
pub(super) fn block_exact_split(k: &mut Block<'_>, steps: u64, threads: usize) {
    split_with(k, steps, threads, crate::engine::cpu::has_avx2());
}

/// [`block_exact_split`] of the portable build (no target feature), for
/// the portable kernel and CPUs other than x86-64.
pub(super) fn block_exact_split_portable(k: &mut Block<'_>, steps: u64, threads: usize) {
    split_with(k, steps, threads, false);
}

fn split_with(k: &mut Block<'_>, steps: u64, threads: usize, avx2: bool) {
    let parts = Parts {
        x: SharedPtr(k.x.as_mut_ptr()),
        v: SharedPtr(k.v.as_mut_ptr()),
        f: SharedPtr(k.f.as_mut_ptr()),
        c: k.c,
        factors: [k.half, k.full],
        gravity: k.gravity.map(|(full, half)| [half, full]),
        dt: k.dt,
        floor: k.floor,
        right: k.n + 1,
        impulse: k.impulse,
    };
    let impulses = split::on_threads(k.lanes, threads, &parts, |own, _, range, turn| {
        // SAFETY (both): the threads keep to the ranges of
        // `split::ranges`, as `range_exact` asks; AVX2 is present where
        // `avx2` says so (the caller checked).
        #[cfg(target_arch = "x86_64")]
        if avx2 {
            return unsafe { range_exact_avx2(own, range, turn, steps) };
        }
        let _ = avx2;
        unsafe { range_exact(own, range, turn, steps) }
    });
    for (left, right) in impulses {
        if let Some(left) = left {
            k.impulse[0] = left;
        }
        if let Some(right) = right {
            k.impulse[1] = right;
        }
    }
}

/// What the threads of a split exact block share.
#[derive(Clone)]
struct Parts<'a> {
    x: SharedPtr<f64>,
    v: SharedPtr<f64>,
    f: SharedPtr<f64>,
    c: &'a [f64],
    /// The half and full kicks' factors.
    factors: [&'a [f64]; 2],
    /// Gravity's increments, half and full, when the chain has gravity.
    gravity: Option<[&'a [f64]; 2]>,
    dt: f64,
    floor: f64,
    /// The right wall's slot, N + 1.
    right: usize,
    impulse: [f64; 2],
}

/// [`range_exact`] built for AVX2.
///
/// # Safety
/// As [`range_exact`], and the CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn range_exact_avx2(
    p: &Parts<'_>,
    range: std::ops::Range<usize>,
    turn: Turn<'_>,
    steps: u64,
) -> (Option<f64>, Option<f64>) {
    // SAFETY: as this function's.
    unsafe { range_exact(p, range, turn, steps) }
}

/// One thread's part of a split exact block: slots `lo..hi`, and the
/// forces of contacts `lo..hi` (`f[lo + 1..=hi]`). Each pass ends in
/// step with the neighbours ([`Turn::pass_done`]): the force pass reads x
/// of `lo..=hi` and writes only its own forces; the kick reads the forces
/// of `lo..=hi` and writes only its own slots. Returns the wall impulses
/// of the walls whose contacts it holds.
///
/// # Safety
/// Every thread of the lock step must run this with the same `p` and
/// `steps`, on the ranges of [`split::ranges`].
#[inline(always)]
unsafe fn range_exact(
    p: &Parts<'_>,
    range: std::ops::Range<usize>,
    turn: Turn<'_>,
    steps: u64,
) -> (Option<f64>, Option<f64>) {
    let mut t = RangeThread {
        p,
        lo: range.start,
        hi: range.end,
        turn,
        imp_left: p.impulse[0],
        imp_right: p.impulse[1],
    };
    // SAFETY (all): as this function's.
    unsafe {
        t.force_pass(0.5);
        t.kick_pass(0, true);
        for _ in 1..steps {
            t.force_pass(1.0);
            t.kick_pass(1, true);
        }
        t.force_pass(0.5);
        t.kick_pass(0, false);
    }
    let holds_left = t.lo == 0;
    (
        holds_left.then_some(t.imp_left),
        t.holds_right().then_some(t.imp_right),
    )
}

/// One thread of a split exact block, and the wall impulses it sums.
struct RangeThread<'a, 'p> {
    p: &'a Parts<'p>,
    lo: usize,
    hi: usize,
    turn: Turn<'a>,
    imp_left: f64,
    imp_right: f64,
}

impl RangeThread<'_, '_> {
    /// Whether contact N (`f[N + 1]`, grain N against the right wall) is
    /// this thread's.
    #[inline(always)]
    fn holds_right(&self) -> bool {
        (self.lo..self.hi).contains(&(self.p.right - 1))
    }

    /// The forces of this range's contacts, the wall impulses' share
    /// `weight`·dt of them, then the lock step.
    ///
    /// # Safety
    /// As [`range_exact`]'s.
    #[inline(always)]
    unsafe fn force_pass(&mut self, weight: f64) {
        let (lo, hi, p) = (self.lo, self.hi, self.p);
        // SAFETY: within the buffers (x and f hold lanes + 8 doubles, hi ≤
        // lanes); no thread writes x in this pass, and each writes only
        // the forces of its own contacts.
        let (x, out) = unsafe { (p.x.slice(lo..hi + 1), p.f.slice_mut(lo + 1..hi + 1)) };
        forces(x, out, &p.c[lo..hi], p.floor);
        if lo == 0 {
            self.imp_left += weight * p.dt * out[0];
        }
        if self.holds_right() {
            self.imp_right -= weight * p.dt * out[p.right - 1 - lo];
        }
        self.turn.pass_done();
    }

    /// The kick with factors `which` (0 half, 1 full) of this range's
    /// slots, and their drift if `drift`, then the lock step.
    ///
    /// # Safety
    /// As [`range_exact`]'s.
    #[inline(always)]
    unsafe fn kick_pass(&mut self, which: usize, drift: bool) {
        let (lo, hi, p) = (self.lo, self.hi, self.p);
        let w = &p.factors[which][lo..hi];
        // SAFETY: within the buffers; no thread writes the forces in this
        // pass, and each writes only its own slots' x and v.
        let (x, v, f) = unsafe {
            (
                p.x.slice_mut(lo..hi),
                p.v.slice_mut(lo..hi),
                p.f.slice(lo..hi + 1),
            )
        };
        match (p.gravity, drift) {
            (Some(g), true) => kick_drift::<true>(x, v, f, (w, &g[which][lo..hi]), p.dt),
            (None, true) => kick_drift::<false>(x, v, f, (w, &[]), p.dt),
            (Some(g), false) => kick::<true>(v, f, (w, &g[which][lo..hi])),
            (None, false) => kick::<false>(v, f, (w, &[])),
        }
        self.turn.pass_done();
    }
}

/// out[k] = c_k · δ^{3/2} (the force of contact k, `f[k + 1]`), δ =
/// x_k − x_{k+1} when above the floor, else 0 ([`hertz::closed_force`]:
/// the same expression, c·(δ·√δ)), for the contacts of `out`; `x` holds
/// one slot more.
#[inline(always)]
fn forces(x: &[f64], out: &mut [f64], c: &[f64], floor: f64) {
    let n = out.len();
    let x0 = &x[..n];
    let x1 = &x[1..n + 1];
    let c = &c[..n];
    for i in 0..n {
        let d = x0[i] - x1[i];
        let d = if d > floor { d } else { 0.0 };
        out[i] = hertz::closed_force(c[i], d);
    }
}

/// v_i += w_i (f_i − f_{i+1}) (then + g_i with `GRAVITY`); x_i += dt v_i,
/// for the slots of `x`; `f` holds one more.
#[inline(always)]
fn kick_drift<const GRAVITY: bool>(
    x: &mut [f64],
    v: &mut [f64],
    f: &[f64],
    (w, g): (&[f64], &[f64]),
    dt: f64,
) {
    let n = x.len();
    let v = &mut v[..n];
    let f0 = &f[..n];
    let f1 = &f[1..n + 1];
    let w = &w[..n];
    let g = if GRAVITY { &g[..n] } else { g };
    for i in 0..n {
        let vi = v[i] + w[i] * (f0[i] - f1[i]);
        let vi = if GRAVITY { vi + g[i] } else { vi };
        v[i] = vi;
        x[i] += dt * vi;
    }
}

/// v_i += w_i (f_i − f_{i+1}) (+ g_i with `GRAVITY`, summed first: the
/// general engine's closing kick), for the slots of `v`; `f` holds one
/// more.
#[inline(always)]
fn kick<const GRAVITY: bool>(v: &mut [f64], f: &[f64], (w, g): (&[f64], &[f64])) {
    let n = v.len();
    let f0 = &f[..n];
    let f1 = &f[1..n + 1];
    let w = &w[..n];
    let g = if GRAVITY { &g[..n] } else { g };
    for i in 0..n {
        let kick = w[i] * (f0[i] - f1[i]);
        v[i] += if GRAVITY { kick + g[i] } else { kick };
    }
}
