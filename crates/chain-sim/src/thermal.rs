//! A thermal initial state: `"thermal": {"kinetic_energy_mg_mm2_per_us2":
//! E, "seed": s}` gives every grain a seeded velocity drawn as a
//! Maxwell–Boltzmann one, v_i = z_i/√m_i with z_i standard normal
//! (SplitMix64 seeded with s, Box–Muller, in grain order), less the
//! centre-of-mass velocity, scaled so that Σ m_i v_i²/2 = E. Kicks add to
//! it; an ensemble's perturbation works on top (its "kick energy" is the
//! whole initial kinetic energy). The velocities drawn are what
//! `chain.run.kicks` records, one per grain.
//!
//! With `"displacements": true` the grains are displaced too, about the
//! static state of a static load (precompression or gravity): the
//! Boltzmann distribution of the harmonic potential ½ uᵀKu of the
//! contacts linearised there (K_k = p k δ₀^{p−1}, K tridiagonal) is the
//! Gaussian of covariance T K⁻¹, drawn as u = L⁻ᵀz with K = LLᵀ (Cholesky)
//! and z standard normal (a second SplitMix64 stream, seeded with
//! s ⊕ [`DISPLACEMENT_STREAM`], so the velocities are those of the same
//! seed without displacements). Then ½ uᵀKu = ½ zᵀz, and u is scaled so
//! that it equals E exactly: the potential energy above the static state
//! that equipartition gives the harmonic chain on average, to leading
//! order in the displacements. An uncompressed Hertz chain has no
//! harmonic modes (K = 0), so a static load is needed; displacements
//! that would open a contact are refused.
//!
//! ```
//! use chain_sim::thermal::{ThermalSpec, velocities};
//! let m = [1.0, 2.0, 3.0, 4.0];
//! let spec = ThermalSpec { kinetic_energy_mg_mm2_per_us2: 0.5, seed: 1, displacements: false };
//! let v = velocities(&m, &spec);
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
    /// The seed of the draw: the same seed, the same state.
    pub seed: u64,
    /// Also draw harmonic displacements about the static state, of
    /// potential energy E (see the module doc).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub displacements: bool,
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

/// What the displacements' stream is seeded with beside the seed
/// (a fixed odd constant: the first 64 bits of the fractional part of √2).
pub const DISPLACEMENT_STREAM: u64 = 0x6A09_E667_F3BC_C909;

/// Harmonic thermal displacements of grains 1..=N (see the module doc)
/// about a static state whose contacts 0..=N have the linearised
/// stiffnesses `stiffness` (0 for an open contact or a free end), with
/// harmonic potential ½ uᵀKu = `energy` exactly; an error when K is not
/// positive definite (a grain or a part of the chain held by no contact).
pub fn displacements(stiffness: &[f64], energy: f64, seed: u64) -> Result<Vec<f64>, String> {
    let n = stiffness.len() - 1;
    let mut rng = SplitMix64::new(seed ^ DISPLACEMENT_STREAM);
    let z: Vec<f64> = (0..n).map(|_| normal(&mut rng)).collect();
    let mut u = whiten(stiffness, &z)?;
    let s = (2.0 * energy / z.iter().map(|z| z * z).sum::<f64>()).sqrt();
    u.iter_mut().for_each(|u| *u *= s);
    Ok(u)
}

/// u = L⁻ᵀz for the Cholesky factor L of the tridiagonal K of contact
/// stiffnesses `stiffness` (K_ii = k_{i−1} + k_i, K_{i,i+1} = −k_i, grains
/// 0-based and contact i to the left of grain i), so that uᵀKu = zᵀz.
pub fn whiten(stiffness: &[f64], z: &[f64]) -> Result<Vec<f64>, String> {
    let n = z.len();
    // L is lower bidiagonal: diagonal d, below it b (b[i] joins i and i+1).
    let (mut d, mut b) = (vec![0.0; n], vec![0.0; n]);
    for i in 0..n {
        let diagonal =
            stiffness[i] + stiffness[i + 1] - if i > 0 { b[i - 1] * b[i - 1] } else { 0.0 };
        if !(diagonal > 0.0 && diagonal.is_finite()) {
            return Err(format!(
                "grains 1..={} can move with no stiffness against it about the static state (an open contact or a free end): no harmonic modes to draw",
                i + 1
            ));
        }
        d[i] = diagonal.sqrt();
        b[i] = -stiffness[i + 1] / d[i];
    }
    let mut u = vec![0.0; n];
    for i in (0..n).rev() {
        let next = if i + 1 < n { b[i] * u[i + 1] } else { 0.0 };
        u[i] = (z[i] - next) / d[i];
    }
    Ok(u)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// uᵀKu by K's definition, apart from the factorisation.
    fn quadratic(stiffness: &[f64], u: &[f64]) -> f64 {
        let n = u.len();
        let slot = |i: isize| {
            if i < 0 || i as usize >= n {
                0.0
            } else {
                u[i as usize]
            }
        };
        (0..=n)
            .map(|k| {
                let stretch = slot(k as isize - 1) - slot(k as isize);
                stiffness[k] * stretch * stretch
            })
            .sum()
    }

    #[test]
    fn the_harmonic_energy_is_the_energy_asked_for() {
        let k = [3.0, 1.0, 0.5, 2.0, 7.0, 0.0];
        for seed in 0..20 {
            let u = displacements(&k, 0.25, seed).unwrap();
            let e = 0.5 * quadratic(&k, &u);
            assert!((e / 0.25 - 1.0).abs() < 1e-14, "seed {seed}: {e}");
        }
    }

    /// E[u uᵀ] = (2E/N) K⁻¹ for z uniform on the sphere |z|² = 2E·(…):
    /// checked against K⁻¹ of a 3-grain chain inverted by hand (cofactors),
    /// each entry within 5 standard errors of its sample mean.
    #[test]
    fn the_covariance_is_k_inverse() {
        let k = [2.0, 1.0, 3.0, 0.5];
        // K = [[3, -1, 0], [-1, 4, -3], [0, -3, 3.5]].
        let m = [[3.0, -1.0, 0.0], [-1.0, 4.0, -3.0], [0.0, -3.0, 3.5]];
        let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]);
        let cof = |i: usize, j: usize| {
            let r: Vec<usize> = (0..3).filter(|&r| r != j).collect();
            let c: Vec<usize> = (0..3).filter(|&c| c != i).collect();
            let minor = m[r[0]][c[0]] * m[r[1]][c[1]] - m[r[0]][c[1]] * m[r[1]][c[0]];
            if (i + j).is_multiple_of(2) {
                minor
            } else {
                -minor
            }
        };
        let draws = 40_000;
        let e = 1.5; // 2E/N = 1: E[u uᵀ] = K⁻¹
        let (mut sum, mut sq) = ([[0.0f64; 3]; 3], [[0.0f64; 3]; 3]);
        for seed in 0..draws {
            let u = displacements(&k, e, seed).unwrap();
            for i in 0..3 {
                for j in 0..3 {
                    sum[i][j] += u[i] * u[j];
                    sq[i][j] += (u[i] * u[j]).powi(2);
                }
            }
        }
        for i in 0..3 {
            for j in 0..3 {
                let mean = sum[i][j] / draws as f64;
                let sd = (sq[i][j] / draws as f64 - mean * mean).sqrt();
                let se = sd / (draws as f64).sqrt();
                let exact = cof(i, j) / det;
                assert!(
                    (mean - exact).abs() < 5.0 * se,
                    "({i}, {j}): {mean} vs {exact} (se {se})"
                );
            }
        }
    }

    #[test]
    fn a_grain_held_by_nothing_is_refused() {
        // Grains 1 and 2 joined by a spring and held by nothing else.
        let e = displacements(&[0.0, 1.0, 0.0, 0.0], 1.0, 1).unwrap_err();
        assert!(e.contains("grains 1..=2"), "{e}");
    }
}
