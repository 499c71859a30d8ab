//! The chain's state in the layout the kernels want.
//!
//! Positions are kept as *displacements* from the barely-touching rest
//! positions, not absolute coordinates: overlaps are micrometres on
//! millimetre coordinates, and a difference of two absolute positions would
//! lose about three of the sixteen digits a double has.
//!
//! Layout (length `L`, a multiple of 8, at least N+2, 64-byte aligned):
//! index 0 is the left wall, 1..=N the grains, N+1 the right wall, the rest
//! padding. Walls and padding have zero displacement, zero velocity and
//! zero inverse mass, so every loop runs over whole SIMD lanes with no
//! special cases at the ends:
//!
//! * `x[i]`, `v[i]` for i in 0..L (`x` has eight more zeros after L, so a
//!   kernel may read one vector past the end);
//! * contact k (k in 0..L) joins slots k and k+1 with overlap
//!   `x[k] − x[k+1]`; the scratch `f[k + 1]` holds its compressive force,
//!   `f[0]` = 0, so slot i feels `f[i] − f[i+1]`;
//! * `c[k]` = (5/2)·a_k ([`hertz::force_coefficient`]), zero for padding
//!   and free ends, so the force is [`hertz::closed_force`]`(c[k], δ)`.
//!
//! Energies, momentum and reduced masses are those of the
//! [`chain_physics::Chain`] the state holds: the contact law has one home.
//!
//! Overlaps below `overlap_floor` count as open contacts. The Hertz
//! precursor ahead of a solitary wave decays super-exponentially, so
//! without a floor its overlaps, forces and velocities sink into subnormal
//! numbers, and every arithmetic operation on a subnormal costs a
//! microcode assist of ~100 cycles: a few per step triple the cost of the
//! whole chain. The floor is a power of two, 2⁻⁹⁰ ≈ 8e-28 times the
//! largest two-body overlap of the initial kick (so it scales exactly with
//! the Hertz scaling symmetry), and forces it drops are below 2⁻¹³⁵ ≈
//! 2e-41 of the wave's: no physical effect. For kicks whose overlap is
//! above 2⁻³⁴ mm (any kick above ~10⁻¹⁴ mm/µs on steel) the floor is then
//! in single precision's range, where the AVX2 kernels' estimate needs no
//! exponent split (`integrator::avx2`).

use chain_io::EnergyRecord;
use chain_physics::{Chain, hertz};

/// Eight doubles on a cache line.
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(64))]
pub(crate) struct Lane(pub(crate) [f64; 8]);

/// A 64-byte aligned buffer of doubles (whole lanes), so that the vector
/// kernels load and store whole cache lines.
#[derive(Debug, Clone)]
pub(crate) struct Aligned(Vec<Lane>);

impl Aligned {
    pub(crate) fn zeros(len: usize) -> Aligned {
        Aligned(vec![Lane::default(); len.div_ceil(8)])
    }
}

impl std::ops::Deref for Aligned {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        // SAFETY: `Lane` is `repr(C)` over `[f64; 8]`, so the lanes are a
        // contiguous run of doubles.
        unsafe { std::slice::from_raw_parts(self.0.as_ptr().cast::<f64>(), self.0.len() * 8) }
    }
}

impl std::ops::DerefMut for Aligned {
    fn deref_mut(&mut self) -> &mut [f64] {
        // SAFETY: as above; the borrow is unique.
        unsafe {
            std::slice::from_raw_parts_mut(self.0.as_mut_ptr().cast::<f64>(), self.0.len() * 8)
        }
    }
}

/// One chain's displacements, velocities, forces and prefactors in the
/// padded, aligned layout of the module doc.
#[derive(Debug, Clone)]
pub struct ChainState {
    pub(crate) n: usize,
    pub(crate) lanes: usize,
    pub(crate) x: Aligned,
    pub(crate) v: Aligned,
    pub(crate) f: Aligned,
    pub(crate) c: Aligned,
    pub(crate) inv_m: Aligned,
    /// Masses and prefactors, for the energy and momentum sums.
    pub(crate) chain: Chain,
    /// ∫F dt of the left wall on grain 1 and of the right wall on grain N.
    pub(crate) wall_impulse: [f64; 2],
    /// Overlaps at or below this are treated as open contacts (mm).
    pub(crate) overlap_floor: f64,
}

impl ChainState {
    /// A chain at rest in its barely-touching positions with velocities `v0`.
    /// `a` are the N+1 contact prefactors (V = a δ^{5/2}).
    pub fn new(masses: &[f64], a: &[f64], v0: &[f64]) -> ChainState {
        Self::from_chain(Chain::new(masses.to_vec(), a.to_vec()), v0)
    }

    /// As [`ChainState::new`], from the chain's masses and prefactors.
    pub fn from_chain(chain: Chain, v0: &[f64]) -> ChainState {
        let x0 = vec![0.0; chain.len()];
        Self::from_chain_at(chain, &x0, v0)
    }

    /// The chain at displacements `x0` (a static state) with velocities
    /// `v0`, its walls where `chain` has them ([`Chain::wall_x`]): the wall
    /// slots hold the walls' displacements, which the kernels read as
    /// they read a grain's (a wall's inverse mass and velocity are 0, so
    /// it stays there).
    pub fn from_chain_at(chain: Chain, x0: &[f64], v0: &[f64]) -> ChainState {
        let n = chain.len();
        assert!(n >= 1 && v0.len() == n);
        let lanes = (n + 2).div_ceil(8) * 8;
        let mut s = ChainState {
            n,
            lanes,
            x: Aligned::zeros(lanes + 8),
            v: Aligned::zeros(lanes),
            f: Aligned::zeros(lanes + 8),
            c: Aligned::zeros(lanes),
            inv_m: Aligned::zeros(lanes),
            wall_impulse: [0.0; 2],
            overlap_floor: overlap_floor(&chain, v0),
            chain,
        };
        for (k, ak) in s.chain.prefactors().iter().enumerate() {
            s.c[k] = hertz::force_coefficient(*ak);
        }
        assert_eq!(x0.len(), n, "N initial displacements");
        for (i, ((m, v), x)) in s.chain.masses().iter().zip(v0).zip(x0).enumerate() {
            s.inv_m[i + 1] = 1.0 / m;
            s.v[i + 1] = *v;
            s.x[i + 1] = *x;
        }
        [s.x[0], s.x[n + 1]] = s.chain.wall_x();
        s.update_forces();
        s
    }

    /// N, the number of grains.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether the chain has no grain (never: [`ChainState::from_chain_at`]
    /// asserts N ≥ 1).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Puts the chain in a synchronised state taken earlier (a checkpoint):
    /// displacements, velocities and the wall impulses so far. Forces
    /// follow from the displacements (every kernel recomputes them at the
    /// start of a block), so this and the state it was taken from advance
    /// bit for bit alike.
    pub fn restore(&mut self, x: &[f64], v: &[f64], wall_impulse: [f64; 2]) {
        assert!(x.len() == self.n && v.len() == self.n);
        self.x[1..=self.n].copy_from_slice(x);
        self.v[1..=self.n].copy_from_slice(v);
        self.wall_impulse = wall_impulse;
        self.update_forces();
    }

    /// Displacements of grains 1..=N, mm.
    pub fn x(&self) -> &[f64] {
        &self.x[1..=self.n]
    }

    /// Velocities of grains 1..=N, mm/µs.
    pub fn v(&self) -> &[f64] {
        &self.v[1..=self.n]
    }

    /// The masses and prefactors.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The cumulative wall impulses (left on grain 1, right on grain N).
    pub fn wall_impulse(&self) -> [f64; 2] {
        self.wall_impulse
    }

    /// Recomputes the contact forces from the positions (scalar; used at
    /// start-up and by tests).
    pub fn update_forces(&mut self) {
        for k in 0..self.lanes {
            let d = self.x[k] - self.x[k + 1];
            let d = if d > self.overlap_floor { d } else { 0.0 };
            self.f[k + 1] = hertz::closed_force(self.c[k], d);
        }
    }

    /// Kinetic, potential and total energy of the synchronised state (the
    /// potential summed in contact order 0..N; no overlap floor: every
    /// closed contact counts).
    pub fn energy(&self) -> EnergyRecord {
        let kinetic = self.chain.kinetic(self.v());
        let potential = self.chain.potential(self.x());
        EnergyRecord {
            kinetic_mg_mm2_per_us2: kinetic,
            potential_mg_mm2_per_us2: potential,
            total_mg_mm2_per_us2: kinetic + potential,
        }
    }

    /// Overlaps at or below this count as open contacts (see the module doc).
    pub fn overlap_floor(&self) -> f64 {
        self.overlap_floor
    }

    /// Total momentum Σ m v, mg·mm/µs.
    pub fn momentum(&self) -> f64 {
        self.chain.momentum(self.v())
    }

    /// The overlap floor raised to at least what an initial speed
    /// `speed` sets.
    pub(crate) fn raise_overlap_floor(&mut self, speed: f64) {
        self.overlap_floor = self.overlap_floor.max(overlap_floor(&self.chain, &[speed]));
    }

    /// True when every velocity is finite and every displacement within
    /// [`DISPLACEMENT_LIMIT_MM`].
    pub fn is_finite(&self) -> bool {
        self.x.iter().all(|&z| displacement_is_sane(z)) && self.v.iter().all(|z| z.is_finite())
    }
}

/// The largest displacement a state may hold, mm (2¹⁰⁰ ≈ 1.3·10³⁰): no
/// chain moves a grain that far, and below it every overlap is within
/// single precision's range, where the AVX2 kernels take the estimate of
/// its root (a blown-up state's overlaps past 2¹²⁷ would get force 0
/// there, not infinity). A state past it counts as no longer finite.
pub const DISPLACEMENT_LIMIT_MM: f64 = (1u128 << 100) as f64;

/// Whether a displacement is finite and within [`DISPLACEMENT_LIMIT_MM`].
pub(crate) fn displacement_is_sane(x: f64) -> bool {
    x.abs() <= DISPLACEMENT_LIMIT_MM
}

/// The floor's distance below the largest overlap, in powers of two.
const FLOOR_BELOW_LARGEST_OVERLAP: f64 = 90.0;

/// 2⁻⁹⁰ times the largest two-body overlap any contact reaches at the
/// largest initial speed, rounded down to a power of two; 0 when nothing
/// moves.
pub(crate) fn overlap_floor(chain: &Chain, v0: &[f64]) -> f64 {
    let v = v0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut largest = 0.0f64;
    for (k, &ak) in chain.prefactors().iter().enumerate() {
        if ak <= 0.0 || v == 0.0 {
            continue;
        }
        largest = largest.max(hertz::max_overlap(chain.reduced_mass(k), ak, v));
    }
    if largest > 0.0 && largest.is_finite() {
        (largest.log2().floor() - FLOOR_BELOW_LARGEST_OVERLAP).exp2()
    } else {
        0.0
    }
}
