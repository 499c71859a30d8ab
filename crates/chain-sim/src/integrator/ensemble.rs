//! Velocity Verlet for an ensemble: K realisations of one chain advanced
//! together, one member per SIMD lane.
//!
//! Every member is a whole chain with the same masses, contacts and time
//! step; only its state differs. Storing the state slot-major with the
//! members innermost — `x[group][slot][lane]`, 8 lanes (one cache line)
//! per group — makes
//! every operation of the scheme a plain element-wise vector operation:
//! no lane ever needs its neighbour (the single-chain AVX-512 kernel must
//! shift contacts across lanes with `valignq`), and one vector instruction
//! advances 8 members (AVX-512) or 4 (AVX2).
//!
//! Slot 0 is the left wall, 1..=N the grains, N+1 the right wall; walls
//! stay at x = v = 0. Contact k joins slots k and k+1.
//!
//! The scheme and its block structure are exactly those of
//! [`super::velocity_verlet`] (half kick + drift, full kicks + drifts,
//! closing half kick per block; wall impulses summed as the kicks transfer
//! momentum), and each variant repeats, per lane, the floating-point
//! operations of its single-chain counterpart in the same order:
//!
//! * [`Kernel::Exact`]: plain IEEE operations and correctly rounded
//!   square roots, no fused multiply-add. Member m is **bit-identical** to
//!   a single exact run from member m's initial state with the same time
//!   step (tested), on every machine.
//! * [`Kernel::Avx512`]: on CPUs with AVX-512F, the single-pass sweep
//!   of the AVX-512 single-chain kernel (the same [`super::avx512`] force,
//!   fused multiply-adds), lane-wise: member m is bit-identical to a single
//!   AVX-512 run of member m. Elsewhere it is the exact kernel.
//! * [`Kernel::Avx2`]: on CPUs with AVX2 and FMA, the same sweep with the
//!   [`super::avx2`] force, each group of 8 as two vectors of 4 taken
//!   side by side: member m is bit-identical to a single AVX2 run of
//!   member m. Elsewhere it is the exact kernel.
//! * [`Kernel::Portable`]: the exact kernel's code built for the baseline
//!   ISA alone (no target feature, no intrinsics: SSE2 on x86-64, NEON on
//!   aarch64), its lane loops written so that the compiler builds them as
//!   vectors (every lane's result formed before any store:
//!   bench/portable-asm.sh checks the assembly). Its bits are the exact
//!   kernel's.
//!
//! A group holds 8 members, or 4 (a *half group*, its low lanes; the
//! kernels advance only those) where that shares the members' vectors
//! out more evenly over the threads ([`layout`]): K = 8 on 2 threads is
//! two half groups, one per thread, each a single AVX2 vector. Member m's
//! group and lane come from one function (`locate`) wherever the state
//! is read or written; a member's operations, and so its bits, are the
//! same in any layout.
//!
//! Memory is 3 × (N + 2) × 8 doubles per group of 8 members (x, v and the
//! force scratch) plus the shared coefficients: K × N, independent of the
//! run length.
//!
//! The groups never read each other's state (nor share a cache line), so
//! [`EnsembleState::split`] lends them out one by one and
//! `Simulation::advance_samples` runs them on parallel threads, a run of
//! groups per thread ([`runs`]) for a whole block of samples; the
//! operations on each member, and so its bits, are the same whichever
//! thread runs it.

use chain_physics::hertz;

#[cfg(target_arch = "x86_64")]
use super::avx2;
use super::avx512::KickFactors;
#[cfg(target_arch = "x86_64")]
use super::avx512::{self, ForceConstants};
use super::state::{Lane, overlap_floor};
use crate::engine::cpu::{has_avx2, has_avx2_fma, has_avx512};
use crate::engine::kernel::Kernel;

/// Members per group: one AVX-512 vector of doubles (two AVX2 vectors).
pub const LANES: usize = 8;

/// The state of K members of one chain.
#[derive(Debug, Clone)]
pub struct EnsembleState {
    n: usize,
    members: usize,
    groups: usize,
    /// Per group, its first member and how many it may hold ([`LANES`], or
    /// [`HALF`] for a half group): see [`layout`].
    firsts: Vec<usize>,
    widths: Vec<usize>,
    /// N + 2 slots per group: walls and grains.
    slots: usize,
    /// Per group, `slots` lanes each.
    x: Vec<Lane>,
    v: Vec<Lane>,
    /// Force scratch: f[k + 1] holds contact k's force; f[0] = 0.
    f: Vec<Lane>,
    /// (5/2) a_k of contacts 0..=N.
    c: Vec<f64>,
    /// 1/m of slots 0..N+1 (0 for the walls).
    inv_m: Vec<f64>,
    /// Per group and lane: overlaps at or below this are open contacts.
    floor: Vec<Lane>,
    /// Per group and lane: ∫F dt of the left wall on grain 1, of the right
    /// wall on grain N.
    impulse_left: Vec<Lane>,
    impulse_right: Vec<Lane>,
    chain: chain_physics::Chain,
}

impl EnsembleState {
    /// Members at rest in the barely-touching positions with initial
    /// velocities `v0[m]` (N each); `a` the N + 1 contact prefactors.
    pub fn new(masses: &[f64], a: &[f64], v0: &[Vec<f64>]) -> EnsembleState {
        let chain = chain_physics::Chain::new(masses.to_vec(), a.to_vec());
        Self::from_chain_at(&chain, &vec![0.0; masses.len()], v0)
    }

    /// As [`Self::new`], the members laid out for `threads` threads of
    /// `kernel` ([`layout`]); the members' bits are the same in any layout.
    pub fn new_for(
        masses: &[f64],
        a: &[f64],
        v0: &[Vec<f64>],
        kernel: Kernel,
        threads: usize,
    ) -> EnsembleState {
        let chain = chain_physics::Chain::new(masses.to_vec(), a.to_vec());
        let widths = layout(v0.len(), threads, kernel);
        Self::laid_out(&chain, &vec![0.0; masses.len()], v0, widths)
    }

    /// Members of `chain` at displacements `x0` (a static state, every
    /// lane's, the unused lanes' too, so that they stay at rest) with
    /// velocities `v0[m]`, the walls where `chain` has them: the wall
    /// slots hold their displacements, as in [`crate::integrator::ChainState`].
    pub fn from_chain_at(
        chain: &chain_physics::Chain,
        x0: &[f64],
        v0: &[Vec<f64>],
    ) -> EnsembleState {
        Self::laid_out(chain, x0, v0, layout(v0.len(), 1, Kernel::Exact))
    }

    /// As [`Self::from_chain_at`], in groups of the capacities `widths`
    /// (their sum at least K, each [`LANES`] or [`HALF`]).
    pub fn laid_out(
        chain: &chain_physics::Chain,
        x0: &[f64],
        v0: &[Vec<f64>],
        widths: Vec<usize>,
    ) -> EnsembleState {
        let (masses, a) = (chain.masses(), chain.prefactors());
        let n = masses.len();
        assert!(n >= 1 && a.len() == n + 1 && !v0.is_empty());
        let members = v0.len();
        assert!(widths.iter().all(|&w| w == LANES || w == HALF));
        let firsts: Vec<usize> = widths
            .iter()
            .scan(0, |first, &w| {
                let this = *first;
                *first += w;
                Some(this)
            })
            .take_while(|&first| first < members)
            .collect();
        let groups = firsts.len();
        assert!(
            firsts[groups - 1] + widths[groups - 1] >= members,
            "room for K members"
        );
        let mut widths = widths;
        widths.truncate(groups);
        let slots = n + 2;
        let mut s = EnsembleState {
            n,
            members,
            groups,
            firsts,
            widths,
            slots,
            x: vec![Lane::default(); groups * slots],
            v: vec![Lane::default(); groups * slots],
            f: vec![Lane::default(); groups * (slots + 1)],
            c: a.iter().map(|&ak| hertz::force_coefficient(ak)).collect(),
            inv_m: std::iter::once(0.0)
                .chain(masses.iter().map(|m| 1.0 / m))
                .chain(std::iter::once(0.0))
                .collect(),
            floor: vec![Lane::default(); groups],
            impulse_left: vec![Lane::default(); groups],
            impulse_right: vec![Lane::default(); groups],
            chain: chain_physics::Chain::new(masses.to_vec(), a.to_vec())
                .with_walls_at(chain.wall_x())
                .with_gravity(chain.gravity()),
        };
        assert_eq!(x0.len(), n, "N initial displacements");
        let [left, right] = chain.wall_x();
        for g in 0..groups {
            let lanes = &mut s.x[g * slots..(g + 1) * slots];
            lanes[0] = Lane([left; LANES]);
            lanes[n + 1] = Lane([right; LANES]);
            for (i, &xi) in x0.iter().enumerate() {
                lanes[i + 1] = Lane([xi; LANES]);
            }
        }
        for (m, vm) in v0.iter().enumerate() {
            assert_eq!(vm.len(), n, "member {m}: {n} initial velocities");
            let (g, l) = s.locate(m);
            for (i, &vi) in vm.iter().enumerate() {
                s.v[g * slots + i + 1].0[l] = vi;
            }
            s.floor[g].0[l] = overlap_floor(&s.chain, vm);
        }
        s
    }

    /// N.
    pub fn grains(&self) -> usize {
        self.n
    }

    /// K.
    pub fn members(&self) -> usize {
        self.members
    }

    /// Groups (the parts that may run on separate threads).
    pub fn groups(&self) -> usize {
        self.groups
    }

    /// The group and lane of member m: the one place the layout is read.
    fn locate(&self, m: usize) -> (usize, usize) {
        assert!(m < self.members, "member {m} of {}", self.members);
        let g = self.firsts.partition_point(|&first| first <= m) - 1;
        (g, m - self.firsts[g])
    }

    /// Displacements of member m's grains 1..=N, into `out`.
    pub fn x_of(&self, m: usize, out: &mut [f64]) {
        self.gather(&self.x, m, out)
    }

    /// Velocities of member m's grains 1..=N, into `out`.
    pub fn v_of(&self, m: usize, out: &mut [f64]) {
        self.gather(&self.v, m, out)
    }

    /// Displacements of every member's grains 1..=N, member-major
    /// (member m's at m·N), into `out` (at least K·N long).
    pub fn x_all(&self, out: &mut [f64]) {
        self.transpose(&self.x, out)
    }

    /// Velocities of every member's grains, as [`Self::x_all`].
    pub fn v_all(&self, out: &mut [f64]) {
        self.transpose(&self.v, out)
    }

    fn transpose(&self, buf: &[Lane], out: &mut [f64]) {
        let n = self.n;
        assert!(out.len() >= self.members * n);
        for g in 0..self.groups {
            let (first, lanes) = (self.firsts[g], self.lanes_of(g));
            write_rows(
                &buf[g * self.slots..(g + 1) * self.slots],
                n,
                &mut out[first * n..(first + lanes) * n],
            );
        }
    }

    /// Members in group g: its width, or fewer in a partly filled last
    /// group.
    fn lanes_of(&self, g: usize) -> usize {
        (self.members - self.firsts[g]).min(self.widths[g])
    }

    fn gather(&self, buf: &[Lane], m: usize, out: &mut [f64]) {
        let (g, l) = self.locate(m);
        let base = g * self.slots + 1;
        for (i, o) in out.iter_mut().enumerate().take(self.n) {
            *o = buf[base + i].0[l];
        }
    }

    /// Puts member m in a state taken earlier (a checkpoint): see
    /// `ChainState::restore`.
    pub fn restore(&mut self, m: usize, x: &[f64], v: &[f64], wall_impulse: [f64; 2]) {
        assert!(x.len() == self.n && v.len() == self.n && m < self.members);
        let (g, l) = self.locate(m);
        let base = g * self.slots + 1;
        for i in 0..self.n {
            self.x[base + i].0[l] = x[i];
            self.v[base + i].0[l] = v[i];
        }
        self.impulse_left[g].0[l] = wall_impulse[0];
        self.impulse_right[g].0[l] = wall_impulse[1];
    }

    /// Every member's overlap floor raised to at least what an initial
    /// speed `speed` sets (see `state.rs`).
    pub(crate) fn raise_overlap_floor(&mut self, speed: f64) {
        let floor = overlap_floor(&self.chain, &[speed]);
        for lane in &mut self.floor {
            for f in &mut lane.0 {
                *f = f.max(floor);
            }
        }
    }

    /// The overlap floor of member m (see `state.rs`).
    pub fn overlap_floor(&self, m: usize) -> f64 {
        let (g, l) = self.locate(m);
        self.floor[g].0[l]
    }

    /// Member m's wall impulses (left on grain 1, right on grain N).
    pub fn wall_impulse(&self, m: usize) -> [f64; 2] {
        let (g, l) = self.locate(m);
        [self.impulse_left[g].0[l], self.impulse_right[g].0[l]]
    }

    /// Member m's energy, as `ChainState::energy` computes it.
    pub fn energy(&self, m: usize) -> chain_io::EnergyRecord {
        let mut x = vec![0.0; self.n];
        let mut v = vec![0.0; self.n];
        self.x_of(m, &mut x);
        self.v_of(m, &mut v);
        let kinetic = self.chain.kinetic(&v);
        let potential = self.chain.potential(&x);
        chain_io::EnergyRecord {
            kinetic_mg_mm2_per_us2: kinetic,
            potential_mg_mm2_per_us2: potential,
            total_mg_mm2_per_us2: kinetic + potential,
        }
    }

    /// Every member's total energy K + V into `out` (K values), bit for
    /// bit as [`Self::energy`] computes it (see [`group_energies`]).
    pub fn total_energies(&self, out: &mut Vec<f64>) {
        out.clear();
        let half_mass = self.half_masses();
        let slots = self.slots;
        for g in 0..self.groups {
            let energies = group_energies(
                &self.x[g * slots..(g + 1) * slots],
                &self.v[g * slots..(g + 1) * slots],
                &half_mass,
                &self.chain,
            );
            out.extend_from_slice(&energies[..self.lanes_of(g)]);
        }
    }

    fn half_masses(&self) -> Vec<f64> {
        self.chain.masses().iter().map(|m| 0.5 * m).collect()
    }

    /// True when every member's state is finite.
    pub fn is_finite(&self) -> bool {
        lanes_finite(&self.x) && lanes_finite(&self.v)
    }

    /// Advances every member by `steps` steps of `dt` (one block: the state
    /// is synchronised on entry and exit).
    pub fn advance(&mut self, kernel: Kernel, dt: f64, steps: u64) {
        if steps == 0 {
            return;
        }
        let (shared, mut groups) = self.split(kernel, dt);
        for g in &mut groups {
            g.advance(&shared, steps);
        }
    }

    /// The exact kernel without any target feature, for tests comparing
    /// the compiled variants bit for bit.
    #[doc(hidden)]
    pub fn advance_exact_portable(&mut self, dt: f64, steps: u64) {
        let (shared, mut groups) = self.split(Kernel::Exact, dt);
        for g in &mut groups {
            let half = g.width == HALF;
            block_portable(&mut g.block(&shared), steps, half);
        }
    }

    /// The groups of members as separate borrows, with what they share
    /// for steps of `dt` with `kernel`. The groups are independent, so
    /// they may be advanced on separate threads: each member's operations
    /// are the same whichever thread runs its group, and the results are
    /// bit-identical to [`Self::advance`].
    pub fn split(&mut self, kernel: Kernel, dt: f64) -> (Shared<'_>, Vec<Group<'_>>) {
        let half_mass = self.half_masses();
        let EnsembleState {
            n,
            members,
            firsts,
            widths,
            slots,
            x,
            v,
            f,
            c,
            inv_m,
            floor,
            impulse_left,
            impulse_right,
            chain,
            ..
        } = self;
        let (n, members, slots) = (*n, *members, *slots);
        // The kick factors exactly as the single-chain kernel computes them.
        let full: Vec<f64> = inv_m.iter().map(|im| dt * im).collect();
        let half: Vec<f64> = inv_m.iter().map(|im| 0.5 * dt * im).collect();
        // Gravity's increments as the single-chain kernel forms them.
        let g = chain.gravity();
        let increments = |h: f64| -> Vec<f64> {
            inv_m
                .iter()
                .map(|im| if *im > 0.0 { g * h } else { 0.0 })
                .collect()
        };
        let (gravity_full, gravity_half) = (increments(dt), increments(0.5 * dt));
        // The fast kernel's kick factors (A, B of `avx512`), from the same
        // weights.
        let fast = match kernel {
            Kernel::Avx512 => has_avx512(),
            Kernel::Avx2 => has_avx2_fma(),
            Kernel::Exact | Kernel::Portable => false,
        };
        let kicks = if fast {
            KickFactors::new(&half, &full, c)
        } else {
            KickFactors::default()
        };
        let groups = x
            .chunks_mut(slots)
            .zip(v.chunks_mut(slots))
            .zip(f.chunks_mut(slots + 1))
            .zip(floor.iter())
            .zip(impulse_left.iter_mut().zip(impulse_right.iter_mut()))
            .enumerate()
            .map(|(g, ((((x, v), f), &floor), (left, right)))| Group {
                first_member: firsts[g],
                lanes: (members - firsts[g]).min(widths[g]),
                width: widths[g],
                x,
                v,
                f,
                floor,
                impulse_left: left,
                impulse_right: right,
            })
            .collect();
        let shared = Shared {
            n,
            kernel,
            dt,
            c,
            full,
            half,
            gravity: (g != 0.0).then_some((gravity_full, gravity_half)),
            kicks,
            half_mass,
            chain,
        };
        (shared, groups)
    }
}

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
    let threads = threads.clamp(1, groups.len().max(1));
    let total: usize = groups.iter().map(|g| g.width / HALF).sum();
    let mut counts = Vec::new();
    let (mut done, mut units) = (0, 0);
    for t in 0..threads {
        let target = (total * (t + 1)).div_ceil(threads);
        let start = done;
        // At least one group each, and one left for each later thread.
        while done < groups.len() - (threads - 1 - t) && (done == start || units < target) {
            units += groups[done].width / HALF;
            done += 1;
        }
        counts.push(done - start);
    }
    *counts.last_mut().expect("one thread at least") += groups.len() - done;
    counts
}

/// What every group of an [`EnsembleState`] shares for steps of one dt.
pub struct Shared<'a> {
    n: usize,
    kernel: Kernel,
    dt: f64,
    c: &'a [f64],
    full: Vec<f64>,
    half: Vec<f64>,
    /// Gravity's increments per slot (full, half), when there is gravity.
    gravity: Option<(Vec<f64>, Vec<f64>)>,
    kicks: KickFactors,
    half_mass: Vec<f64>,
    chain: &'a chain_physics::Chain,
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
    first_member: usize,
    lanes: usize,
    /// [`LANES`], or [`HALF`] for a half group.
    width: usize,
    x: &'a mut [Lane],
    v: &'a mut [Lane],
    f: &'a mut [Lane],
    floor: Lane,
    impulse_left: &'a mut Lane,
    impulse_right: &'a mut Lane,
}

impl Group<'_> {
    /// The members of this group: `first()..first() + len()`.
    pub fn first(&self) -> usize {
        self.first_member
    }

    pub fn len(&self) -> usize {
        self.lanes
    }

    pub fn is_empty(&self) -> bool {
        self.lanes == 0
    }

    /// Members this group may hold: [`LANES`], or [`HALF`] for a half
    /// group (see [`layout`]).
    pub fn width(&self) -> usize {
        self.width
    }

    fn block<'b>(&'b mut self, s: &'b Shared<'_>) -> GroupBlock<'b> {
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

    pub fn is_finite(&self) -> bool {
        lanes_finite(self.x) && lanes_finite(self.v)
    }
}

/// Lanes to rows for one group's slots (wall, grains, wall): member l's
/// N values at l·N of `out`, for as many members as `out` holds. Each
/// slot's cache line of 8 members is read once (a gather member by member
/// reads every line 8 times; at N = 1000 that was a tenth of the kernel's
/// time at every sample).
fn write_rows(group: &[Lane], n: usize, out: &mut [f64]) {
    let lanes = out.len() / n;
    for (i, lane) in group[1..=n].iter().enumerate() {
        for (l, &value) in lane.0[..lanes].iter().enumerate() {
            out[l * n + i] = value;
        }
    }
}

fn lanes_finite(buf: &[Lane]) -> bool {
    buf.iter().all(|l| l.0.iter().all(|z| z.is_finite()))
}

/// One group's total energies K + V, bit for bit as
/// [`EnsembleState::energy`] computes them: per lane the operations of
/// `Chain::kinetic` and `Chain::potential` in their order, for eight
/// members at once. The energy is checked at every sample, and member by
/// member (a gather of 2N strided values and N + 1 scalar roots each) it
/// cost a fifth of the kernel's time at N = 38.
fn group_energies(
    x: &[Lane],
    v: &[Lane],
    half_mass: &[f64],
    chain: &chain_physics::Chain,
) -> [f64; LANES] {
    let a = chain.prefactors();
    let n = half_mass.len();
    let mut kinetic = [0.0; LANES];
    for (i, h) in half_mass.iter().enumerate() {
        let vi = &v[i + 1].0;
        for l in 0..LANES {
            kinetic[l] += h * vi[l] * vi[l];
        }
    }
    // Contacts 0..=N join slots k, k + 1 (the wall slots hold the walls'
    // displacements, so these are the Chain's wall overlaps exactly).
    let contact = |k: usize| -> [f64; LANES] {
        let (x0, x1) = (&x[k].0, &x[k + 1].0);
        std::array::from_fn(|l| hertz::potential(a[k], hertz::overlap(x0[l], x1[l])))
    };
    let mut potential = contact(0);
    for k in 1..n {
        let p = contact(k);
        for l in 0..LANES {
            potential[l] += p[l];
        }
    }
    let last = contact(n);
    if chain.gravity() != 0.0 {
        // V = V_elastic + V_g, each member's V_g by
        // `Chain::gravity_potential`'s own expression.
        return std::array::from_fn(|l| {
            let x_l: Vec<f64> = x[1..=n].iter().map(|s| s.0[l]).collect();
            kinetic[l] + ((potential[l] + last[l]) + chain.gravity_potential(&x_l))
        });
    }
    std::array::from_fn(|l| kinetic[l] + (potential[l] + last[l]))
}

/// One group's buffers for one block of steps.
struct GroupBlock<'a> {
    x: &'a mut [Lane],
    v: &'a mut [Lane],
    f: &'a mut [Lane],
    c: &'a [f64],
    full: &'a [f64],
    half: &'a [f64],
    /// Gravity's increments per slot (full, half), when there is gravity.
    gravity: Option<(&'a [f64], &'a [f64])>,
    /// The fast kernel's kick factors (empty for the exact kernel).
    kicks: &'a KickFactors,
    n: usize,
    dt: f64,
    floor: Lane,
    impulse_left: &'a mut Lane,
    impulse_right: &'a mut Lane,
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn block_exact_avx512(b: &mut GroupBlock<'_>, steps: u64, half: bool) {
    block_exact_of(b, steps, half)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn block_exact_avx2(b: &mut GroupBlock<'_>, steps: u64, half: bool) {
    block_exact_of(b, steps, half)
}

/// The exact kernel built for the baseline ISA alone (SSE2 on x86-64,
/// NEON on aarch64), no target feature: [`Kernel::Portable`]. The lane
/// loops are plain Rust that the compiler vectorises (`sqrtpd`, `mulpd`:
/// bench/portable-asm.sh checks this function's assembly); per lane the
/// operations of the exact kernel, so its bits are the exact kernel's.
#[inline(never)]
fn block_portable(b: &mut GroupBlock<'_>, steps: u64, half: bool) {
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
/// `velocity_verlet::block_exact`.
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

/// The AVX-512 sweep kernel, lane-wise: `steps + 1` single-pass sweeps
/// (half kick + drift, `steps − 1` × full kick + drift, closing half kick).
/// Per member it performs the operations of `velocity_verlet::sweep` in
/// the same order (the same [`super::avx512`] overlap power and kick).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn block_fast_avx512(b: &mut GroupBlock<'_>, steps: u64) {
    use std::arch::x86_64::*;
    let zero = _mm512_setzero_pd();
    let mut imp = [zero, zero];
    // SAFETY: AVX-512F is present (this function's contract).
    let constants = unsafe { ForceConstants::new(&b.floor.0) };
    let dt = b.dt;
    let kicks = b.kicks;
    let (half, full) = (
        (&kicks.half_a[..], &kicks.half_b[..]),
        (&kicks.full_a[..], &kicks.full_b[..]),
    );
    // SAFETY (all): AVX-512F is present and the slices hold N + 2 lanes.
    unsafe {
        match b.gravity {
            Some((g_full, g_half)) => {
                sweep_avx512::<true, true>(b, &constants, half, g_half, 0.5 * dt, &mut imp);
                for _ in 1..steps {
                    sweep_avx512::<true, true>(b, &constants, full, g_full, dt, &mut imp);
                }
                sweep_avx512::<false, true>(b, &constants, half, g_half, 0.5 * dt, &mut imp);
            }
            None => {
                sweep_avx512::<true, false>(b, &constants, half, &[], 0.5 * dt, &mut imp);
                for _ in 1..steps {
                    sweep_avx512::<true, false>(b, &constants, full, &[], dt, &mut imp);
                }
                sweep_avx512::<false, false>(b, &constants, half, &[], 0.5 * dt, &mut imp);
            }
        }
        let mut left = [0.0; LANES];
        let mut right = [0.0; LANES];
        _mm512_storeu_pd(left.as_mut_ptr(), imp[0]);
        _mm512_storeu_pd(right.as_mut_ptr(), imp[1]);
        for l in 0..LANES {
            b.impulse_left.0[l] += left[l];
            b.impulse_right.0[l] -= right[l];
        }
    }
}

/// One sweep over the contacts and grains of a group: contact k's δ^{3/2}
/// from the (not yet drifted) x_k and x_{k+1}, then grain k's kick with
/// contacts k − 1 and k (factors `(A, B)` of [`KickFactors`]) and, with
/// `DRIFT`, its drift; `weight` × the wall forces is added to `imp` (left,
/// right). The wall contacts 0 and N are taken outside the loop, so that
/// its body has no branch (the kernel is bound by its instructions).
///
/// # Safety
/// AVX-512F must be present; `b.x`, `b.v` hold N + 2 lanes, `ab` N + 2
/// doubles each, `b.c` N + 1.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn sweep_avx512<const DRIFT: bool, const GRAVITY: bool>(
    b: &mut GroupBlock<'_>,
    constants: &ForceConstants,
    (a, bk): (&[f64], &[f64]),
    g: &[f64],
    weight: f64,
    imp: &mut [std::arch::x86_64::__m512d; 2],
) {
    use std::arch::x86_64::*;
    let n = b.n;
    let x = b.x.as_mut_ptr().cast::<f64>();
    let v = b.v.as_mut_ptr().cast::<f64>();
    // SAFETY (loads and stores): slot s lives at 8s..8s+8, s ≤ N + 1.
    unsafe {
        let dtv = _mm512_set1_pd(b.dt);
        // The wall forces' weights as the single kernel forms them.
        let wall_left = _mm512_set1_pd(weight * *b.c.get_unchecked(0));
        let wall_right = _mm512_set1_pd(weight * *b.c.get_unchecked(n));
        // Grain k (1 ≤ k ≤ N): kicked by contacts k − 1 and k, drifted.
        let grain = |k: usize, sprev: __m512d, s: __m512d, xk: __m512d| {
            let o = 8 * k;
            let vk = avx512::kick(
                _mm512_loadu_pd(v.add(o)),
                _mm512_set1_pd(*a.get_unchecked(k)),
                sprev,
                _mm512_set1_pd(*bk.get_unchecked(k)),
                s,
            );
            let vk = if GRAVITY {
                _mm512_add_pd(vk, _mm512_set1_pd(*g.get_unchecked(k)))
            } else {
                vk
            };
            _mm512_storeu_pd(v.add(o), vk);
            if DRIFT {
                _mm512_storeu_pd(x.add(o), _mm512_fmadd_pd(dtv, vk, xk));
            }
        };
        // Contact 0: the left wall (slot 0, x = 0) and grain 1.
        let mut xk = _mm512_loadu_pd(x.add(8));
        let mut sprev = avx512::overlap_power(constants, _mm512_sub_pd(_mm512_loadu_pd(x), xk));
        imp[0] = _mm512_fmadd_pd(wall_left, sprev, imp[0]);
        for k in 1..n {
            let xn = _mm512_loadu_pd(x.add(8 * (k + 1)));
            let s = avx512::overlap_power(constants, _mm512_sub_pd(xk, xn));
            grain(k, sprev, s, xk);
            sprev = s;
            xk = xn;
        }
        // Contact N: grain N and the right wall (slot N + 1).
        let s = avx512::overlap_power(
            constants,
            _mm512_sub_pd(xk, _mm512_loadu_pd(x.add(8 * (n + 1)))),
        );
        imp[1] = _mm512_fmadd_pd(wall_right, s, imp[1]);
        grain(n, sprev, s, xk);
    }
}

/// The AVX2 sweep kernel, lane-wise: the sweeps of [`block_fast_avx512`]
/// with the [`super::avx2`] force, a group's lanes as `V` vectors of 4
/// (two for a full group, independent, so that the two halves'
/// operations overlap; one for a half group, its low 4 lanes). Per member
/// it performs the operations of `velocity_verlet::block_avx2` (the same
/// force, kick and drift, and the wall impulses formed alike) in the same
/// order, whichever `V`.
#[cfg(target_arch = "x86_64")]
#[allow(clippy::needless_range_loop)] // j indexes several vectors alike
#[target_feature(enable = "avx2,fma")]
unsafe fn block_fast_avx2<const V: usize>(b: &mut GroupBlock<'_>, steps: u64) {
    use std::arch::x86_64::*;
    let zero = _mm256_setzero_pd();
    // Left and right wall impulses, per vector.
    let mut imp = [[zero; V]; 2];
    // SAFETY: AVX2 and FMA are present (this function's contract).
    let constants: [avx2::ForceConstants; V] = std::array::from_fn(|j| unsafe {
        avx2::ForceConstants::new(b.floor.0[4 * j..4 * j + 4].try_into().unwrap())
    });
    let dt = b.dt;
    let kicks = b.kicks;
    let (half, full) = (
        (&kicks.half_a[..], &kicks.half_b[..]),
        (&kicks.full_a[..], &kicks.full_b[..]),
    );
    // SAFETY (all): AVX2 and FMA are present and the slices hold N + 2
    // lanes.
    unsafe {
        match b.gravity {
            Some((g_full, g_half)) => {
                sweep_avx2::<V, true, true>(b, &constants, half, g_half, 0.5 * dt, &mut imp);
                for _ in 1..steps {
                    sweep_avx2::<V, true, true>(b, &constants, full, g_full, dt, &mut imp);
                }
                sweep_avx2::<V, false, true>(b, &constants, half, g_half, 0.5 * dt, &mut imp);
            }
            None => {
                sweep_avx2::<V, true, false>(b, &constants, half, &[], 0.5 * dt, &mut imp);
                for _ in 1..steps {
                    sweep_avx2::<V, true, false>(b, &constants, full, &[], dt, &mut imp);
                }
                sweep_avx2::<V, false, false>(b, &constants, half, &[], 0.5 * dt, &mut imp);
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

/// One AVX2 sweep over the contacts and grains of a group, as
/// [`sweep_avx512`], each slot's first 4·`V` lanes as `V` vectors of 4
/// (`imp`: left then right wall, each per vector).
///
/// # Safety
/// AVX2 and FMA must be present; `b.x`, `b.v` hold N + 2 lanes, `ab`
/// N + 2 doubles each, `b.c` N + 1.
#[cfg(target_arch = "x86_64")]
#[allow(clippy::needless_range_loop)] // j indexes several vectors alike
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn sweep_avx2<const V: usize, const DRIFT: bool, const GRAVITY: bool>(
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
            let mut out = [avx2::start(&constants[0], d); V];
            for j in 1..V {
                out[j] = avx2::start(&constants[j], _mm256_sub_pd(left[j], right[j]));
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The layouts share ⌈K/4⌉ vectors out evenly, and `runs` cuts them
    /// where the layout meant: K = 8 on 2 threads is 4 + 4.
    #[test]
    fn layouts_balance_the_vectors_over_the_threads() {
        let four_wide = [Kernel::Exact, Kernel::Portable];
        for kernel in four_wide {
            assert_eq!(layout(8, 1, kernel), [LANES]);
            assert_eq!(layout(8, 2, kernel), [HALF, HALF]);
            assert_eq!(layout(5, 2, kernel), [HALF, HALF]);
            assert_eq!(layout(3, 2, kernel), [HALF]);
            assert_eq!(layout(11, 1, kernel), [LANES, HALF]);
            assert_eq!(layout(19, 2, kernel), [LANES, HALF, LANES]);
            assert_eq!(layout(32, 2, kernel), [LANES; 4]);
            assert_eq!(layout(12, 3, kernel), [HALF; 3]);
        }
        let v0 = |k: usize| vec![vec![0.0; 2]; k];
        let (masses, a) = ([1.0, 1.0], [1.0, 1.0, 1.0]);
        for (k, threads, counts) in [
            (8, 2, vec![1, 1]),
            (19, 2, vec![2, 1]),
            (19, 3, vec![1, 1, 1]),
            (32, 2, vec![2, 2]),
            (32, 3, vec![2, 2, 1]),
            (3, 2, vec![1]),
        ] {
            let mut s = EnsembleState::new_for(&masses, &a, &v0(k), Kernel::Exact, threads);
            let (_, groups) = s.split(Kernel::Exact, 0.1);
            assert_eq!(runs(&groups, threads), counts, "K = {k}, {threads} threads");
            let members: usize = groups.iter().map(|g| g.len()).sum();
            assert_eq!(members, k);
        }
    }

    /// The lanes' total energies are each member's `energy(m).total`, bit
    /// for bit, also for a partly filled last group.
    #[test]
    fn total_energies_are_the_members_energies_bit_for_bit() {
        let masses = [1.0, 2.5, 0.7, 1.3];
        let a = [0.9, 1.1, 0.4, 2.0, 0.6];
        let v0: Vec<Vec<f64>> = (0..11)
            .map(|m| {
                (0..4)
                    .map(|i| 1e-3 * ((m * 7 + i * 3) % 5) as f64 - 2e-3)
                    .collect()
            })
            .collect();
        let mut s = EnsembleState::new(&masses, &a, &v0);
        s.advance(Kernel::Exact, 0.05, 300);
        let mut totals = Vec::new();
        s.total_energies(&mut totals);
        assert_eq!(totals.len(), 11);
        for (m, t) in totals.iter().enumerate() {
            assert_eq!(
                t.to_bits(),
                s.energy(m).total_mg_mm2_per_us2.to_bits(),
                "member {m}"
            );
        }
        assert!(totals.iter().any(|&t| t > 0.0));
    }

    /// All members at once, member-major, are each member's x_of / v_of.
    #[test]
    fn x_all_and_v_all_are_the_members_rows() {
        let masses = [1.0, 2.5, 0.7];
        let a = [0.9, 1.1, 0.4, 2.0];
        let v0: Vec<Vec<f64>> = (0..10)
            .map(|m| {
                (0..3)
                    .map(|i| 1e-3 * ((m * 5 + i) % 7) as f64 - 3e-3)
                    .collect()
            })
            .collect();
        let mut s = EnsembleState::new(&masses, &a, &v0);
        s.advance(Kernel::Exact, 0.05, 200);
        let (mut xs, mut vs) = (vec![0.0; 30], vec![0.0; 30]);
        s.x_all(&mut xs);
        s.v_all(&mut vs);
        for m in 0..10 {
            let (mut x, mut v) = (vec![0.0; 3], vec![0.0; 3]);
            s.x_of(m, &mut x);
            s.v_of(m, &mut v);
            assert_eq!(&xs[m * 3..m * 3 + 3], &x[..], "member {m}");
            assert_eq!(&vs[m * 3..m * 3 + 3], &v[..], "member {m}");
        }
        assert!(xs.iter().any(|&x| x != 0.0));
    }
}
