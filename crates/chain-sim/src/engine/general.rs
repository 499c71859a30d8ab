//! The general engine: any number of members, any contact law F = k δ^p
//! per contact ([`chain_physics::power_law`]), plain scalar velocity
//! Verlet with the `exact` kernel only.
//!
//! Each member keeps its own arrays, laid out as [`crate::integrator::state`]
//! lays out one chain without the padding: slot 0 the left wall, 1..=N
//! the grains, N + 1 the right wall (walls with zero displacement,
//! velocity and inverse mass), contact k joining slots k and k + 1 and its
//! force in `f[k + 1]`. A block of steps has the structure of
//! `velocity_verlet`'s exact kernel: forces, half kick + drift,
//! (steps − 1) × (forces, full kick + drift), forces, closing half kick,
//! and the wall impulses trapezoidal in the forces exactly as the kicks
//! use them. The force is `k · δ.powf(p)`: one `powf` per contact and
//! step, which is what makes this engine slower than the Hertz ones
//! ([`super::EngineId::ns_per_grain_step`]); for p = 3/2 it agrees with
//! the Hertz exact kernel's c·(δ·√δ) to rounding, not bit for bit.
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
//! E + W_dissipated keeps the conservative scheme's own error.
//!
//! Overlaps at or below a floor count as open, as in the Hertz engines
//! (the subnormal precursor): 2⁻⁴⁰⁰ times the largest two-body overlap
//! [`power_law::max_overlap`] of any contact at the member's largest
//! initial speed, rounded down to a power of two.

use chain_io::EnergyRecord;
use chain_physics::dissipation::Damping;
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
}

pub struct GeneralEngine {
    physics: chain_physics::Chain,
    n: usize,
    /// p_k and k_k of contacts 0..=N (k = 0 at a free end).
    exponent: Vec<f64>,
    stiffness: Vec<f64>,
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
    members: Vec<Member>,
}

impl GeneralEngine {
    /// The members at displacements `x0` (N) with velocities `v0s[slot]`
    /// (N each), the walls where `physics` puts them.
    pub fn new(physics: &chain_physics::Chain, x0: &[f64], v0s: &[Vec<f64>]) -> GeneralEngine {
        let n = physics.len();
        assert_eq!(x0.len(), n, "N initial displacements");
        let [wall_left, wall_right] = physics.wall_x();
        let damping: Vec<Option<Damping>> = if physics.is_conservative() {
            Vec::new()
        } else {
            (0..=n).map(|k| physics.damping(k)).collect()
        };
        let damped = !damping.is_empty();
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
                let scratch = || if damped { vec![0.0; n + 2] } else { Vec::new() };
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
                }
            })
            .collect();
        GeneralEngine {
            physics: physics.clone(),
            n,
            exponent: laws.iter().map(|l| l.exponent).collect(),
            stiffness: laws.iter().map(|l| l.stiffness).collect(),
            inv_m,
            full: Vec::new(),
            half: Vec::new(),
            g_full: Vec::new(),
            g_half: Vec::new(),
            dt: 0.0,
            damping,
            members,
            gravity: physics.gravity(),
        }
    }

    /// The kick factors for `dt`, as the Hertz kernels form them.
    fn prepare(&mut self, dt: f64) {
        if self.dt != dt || self.full.is_empty() {
            self.full = self.inv_m.iter().map(|im| dt * im).collect();
            self.half = self.inv_m.iter().map(|im| 0.5 * dt * im).collect();
            let g = |im: &f64, h: f64| if *im > 0.0 { self.gravity * h } else { 0.0 };
            self.g_full = self.inv_m.iter().map(|im| g(im, dt)).collect();
            self.g_half = self.inv_m.iter().map(|im| g(im, 0.5 * dt)).collect();
            self.dt = dt;
        }
    }

    /// `steps` steps of the damped scheme (the module doc) for one member.
    /// Each step starts from the forces at (x_n, v_n) exactly, so a block
    /// of steps gives the same state however the steps are blocked (and
    /// a checkpoint, which keeps x and v, resumes bit for bit).
    fn advance_damped(&self, m: &mut Member, dt: f64, steps: u64) {
        let right = self.n + 1;
        let (p, k, damping) = (&self.exponent[..], &self.stiffness[..], &self.damping[..]);
        elastic_forces(m, p, k);
        let mut power = damp(m, damping, Rates::Current);
        for _ in 0..steps {
            let (f_left, f_right) = (m.f[1], m.f[right]);
            half_kick_drift(m, &self.half, &self.g_half, dt);
            elastic_forces(m, p, k);
            damp(m, damping, Rates::Predicted);
            let (c_left, c_right) = (m.f[1], m.f[right]);
            closing_kick(m, &self.half, &self.g_half);
            m.impulse[0] += 0.5 * dt * (f_left + c_left);
            m.impulse[1] -= 0.5 * dt * (f_right + c_right);
            let now = damp(m, damping, Rates::Current);
            m.dissipated += 0.5 * dt * (power + now);
            power = now;
        }
    }
}

/// With damping: v_{n+½} = v_n + (dt/2m) F_n + g dt/2 into `vh`, the
/// drift x += dt v_{n+½}, and the prediction v* = 2 v_{n+½} − v_n.
#[inline]
fn half_kick_drift(m: &mut Member, w: &[f64], g: &[f64], dt: f64) {
    let n = m.x.len() - 1;
    for i in 0..n {
        let vh = m.v[i] + w[i] * (m.f[i] - m.f[i + 1]) + g[i];
        m.vh[i] = vh;
        m.x[i] += dt * vh;
        m.predicted[i] = 2.0 * vh - m.v[i];
    }
}

/// With damping: v_{n+1} = v_{n+½} + (dt/2m) F_{n+1} + g dt/2.
#[inline]
fn closing_kick(m: &mut Member, w: &[f64], g: &[f64]) {
    let n = m.x.len() - 1;
    for i in 0..n {
        m.v[i] = m.vh[i] + w[i] * (m.f[i] - m.f[i + 1]) + g[i];
    }
}

/// e[k + 1] = k_k δ_k^{p_k}, the elastic force of contact k, as
/// [`forces`] forms it.
#[inline]
fn elastic_forces(m: &mut Member, exponent: &[f64], stiffness: &[f64]) {
    for k in 0..exponent.len() {
        let d = m.x[k] - m.x[k + 1];
        let d = if d > m.floor { d } else { 0.0 };
        m.e[k + 1] = power_law::force(exponent[k], stiffness[k], d);
    }
}

/// Which velocities the damping forces take.
#[derive(Clone, Copy, PartialEq)]
enum Rates {
    /// v: the state's own.
    Current,
    /// v*: the prediction for the closing kick.
    Predicted,
}

/// f[k + 1] = the whole force of contact k from its elastic force e and
/// the rate δ̇_k of `rates`; returns P = Σ_k (f − e)_k δ̇_k, the power the
/// damping takes out (≥ 0) at those rates.
#[inline]
fn damp(m: &mut Member, damping: &[Option<Damping>], rates: Rates) -> f64 {
    let v = match rates {
        Rates::Current => &m.v,
        Rates::Predicted => &m.predicted,
    };
    let mut power = 0.0;
    for (k, damp) in damping.iter().enumerate() {
        let elastic = m.e[k + 1];
        let total = match damp {
            Some(damp) => {
                let d = m.x[k] - m.x[k + 1];
                let d = if d > m.floor { d } else { 0.0 };
                let rate = v[k] - v[k + 1];
                let total = damp.total(elastic, d, rate);
                power += (total - elastic) * rate;
                total
            }
            None => elastic,
        };
        m.f[k + 1] = total;
    }
    power
}

/// f[k + 1] = k_k δ_k^{p_k}, δ_k = x_k − x_{k+1} when above the floor.
#[inline]
fn forces(m: &mut Member, exponent: &[f64], stiffness: &[f64]) {
    for k in 0..exponent.len() {
        let d = m.x[k] - m.x[k + 1];
        let d = if d > m.floor { d } else { 0.0 };
        m.f[k + 1] = power_law::force(exponent[k], stiffness[k], d);
    }
}

/// v_i += w_i (f_i − f_{i+1}) + g_i; x_i += dt v_i over every slot but
/// the right wall's (whose w and g are 0 like the left wall's).
#[inline]
fn kick_drift(m: &mut Member, w: &[f64], g: &[f64], dt: f64) {
    let n = m.x.len() - 1;
    let (f0, f1) = (&m.f[..n], &m.f[1..=n]);
    let slots = m.x[..n]
        .iter_mut()
        .zip(&mut m.v[..n])
        .zip(w[..n].iter().zip(&g[..n]));
    for (((x, v), (w, g)), (f0, f1)) in slots.zip(f0.iter().zip(f1)) {
        let vi = *v + w * (f0 - f1) + g;
        *v = vi;
        *x += dt * vi;
    }
}

/// v_i += w_i (f_i − f_{i+1}) + g_i.
#[inline]
fn kick(m: &mut Member, w: &[f64], g: &[f64]) {
    let n = m.x.len() - 1;
    let (f0, f1) = (&m.f[..n], &m.f[1..=n]);
    let slots = m.v[..n].iter_mut().zip(w[..n].iter().zip(&g[..n]));
    for ((v, (w, g)), (f0, f1)) in slots.zip(f0.iter().zip(f1)) {
        *v += w * (f0 - f1) + g;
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
    fn id(&self) -> EngineId {
        EngineId {
            kind: EngineKind::General,
            kernel: Kernel::Exact,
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
        if !self.damping.is_empty() {
            let mut members = std::mem::take(&mut self.members);
            for m in &mut members {
                self.advance_damped(m, dt, steps);
            }
            self.members = members;
            return;
        }
        let right = self.n + 1;
        let (p, k) = (&self.exponent[..], &self.stiffness[..]);
        let (gf, gh) = (&self.g_full[..], &self.g_half[..]);
        for m in &mut self.members {
            forces(m, p, k);
            let mut imp_left = m.impulse[0] + 0.5 * dt * m.f[1];
            let mut imp_right = m.impulse[1] - 0.5 * dt * m.f[right];
            kick_drift(m, &self.half, gh, dt);
            for _ in 1..steps {
                forces(m, p, k);
                imp_left += dt * m.f[1];
                imp_right -= dt * m.f[right];
                kick_drift(m, &self.full, gf, dt);
            }
            forces(m, p, k);
            imp_left += 0.5 * dt * m.f[1];
            imp_right -= 0.5 * dt * m.f[right];
            kick(m, &self.half, gh);
            m.impulse = [imp_left, imp_right];
        }
    }

    fn energy(&self, slot: usize) -> EnergyRecord {
        let m = &self.members[slot];
        let kinetic = self.physics.kinetic(&m.v[1..=self.n]);
        let potential = self.physics.potential(&m.x[1..=self.n]);
        EnergyRecord {
            kinetic_mg_mm2_per_us2: kinetic,
            potential_mg_mm2_per_us2: potential,
            total_mg_mm2_per_us2: kinetic + potential,
        }
    }

    /// E + W_dissipated: what the scheme conserves.
    fn total_energies(&self, out: &mut Vec<f64>) {
        out.clear();
        out.extend(
            (0..self.members.len())
                .map(|s| self.energy(s).total_mg_mm2_per_us2 + self.members[s].dissipated),
        );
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
        // Plain scalar IEEE arithmetic and `powf`: no target-feature build.
        "exact"
    }
}
