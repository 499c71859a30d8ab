//! The groups of an ensemble: how many members each holds for a number
//! of threads ([`layout`]), which groups each thread runs ([`runs`]), and
//! a group borrowed out of the state ([`Group`], with what all groups
//! share, [`Shared`]) with the dispatch to the kernel that advances it.

#[cfg(doc)]
use super::EnsembleState;
use super::LANES;
#[cfg(target_arch = "x86_64")]
use super::avx2::block_fast_avx2;
#[cfg(target_arch = "x86_64")]
use super::avx512::block_fast_avx512;
use super::exact::block_portable;
#[cfg(target_arch = "x86_64")]
use super::exact::{block_exact_avx2, block_exact_avx512};
use super::rows::{group_energies, lanes_finite, lanes_sane_displacements, write_rows};
use crate::engine::cpu::{has_avx2, has_avx2_fma, has_avx512};
use crate::engine::kernel::Kernel;
use crate::integrator::avx512::KickFactors;
use crate::integrator::state::Lane;

/// Members in a half group: one AVX2 vector of doubles.
pub const HALF: usize = 4;

/// How many members each group holds for `members` members on `threads`
/// threads of `kernel`: [`LANES`] (a full group) or [`HALF`] (a half
/// group: 8 lanes of storage, so that no two groups share a cache line,
/// and only the low 4 advanced).
///
/// A 4-wide kernel (AVX2, and the exact and portable ones, whose loops
/// the compiler builds 4 or 2 wide) costs one unit per 4 lanes it
/// advances, so the members' ⌈K/4⌉ units are shared out as evenly as
/// threads allow, each thread's as full groups and at most one half
/// group: K = 8 on 2 threads is two half groups (4 + 4), K = 11 on one
/// thread 8 + 3 in a full and a half group. The AVX-512 kernel advances a
/// group as one 8-wide vector, so a half group would save nothing: full
/// groups only.
pub fn layout(members: usize, threads: usize, kernel: Kernel) -> Vec<usize> {
    if kernel == Kernel::Avx512 && has_avx512() {
        return vec![LANES; members.div_ceil(LANES)];
    }
    let units = members.div_ceil(HALF);
    let threads = threads.clamp(1, units.max(1));
    let mut widths = Vec::new();
    for t in 0..threads {
        let mine = units / threads + usize::from(t < units % threads);
        widths.extend(std::iter::repeat_n(LANES, mine / 2));
        if mine % 2 == 1 {
            widths.push(HALF);
        }
    }
    widths
}

/// The groups' counts per thread for `threads` threads: contiguous runs,
/// as even in units of 4 lanes as whole groups allow (the runs
/// [`layout`] made for that many threads), none empty.
pub fn runs(groups: &[Group<'_>], threads: usize) -> Vec<usize> {
    let widths: Vec<usize> = groups.iter().map(|g| g.width).collect();
    runs_of_widths(&widths, threads)
}

/// [`runs`] for groups of these widths ([`LANES`] or [`HALF`] each), as
/// [`layout`] gives them: what the cost model deals out without groups.
pub fn runs_of_widths(widths: &[usize], threads: usize) -> Vec<usize> {
    let threads = threads.clamp(1, widths.len().max(1));
    let total: usize = widths.iter().map(|w| w / HALF).sum();
    let mut counts = Vec::new();
    let (mut done, mut units) = (0, 0);
    for t in 0..threads {
        let target = (total * (t + 1)).div_ceil(threads);
        let start = done;
        // At least one group each, and one left for each later thread.
        while done < widths.len() - (threads - 1 - t) && (done == start || units < target) {
            units += widths[done] / HALF;
            done += 1;
        }
        counts.push(done - start);
    }
    *counts.last_mut().expect("one thread at least") += widths.len() - done;
    counts
}

/// What every group of an [`EnsembleState`] shares for steps of one dt.
pub struct Shared<'a> {
    pub(super) n: usize,
    pub(super) kernel: Kernel,
    pub(super) dt: f64,
    pub(super) c: &'a [f64],
    pub(super) full: Vec<f64>,
    pub(super) half: Vec<f64>,
    /// Gravity's increments per slot (full, half), when there is gravity.
    pub(super) gravity: Option<(Vec<f64>, Vec<f64>)>,
    pub(super) kicks: KickFactors,
    pub(super) half_mass: Vec<f64>,
    pub(super) chain: &'a chain_physics::Chain,
}

impl Shared<'_> {
    /// N.
    pub fn grains(&self) -> usize {
        self.n
    }
}

/// One group of (up to) 8 members, borrowed out of an [`EnsembleState`]
/// by [`EnsembleState::split`].
pub struct Group<'a> {
    pub(super) first_member: usize,
    pub(super) lanes: usize,
    /// [`LANES`], or [`HALF`] for a half group.
    pub(super) width: usize,
    pub(super) x: &'a mut [Lane],
    pub(super) v: &'a mut [Lane],
    pub(super) f: &'a mut [Lane],
    pub(super) floor: Lane,
    pub(super) impulse_left: &'a mut Lane,
    pub(super) impulse_right: &'a mut Lane,
}

impl Group<'_> {
    /// The members of this group: `first()..first() + len()`.
    pub fn first(&self) -> usize {
        self.first_member
    }

    /// Members in this group (its lanes in use).
    pub fn len(&self) -> usize {
        self.lanes
    }

    /// Whether the group holds no member.
    pub fn is_empty(&self) -> bool {
        self.lanes == 0
    }

    /// Members this group may hold: [`LANES`], or [`HALF`] for a half
    /// group (see [`layout`]).
    pub fn width(&self) -> usize {
        self.width
    }

    pub(super) fn block<'b>(&'b mut self, s: &'b Shared<'_>) -> GroupBlock<'b> {
        GroupBlock {
            x: self.x,
            v: self.v,
            f: self.f,
            c: s.c,
            full: &s.full,
            half: &s.half,
            gravity: s.gravity.as_ref().map(|(f, h)| (&f[..], &h[..])),
            kicks: &s.kicks,
            n: s.n,
            dt: s.dt,
            floor: self.floor,
            impulse_left: self.impulse_left,
            impulse_right: self.impulse_right,
        }
    }

    /// Advances the group's members by `steps` steps (one block).
    pub fn advance(&mut self, s: &Shared<'_>, steps: u64) {
        if steps == 0 {
            return;
        }
        let kernel = s.kernel;
        let half = self.width == HALF;
        let mut block = self.block(s);
        if kernel == Kernel::Portable {
            block_portable(&mut block, steps, half);
            return;
        }
        #[cfg(target_arch = "x86_64")]
        {
            if kernel == Kernel::Avx512 && has_avx512() {
                // SAFETY: the CPU has AVX-512F (checked); the slices
                // have the lengths `block_fast_avx512` indexes.
                unsafe { block_fast_avx512(&mut block, steps) };
                return;
            } else if kernel == Kernel::Avx2 && has_avx2_fma() {
                // SAFETY: the CPU has AVX2 and FMA (checked); the slices
                // have the lengths `block_fast_avx2` indexes.
                unsafe {
                    if half {
                        block_fast_avx2::<1>(&mut block, steps)
                    } else {
                        block_fast_avx2::<2>(&mut block, steps)
                    }
                };
                return;
            } else if has_avx512() {
                // SAFETY: AVX-512F present (checked).
                unsafe { block_exact_avx512(&mut block, steps, half) };
                return;
            } else if has_avx2() {
                // SAFETY: AVX2 present (checked).
                unsafe { block_exact_avx2(&mut block, steps, half) };
                return;
            }
        }
        block_portable(&mut block, steps, half);
    }

    /// The members' total energies (lanes past [`Self::len`] are padding).
    pub fn total_energies(&self, s: &Shared<'_>) -> [f64; LANES] {
        group_energies(self.x, self.v, &s.half_mass, s.chain)
    }

    /// The members' displacements and velocities as rows, member-major
    /// (`len()` × N values each).
    pub fn rows(&self, n: usize, x: &mut [f64], v: &mut [f64]) {
        write_rows(self.x, n, x);
        write_rows(self.v, n, v);
    }

    /// Whether every member's displacements are finite and within
    /// [`DISPLACEMENT_LIMIT_MM`](crate::integrator::state::DISPLACEMENT_LIMIT_MM)
    /// and its velocities finite.
    pub fn is_finite(&self) -> bool {
        lanes_sane_displacements(self.x) && lanes_finite(self.v)
    }
}

/// One group's buffers for one block of steps.
pub(super) struct GroupBlock<'a> {
    pub(super) x: &'a mut [Lane],
    pub(super) v: &'a mut [Lane],
    pub(super) f: &'a mut [Lane],
    pub(super) c: &'a [f64],
    pub(super) full: &'a [f64],
    pub(super) half: &'a [f64],
    /// Gravity's increments per slot (full, half), when there is gravity.
    pub(super) gravity: Option<(&'a [f64], &'a [f64])>,
    /// The fast kernel's kick factors (empty for the exact kernel).
    pub(super) kicks: &'a KickFactors,
    pub(super) n: usize,
    pub(super) dt: f64,
    pub(super) floor: Lane,
    pub(super) impulse_left: &'a mut Lane,
    pub(super) impulse_right: &'a mut Lane,
}
