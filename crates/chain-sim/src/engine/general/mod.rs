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
//!
//! | file | job |
//! |---|---|
//! | `mod.rs` | the engine and its members: what they hold, construction |
//! | `step.rs` | the step schemes: plain velocity Verlet, the damped one |
//! | `forces.rs` | the forms of δ^p, the contacts' runs, the forces |
//! | `drives.rs` | the drives on the step grid: driven walls and grains |
//! | `engine_impl.rs` | the [`Engine`](super::Engine) interface |

mod drives;
mod engine_impl;
mod forces;
mod step;

pub(crate) use forces::takes_powf;

use chain_physics::dissipation::Damping;
use chain_physics::power_law;

use super::kernel::Kernel;
use drives::StepDrive;
use forces::{Run, runs};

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

pub(crate) struct GeneralEngine {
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
        let damping: Vec<Option<Damping>> = if physics.is_conservative() {
            Vec::new()
        } else {
            (0..=n).map(|k| physics.damping(k)).collect()
        };
        let drives = step_drives(physics);
        let stepwise = !damping.is_empty() || !drives.is_empty();
        let laws: Vec<_> = (0..=n).map(|k| physics.law(k)).collect();
        let mut inv_m = vec![0.0; n + 2];
        for (i, m) in physics.masses().iter().enumerate() {
            inv_m[i + 1] = 1.0 / m;
        }
        let members = v0s
            .iter()
            .map(|v0| Member::at_start(physics, x0, v0, &drives, stepwise))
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
}

/// The chain's prescribed motions, each on the step grid of dt = 1 until
/// the first step sets the real one (step 0 is the same on every grid).
fn step_drives(physics: &chain_physics::Chain) -> Vec<StepDrive> {
    physics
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
            d.on_grid(1.0);
            d
        })
        .collect()
}

impl Member {
    /// One member at t = 0: the grains at `x0` with velocities `v0`, the
    /// walls where `physics` puts them, the drives that hold step 0 at
    /// their velocities; `stepwise` (damping or drives): with the scratch
    /// the stepwise integration needs.
    fn at_start(
        physics: &chain_physics::Chain,
        x0: &[f64],
        v0: &[f64],
        drives: &[StepDrive],
        stepwise: bool,
    ) -> Member {
        let n = physics.len();
        assert_eq!(v0.len(), n, "N initial velocities per member");
        let [wall_left, wall_right] = physics.wall_x();
        let mut v = vec![0.0; n + 2];
        v[1..=n].copy_from_slice(v0);
        let mut x = vec![0.0; n + 2];
        x[1..=n].copy_from_slice(x0);
        (x[0], x[n + 1]) = (wall_left, wall_right);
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
