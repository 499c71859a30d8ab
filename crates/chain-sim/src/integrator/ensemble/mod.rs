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
//!   of the AVX-512 single-chain kernel (the same `integrator::avx512` force,
//!   fused multiply-adds), lane-wise: member m is bit-identical to a single
//!   AVX-512 run of member m. Elsewhere it is the exact kernel.
//! * [`Kernel::Avx2`]: on CPUs with AVX2 and FMA, the same sweep with the
//!   `integrator::avx2` force, each group of 8 as two vectors of 4 taken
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
//!
//! | file | job |
//! |---|---|
//! | `mod.rs` | [`EnsembleState`]: the members' storage, reads and writes |
//! | `group.rs` | [`layout`], [`runs`], the groups [`Group`] and [`Shared`] |
//! | `rows.rs` | lanes to rows, the groups' energies |
//! | `exact.rs` | the exact and portable kernels |
//! | `avx512.rs` | the AVX-512 sweep kernel |
//! | `avx2.rs` | the AVX2 sweep kernel |

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod avx512;
mod exact;
mod group;
mod rows;
#[cfg(test)]
mod tests;

pub use group::{Group, HALF, Shared, layout, runs, runs_of_widths};

use chain_physics::hertz;

use super::avx512::KickFactors;
use super::state::{Lane, overlap_floor};
use crate::engine::cpu::{has_avx2_fma, has_avx512};
use crate::engine::kernel::Kernel;
use exact::block_portable;
use rows::{group_energies, lanes_finite, lanes_sane_displacements, write_rows};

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
    /// bit as [`Self::energy`] computes it (see `group_energies`).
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
        lanes_sane_displacements(&self.x) && lanes_finite(&self.v)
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
