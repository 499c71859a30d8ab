//! Velocity Verlet for an ensemble: K realisations of one chain advanced
//! together, one member per SIMD lane.
//!
//! Every member is a whole chain with the same masses, contacts and time
//! step; only its state differs. Storing the state slot-major with the
//! members innermost — `x[group][slot][lane]`, 8 lanes per group — makes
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
//!
//! Memory is 3 × (N + 2) × 8 doubles per group of 8 members (x, v and the
//! force scratch) plus the shared coefficients: K × N, independent of the
//! run length.
//!
//! The groups never read each other's state, so [`EnsembleState::split`]
//! lends them out one by one and `Simulation::advance_samples` runs them
//! on parallel threads, a run of groups per thread for a whole block of
//! samples; the operations on each member, and so its bits, are the same
//! whichever thread runs it.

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

    /// Members of `chain` at displacements `x0` (a static state, every
    /// lane's, the unused lanes' too, so that they stay at rest) with
    /// velocities `v0[m]`, the walls where `chain` has them: the wall
    /// slots hold their displacements, as in [`crate::integrator::ChainState`].
    pub fn from_chain_at(
        chain: &chain_physics::Chain,
        x0: &[f64],
        v0: &[Vec<f64>],
    ) -> EnsembleState {
        let (masses, a) = (chain.masses(), chain.prefactors());
        let n = masses.len();
        assert!(n >= 1 && a.len() == n + 1 && !v0.is_empty());
        let members = v0.len();
        let groups = members.div_ceil(LANES);
        let slots = n + 2;
        let mut s = EnsembleState {
            n,
            members,
            groups,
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
            let (g, l) = (m / LANES, m % LANES);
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
            let lanes = self.lanes_of(g);
            write_rows(
                &buf[g * self.slots..(g + 1) * self.slots],
                n,
                &mut out[g * LANES * n..(g * LANES + lanes) * n],
            );
        }
    }

    /// Members in group g (see [`lanes_in_group`]).
    fn lanes_of(&self, g: usize) -> usize {
        lanes_in_group(self.members, g)
    }

    fn gather(&self, buf: &[Lane], m: usize, out: &mut [f64]) {
        let (g, l) = (m / LANES, m % LANES);
        let base = g * self.slots + 1;
        for (i, o) in out.iter_mut().enumerate().take(self.n) {
            *o = buf[base + i].0[l];
        }
    }

    /// Puts member m in a state taken earlier (a checkpoint): see
    /// `ChainState::restore`.
    pub fn restore(&mut self, m: usize, x: &[f64], v: &[f64], wall_impulse: [f64; 2]) {
        assert!(x.len() == self.n && v.len() == self.n && m < self.members);
        let (g, l) = (m / LANES, m % LANES);
        let base = g * self.slots + 1;
        for i in 0..self.n {
            self.x[base + i].0[l] = x[i];
            self.v[base + i].0[l] = v[i];
        }
        self.impulse_left[g].0[l] = wall_impulse[0];
        self.impulse_right[g].0[l] = wall_impulse[1];
    }

    /// The overlap floor of member m (see `state.rs`).
    pub fn overlap_floor(&self, m: usize) -> f64 {
        self.floor[m / LANES].0[m % LANES]
    }

    /// Member m's wall impulses (left on grain 1, right on grain N).
    pub fn wall_impulse(&self, m: usize) -> [f64; 2] {
        let (g, l) = (m / LANES, m % LANES);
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
            block_exact(&mut g.block(&shared), steps);
        }
    }

    /// The groups of 8 members as separate borrows, with what they share
    /// for steps of `dt` with `kernel`. The groups are independent, so
    /// they may be advanced on separate threads: each member's operations
    /// are the same whichever thread runs its group, and the results are
    /// bit-identical to [`Self::advance`].
    pub fn split(&mut self, kernel: Kernel, dt: f64) -> (Shared<'_>, Vec<Group<'_>>) {
        let half_mass = self.half_masses();
        let EnsembleState {
            n,
            members,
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
            Kernel::Exact => false,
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
                first_member: g * LANES,
                lanes: lanes_in_group(members, g),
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

/// Members in group g of an ensemble of `members`: 8, or fewer in a
/// partly filled last group.
fn lanes_in_group(members: usize, g: usize) -> usize {
    (members - g * LANES).min(LANES)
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
        let mut block = self.block(s);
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
                unsafe { block_fast_avx2(&mut block, steps) };
                return;
            } else if has_avx512() {
                // SAFETY: AVX-512F present (checked).
                unsafe { block_exact_avx512(&mut block, steps) };
                return;
            } else if has_avx2() {
                // SAFETY: AVX2 present (checked).
                unsafe { block_exact_avx2(&mut block, steps) };
                return;
            }
        }
        let _ = kernel;
        block_exact(&mut block, steps);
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
unsafe fn block_exact_avx512(b: &mut GroupBlock<'_>, steps: u64) {
    block_exact(b, steps)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn block_exact_avx2(b: &mut GroupBlock<'_>, steps: u64) {
    block_exact(b, steps)
}

/// The exact kernel, lane-wise: forces, then half kick + drift, then
/// (steps − 1) × (forces, full kick + drift), then forces and the closing
/// half kick; per lane the operations of `velocity_verlet::block_exact`.
#[inline(always)]
fn block_exact(b: &mut GroupBlock<'_>, steps: u64) {
    let dt = b.dt;
    let n = b.n;
    let right = n + 1;
    forces(b);
    let mut imp_left = *b.impulse_left;
    let mut imp_right = *b.impulse_right;
    for l in 0..LANES {
        imp_left.0[l] += 0.5 * dt * b.f[1].0[l];
        imp_right.0[l] -= 0.5 * dt * b.f[right].0[l];
    }
    kick_drift(b, false);
    for _ in 1..steps {
        forces(b);
        for l in 0..LANES {
            imp_left.0[l] += dt * b.f[1].0[l];
            imp_right.0[l] -= dt * b.f[right].0[l];
        }
        kick_drift(b, true);
    }
    forces(b);
    for l in 0..LANES {
        imp_left.0[l] += 0.5 * dt * b.f[1].0[l];
        imp_right.0[l] -= 0.5 * dt * b.f[right].0[l];
    }
    kick(b);
    *b.impulse_left = imp_left;
    *b.impulse_right = imp_right;
}

/// f[k+1] = c_k · δ^{3/2} for contacts k = 0..=N, δ = x_k − x_{k+1} when
/// above the floor, else 0.
#[inline(always)]
fn forces(b: &mut GroupBlock<'_>) {
    let floor = b.floor.0;
    for k in 0..=b.n {
        let (x0, x1) = (b.x[k].0, b.x[k + 1].0);
        let c = b.c[k];
        let out = &mut b.f[k + 1].0;
        for l in 0..LANES {
            let d = hertz::overlap(x0[l], x1[l]);
            let d = if d > floor[l] { d } else { 0.0 };
            out[l] = hertz::closed_force(c, d);
        }
    }
}

/// v_i += w_i (f_i − f_{i+1}) (then + g_i with gravity); x_i += dt v_i
/// for the grains, with w the full (`full`) or half kick factors.
#[inline(always)]
fn kick_drift(b: &mut GroupBlock<'_>, full: bool) {
    match b.gravity {
        Some((g_full, g_half)) => {
            kick_drift_with::<true>(b, full, if full { g_full } else { g_half })
        }
        None => kick_drift_with::<false>(b, full, &[]),
    }
}

#[inline(always)]
#[allow(clippy::needless_range_loop)] // i indexes x, v, f, w and g alike
fn kick_drift_with<const GRAVITY: bool>(b: &mut GroupBlock<'_>, full: bool, g: &[f64]) {
    let dt = b.dt;
    let w = if full { b.full } else { b.half };
    for i in 1..=b.n {
        let (f0, f1) = (b.f[i].0, b.f[i + 1].0);
        let wi = w[i];
        let gi = if GRAVITY { g[i] } else { 0.0 };
        let (x, v) = (&mut b.x[i].0, &mut b.v[i].0);
        for l in 0..LANES {
            let vi = v[l] + wi * (f0[l] - f1[l]);
            let vi = if GRAVITY { vi + gi } else { vi };
            v[l] = vi;
            x[l] += dt * vi;
        }
    }
}

/// The closing half kick v_i += w_i (f_i − f_{i+1}) (+ g_i with gravity,
/// summed first, as the single-chain kernel does).
#[inline(always)]
fn kick(b: &mut GroupBlock<'_>) {
    match b.gravity {
        Some((_, g_half)) => kick_with::<true>(b, g_half),
        None => kick_with::<false>(b, &[]),
    }
}

#[inline(always)]
#[allow(clippy::needless_range_loop)] // i indexes v, f, w and g alike
fn kick_with<const GRAVITY: bool>(b: &mut GroupBlock<'_>, g: &[f64]) {
    for i in 1..=b.n {
        let (f0, f1) = (b.f[i].0, b.f[i + 1].0);
        let wi = b.half[i];
        let gi = if GRAVITY { g[i] } else { 0.0 };
        let v = &mut b.v[i].0;
        for l in 0..LANES {
            let kick = wi * (f0[l] - f1[l]);
            v[l] += if GRAVITY { kick + gi } else { kick };
        }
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
/// with the [`super::avx2`] force, a group's 8 lanes as two vectors of 4
/// (independent, so that the two halves' operations overlap). Per member
/// it performs the operations of `velocity_verlet::block_avx2` (the same
/// force, kick and drift, and the wall impulses formed alike) in the same
/// order.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn block_fast_avx2(b: &mut GroupBlock<'_>, steps: u64) {
    use std::arch::x86_64::*;
    let zero = _mm256_setzero_pd();
    // Left and right wall impulses, low and high half.
    let mut imp = [[zero; 2]; 2];
    let (lo, hi) = b.floor.0.split_at(4);
    // SAFETY: AVX2 and FMA are present (this function's contract).
    let constants = unsafe {
        [
            avx2::ForceConstants::new(lo.try_into().unwrap()),
            avx2::ForceConstants::new(hi.try_into().unwrap()),
        ]
    };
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
                sweep_avx2::<true, true>(b, &constants, half, g_half, 0.5 * dt, &mut imp);
                for _ in 1..steps {
                    sweep_avx2::<true, true>(b, &constants, full, g_full, dt, &mut imp);
                }
                sweep_avx2::<false, true>(b, &constants, half, g_half, 0.5 * dt, &mut imp);
            }
            None => {
                sweep_avx2::<true, false>(b, &constants, half, &[], 0.5 * dt, &mut imp);
                for _ in 1..steps {
                    sweep_avx2::<true, false>(b, &constants, full, &[], dt, &mut imp);
                }
                sweep_avx2::<false, false>(b, &constants, half, &[], 0.5 * dt, &mut imp);
            }
        }
        let mut left = [0.0; LANES];
        let mut right = [0.0; LANES];
        _mm256_storeu_pd(left.as_mut_ptr(), imp[0][0]);
        _mm256_storeu_pd(left.as_mut_ptr().add(4), imp[0][1]);
        _mm256_storeu_pd(right.as_mut_ptr(), imp[1][0]);
        _mm256_storeu_pd(right.as_mut_ptr().add(4), imp[1][1]);
        for l in 0..LANES {
            b.impulse_left.0[l] += left[l];
            b.impulse_right.0[l] -= right[l];
        }
    }
}

/// One AVX2 sweep over the contacts and grains of a group, as
/// [`sweep_avx512`], each slot's 8 lanes as two vectors of 4 (`imp`:
/// left then right wall, each low then high half).
///
/// # Safety
/// AVX2 and FMA must be present; `b.x`, `b.v` hold N + 2 lanes, `ab`
/// N + 2 doubles each, `b.c` N + 1.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn sweep_avx2<const DRIFT: bool, const GRAVITY: bool>(
    b: &mut GroupBlock<'_>,
    constants: &[avx2::ForceConstants; 2],
    (a, bk): (&[f64], &[f64]),
    g: &[f64],
    weight: f64,
    imp: &mut [[std::arch::x86_64::__m256d; 2]; 2],
) {
    use std::arch::x86_64::*;
    let n = b.n;
    let x = b.x.as_mut_ptr().cast::<f64>();
    let v = b.v.as_mut_ptr().cast::<f64>();
    let [k0, k1] = constants;
    // SAFETY (loads and stores): slot s lives at 8s..8s+8, s ≤ N + 1.
    unsafe {
        let dtv = _mm256_set1_pd(b.dt);
        // The wall forces' weights as the single kernel forms them.
        let wall_left = _mm256_set1_pd(weight * *b.c.get_unchecked(0));
        let wall_right = _mm256_set1_pd(weight * *b.c.get_unchecked(n));
        let load = |k: usize| {
            (
                _mm256_loadu_pd(x.add(8 * k)),
                _mm256_loadu_pd(x.add(8 * k + 4)),
            )
        };
        let start = |left: (__m256d, __m256d), right: (__m256d, __m256d)| {
            (
                avx2::start(k0, _mm256_sub_pd(left.0, right.0)),
                avx2::start(k1, _mm256_sub_pd(left.1, right.1)),
            )
        };
        let finish = |started: (avx2::Started, avx2::Started)| {
            (avx2::finish(k0, started.0), avx2::finish(k1, started.1))
        };
        // Grain k (1 ≤ k ≤ N): kicked by contacts k − 1 and k, drifted.
        let grain =
            |k: usize, sprev: (__m256d, __m256d), s: (__m256d, __m256d), xk: (__m256d, __m256d)| {
                let o = 8 * k;
                let ak = _mm256_set1_pd(*a.get_unchecked(k));
                let bk = _mm256_set1_pd(*bk.get_unchecked(k));
                let v0 = avx2::kick(_mm256_loadu_pd(v.add(o)), ak, sprev.0, bk, s.0);
                let v1 = avx2::kick(_mm256_loadu_pd(v.add(o + 4)), ak, sprev.1, bk, s.1);
                let (v0, v1) = if GRAVITY {
                    let gk = _mm256_set1_pd(*g.get_unchecked(k));
                    (_mm256_add_pd(v0, gk), _mm256_add_pd(v1, gk))
                } else {
                    (v0, v1)
                };
                _mm256_storeu_pd(v.add(o), v0);
                _mm256_storeu_pd(v.add(o + 4), v1);
                if DRIFT {
                    _mm256_storeu_pd(x.add(o), _mm256_fmadd_pd(dtv, v0, xk.0));
                    _mm256_storeu_pd(x.add(o + 4), _mm256_fmadd_pd(dtv, v1, xk.1));
                }
            };
        // Contact 0: the left wall (slot 0, x = 0) and grain 1.
        let mut xk = load(1);
        let mut sprev = finish(start(load(0), xk));
        imp[0][0] = _mm256_fmadd_pd(wall_left, sprev.0, imp[0][0]);
        imp[0][1] = _mm256_fmadd_pd(wall_left, sprev.1, imp[0][1]);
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
        imp[1][0] = _mm256_fmadd_pd(wall_right, s.0, imp[1][0]);
        imp[1][1] = _mm256_fmadd_pd(wall_right, s.1, imp[1][1]);
        grain(n, sprev, s, xk);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
