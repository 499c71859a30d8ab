//! A thermal initial state: `"thermal": {"kinetic_energy_mg_mm2_per_us2":
//! E, "seed": s}` gives every grain a seeded velocity drawn as a
//! Maxwell–Boltzmann one, v_i = z_i/√m_i with z_i standard normal
//! (SplitMix64 seeded with s, Box–Muller, in grain order), less the
//! centre-of-mass velocity, scaled so that Σ m_i v_i²/2 = E. Kicks add to
//! it; an ensemble's perturbation works on top (its "kick energy" is the
//! whole initial kinetic energy). The velocities drawn are what
//! `chain.run.kicks` records, one per grain.
//!
//! ```
//! use chain_sim::thermal::{ThermalSpec, velocities};
//! let m = [1.0, 2.0, 3.0, 4.0];
//! let v = velocities(&m, &ThermalSpec { kinetic_energy_mg_mm2_per_us2: 0.5, seed: 1 });
//! let p: f64 = m.iter().zip(&v).map(|(m, v)| m * v).sum();
//! let k: f64 = m.iter().zip(&v).map(|(m, v)| 0.5 * m * v * v).sum();
//! assert!(p.abs() < 1e-15 && (k - 0.5).abs() < 1e-15);
//! ```

use serde::{Deserialize, Serialize};

use crate::ensemble::SplitMix64;

/// `"thermal"` of a config.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ThermalSpec {
    /// E > 0, the state's kinetic energy.
    pub kinetic_energy_mg_mm2_per_us2: f64,
    pub seed: u64,
}

/// A standard normal draw by Box–Muller from two uniforms of `rng` (the
/// first taken as 1 − u in (0, 1], so that ln never sees 0).
pub fn normal(rng: &mut SplitMix64) -> f64 {
    let mut unit = || (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
    let u1 = 1.0 - unit();
    let u2 = unit();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The thermal velocities of grains of masses `masses` (N ≥ 2; zeros for
/// N = 1, which has no motion of zero momentum).
pub fn velocities(masses: &[f64], spec: &ThermalSpec) -> Vec<f64> {
    let mut rng = SplitMix64::new(spec.seed);
    let mut v: Vec<f64> = masses.iter().map(|m| normal(&mut rng) / m.sqrt()).collect();
    let total: f64 = masses.iter().sum();
    let centre = masses.iter().zip(&v).map(|(m, v)| m * v).sum::<f64>() / total;
    v.iter_mut().for_each(|vi| *vi -= centre);
    let twice_k: f64 = masses.iter().zip(&v).map(|(m, v)| m * v * v).sum();
    if twice_k.is_nan() || twice_k <= 0.0 || masses.len() < 2 {
        return vec![0.0; masses.len()];
    }
    let s = (2.0 * spec.kinetic_energy_mg_mm2_per_us2 / twice_k).sqrt();
    v.iter().map(|vi| s * vi).collect()
}
