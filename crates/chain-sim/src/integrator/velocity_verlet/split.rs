//! One long chain's grains split over threads.
//!
//! Each thread takes a contiguous range of slots, in whole vectors of
//! eight (the AVX-512 kernel's width, and two of the AVX2 kernel's), and
//! every thread runs the kernel's passes over its own range, step by step
//! in lock step with the others:
//!
//! * the two-pass kernels (exact, avx2) wait for their neighbours after
//!   the forces and again after the kick and drift: a range's first grain
//!   is kicked by the force of the contact its left neighbour computed,
//!   and its last contact reads the displacement of the next range's first
//!   grain before that grain drifts;
//! * the one-pass AVX-512 kernel waits once a step: the displacements a
//!   range needs of its neighbours (the slot before its first, for the
//!   force on its first grain, and the slot after its last) are the ones
//!   from before this step's drift, so each thread publishes its first and
//!   last slot after its sweep, with the count of its sweeps, in a cache
//!   line of the step's parity, and reads its neighbours' lines of the
//!   other parity in the next sweep (`bench/split-chain.c`, the
//!   measurement this was built on, passes whole vectors the same way).
//!
//! A thread waits for its two neighbours alone (`LockStep`, or the edge
//! lines of the AVX-512 kernel), not for every thread: a range touches
//! nothing of any other. What the threads read of the block's parameters
//! they read from a copy of their own (`on_threads` says why).
//!
//! Every contact and grain sees the same operations in the same order
//! whatever the threads (the kernels' arithmetic is lane by lane; a force
//! two ranges both need is computed by each from the same operands), so a
//! run's bits do not depend on its threads (tested).
//!
//! It pays only for long chains. A step of N = 10⁴ grains takes 3–10 µs
//! on one thread, depending on the kernel, against some 0.3 µs for a
//! neighbour's cache line to reach a thread (a round trip between the two
//! vCPUs of the AMD Zen 5 host of docs/benchmarks.md took 0.6 µs), and at
//! N = 10³ the split lost ("A single long chain split over threads"
//! there). Each block starts its threads afresh, which costs some 55 µs
//! there (a thread's creation and join). So a chain splits from
//! [`SPLIT_MIN_GRAINS`] grains ([`SPLIT_MIN_GRAINS_AVX512`] on the
//! AVX-512 kernel, whose step is the shortest) and for blocks of at least
//! [`SPLIT_MIN_GRAIN_STEPS`], 0.7–2 ms of one thread's work.

use std::ops::Range;
use std::sync::atomic::{AtomicU64, Ordering};

/// The fewest grains a chain splits its grains over threads at, with the
/// two-pass kernels (exact, portable, avx2).
pub const SPLIT_MIN_GRAINS: usize = 10_000;

/// The fewest grains a chain splits its grains over threads at with the
/// AVX-512 kernel, whose step is two to three times shorter: on the AMD
/// Zen 5 host of docs/benchmarks.md two threads were no faster than one at
/// 10⁴ grains, and 1.0–1.7× faster at 4·10⁴ (kernel alone, over two runs).
pub const SPLIT_MIN_GRAINS_AVX512: usize = 40_000;

/// The fewest grain-steps a block splits at: below it, starting the
/// threads would cost more than a few percent of the block (the module
/// doc).
pub const SPLIT_MIN_GRAIN_STEPS: u64 = 2_000_000;

/// The slots of `lanes` each of `threads` threads takes, in whole vectors
/// of eight, as even as whole vectors allow; never an empty range.
pub(super) fn ranges(lanes: usize, threads: usize) -> Vec<Range<usize>> {
    let vectors = lanes / 8;
    let threads = threads.clamp(1, vectors.max(1));
    (0..threads)
        .map(|t| 8 * (vectors * t / threads)..8 * (vectors * (t + 1) / threads))
        .collect()
}

/// The threads a block of `steps` steps of a chain of `n` grains splits
/// over, out of `threads` allowed on `cpus()` CPUs: 1 below `min_grains`
/// (the kernel's: [`SPLIT_MIN_GRAINS`], [`SPLIT_MIN_GRAINS_AVX512`]) or
/// [`SPLIT_MIN_GRAIN_STEPS`], and never more than the CPUs (a thread
/// that waits for a neighbour with no CPU to run on wastes its own).
/// `cpus` is asked only past the thresholds.
pub(super) fn threads_for(
    (n, min_grains): (usize, usize),
    steps: u64,
    threads: usize,
    cpus: impl FnOnce() -> usize,
) -> usize {
    if threads <= 1 || n < min_grains || (n as u64).saturating_mul(steps) < SPLIT_MIN_GRAIN_STEPS {
        1
    } else {
        threads.min(cpus()).max(1)
    }
}

/// The CPUs this process may run on, asked once: the question reads the
/// affinity and the cgroup's quota, tens of µs, more than a short block
/// of a small chain takes.
pub(super) fn cpus() -> usize {
    static CPUS: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    *CPUS.get_or_init(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// How the threads of a split block keep in step: each counts the passes
/// it has finished in a cache line of its own, and after each pass waits
/// until both its neighbours have finished as many. A range reads and
/// writes nothing of any range but its neighbours', so that is all the
/// kernels need; a thread may run one pass ahead of a range two away.
/// The wait spins, then yields: a pass is microseconds, far shorter than a
/// sleep and a wake-up, but a thread whose neighbour lost its CPU must not
/// keep it from running.
pub(super) struct LockStep {
    finished: Vec<PassCount>,
}

/// One thread's finished passes, alone on its cache lines (two, for the
/// adjacent-line prefetch).
#[repr(align(128))]
struct PassCount(AtomicU64);

/// Spins before each yield while waiting ([`spin_until`]): about 8 µs
/// (a `pause` takes some 30 ns on AMD Zen 5), a few steps of a chain of
/// 10⁴ grains, so that a thread whose neighbour lost its CPU gives its
/// own up soon.
const SPINS_BEFORE_YIELD: u32 = 256;

impl LockStep {
    pub(super) fn new(threads: usize) -> LockStep {
        LockStep {
            finished: (0..threads).map(|_| PassCount(AtomicU64::new(0))).collect(),
        }
    }

    /// Thread `t`'s hold on the lock step.
    pub(super) fn thread(&self, t: usize) -> Turn<'_> {
        Turn {
            step: self,
            t,
            passes: 0,
        }
    }
}

/// One thread's hold on a [`LockStep`].
pub(super) struct Turn<'a> {
    step: &'a LockStep,
    t: usize,
    passes: u64,
}

impl Turn<'_> {
    /// Marks this thread's next pass finished and returns once its
    /// neighbours have finished theirs: what they wrote in it is visible
    /// to this thread after, and what this thread wrote to them.
    pub(super) fn pass_done(&mut self) {
        self.passes += 1;
        let finished = &self.step.finished;
        finished[self.t].0.store(self.passes, Ordering::Release);
        let neighbours = [self.t.checked_sub(1), Some(self.t + 1)];
        for n in neighbours.into_iter().flatten() {
            if let Some(count) = finished.get(n) {
                spin_until(|| count.0.load(Ordering::Acquire) >= self.passes);
            }
        }
    }
}

/// Returns once `done` says so, asking it in a spin loop that yields
/// now and then.
#[inline]
pub(super) fn spin_until(mut done: impl FnMut() -> bool) {
    let mut spins = 0u32;
    while !done() {
        if spins < SPINS_BEFORE_YIELD {
            spins += 1;
            std::hint::spin_loop();
        } else {
            spins = 0;
            std::thread::yield_now();
        }
    }
}

/// A pointer to the chain's buffers that the threads of one block share:
/// each writes only its own range, and reads another's only across a
/// [`LockStep`] from where it was written.
#[derive(Clone, Copy)]
pub(super) struct SharedPtr<T>(pub(super) *mut T);

// SAFETY: the threads of a split block access disjoint ranges within a
// pass (the module doc), and the lock step orders what they write.
unsafe impl<T> Send for SharedPtr<T> {}
unsafe impl<T> Sync for SharedPtr<T> {}

impl<T> SharedPtr<T> {
    /// The elements `range` as a shared slice.
    ///
    /// # Safety
    /// No thread may write them while the slice lives, and they must lie
    /// within the buffer.
    pub(super) unsafe fn slice<'a>(self, range: Range<usize>) -> &'a [T] {
        // SAFETY: as this function's.
        unsafe { std::slice::from_raw_parts(self.0.add(range.start), range.len()) }
    }

    /// The elements `range` as a unique slice.
    ///
    /// # Safety
    /// No other thread may read or write them while the slice lives, and
    /// they must lie within the buffer.
    #[allow(clippy::mut_from_ref)] // the pointer is shared; the ranges are not
    pub(super) unsafe fn slice_mut<'a>(self, range: Range<usize>) -> &'a mut [T] {
        // SAFETY: as this function's.
        unsafe { std::slice::from_raw_parts_mut(self.0.add(range.start), range.len()) }
    }
}

/// Runs `body(its copy of parts, thread, its range, its turn)` on each
/// range of [`ranges`]`(lanes, threads)`, the first on the calling thread,
/// and returns what each returned, in range order. Each thread gets a copy
/// of `parts` of its own: the caller's stack, where the parts are built,
/// is written as it runs, and a thread that read them there would wait
/// for that cache line every pass (it halved the speed of the AVX-512
/// kernel's second thread).
pub(super) fn on_threads<P: Clone + Sync, R: Send>(
    lanes: usize,
    threads: usize,
    parts: &P,
    body: impl Fn(&P, usize, Range<usize>, Turn<'_>) -> R + Sync,
) -> Vec<R> {
    let ranges = ranges(lanes, threads);
    let step = LockStep::new(ranges.len());
    let (body, step) = (&body, &step);
    let run = move |t: usize, r: Range<usize>| body(&parts.clone(), t, r, step.thread(t));
    std::thread::scope(|scope| {
        let others: Vec<_> = ranges[1..]
            .iter()
            .enumerate()
            .map(|(t, r)| {
                let r = r.clone();
                scope.spawn(move || run(t + 1, r))
            })
            .collect();
        let mut out = vec![run(0, ranges[0].clone())];
        out.extend(
            others
                .into_iter()
                .map(|h| h.join().expect("a kernel thread does not panic")),
        );
        out
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::cpu::Cpu;
    use crate::engine::kernel::Kernel;
    use crate::integrator::{ChainState, VelocityVerlet};

    /// A tapered chain of `n` grains between two walls, every grain
    /// kicked ±v₀ in turn so that every contact, those between two
    /// threads' ranges among them, opens and closes.
    fn long_chain(n: usize, gravity: f64) -> ChainState {
        let masses: Vec<f64> = (0..n)
            .map(|i| 1.0 + 0.5 * (i as f64 * 0.37).sin())
            .collect();
        let a: Vec<f64> = (0..=n)
            .map(|k| 0.8 + 0.3 * (k as f64 * 0.11).cos())
            .collect();
        let v0: Vec<f64> = (0..n)
            .map(|i| if i % 2 == 0 { 1e-3 } else { -1e-3 })
            .collect();
        let chain = chain_physics::Chain::new(masses, a).with_gravity(gravity);
        ChainState::from_chain_at(chain, &vec![0.0; n], &v0)
    }

    #[test]
    fn a_long_chain_has_the_same_bits_on_any_threads() {
        let (dt, steps) = (0.05, 250);
        for kernel in Kernel::available(&Cpu::this()) {
            // N = 10⁴ ends on a whole vector, 10 013 inside one (the right
            // wall's contact in the last thread's last vector but one).
            for n in [SPLIT_MIN_GRAINS, SPLIT_MIN_GRAINS + 13] {
                assert!(
                    n as u64 * steps >= SPLIT_MIN_GRAIN_STEPS,
                    "blocks that split"
                );
                for gravity in [0.0, 2e-7] {
                    let run = |threads: usize| {
                        let mut state = long_chain(n, gravity);
                        let mut vv = VelocityVerlet::with_kernel(kernel);
                        // Two blocks: the second starts from the first's
                        // synchronised state. On exactly `threads`
                        // threads, even past this machine's CPUs.
                        vv.advance_in(&mut state, dt, steps, threads);
                        vv.advance_in(&mut state, dt, steps, threads);
                        state
                    };
                    let one = run(1);
                    let moved = one.x().iter().filter(|x| x.abs() > 1e-3 * dt).count();
                    assert!(moved > n / 2, "{kernel:?}: the chain moves");
                    assert!(
                        one.wall_impulse().iter().all(|j| *j != 0.0),
                        "both walls act"
                    );
                    for threads in [2, 3] {
                        let split = run(threads);
                        let what = format!("{kernel:?}, N = {n}, g = {gravity}, {threads} threads");
                        let bits = |s: &[f64]| s.iter().map(|z| z.to_bits()).collect::<Vec<_>>();
                        assert!(bits(split.x()) == bits(one.x()), "{what}: x");
                        assert!(bits(split.v()) == bits(one.v()), "{what}: v");
                        assert_eq!(
                            split.wall_impulse().map(f64::to_bits),
                            one.wall_impulse().map(f64::to_bits),
                            "{what}: wall impulses"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn ranges_are_whole_vectors_covering_every_slot_once() {
        for lanes in [8, 16, 80, 10_008, 1_000_008] {
            for threads in 1..=5 {
                let r = ranges(lanes, threads);
                assert_eq!(r.len(), threads.min(lanes / 8));
                assert_eq!(r[0].start, 0);
                assert_eq!(r.last().unwrap().end, lanes);
                for w in r.windows(2) {
                    assert_eq!(w[0].end, w[1].start);
                }
                for range in &r {
                    assert!(range.start % 8 == 0 && range.end % 8 == 0 && !range.is_empty());
                    // As even as whole vectors allow.
                    let vectors = range.len() / 8;
                    assert!(
                        vectors >= lanes / 8 / r.len() && vectors <= (lanes / 8).div_ceil(r.len())
                    );
                }
            }
        }
    }

    #[test]
    fn only_long_chains_and_long_blocks_split() {
        assert_eq!(
            threads_for((SPLIT_MIN_GRAINS - 1, SPLIT_MIN_GRAINS), u64::MAX, 4, || 8),
            1
        );
        assert_eq!(
            threads_for((SPLIT_MIN_GRAINS, SPLIT_MIN_GRAINS), 199, 4, || 8),
            1
        );
        assert_eq!(
            threads_for((SPLIT_MIN_GRAINS, SPLIT_MIN_GRAINS), 200, 4, || 8),
            4
        );
        assert_eq!(threads_for((2_000_000, SPLIT_MIN_GRAINS), 1, 2, || 8), 2);
        assert_eq!(threads_for((2_000_000, SPLIT_MIN_GRAINS), 1, 0, || 8), 1);
        // The AVX-512 kernel's own minimum.
        assert_eq!(
            threads_for((39_999, SPLIT_MIN_GRAINS_AVX512), 10_000, 2, || 2),
            1
        );
        assert_eq!(
            threads_for((40_000, SPLIT_MIN_GRAINS_AVX512), 10_000, 2, || 2),
            2
        );
        // No more threads than CPUs, asked only past the thresholds.
        assert_eq!(
            threads_for((10, SPLIT_MIN_GRAINS), 1, 4, || unreachable!()),
            1
        );
        assert_eq!(threads_for((2_000_000, SPLIT_MIN_GRAINS), 1, 4, || 2), 2);
    }

    #[test]
    fn the_lock_step_keeps_neighbours_in_step() {
        // Each thread writes its pass into its own cell, finishes the
        // pass, then checks that its neighbours' cells hold at least that
        // pass and at most the next: a lock step that let a thread through
        // early would show a neighbour a pass behind.
        let threads = 4;
        let cells: Vec<AtomicU64> = (0..threads).map(|_| AtomicU64::new(0)).collect();
        let out = on_threads(8 * threads, threads, &(), |_, t, _, mut turn| {
            let mut ok = true;
            for pass in 1..=2000u64 {
                cells[t].store(pass, Ordering::Relaxed);
                turn.pass_done();
                for n in [t.wrapping_sub(1), t + 1] {
                    if let Some(c) = cells.get(n) {
                        let seen = c.load(Ordering::Relaxed);
                        ok &= seen == pass || seen == pass + 1;
                    }
                }
            }
            ok
        });
        assert_eq!(out, vec![true; threads]);
    }
}
