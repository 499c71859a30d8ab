//! Velocity Verlet (Allen & Tildesley; the paper's scheme).
//!
//! One step of length h from a synchronised state (x, v, F(x)):
//!
//! ```text
//! v ← v + (h/2) F(x)/m      half kick
//! x ← x + h v               drift
//! F ← F(x)                  Hertz forces, F_k = (5/2) a_k δ_k^{3/2} for δ_k > 0
//! v ← v + (h/2) F(x)/m      half kick
//! ```
//!
//! It is symplectic and time-reversible, so the energy error does not
//! drift: it oscillates, of order (h/t_c)², around zero. Momentum
//! exchanged at a contact is exactly equal and opposite each step.
//!
//! Within a block of steps the closing half kick of one step and the
//! opening half kick of the next are merged into one full kick (the
//! "leapfrog" form): the same scheme with one pass over the chain fewer per
//! step. The state is synchronised again at the end of every block.
//!
//! Three kernels compute the same scheme over the fixed-width lanes of
//! [`super::state`]:
//!
//! * **exact** (portable, compiled also for AVX2): two passes per step,
//!   plain IEEE adds, multiplies and correctly rounded square roots — no
//!   fused multiply-add, no reassociation — so its portable and AVX2 builds
//!   give bit-identical trajectories on every x86-64 (and any other) CPU.
//! * **avx512** (chosen at run time when the CPU has AVX-512F): one fused
//!   pass per step, the neighbour's displacement and force shifted in
//!   registers (`valignq`) rather than reloaded, and δ^{3/2} from the
//!   14-bit `vrsqrt14pd` estimate refined by a second-order series in one
//!   go ([`super::avx512`]: within 5.7·10⁻¹³ of the Hertz force, far
//!   below the integrator's own error). The hardware square root is the
//!   bottleneck of the exact kernel; this one is about twice as fast.
//!   Its trajectories agree with the exact kernel's at first (N = 38:
//!   within 3·10⁻¹⁴ of v_max over 300 µs, 6·10⁻¹³ over 2 ms) and, the
//!   dynamics being chaotic, drift apart after long times: choose
//!   `Kernel::Exact` (`--exact`) where bit-reproducibility across machines
//!   matters more than speed.
//! * **avx2** (chosen at run time when the CPU has AVX2 and FMA but not
//!   AVX-512F): two passes per step, δ^{3/2} of every contact from the
//!   single-precision `vrsqrtps` estimate (without the exponent split
//!   where the floor is in single precision's range) refined by a
//!   third-order series ([`super::avx2`]: within 2.5·10⁻¹³ of the force),
//!   then the fused kick and drift with the AVX-512 kernel's factors.
//!
//! All three respect the exact scaling symmetry of the Hertz law bit for
//! bit (every operation commutes with scaling by powers of two).

use chain_physics::hertz;

#[cfg(target_arch = "x86_64")]
use super::avx2;
use super::avx512::KickFactors;
#[cfg(target_arch = "x86_64")]
use super::avx512::{self, ForceConstants};
use super::state::Aligned;
use super::{ChainState, Integrator};
use crate::engine::cpu::{Cpu, has_avx2, has_avx2_fma, has_avx512};
use crate::engine::kernel::Kernel;

#[derive(Debug, Clone)]
pub struct VelocityVerlet {
    kernel: Kernel,
    /// dt/m and (dt/2)/m per slot, cached for the last dt.
    full: Aligned,
    half: Aligned,
    /// Gravity's velocity increments g·dt and g·(dt/2) per grain (0 at
    /// the walls and the padding), added after each kick when the chain
    /// has gravity: the general engine's kicks, bit for bit.
    gravity_full: Aligned,
    gravity_half: Aligned,
    /// g, mm/µs², of the chain the factors were computed for.
    gravity: f64,
    /// The fast kernels' kick factors (A, B of `avx512`), padded to
    /// whole vectors.
    kicks: KickFactors,
    /// What the cached factors were computed from.
    dt: f64,
    inv_m: Vec<f64>,
    c: Vec<f64>,
}

impl Default for VelocityVerlet {
    fn default() -> Self {
        Self::with_kernel(Kernel::fastest(&Cpu::this()))
    }
}

impl VelocityVerlet {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn with_kernel(kernel: Kernel) -> Self {
        VelocityVerlet {
            kernel,
            full: Aligned::zeros(0),
            half: Aligned::zeros(0),
            gravity_full: Aligned::zeros(0),
            gravity_half: Aligned::zeros(0),
            gravity: 0.0,
            kicks: KickFactors::default(),
            dt: 0.0,
            inv_m: Vec::new(),
            c: Vec::new(),
        }
    }

    /// The compiled variant that runs on this CPU, by name.
    pub fn kernel_name(&self) -> &'static str {
        self.kernel.variant(&Cpu::this())
    }

    /// The buffers of `state` and the cached kick factors, for one block.
    fn block<'a>(&'a self, state: &'a mut ChainState, dt: f64) -> Block<'a> {
        Block {
            x: &mut state.x,
            v: &mut state.v,
            f: &mut state.f,
            c: &state.c,
            full: &self.full,
            half: &self.half,
            gravity: (self.gravity != 0.0)
                .then_some((&self.gravity_full[..], &self.gravity_half[..])),
            kicks: &self.kicks,
            lanes: state.lanes,
            n: state.n,
            dt,
            floor: state.overlap_floor,
            impulse: state.wall_impulse,
        }
    }

    /// The kick factors for `dt` and this state's masses and contacts
    /// (recomputed when any of them differs from the last call's).
    fn prepare(&mut self, state: &ChainState, dt: f64) {
        let lanes = state.lanes;
        let gravity = state.chain.gravity();
        if self.dt != dt
            || self.full.len() != lanes
            || self.inv_m[..] != state.inv_m[..lanes]
            || self.c[..] != state.c[..lanes]
            || self.gravity != gravity
        {
            self.full = Aligned::zeros(lanes);
            self.half = Aligned::zeros(lanes);
            self.gravity_full = Aligned::zeros(lanes);
            self.gravity_half = Aligned::zeros(lanes);
            for i in 0..lanes {
                self.full[i] = dt * state.inv_m[i];
                self.half[i] = 0.5 * dt * state.inv_m[i];
                if state.inv_m[i] > 0.0 {
                    self.gravity_full[i] = gravity * dt;
                    self.gravity_half[i] = gravity * (0.5 * dt);
                }
            }
            self.gravity = gravity;
            self.kicks =
                KickFactors::new(&self.half[..lanes], &self.full[..lanes], &state.c[..lanes]);
            self.dt = dt;
            self.inv_m = state.inv_m[..lanes].to_vec();
            self.c = state.c[..lanes].to_vec();
        }
    }
}

impl Integrator for VelocityVerlet {
    fn name(&self) -> &'static str {
        "velocity-verlet"
    }

    fn variant(&self) -> &'static str {
        self.kernel_name()
    }

    fn advance(&mut self, state: &mut ChainState, dt: f64, steps: u64) {
        if steps == 0 {
            return;
        }
        self.prepare(state, dt);
        let mut k = self.block(state, dt);
        #[cfg(target_arch = "x86_64")]
        {
            if self.kernel == Kernel::Portable {
                // The baseline ISA alone (no target feature).
                block_exact(&mut k, steps);
            } else if self.kernel == Kernel::Avx512 && has_avx512() {
                // SAFETY: the CPU has AVX-512F (checked), and the buffers
                // have the layout `block_avx512` reads (see state.rs).
                unsafe { block_avx512(&mut k, steps) };
            } else if self.kernel == Kernel::Avx2 && has_avx2_fma() {
                // SAFETY: the CPU has AVX2 and FMA (checked), and the
                // buffers have the layout `block_avx2` reads (see state.rs).
                unsafe { block_avx2(&mut k, steps) };
            } else if has_avx2() {
                // SAFETY: the CPU has AVX2, checked.
                unsafe { block_exact_avx2(&mut k, steps) };
            } else {
                block_exact(&mut k, steps);
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        block_exact(&mut k, steps);
        state.wall_impulse = k.impulse;
    }
}

/// The buffers one block of steps works on.
struct Block<'a> {
    x: &'a mut [f64],
    v: &'a mut [f64],
    f: &'a mut [f64],
    c: &'a [f64],
    full: &'a [f64],
    half: &'a [f64],
    /// Gravity's increments (full, half), when the chain has gravity.
    gravity: Option<(&'a [f64], &'a [f64])>,
    kicks: &'a KickFactors,
    lanes: usize,
    n: usize,
    dt: f64,
    floor: f64,
    impulse: [f64; 2],
}

/// The exact kernel without any target feature: exposed so that tests can
/// compare the compiled variants bit for bit.
#[doc(hidden)]
pub fn advance_exact_portable(state: &mut ChainState, dt: f64, steps: u64) {
    let mut vv = VelocityVerlet::with_kernel(Kernel::Exact);
    vv.prepare(state, dt);
    let mut k = vv.block(state, dt);
    block_exact(&mut k, steps);
    state.wall_impulse = k.impulse;
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn block_exact_avx2(k: &mut Block<'_>, steps: u64) {
    block_exact(k, steps)
}

/// Exact kernel: forces, then half kick + drift, then (steps − 1) ×
/// (forces, full kick + drift), then forces and the closing half kick;
/// with gravity, its increment after every kick.
#[inline(always)]
fn block_exact(k: &mut Block<'_>, steps: u64) {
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

/// The AVX-512 kernel: `steps + 1` fused sweeps (half kick + drift,
/// `steps − 1` × full kick + drift, closing half kick). In each sweep,
/// vector j of contacts needs slots 8j..8j+8 of x (its own vector and the
/// first lane of the next, shifted in with `valignq`), and vector j of
/// grains needs contacts 8j−1..8j+7 (the last lane of the previous force
/// vector, carried in a register). The next vector's x is loaded before
/// this one's is drifted, so one left-to-right pass is a whole step.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn block_avx512(k: &mut Block<'_>, steps: u64) {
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
    // SAFETY (all): the buffers have the layout `sweep` reads.
    unsafe {
        match k.gravity {
            Some((g_full, g_half)) => {
                let (g_full, g_half) = (g_full.as_ptr(), g_half.as_ptr());
                sweep::<true>(
                    &p,
                    half,
                    g_half,
                    0.5 * k.dt,
                    true,
                    (&mut imp_left, &mut imp_right),
                );
                for _ in 1..steps {
                    sweep::<true>(
                        &p,
                        full,
                        g_full,
                        k.dt,
                        true,
                        (&mut imp_left, &mut imp_right),
                    );
                }
                sweep::<true>(
                    &p,
                    half,
                    g_half,
                    0.5 * k.dt,
                    false,
                    (&mut imp_left, &mut imp_right),
                );
            }
            None => {
                let none = std::ptr::null();
                sweep::<false>(
                    &p,
                    half,
                    none,
                    0.5 * k.dt,
                    true,
                    (&mut imp_left, &mut imp_right),
                );
                for _ in 1..steps {
                    sweep::<false>(&p, full, none, k.dt, true, (&mut imp_left, &mut imp_right));
                }
                sweep::<false>(
                    &p,
                    half,
                    none,
                    0.5 * k.dt,
                    false,
                    (&mut imp_left, &mut imp_right),
                );
            }
        }
    }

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

#[cfg(target_arch = "x86_64")]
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
/// `(A, B)` of [`KickFactors`] (then + g with `GRAVITY`), the drift if
/// asked; `weight` × the wall forces is added to the impulse accumulators
/// (left, right).
///
/// # Safety
/// AVX-512F must be present; `x` must hold `8·vectors + 8` doubles and
/// `v`, `c`, both factor arrays and, with `GRAVITY`, `g` `8·vectors`.
#[cfg(target_arch = "x86_64")]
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

/// The AVX2 kernel: per sweep, δ^{3/2} of every contact from
/// [`super::avx2`] into the scratch `f` (s_k at `f[k]`), then the kick
/// with the factors `(A, B)` of [`KickFactors`] and the drift; `steps + 1`
/// sweeps as in [`block_avx512`] (half kick + drift, `steps − 1` × full
/// kick + drift, closing half kick). Per contact and grain it performs the
/// operations of the lanes kernel (`ensemble::sweep_avx2`) in the same
/// order. Two passes rather than the AVX-512 kernel's one: AVX2 has no
/// single-instruction shift across a vector's halves, and on Zen 3 one
/// fused pass with the shifts was no faster (docs/benchmarks.md; neither
/// beats the exact kernel for a single chain there).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn block_avx2(k: &mut Block<'_>, steps: u64) {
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
            if gravity {
                unsafe { kick_drift_avx2::<true>(k.x, k.v, k.f, ab, g, k.dt, k.lanes, drift) };
            } else {
                unsafe { kick_drift_avx2::<false>(k.x, k.v, k.f, ab, g, k.dt, k.lanes, drift) };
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

/// (a₁, a₂, a₃, b₀): `a` shifted one lane down, `b`'s first lane in. The
/// AVX2 passes shift in registers rather than load at an offset of one
/// lane: a load across two recent vector stores cannot be forwarded from
/// them and waits for both to reach the cache, which at N = 38 chained
/// the passes one after the other.
#[cfg(target_arch = "x86_64")]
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
#[cfg(target_arch = "x86_64")]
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
#[cfg(target_arch = "x86_64")]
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

/// v_i += A_i s_{i−1} − B_i s_i (s_k = `f[k]`, s_{−1} = 0), then
/// + g_i with `GRAVITY`, then x_i += dt v_i if `drift`, for slots 0..lanes.
///
/// # Safety
/// AVX2 and FMA must be present; `x`, `v`, `f`, both factor arrays and,
/// with `GRAVITY`, `g` must hold `lanes` doubles, `lanes` a multiple of 4.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
#[allow(clippy::too_many_arguments)] // one kernel pass: every buffer it touches
unsafe fn kick_drift_avx2<const GRAVITY: bool>(
    x: &mut [f64],
    v: &mut [f64],
    f: &[f64],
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
        // The contacts before this vector's: (s₋₄..s₋₁), no contact left
        // of the left wall.
        let mut before = _mm256_setzero_pd();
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
