//! The general engine: any number of members, any contact law F = k δ^p
//! per contact ([`chain_physics::power_law`]), plain scalar velocity
//! Verlet with the `exact` kernel, and the `avx2` kernel for exponents
//! without a closed form of δ^p.
//!
//! Each member keeps its own arrays, laid out as [`crate::integrator::state`]
//! lays out one chain without the padding: slot 0 the left wall, 1..=N
//! the grains, N + 1 the right wall (walls with zero displacement,
//! velocity and inverse mass), contact k joining slots k and k + 1 and its
//! force in `f[k + 1]`. A block of steps has the structure of
//! `velocity_verlet`'s exact kernel: forces, half kick + drift,
//! (steps − 1) × (forces, full kick + drift), forces, closing half kick,
//! and the wall impulses trapezoidal in the forces exactly as the kicks
//! use them.
//!
//! **Forces.** The contacts are held in runs of one exponent (and one
//! damping), and each run's loop is compiled for the form of δ^p its p
//! takes (`Power`): δ for p = 1, δ·√δ for 3/2, δ·δ for 2, δ·(δ·√δ)
//! for 5/2, `powi` for another integer up to 16 and `powf` otherwise;
//! the sqrt forms have no branch, so that their loops vectorise. With the
//! `avx2` kernel (offered only for a chain with such an exponent,
//! [`super::ContactLaw::RealPowerLaw`]) the `powf` exponents take
//! `integrator::avx2_pow` instead: exp(p ln δ) from series, four contacts
//! at once, within (8 + 2|p ln δ|)·2⁻⁵³ of δ^p (6·10⁻¹⁵ at a chain's
//! overlaps), bit-identical on every CPU with AVX2 and FMA. p = 1
//! and every `powf` exponent give the bits `k · δ.powf(p)` gave; p = 2
//! differs from it where `powf` is not correctly rounded (now and then,
//! in the last bit); 3/2, 5/2 and `powi` are within a few ulps of it (two
//! or three roundings), so runs with them differ from what the all-`powf`
//! engine gave in the last bits, and then, the dynamics being chaotic,
//! drift apart as the Hertz kernels do. p = 3/2 is the Hertz exact
//! kernel's c·(δ·√δ) with k = c, and without gravity the kicks are its
//! kicks: the general engine integrates a Hertz chain bit for bit as the
//! single-chain exact kernel does. `make bench` quotes the engine against
//! a C loop doing the same work (docs/benchmarks.md).
//!
//! **Loads** ([`crate::loads`]). Gravity adds g·dt (g·dt/2 in a half
//! kick) to every grain's velocity in each kick; the walls sit where the
//! static state puts them (slots 0 and N + 1), and the members start from
//! its displacements.
//!
//! **Damping** makes the force depend on the velocities, and velocity
//! Verlet is no longer explicit: the closing half kick needs the forces
//! at v_{n+1}. This engine uses the velocities predicted by
//! extrapolation, v* = 2 v_{n+½} − v_n (= v_{n+1} + O(dt²)), in the
//! damping forces of step n + 1, then kicks with them; the scheme stays
//! second order (tested by step halving) at one force evaluation per
//! step. The energy dissipated is accumulated by the trapezoidal rule
//! over the dissipated power P = Σ_k (F_k − F_el,k) δ̇_k at the step's
//! ends, with the velocities after each closing kick, so that
//! E + W_dissipated keeps the conservative scheme's own error. A damped
//! step is four passes: half kick, drift and prediction; the elastic
//! forces (one δ^p per contact, kept) and the whole forces at v*; the
//! closing kick; the whole forces at v_{n+1} from the kept elastic ones,
//! with their power.
//!
//! **Drives** ([`chain_physics::drive`]) prescribe the motion of walls
//! and grains, so a driven run steps one step at a time too (the damped
//! scheme, which without damping is velocity Verlet step by step). A
//! drive's window is put on the step grid: it holds the states at steps s
//! with from ≤ s·dt < to (`from_step ≤ s < to_step`), τ = (s −
//! from_step)·dt. A driven wall's x and v at step s are functions of s
//! alone (its rest position plus what its drives moved it), so a
//! checkpoint needs nothing more to resume it. A driven grain moves by
//! X(τ_{s+1}) − X(τ_s) over a step it is driven at both ends of, takes
//! V(τ) at each driven step (at its first, after moving freely to it),
//! and goes on freely after its window. Its predicted velocity (for the
//! damping) is V(τ_{s+1}). The drives' work is summed step by step: a
//! wall's as its force, trapezoidal, times its displacement over the
//! step (no work where it does not move, as over the step a drive starts
//! or stops in, where its velocity jumps), a grain's as
//! [`chain_physics::drive::grain_work`] over each step that ends driven.
//!
//! Overlaps at or below a floor count as open, as in the Hertz engines
//! (the subnormal precursor): 2⁻⁴⁰⁰ times the largest two-body overlap
//! [`power_law::max_overlap`] of any contact at the member's largest
//! initial speed, rounded down to a power of two.

use chain_io::EnergyRecord;
use chain_physics::dissipation::{Damping, Model};
use chain_physics::drive::{self, Motion};
use chain_physics::power_law;

use super::kernel::Kernel;
use super::{Engine, EngineId, EngineKind};

/// One member's state.
#[derive(Debug, Clone)]
struct Member {
    /// Slots 0..=N+1 (walls at 0 and N + 1).
    x: Vec<f64>,
    v: Vec<f64>,
    /// f[k + 1]: the compressive force of contact k; f[0] = 0.
    f: Vec<f64>,
    floor: f64,
    impulse: [f64; 2],
    /// With damping: e[k + 1] = F_el,k, the elastic part of f.
    e: Vec<f64>,
    /// With damping: the half-step velocities and the predicted ones.
    vh: Vec<f64>,
    predicted: Vec<f64>,
    /// The energy dissipated so far.
    dissipated: f64,
    /// The work the drives did so far.
    drive_work: f64,
    /// Scratch: the driven grains' x, v and chain force at a step's start,
    /// and the driven walls' force on the chain and x.
    held: Vec<(f64, f64, f64)>,
    held_walls: Vec<(f64, f64)>,
}

/// A drive on the step grid (the module doc).
#[derive(Debug, Clone)]
struct StepDrive {
    slot: usize,
    motion: Motion,
    from_us: f64,
    to_us: f64,
    from_step: u64,
    /// `u64::MAX` for a drive that never ends.
    to_step: u64,
}

impl StepDrive {
    /// Whether it holds the state at step `s`.
    fn holds(&self, s: u64) -> bool {
        self.from_step <= s && s < self.to_step
    }

    /// τ at step `s` (≥ from_step).
    fn tau(&self, s: u64, dt: f64) -> f64 {
        (s - self.from_step) as f64 * dt
    }

    /// `from_us` and `to_us` on the grid of `dt`: the first step at or
    /// after each (a time within 10⁻⁹ of a step counts as on it; a window
    /// that starts after 0 never holds step 0).
    fn on_grid(&mut self, dt: f64) {
        let step_at = |t: f64| {
            let q = t / dt;
            let r = q.round();
            if (q - r).abs() <= 1e-9 * r.max(1.0) {
                r as u64
            } else {
                q.ceil() as u64
            }
        };
        self.from_step = if self.from_us > 0.0 {
            step_at(self.from_us).max(1)
        } else {
            0
        };
        self.to_step = if self.to_us.is_finite() {
            step_at(self.to_us).max(self.from_step + 1)
        } else {
            u64::MAX
        };
    }
}

pub struct GeneralEngine {
    physics: chain_physics::Chain,
    n: usize,
    /// k_k of contacts 0..=N (0 at a free end), and the contacts in runs
    /// of one exponent and one damping.
    stiffness: Vec<f64>,
    runs: Vec<Run>,
    /// 1/m per slot, 0 at the walls.
    inv_m: Vec<f64>,
    /// dt/m and (dt/2)/m per slot for `dt`.
    full: Vec<f64>,
    half: Vec<f64>,
    /// g·dt and g·dt/2 per slot (0 at the walls).
    g_full: Vec<f64>,
    g_half: Vec<f64>,
    dt: f64,
    /// g, mm/µs².
    gravity: f64,
    /// Each contact's damping, empty when conservative.
    damping: Vec<Option<Damping>>,
    /// The drives (on the grid of `dt` once `prepare`d).
    drives: Vec<StepDrive>,
    /// The wall slots some drive moves (0 and/or N + 1).
    driven_walls: Vec<usize>,
    /// The step the members are at.
    step: u64,
    members: Vec<Member>,
    /// `exact` (`powf` for an exponent without a form of its own) or
    /// `avx2` (those exponents' powers four at a time, `avx2_pow`).
    kernel: Kernel,
}

impl GeneralEngine {
    /// The members at displacements `x0` (N) with velocities `v0s[slot]`
    /// (N each), the walls where `physics` puts them, stepped with
    /// `kernel` (`exact`, or `avx2` where the CPU has AVX2 and FMA; any
    /// other kernel, or `avx2` elsewhere, runs the exact arithmetic).
    pub fn new(
        kernel: Kernel,
        physics: &chain_physics::Chain,
        x0: &[f64],
        v0s: &[Vec<f64>],
    ) -> GeneralEngine {
        let kernel = if kernel == Kernel::Avx2 && crate::engine::cpu::has_avx2_fma() {
            Kernel::Avx2
        } else {
            Kernel::Exact
        };
        let n = physics.len();
        assert_eq!(x0.len(), n, "N initial displacements");
        let [wall_left, wall_right] = physics.wall_x();
        let damping: Vec<Option<Damping>> = if physics.is_conservative() {
            Vec::new()
        } else {
            (0..=n).map(|k| physics.damping(k)).collect()
        };
        let drives: Vec<StepDrive> = physics
            .drives()
            .iter()
            .map(|d| {
                let mut d = StepDrive {
                    slot: d.slot,
                    motion: d.motion.clone(),
                    from_us: d.from_us,
                    to_us: d.to_us,
                    from_step: 0,
                    to_step: u64::MAX,
                };
                // Step 0 is the same on every grid.
                d.on_grid(1.0);
                d
            })
            .collect();
        let stepwise = !damping.is_empty() || !drives.is_empty();
        let laws: Vec<_> = (0..=n).map(|k| physics.law(k)).collect();
        let mut inv_m = vec![0.0; n + 2];
        for (i, m) in physics.masses().iter().enumerate() {
            inv_m[i + 1] = 1.0 / m;
        }
        let members = v0s
            .iter()
            .map(|v0| {
                assert_eq!(v0.len(), n, "N initial velocities per member");
                let mut v = vec![0.0; n + 2];
                v[1..=n].copy_from_slice(v0);
                let mut x = vec![0.0; n + 2];
                x[1..=n].copy_from_slice(x0);
                (x[0], x[n + 1]) = (wall_left, wall_right);
                // Step 0 of the drives that hold it.
                for d in drives.iter().filter(|d| d.holds(0)) {
                    v[d.slot] = d.motion.velocity(0.0);
                }
                let scratch = || {
                    if stepwise {
                        vec![0.0; n + 2]
                    } else {
                        Vec::new()
                    }
                };
                Member {
                    x,
                    v,
                    f: vec![0.0; n + 2],
                    floor: overlap_floor(physics, v0),
                    impulse: [0.0; 2],
                    e: scratch(),
                    vh: scratch(),
                    predicted: scratch(),
                    dissipated: 0.0,
                    drive_work: 0.0,
                    held: Vec::new(),
                    held_walls: Vec::new(),
                }
            })
            .collect();
        GeneralEngine {
            physics: physics.clone(),
            n,
            stiffness: laws.iter().map(|l| l.stiffness).collect(),
            runs: runs(
                &laws.iter().map(|l| l.exponent).collect::<Vec<_>>(),
                &damping,
                kernel == Kernel::Avx2,
            ),
            inv_m,
            full: Vec::new(),
            half: Vec::new(),
            g_full: Vec::new(),
            g_half: Vec::new(),
            dt: 0.0,
            damping,
            drives,
            driven_walls: [0, n + 1]
                .into_iter()
                .filter(|&w| physics.drives().iter().any(|d| d.slot == w))
                .collect(),
            step: 0,
            members,
            gravity: physics.gravity(),
            kernel,
        }
    }

    /// A driven wall's x and v at step `s` (slot 0 or N + 1): its rest
    /// position plus what each of its drives moved it by then, and the
    /// velocity of the drive that holds it (0 when none does).
    fn wall_at(&self, slot: usize, s: u64, dt: f64) -> (f64, f64) {
        let rest = self.physics.wall_x()[if slot == 0 { 0 } else { 1 }];
        let (mut x, mut v) = (rest, 0.0);
        for d in self
            .drives
            .iter()
            .filter(|d| d.slot == slot && s >= d.from_step)
        {
            let last = s.min(d.to_step - 1);
            x += d.motion.displacement(d.tau(last, dt));
            if d.holds(s) {
                v = d.motion.velocity(d.tau(s, dt));
            }
        }
        (x, v)
    }

    /// Whether `slot` is a wall.
    fn is_wall(&self, slot: usize) -> bool {
        slot == 0 || slot == self.n + 1
    }

    /// The kick factors for `dt`, as the Hertz kernels form them, and the
    /// drives on its grid.
    fn prepare(&mut self, dt: f64) {
        if self.dt != dt || self.full.is_empty() {
            for d in &mut self.drives {
                d.on_grid(dt);
            }
            self.full = self.inv_m.iter().map(|im| dt * im).collect();
            self.half = self.inv_m.iter().map(|im| 0.5 * dt * im).collect();
            let g = |im: &f64, h: f64| if *im > 0.0 { self.gravity * h } else { 0.0 };
            self.g_full = self.inv_m.iter().map(|im| g(im, dt)).collect();
            self.g_half = self.inv_m.iter().map(|im| g(im, 0.5 * dt)).collect();
            self.dt = dt;
        }
    }

    /// `steps` steps of the damped scheme (the module doc) for one member
    /// from step `s0`, with its drives. Each step starts from the forces
    /// at (x_n, v_n) exactly, so a block of steps gives the same state
    /// however the steps are blocked (and a checkpoint, which keeps x and
    /// v, resumes bit for bit).
    fn advance_stepwise(&self, m: &mut Member, dt: f64, s0: u64, steps: u64) {
        let right = self.n + 1;
        let (runs, k) = (&self.runs[..], &self.stiffness[..]);
        let (half, g) = (&self.half[..], &self.g_half[..]);
        let driven = !self.drives.is_empty();
        let mut power = m.current_forces(runs, k, true);
        for s in s0..s0 + steps {
            let (f_left, f_right) = (m.f[1], m.f[right]);
            if driven {
                self.hold(m, s);
            }
            m.half_kick_drift(half, g, dt);
            if driven {
                self.impose_positions(m, s, dt);
            }
            m.predicted_forces(runs, k);
            let (c_left, c_right) = (m.f[1], m.f[right]);
            m.closing_kick(half, g);
            if driven {
                self.impose_velocities(m, s + 1, dt);
            }
            m.impulse[0] += 0.5 * dt * (f_left + c_left);
            m.impulse[1] -= 0.5 * dt * (f_right + c_right);
            let now = m.current_forces(runs, k, false);
            m.dissipated += 0.5 * dt * (power + now);
            power = now;
            if driven {
                m.drive_work += self.step_work(m, s + 1);
            }
        }
    }

    /// At the start of step s → s + 1: keeps each grain that ends the
    /// step driven its x, v and chain force (with gravity) in `m.held`, in
    /// drive order, and each driven wall its force on the chain and x in
    /// `m.held_walls`.
    fn hold(&self, m: &mut Member, s: u64) {
        m.held.clear();
        for d in &self.drives {
            let j = d.slot;
            if !self.is_wall(j) && d.holds(s + 1) {
                m.held.push((m.x[j], m.v[j], self.chain_force(m, j)));
            }
        }
        m.held_walls.clear();
        for &w in &self.driven_walls {
            m.held_walls.push((self.wall_force(m, w), m.x[w]));
        }
    }

    /// The force wall `slot` exerts on the chain: its contact's
    /// compressive force, + (to the right) from the left wall.
    fn wall_force(&self, m: &Member, slot: usize) -> f64 {
        if slot == 0 { m.f[1] } else { -m.f[slot] }
    }

    /// The force on grain j from its contacts and gravity.
    fn chain_force(&self, m: &Member, j: usize) -> f64 {
        (m.f[j] - m.f[j + 1]) + self.gravity * self.physics.masses()[j - 1]
    }

    /// After the drift of step s → s + 1: the driven walls and grains
    /// where their drives put them at s + 1, their predicted velocities
    /// their drives' (the module doc).
    fn impose_positions(&self, m: &mut Member, s: u64, dt: f64) {
        for &w in &self.driven_walls {
            let (x, v) = self.wall_at(w, s + 1, dt);
            m.x[w] = x;
            m.predicted[w] = v;
        }
        let mut held = 0;
        for d in &self.drives {
            let j = d.slot;
            if !self.is_wall(j) && d.holds(s + 1) {
                if d.holds(s) {
                    let moved = d.motion.displacement(d.tau(s + 1, dt))
                        - d.motion.displacement(d.tau(s, dt));
                    m.x[j] = m.held[held].0 + moved;
                }
                m.predicted[j] = d.motion.velocity(d.tau(s + 1, dt));
                held += 1;
            }
        }
    }

    /// After the closing kick: the driven walls and grains at their
    /// drives' velocities at step `s`.
    fn impose_velocities(&self, m: &mut Member, s: u64, dt: f64) {
        for &w in &self.driven_walls {
            m.v[w] = self.wall_at(w, s, dt).1;
        }
        for d in &self.drives {
            let j = d.slot;
            if !self.is_wall(j) && d.holds(s) {
                m.v[j] = d.motion.velocity(d.tau(s, dt));
            }
        }
    }

    /// The drives' work over the step that ends at step `s`: a wall's
    /// force (trapezoidal) times its displacement over the step, a
    /// grain's [`drive::grain_work`]. (Over the steps where a drive starts
    /// or ends a wall does not move, so its velocity's jump there does no
    /// work.)
    fn step_work(&self, m: &Member, s: u64) -> f64 {
        let mut work = 0.0;
        for (&w, &(f0, x0)) in self.driven_walls.iter().zip(&m.held_walls) {
            work += 0.5 * (f0 + self.wall_force(m, w)) * (m.x[w] - x0);
        }
        let mut held = 0;
        for d in &self.drives {
            let j = d.slot;
            if !self.is_wall(j) && d.holds(s) {
                let (x0, v0, f0) = m.held[held];
                let mass = self.physics.masses()[j - 1];
                work += drive::grain_work(
                    mass,
                    (v0, m.v[j]),
                    (f0, self.chain_force(m, j)),
                    m.x[j] - x0,
                );
                held += 1;
            }
        }
        work
    }

    /// `steps` steps of plain velocity Verlet for one member (the module
    /// doc), with gravity's term in the kicks when `GRAVITY`.
    fn advance_conservative<const GRAVITY: bool>(&self, m: &mut Member, dt: f64, steps: u64) {
        let right = self.n + 1;
        let (runs, k) = (&self.runs[..], &self.stiffness[..]);
        let (gf, gh) = (&self.g_full[..], &self.g_half[..]);
        m.forces(runs, k);
        let mut imp_left = m.impulse[0] + 0.5 * dt * m.f[1];
        let mut imp_right = m.impulse[1] - 0.5 * dt * m.f[right];
        m.kick_drift::<GRAVITY>(&self.half, gh, dt);
        for _ in 1..steps {
            m.forces(runs, k);
            imp_left += dt * m.f[1];
            imp_right -= dt * m.f[right];
            m.kick_drift::<GRAVITY>(&self.full, gf, dt);
        }
        m.forces(runs, k);
        imp_left += 0.5 * dt * m.f[1];
        imp_right -= 0.5 * dt * m.f[right];
        m.kick::<GRAVITY>(&self.half, gh);
        m.impulse = [imp_left, imp_right];
    }

    /// Every member `steps` steps: by the damped scheme, or by plain
    /// velocity Verlet with gravity's term in the kicks only where there
    /// is gravity (without it, the Hertz exact kernel's kicks).
    fn advance_members(&self, members: &mut [Member], dt: f64, steps: u64) {
        for m in members {
            if !self.damping.is_empty() || !self.drives.is_empty() {
                self.advance_stepwise(m, dt, self.step, steps);
            } else if self.gravity != 0.0 {
                self.advance_conservative::<true>(m, dt, steps);
            } else {
                self.advance_conservative::<false>(m, dt, steps);
            }
        }
    }
}

/// δ^p for a closed contact, δ ≥ 0 (0 for δ = 0): the form chosen once,
/// from p, for a run of contacts that share their law (`Run`), so that
/// the step loops are compiled once per form and the common exponents
/// take a few multiplies and a square root instead of `powf`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Power {
    /// p = 1: δ, which is `powf`'s result exactly.
    One,
    /// p = 3/2: δ·√δ, the Hertz kernels' expression
    /// ([`chain_physics::hertz::closed_force`]), so that k·(δ·√δ) is
    /// their force bit for bit.
    ThreeHalves,
    /// p = 2: δ·δ, correctly rounded (`powf` is not always: its result
    /// differs in the last bit now and then).
    Two,
    /// p = 5/2: δ·(δ·√δ).
    FiveHalves,
    /// Another integer p (up to [`Power::MAX_INTEGER`]): `powi`, repeated
    /// multiplication.
    Integer(i32),
    /// Any other p: `powf`.
    Real(f64),
    /// Any other p with the `avx2` kernel: four contacts' powers at once
    /// from series (`avx2_pow`), within its bound of `powf`.
    Avx2Real(f64),
}

impl Power {
    /// The largest integer p taken by `powi` rather than `powf`.
    const MAX_INTEGER: f64 = 16.0;

    /// The form of δ^p; `avx2` where the `avx2` kernel runs on a CPU
    /// with AVX2 and FMA.
    fn of(p: f64, avx2: bool) -> Power {
        match p {
            1.0 => Power::One,
            1.5 => Power::ThreeHalves,
            2.0 => Power::Two,
            2.5 => Power::FiveHalves,
            _ if p.fract() == 0.0 && p > 0.0 && p <= Self::MAX_INTEGER => Power::Integer(p as i32),
            _ if avx2 => Power::Avx2Real(p),
            _ => Power::Real(p),
        }
    }
}

/// One form of [`Power`]: the force k δ^p of a contact of stiffness k at
/// overlap δ (already floored: ≥ 0, or 0 when open).
trait Form: Copy {
    fn force(self, k: f64, d: f64) -> f64;
}

#[derive(Clone, Copy)]
struct One;
#[derive(Clone, Copy)]
struct ThreeHalves;
#[derive(Clone, Copy)]
struct Two;
#[derive(Clone, Copy)]
struct FiveHalves;
#[derive(Clone, Copy)]
struct Integer(i32);
#[derive(Clone, Copy)]
struct Real(f64);

// Without a branch (δ = 0 gives 0), so that the loops vectorise; `powf`
// keeps [`power_law::force`]'s branch, which skips the call for an open
// contact.
impl Form for One {
    #[inline(always)]
    fn force(self, k: f64, d: f64) -> f64 {
        k * d
    }
}
impl Form for ThreeHalves {
    #[inline(always)]
    fn force(self, k: f64, d: f64) -> f64 {
        chain_physics::hertz::closed_force(k, d)
    }
}
impl Form for Two {
    #[inline(always)]
    fn force(self, k: f64, d: f64) -> f64 {
        k * (d * d)
    }
}
impl Form for FiveHalves {
    #[inline(always)]
    fn force(self, k: f64, d: f64) -> f64 {
        k * (d * (d * d.sqrt()))
    }
}
impl Form for Integer {
    #[inline(always)]
    fn force(self, k: f64, d: f64) -> f64 {
        k * d.powi(self.0)
    }
}
impl Form for Real {
    #[inline(always)]
    fn force(self, k: f64, d: f64) -> f64 {
        power_law::force(self.0, k, d)
    }
}

/// Whether δ^p takes `powf` on the exact kernel (and the AVX2 series on
/// the avx2 one): p has no closed form of its own.
pub fn takes_powf(p: f64) -> bool {
    matches!(Power::of(p, false), Power::Real(_))
}

/// `$body` with `$form` bound to the [`Form`] of `$power`: one copy of
/// the body per form.
macro_rules! with_form {
    ($power:expr, |$form:ident| $body:expr) => {
        match $power {
            Power::One => {
                let $form = One;
                $body
            }
            Power::ThreeHalves => {
                let $form = ThreeHalves;
                $body
            }
            Power::Two => {
                let $form = Two;
                $body
            }
            Power::FiveHalves => {
                let $form = FiveHalves;
                $body
            }
            Power::Integer(n) => {
                let $form = Integer(n);
                $body
            }
            Power::Real(p) => {
                let $form = Real(p);
                $body
            }
            Power::Avx2Real(_) => unreachable!("elastic_run takes the AVX2 powers"),
        }
    };
}

/// `$body` with `$total` bound to `$damp`'s [`Damping::total`] for its
/// model and clamp, made constants: one copy of the body per model and
/// clamp. The whole force is [`Damping::total`]'s expression, F_el + F_d
/// ([`Damping::force`]) clamped at 0 when asked, computed for every
/// contact and masked to 0 where it is open (δ = 0 after the floor; its
/// F_el is 0 and F_d finite then), rather than branched on: the same
/// bits, and a loop without branches, which the compiler vectorises.
macro_rules! with_damping {
    ($damp:expr, |$total:ident| $body:expr) => {{
        let gamma = $damp.gamma;
        macro_rules! arm {
            ($model:expr, $clamp:expr) => {{
                let damp = Damping {
                    model: $model,
                    gamma,
                    clamp: $clamp,
                };
                let $total = |elastic: f64, d: f64, rate: f64| {
                    let whole = elastic + damp.force(d, rate);
                    let whole = if $clamp { whole.max(0.0) } else { whole };
                    closed_only(d, whole)
                };
                $body
            }};
        }
        match ($damp.model, $damp.clamp) {
            (Model::Viscous, true) => arm!(Model::Viscous, true),
            (Model::Viscous, false) => arm!(Model::Viscous, false),
            (Model::Viscoelastic, true) => arm!(Model::Viscoelastic, true),
            (Model::Viscoelastic, false) => arm!(Model::Viscoelastic, false),
        }
    }};
}

/// `z` where the contact is closed (δ > 0), else 0, by a bit mask.
#[inline(always)]
fn closed_only(d: f64, z: f64) -> f64 {
    let mask = if d > 0.0 { u64::MAX } else { 0 };
    f64::from_bits(z.to_bits() & mask)
}

/// Contacts `start..end`, consecutive, of one exponent and one damping.
#[derive(Debug, Clone, Copy)]
struct Run {
    start: usize,
    end: usize,
    power: Power,
    damping: Option<Damping>,
}

/// The runs of contacts 0..=N (`damping` empty when conservative), with
/// the AVX2 powers where `avx2`.
fn runs(exponent: &[f64], damping: &[Option<Damping>], avx2: bool) -> Vec<Run> {
    let mut runs: Vec<Run> = Vec::new();
    for (k, p) in exponent.iter().enumerate() {
        let (power, damping) = (Power::of(*p, avx2), damping.get(k).copied().flatten());
        match runs.last_mut() {
            Some(r) if r.power == power && r.damping == damping => r.end = k + 1,
            _ => runs.push(Run {
                start: k,
                end: k + 1,
                power,
                damping,
            }),
        }
    }
    runs
}

/// δ = x_k − x_{k+1} when above `floor`, else 0 (open).
#[inline(always)]
fn overlap(left: f64, right: f64, floor: f64) -> f64 {
    let d = left - right;
    if d > floor { d } else { 0.0 }
}

/// f_k = k_k δ_k^p over one run: `x` its slots (one more than its
/// contacts), `k` and `f` its contacts. (Every slice is cut to its length
/// first, so that the indexing needs no bounds checks.)
#[inline(always)]
fn forces_run<F: Form>(form: F, x: &[f64], k: &[f64], f: &mut [f64], floor: f64) {
    let n = k.len();
    let (x0, x1, f) = (&x[..n], &x[1..=n], &mut f[..n]);
    for i in 0..n {
        f[i] = form.force(k[i], overlap(x0[i], x1[i], floor));
    }
}

/// f_k = k_k δ_k^p over one run in `power`'s form: [`forces_run`], or
/// the AVX2 powers four at a time.
#[inline(always)]
fn elastic_run(power: Power, x: &[f64], k: &[f64], f: &mut [f64], floor: f64) {
    if let Power::Avx2Real(p) = power {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `Power::Avx2Real` is chosen only where the CPU has AVX2
        // and FMA (`GeneralEngine::new`).
        unsafe {
            crate::integrator::avx2_pow::forces(p, x, k, f, floor)
        };
        #[cfg(not(target_arch = "x86_64"))]
        unreachable!("AVX2 powers on x86-64 only ({p})");
        return;
    }
    with_form!(power, |form| forces_run(form, x, k, f, floor));
}

/// e_k = k_k δ_k^p and f_k the whole force at the rates of `rates` (the
/// predicted velocities) over one run, as [`Damping::total`] forms it
/// (f = e undamped): `x` and `rates` its slots, `k`, `e` and `f` its
/// contacts.
#[inline(always)]
fn predicted_forces_run<F: Form>(
    form: F,
    damping: Option<Damping>,
    (x, rates): (&[f64], &[f64]),
    k: &[f64],
    (e, f): (&mut [f64], &mut [f64]),
    floor: f64,
) {
    let n = k.len();
    let (x0, x1, e, f) = (&x[..n], &x[1..=n], &mut e[..n], &mut f[..n]);
    match damping {
        None => {
            for i in 0..n {
                let elastic = form.force(k[i], overlap(x0[i], x1[i], floor));
                e[i] = elastic;
                f[i] = elastic;
            }
        }
        Some(damp) => with_damping!(damp, |total| {
            let (r0, r1) = (&rates[..n], &rates[1..=n]);
            for i in 0..n {
                let d = overlap(x0[i], x1[i], floor);
                let elastic = form.force(k[i], d);
                e[i] = elastic;
                f[i] = total(elastic, d, r0[i] - r1[i]);
            }
        }),
    }
}

/// f_k from the elastic forces `e` at the rates of `v` (the state's own)
/// over one run; adds the power the damping takes out, (f − e)_k δ̇_k, to
/// `power` in contact order.
#[inline(always)]
fn current_forces_run(
    damping: Option<Damping>,
    (x, v): (&[f64], &[f64]),
    (e, f): (&[f64], &mut [f64]),
    floor: f64,
    power: &mut f64,
) {
    let n = e.len();
    let Some(damp) = damping else {
        f[..n].copy_from_slice(e);
        return;
    };
    let (x0, x1, v0, v1, f) = (&x[..n], &x[1..=n], &v[..n], &v[1..=n], &mut f[..n]);
    with_damping!(damp, |total| {
        let mut sum = *power;
        for i in 0..n {
            let d = overlap(x0[i], x1[i], floor);
            let rate = v0[i] - v1[i];
            let whole = total(e[i], d, rate);
            sum += (whole - e[i]) * rate;
            f[i] = whole;
        }
        *power = sum;
    })
}

impl Member {
    /// f[k + 1] = k_k δ_k^{p_k} for every contact k.
    #[inline(always)]
    fn forces(&mut self, runs: &[Run], stiffness: &[f64]) {
        for r in runs {
            let (x, k) = (&self.x[r.start..=r.end], &stiffness[r.start..r.end]);
            let f = &mut self.f[r.start + 1..=r.end];
            elastic_run(r.power, x, k, f, self.floor);
        }
    }

    /// With damping: e = the elastic forces at x and f the whole forces
    /// at the predicted velocities, for the closing kick.
    #[inline(always)]
    fn predicted_forces(&mut self, runs: &[Run], stiffness: &[f64]) {
        for r in runs {
            let (x, rates) = (&self.x[r.start..=r.end], &self.predicted[r.start..=r.end]);
            let k = &stiffness[r.start..r.end];
            let e = &mut self.e[r.start + 1..=r.end];
            let f = &mut self.f[r.start + 1..=r.end];
            if let Power::Avx2Real(_) = r.power {
                // The elastic forces four at a time, then the whole ones
                // from them as `predicted_forces_run` forms them.
                elastic_run(r.power, x, k, e, self.floor);
                let mut unused = 0.0;
                current_forces_run(r.damping, (x, rates), (e, f), self.floor, &mut unused);
                continue;
            }
            with_form!(r.power, |form| predicted_forces_run(
                form,
                r.damping,
                (x, rates),
                k,
                (&mut *e, &mut *f),
                self.floor
            ));
        }
    }

    /// With damping: f = the whole forces at (x, v), from e when
    /// `elastic` is false (e holds the elastic forces at x), else from the
    /// elastic forces computed here into e; returns the power the damping
    /// takes out, P = Σ_k (f − e)_k δ̇_k (≥ 0 clamped).
    #[inline(always)]
    fn current_forces(&mut self, runs: &[Run], stiffness: &[f64], elastic: bool) -> f64 {
        if elastic {
            for r in runs {
                let (x, k) = (&self.x[r.start..=r.end], &stiffness[r.start..r.end]);
                let e = &mut self.e[r.start + 1..=r.end];
                elastic_run(r.power, x, k, e, self.floor);
            }
        }
        let mut power = 0.0;
        for r in runs {
            let (x, v) = (&self.x[r.start..=r.end], &self.v[r.start..=r.end]);
            let e = &self.e[r.start + 1..=r.end];
            let f = &mut self.f[r.start + 1..=r.end];
            current_forces_run(r.damping, (x, v), (e, f), self.floor, &mut power);
        }
        power
    }

    /// With damping: v_{n+½} = v_n + (dt/2m) F_n + g dt/2 into `vh`, the
    /// drift x += dt v_{n+½}, and the prediction v* = 2 v_{n+½} − v_n,
    /// over every slot but the right wall's (whose w and g are 0 like the
    /// left wall's). (The slices are cut to one length, so that the
    /// indexing needs no bounds checks.)
    #[inline(always)]
    fn half_kick_drift(&mut self, w: &[f64], g: &[f64], dt: f64) {
        let n = self.x.len() - 1;
        let (f0, f1) = (&self.f[..n], &self.f[1..=n]);
        let (x, v, w, g) = (&mut self.x[..n], &self.v[..n], &w[..n], &g[..n]);
        let (vh, predicted) = (&mut self.vh[..n], &mut self.predicted[..n]);
        for i in 0..n {
            let half = v[i] + w[i] * (f0[i] - f1[i]) + g[i];
            vh[i] = half;
            x[i] += dt * half;
            predicted[i] = 2.0 * half - v[i];
        }
    }

    /// With damping: v_{n+1} = v_{n+½} + (dt/2m) F_{n+1} + g dt/2.
    #[inline(always)]
    fn closing_kick(&mut self, w: &[f64], g: &[f64]) {
        let n = self.x.len() - 1;
        let (f0, f1) = (&self.f[..n], &self.f[1..=n]);
        let (v, vh, w, g) = (&mut self.v[..n], &self.vh[..n], &w[..n], &g[..n]);
        for i in 0..n {
            v[i] = vh[i] + w[i] * (f0[i] - f1[i]) + g[i];
        }
    }

    /// v_i += w_i (f_i − f_{i+1}) (+ g_i with `GRAVITY`); x_i += dt v_i
    /// over every slot but the right wall's.
    #[inline(always)]
    fn kick_drift<const GRAVITY: bool>(&mut self, w: &[f64], g: &[f64], dt: f64) {
        let n = self.x.len() - 1;
        let (f0, f1) = (&self.f[..n], &self.f[1..=n]);
        let (x, v, w, g) = (&mut self.x[..n], &mut self.v[..n], &w[..n], &g[..n]);
        for i in 0..n {
            let kicked = v[i] + w[i] * (f0[i] - f1[i]);
            let vi = if GRAVITY { kicked + g[i] } else { kicked };
            v[i] = vi;
            x[i] += dt * vi;
        }
    }

    /// v_i += w_i (f_i − f_{i+1}) (+ g_i with `GRAVITY`).
    #[inline(always)]
    fn kick<const GRAVITY: bool>(&mut self, w: &[f64], g: &[f64]) {
        let n = self.x.len() - 1;
        let (f0, f1) = (&self.f[..n], &self.f[1..=n]);
        let (v, w, g) = (&mut self.v[..n], &w[..n], &g[..n]);
        for i in 0..n {
            let kick = w[i] * (f0[i] - f1[i]);
            v[i] += if GRAVITY { kick + g[i] } else { kick };
        }
    }
}

/// 2⁻⁴⁰⁰ × the largest two-body overlap at the largest speed of `v0`,
/// rounded down to a power of two; 0 when nothing moves.
fn overlap_floor(physics: &chain_physics::Chain, v0: &[f64]) -> f64 {
    let v = v0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut largest = 0.0f64;
    for k in 0..=physics.len() {
        let law = physics.law(k);
        if law.stiffness <= 0.0 || v == 0.0 {
            continue;
        }
        let mu = physics.reduced_mass(k);
        largest = largest.max(power_law::max_overlap(law.exponent, mu, law.stiffness, v));
    }
    if largest > 0.0 && largest.is_finite() {
        (largest.log2().floor() - 400.0).exp2()
    } else {
        0.0
    }
}

impl Engine for GeneralEngine {
    fn raise_overlap_floor(&mut self, speed: f64) {
        let floor = overlap_floor(&self.physics, &[speed]);
        for m in &mut self.members {
            m.floor = m.floor.max(floor);
        }
    }

    fn id(&self) -> EngineId {
        EngineId {
            kind: EngineKind::General,
            kernel: self.kernel,
        }
    }

    fn members(&self) -> usize {
        self.members.len()
    }

    fn advance(&mut self, dt: f64, steps: u64) {
        if steps == 0 {
            return;
        }
        self.prepare(dt);
        let mut members = std::mem::take(&mut self.members);
        self.advance_members(&mut members, dt, steps);
        self.members = members;
        self.step += steps;
    }

    /// The walls of every member where their drives have them at `step`.
    fn seek(&mut self, step: u64, dt: f64) {
        self.prepare(dt);
        self.step = step;
        let right = self.n + 1;
        let walls = [self.wall_at(0, step, dt), self.wall_at(right, step, dt)];
        for m in &mut self.members {
            (m.x[0], m.v[0]) = walls[0];
            (m.x[right], m.v[right]) = walls[1];
        }
    }

    fn drive_work(&self, slot: usize) -> f64 {
        self.members[slot].drive_work
    }

    fn restore_drive_work(&mut self, slot: usize, work: f64) {
        self.members[slot].drive_work = work;
    }

    fn wall_x_of(&self, slot: usize) -> [f64; 2] {
        let m = &self.members[slot];
        [m.x[0], m.x[self.n + 1]]
    }

    fn energy(&self, slot: usize) -> EnergyRecord {
        let m = &self.members[slot];
        let kinetic = self.physics.kinetic(&m.v[1..=self.n]);
        let potential = self
            .physics
            .potential_walls_at(&m.x[1..=self.n], [m.x[0], m.x[self.n + 1]]);
        EnergyRecord {
            kinetic_mg_mm2_per_us2: kinetic,
            potential_mg_mm2_per_us2: potential,
            total_mg_mm2_per_us2: kinetic + potential,
        }
    }

    /// E + W_dissipated − W_drive: what the scheme conserves.
    fn total_energies(&self, out: &mut Vec<f64>) {
        out.clear();
        out.extend((0..self.members.len()).map(|s| {
            let m = &self.members[s];
            self.energy(s).total_mg_mm2_per_us2 + m.dissipated - m.drive_work
        }));
    }

    fn dissipated(&self, slot: usize) -> f64 {
        self.members[slot].dissipated
    }

    fn restore_dissipated(&mut self, slot: usize, dissipated: f64) {
        self.members[slot].dissipated = dissipated;
    }

    fn wall_impulse(&self, slot: usize) -> [f64; 2] {
        self.members[slot].impulse
    }

    fn is_finite(&self) -> bool {
        self.members
            .iter()
            .all(|m| m.x.iter().chain(&m.v).all(|z| z.is_finite()))
    }

    fn x_of(&self, slot: usize, out: &mut [f64]) {
        out.copy_from_slice(&self.members[slot].x[1..=self.n]);
    }

    fn v_of(&self, slot: usize, out: &mut [f64]) {
        out.copy_from_slice(&self.members[slot].v[1..=self.n]);
    }

    fn all_xv(&self, x: &mut [f64], v: &mut [f64]) {
        let n = self.n;
        for (s, m) in self.members.iter().enumerate() {
            x[s * n..(s + 1) * n].copy_from_slice(&m.x[1..=n]);
            v[s * n..(s + 1) * n].copy_from_slice(&m.v[1..=n]);
        }
    }

    fn restore(&mut self, slot: usize, x: &[f64], v: &[f64], wall_impulse: [f64; 2]) {
        let n = self.n;
        let m = &mut self.members[slot];
        m.x[1..=n].copy_from_slice(x);
        m.v[1..=n].copy_from_slice(v);
        m.impulse = wall_impulse;
    }

    fn variant(&self) -> &'static str {
        // Exact: plain IEEE arithmetic (no fused multiply-add), correctly
        // rounded square roots, `powi` and `powf`, no target-feature
        // build. AVX2: the same, but the powers `powf` would take.
        match self.kernel {
            Kernel::Avx2 => "avx2",
            _ => "exact",
        }
    }
}
