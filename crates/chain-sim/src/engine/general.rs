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
//! Overlaps at or below a floor count as open, as in the Hertz engines
//! (the subnormal precursor): 2⁻⁴⁰⁰ times the largest two-body overlap
//! [`power_law::max_overlap`] of any contact at the member's largest
//! initial speed, rounded down to a power of two.

use chain_io::EnergyRecord;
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
    dt: f64,
    members: Vec<Member>,
}

impl GeneralEngine {
    /// The members at rest in the touching positions with velocities
    /// `v0s[slot]` (N each).
    pub fn new(physics: &chain_physics::Chain, v0s: &[Vec<f64>]) -> GeneralEngine {
        let n = physics.len();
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
                Member {
                    x: vec![0.0; n + 2],
                    v,
                    f: vec![0.0; n + 2],
                    floor: overlap_floor(physics, v0),
                    impulse: [0.0; 2],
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
            dt: 0.0,
            members,
        }
    }

    /// The kick factors for `dt`, as the Hertz kernels form them.
    fn prepare(&mut self, dt: f64) {
        if self.dt != dt || self.full.is_empty() {
            self.full = self.inv_m.iter().map(|im| dt * im).collect();
            self.half = self.inv_m.iter().map(|im| 0.5 * dt * im).collect();
            self.dt = dt;
        }
    }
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

/// v_i += w_i (f_i − f_{i+1}); x_i += dt v_i over every slot but the
/// right wall's (whose w is 0 like the left wall's).
#[inline]
fn kick_drift(m: &mut Member, w: &[f64], dt: f64) {
    let n = m.x.len() - 1;
    let (f0, f1) = (&m.f[..n], &m.f[1..=n]);
    let slots = m.x[..n].iter_mut().zip(&mut m.v[..n]).zip(&w[..n]);
    for (((x, v), w), (f0, f1)) in slots.zip(f0.iter().zip(f1)) {
        let vi = *v + w * (f0 - f1);
        *v = vi;
        *x += dt * vi;
    }
}

/// v_i += w_i (f_i − f_{i+1}).
#[inline]
fn kick(m: &mut Member, w: &[f64]) {
    let n = m.x.len() - 1;
    let (f0, f1) = (&m.f[..n], &m.f[1..=n]);
    for ((v, w), (f0, f1)) in m.v[..n].iter_mut().zip(&w[..n]).zip(f0.iter().zip(f1)) {
        *v += w * (f0 - f1);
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
        let right = self.n + 1;
        let (p, k) = (&self.exponent[..], &self.stiffness[..]);
        for m in &mut self.members {
            forces(m, p, k);
            let mut imp_left = m.impulse[0] + 0.5 * dt * m.f[1];
            let mut imp_right = m.impulse[1] - 0.5 * dt * m.f[right];
            kick_drift(m, &self.half, dt);
            for _ in 1..steps {
                forces(m, p, k);
                imp_left += dt * m.f[1];
                imp_right -= dt * m.f[right];
                kick_drift(m, &self.full, dt);
            }
            forces(m, p, k);
            imp_left += 0.5 * dt * m.f[1];
            imp_right -= 0.5 * dt * m.f[right];
            kick(m, &self.half);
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

    fn total_energies(&self, out: &mut Vec<f64>) {
        out.clear();
        out.extend((0..self.members.len()).map(|s| self.energy(s).total_mg_mm2_per_us2));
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
