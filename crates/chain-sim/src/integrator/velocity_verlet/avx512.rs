//! The AVX-512 kernel: one fused pass per step, the neighbours shifted in
//! registers (`valignq`), δ^{3/2} from [`crate::integrator::avx512`].

use super::Block;
use std::sync::atomic::{AtomicU64, Ordering};

use super::split;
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
        let whole = (0..vectors, None, None);
        if gravity {
            unsafe { sweep::<true, false>(&p, ab, g, weight, drift, impulses, whole) };
        } else {
            unsafe { sweep::<false, false>(&p, ab, g, weight, drift, impulses, whole) };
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

/// [`block_avx512`] with the vectors split over `threads` threads
/// ([`split`]): each thread sweeps its own vectors, the displacements of
/// its neighbours' edge vectors from the buffer of the sweep's parity,
/// and waits for its neighbours once a sweep. The same operations on every
/// contact and grain, so the same bits.
///
/// # Safety
/// AVX-512F must be present.
pub(super) unsafe fn block_avx512_split(k: &mut Block<'_>, steps: u64, threads: usize) {
    let ranges = split::ranges(k.lanes, threads);
    // Each thread's edge slots of x at the start, in the lines of parity 0.
    let edges: Vec<EdgeLine> = ranges
        .iter()
        .map(|r| EdgeLine::new(0, k.x[r.start], k.x[r.end - 1]))
        .chain(ranges.iter().map(|_| EdgeLine::new(0, 0.0, 0.0)))
        .collect();
    let parts = SplitSweep {
        sweep: Sweep {
            x: k.x.as_mut_ptr(),
            v: k.v.as_mut_ptr(),
            c: k.c.as_ptr(),
            right_vector: k.n / 8,
            dt: k.dt,
            floor: k.floor,
        },
        edges: &edges,
        threads: ranges.len(),
        factors: [
            (k.kicks.half_a.as_ptr(), k.kicks.half_b.as_ptr()),
            (k.kicks.full_a.as_ptr(), k.kicks.full_b.as_ptr()),
        ],
        gravity: k.gravity.map(|(full, half)| [half.as_ptr(), full.as_ptr()]),
    };
    let impulses = split::on_threads(k.lanes, threads, &parts, |own, t, range, _| {
        // SAFETY: AVX-512F is present (this function's contract); the
        // threads keep to the ranges of `split::ranges`.
        unsafe { range_avx512(own, t, range, steps) }
    });
    let right_lane = k.n % 8;
    for (left, right) in impulses {
        if let Some(left) = left {
            k.impulse[0] += left[0];
        }
        if let Some(right) = right {
            k.impulse[1] -= right[right_lane];
        }
    }
}

/// What the threads of a split AVX-512 block share.
#[derive(Clone)]
struct SplitSweep<'a> {
    sweep: Sweep,
    /// Line `parity · threads + t`: what thread t published after its
    /// last sweep of that parity ([`EdgeLine`]).
    edges: &'a [EdgeLine],
    threads: usize,
    /// The half and full kicks' factors (A, B).
    factors: [(*const f64, *const f64); 2],
    /// Gravity's increments, half and full, when the chain has gravity.
    gravity: Option<[*const f64; 2]>,
}

// SAFETY: each thread writes only its own vectors of x and v, and reads
// another's displacements only through the edge lines (`range_avx512`).
unsafe impl Sync for SplitSweep<'_> {}

/// What a thread of a split AVX-512 block publishes after a sweep, for
/// its neighbours' next: the displacement of its first slot (the left
/// neighbour's last contact needs it) and of its last (the right
/// neighbour's first contact), and the sweeps it has finished, in one
/// cache line, so that a neighbour that sees the count has the values
/// in the same transfer.
#[repr(C, align(128))]
struct EdgeLine {
    sweeps: AtomicU64,
    first: AtomicU64,
    last: AtomicU64,
}

impl EdgeLine {
    fn new(sweeps: u64, first: f64, last: f64) -> EdgeLine {
        EdgeLine {
            sweeps: AtomicU64::new(sweeps),
            first: AtomicU64::new(first.to_bits()),
            last: AtomicU64::new(last.to_bits()),
        }
    }

    /// Publishes the edge slots after sweep `sweeps` − 1.
    fn publish(&self, sweeps: u64, first: f64, last: f64) {
        self.first.store(first.to_bits(), Ordering::Relaxed);
        self.last.store(last.to_bits(), Ordering::Relaxed);
        self.sweeps.store(sweeps, Ordering::Release);
    }

    /// The edge slots (first, last) once at least `sweeps` sweeps are
    /// published.
    fn wait(&self, sweeps: u64) -> (f64, f64) {
        split::spin_until(|| self.sweeps.load(Ordering::Acquire) >= sweeps);
        (
            f64::from_bits(self.first.load(Ordering::Relaxed)),
            f64::from_bits(self.last.load(Ordering::Relaxed)),
        )
    }
}

/// One thread's part of a split AVX-512 block, thread `t` of
/// [`SplitSweep::threads`] on the slots `range`. Sweep i waits for its
/// neighbours' edge lines of parity i mod 2 to hold sweep i − 1's edge
/// slots and, after its drift, publishes its own in the line of the other
/// parity: a line is written again only after both neighbours have
/// published the sweep that read it. Of the vectors before and after the
/// range only the lane next to it is used (the contact into the range's
/// first slot, and out of its last), so the edge slots are broadcast.
/// Returns the impulse accumulators of the walls whose contacts it holds.
///
/// # Safety
/// AVX-512F must be present; every thread must run this with the same
/// `p` and `steps`, on the ranges of [`split::ranges`].
#[target_feature(enable = "avx512f")]
unsafe fn range_avx512(
    p: &SplitSweep<'_>,
    t: usize,
    range: std::ops::Range<usize>,
    steps: u64,
) -> (Option<[f64; 8]>, Option<[f64; 8]>) {
    use std::arch::x86_64::*;
    let vectors = range.start / 8..range.end / 8;
    let holds_left = vectors.start == 0;
    let holds_right = vectors.contains(&p.sweep.right_vector);
    let mut imp_left = _mm512_setzero_pd();
    let mut imp_right = _mm512_setzero_pd();
    let line = |parity: u64, of: usize| &p.edges[parity as usize * p.threads + of];
    let dt = p.sweep.dt;
    for i in 0..=steps {
        let (which, weight, drift) = match i {
            0 => (0, 0.5 * dt, true),
            i if i == steps => (0, 0.5 * dt, false),
            _ => (1, dt, true),
        };
        let left = (t > 0).then(|| _mm512_set1_pd(line(i % 2, t - 1).wait(i).1));
        let right = (t + 1 < p.threads).then(|| _mm512_set1_pd(line(i % 2, t + 1).wait(i).0));
        let g = p.gravity.map_or(std::ptr::null(), |g| g[which]);
        let impulses = (&mut imp_left, &mut imp_right);
        let span = (vectors.clone(), left, right);
        // SAFETY: AVX-512F is present and the buffers have the layout
        // `sweep` reads; this thread writes only its own vectors.
        unsafe {
            if p.gravity.is_some() {
                sweep::<true, true>(&p.sweep, p.factors[which], g, weight, drift, impulses, span);
            } else {
                sweep::<false, true>(&p.sweep, p.factors[which], g, weight, drift, impulses, span);
            }
        }
        if drift {
            // SAFETY: this thread's own slots.
            let (first, last) =
                unsafe { (*p.sweep.x.add(range.start), *p.sweep.x.add(range.end - 1)) };
            line((i + 1) % 2, t).publish(i + 1, first, last);
        }
    }
    let lanes = |v: __m512d| {
        let mut out = [0.0; 8];
        // SAFETY: 8 doubles.
        unsafe { _mm512_storeu_pd(out.as_mut_ptr(), v) };
        out
    };
    (
        holds_left.then(|| lanes(imp_left)),
        holds_right.then(|| lanes(imp_right)),
    )
}

#[derive(Clone)]
struct Sweep {
    x: *mut f64,
    v: *mut f64,
    c: *const f64,
    right_vector: usize,
    dt: f64,
    floor: f64,
}

/// One sweep: δ^{3/2} at the current x, the kick with the factors
/// `(A, B)` of [`avx512::KickFactors`] (then + g with `GRAVITY`), the
/// drift if asked; `weight` × the wall forces is added to the impulse accumulators
/// (left, right). It sweeps the vectors `range`: all of them, or, with
/// `SPLIT`, one thread's of a split block, where `left` and `right`, when
/// given, are the displacements of the vectors before and after the range
/// as they were before this sweep, read in place of x there (which
/// another thread may be drifting). Without `SPLIT` they are not looked
/// at, and the loop is the whole chain's alone.
///
/// # Safety
/// AVX-512F must be present; `range` must not be empty, `x` must hold
/// `8·range.end + 8` doubles and `v`, `c`, both factor arrays and, with
/// `GRAVITY`, `g` `8·range.end`.
#[target_feature(enable = "avx512f")]
#[inline]
#[allow(clippy::too_many_arguments)] // one kernel pass: every buffer it touches
unsafe fn sweep<const GRAVITY: bool, const SPLIT: bool>(
    p: &Sweep,
    (a, b): (*const f64, *const f64),
    g: *const f64,
    weight: f64,
    drift: bool,
    (imp_left, imp_right): (
        &mut std::arch::x86_64::__m512d,
        &mut std::arch::x86_64::__m512d,
    ),
    (range, left, right): (
        std::ops::Range<usize>,
        Option<std::arch::x86_64::__m512d>,
        Option<std::arch::x86_64::__m512d>,
    ),
) {
    use std::arch::x86_64::*;
    let zero = _mm512_setzero_pd();
    // SAFETY: AVX-512F is present (this function's contract).
    let constants = unsafe { ForceConstants::new(&[p.floor; 8]) };
    let dtv = _mm512_set1_pd(p.dt);
    let weight = _mm512_set1_pd(weight);
    let (x, v, c) = (p.x, p.v, p.c);
    let last = range.end - 1;
    // SAFETY (all loads and stores): offsets stay below the lengths above.
    let mut xj = unsafe { _mm512_loadu_pd(x.add(8 * range.start)) };
    // The powers of the contacts before the range: only the last lane,
    // the contact into its first slot, is used.
    let mut carry = match left {
        Some(before) if SPLIT => avx512::overlap_power(
            &constants,
            _mm512_sub_pd(
                before,
                _mm512_castsi512_pd(_mm512_alignr_epi64::<1>(
                    _mm512_castpd_si512(xj),
                    _mm512_castpd_si512(before),
                )),
            ),
        ),
        _ => zero,
    };
    for j in range {
        let o = 8 * j;
        let xn = match right {
            Some(after) if SPLIT && j == last => after,
            _ => unsafe { _mm512_loadu_pd(x.add(o + 8)) },
        };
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
