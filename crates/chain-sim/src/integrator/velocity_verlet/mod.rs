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
//!   go (`integrator::avx512`: within 5.7·10⁻¹³ of the Hertz force, far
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
//!   third-order series (`integrator::avx2`: within 2.5·10⁻¹³ of the
//!   force), then the fused kick and drift with the AVX-512 kernel's
//!   factors.
//!
//! All three respect the exact scaling symmetry of the Hertz law bit for
//! bit (every operation commutes with scaling by powers of two).
//!
//! A chain of at least [`split::SPLIT_MIN_GRAINS`] grains (4·10⁴ on the
//! AVX-512 kernel) splits its grains over threads
//! ([`VelocityVerlet::advance_on`], [`split`]): each kernel runs its own
//! passes over each thread's range of whole vectors, the threads in step
//! every pass, so every contact and grain sees the same operations
//! whatever the threads and the state is the same bit for bit.

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod avx512;
mod exact;
pub mod split;

use super::avx512::KickFactors;
use super::state::Aligned;
use super::{ChainState, Integrator};
use crate::engine::cpu::{Cpu, has_avx2, has_avx2_fma, has_avx512};
use crate::engine::kernel::Kernel;
#[cfg(target_arch = "x86_64")]
use avx2::{block_avx2, block_avx2_split};
#[cfg(target_arch = "x86_64")]
use avx512::{block_avx512, block_avx512_split};
#[cfg(target_arch = "x86_64")]
use exact::block_exact_avx2;
#[cfg(target_arch = "x86_64")]
use exact::block_exact_split;
use exact::{block_exact, block_exact_split_portable};

/// Velocity Verlet with one of the kernels above, and the kick factors it
/// cached for the last time step and chain.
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
    /// The scheme with the fastest kernel this CPU runs
    /// ([`Kernel::fastest`]).
    pub fn new() -> Self {
        Self::default()
    }

    /// The scheme with `kernel`; one this CPU lacks runs the exact
    /// arithmetic (the portable build or its AVX2 build).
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
        self.advance_on(state, dt, steps, 1);
    }
}

impl VelocityVerlet {
    /// As [`Integrator::advance`], on up to `threads` threads (and no
    /// more than this process has CPUs): a chain of at least
    /// [`split::SPLIT_MIN_GRAINS`] grains
    /// ([`split::SPLIT_MIN_GRAINS_AVX512`] on the AVX-512 kernel) splits
    /// its grains over them for a block of at least
    /// [`split::SPLIT_MIN_GRAIN_STEPS`] grain-steps ([`split`]). The state it ends in is the same bit for
    /// bit whatever `threads`.
    pub fn advance_on(&mut self, state: &mut ChainState, dt: f64, steps: u64, threads: usize) {
        if steps == 0 {
            return;
        }
        #[cfg(target_arch = "x86_64")]
        let one_pass = self.kernel == Kernel::Avx512 && has_avx512();
        #[cfg(not(target_arch = "x86_64"))]
        let one_pass = false;
        let min_grains = if one_pass {
            split::SPLIT_MIN_GRAINS_AVX512
        } else {
            split::SPLIT_MIN_GRAINS
        };
        let threads = split::threads_for((state.n, min_grains), steps, threads, split::cpus);
        self.advance_in(state, dt, steps, threads);
    }

    /// [`VelocityVerlet::advance_on`] on exactly `threads` threads (split
    /// when more than one), `steps` ≥ 1.
    fn advance_in(&mut self, state: &mut ChainState, dt: f64, steps: u64, threads: usize) {
        self.prepare(state, dt);
        let mut k = self.block(state, dt);
        let split = threads > 1;
        #[cfg(target_arch = "x86_64")]
        {
            if self.kernel == Kernel::Portable {
                // The baseline ISA alone (no target feature).
                if split {
                    block_exact_split_portable(&mut k, steps, threads);
                } else {
                    block_exact(&mut k, steps);
                }
            } else if self.kernel == Kernel::Avx512 && has_avx512() {
                // SAFETY (both): the CPU has AVX-512F (checked), and the
                // buffers have the layout `block_avx512` reads (see
                // state.rs).
                if split {
                    unsafe { block_avx512_split(&mut k, steps, threads) };
                } else {
                    unsafe { block_avx512(&mut k, steps) };
                }
            } else if self.kernel == Kernel::Avx2 && has_avx2_fma() {
                // SAFETY (both): the CPU has AVX2 and FMA (checked), and
                // the buffers have the layout `block_avx2` reads (see
                // state.rs).
                if split {
                    unsafe { block_avx2_split(&mut k, steps, threads) };
                } else {
                    unsafe { block_avx2(&mut k, steps) };
                }
            } else if split {
                // The AVX2 build where the CPU has it.
                block_exact_split(&mut k, steps, threads);
            } else if has_avx2() {
                // SAFETY: the CPU has AVX2, checked.
                unsafe { block_exact_avx2(&mut k, steps) };
            } else {
                block_exact(&mut k, steps);
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        if split {
            block_exact_split_portable(&mut k, steps, threads);
        } else {
            block_exact(&mut k, steps);
        }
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
