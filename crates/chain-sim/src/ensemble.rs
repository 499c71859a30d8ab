//! Ensembles: K realisations of one system, which differ only by a tiny
//! seeded perturbation of their initial velocities.
//!
//! The chains are chaotic: the paper's N = 38 steel chain with D_w = 19
//! walls has a largest Lyapunov exponent of (2.03 ± 0.02)·10⁻³ per µs
//! (`chain-analyze lyapunov`, docs/analyses.md), so states that differ in
//! the last bit (10⁻¹⁶) part to order one in about 18 ms, and one run is
//! one realisation: statistics need many. Member 0 is the unperturbed system (the run without an ensemble);
//! member m ≥ 1 adds to every grain's initial velocity
//!
//! ```text
//! δv_m = s · P u_m,   u_m,i uniform in [−1, 1)   (i = 1..N)
//! ```
//!
//! where P projects out, in the mass-weighted inner product
//! ⟨a, b⟩ = Σ m_i a_i b_i, the uniform motion (1, …, 1) and the kick
//! v₀ itself, and s scales the result to a kinetic energy of exactly
//! ε × E_kick. So the perturbation
//!
//! * carries zero total momentum (⟨δv, 1⟩ = 0): the member's momentum is
//!   the kick's, and the centre of mass moves as in member 0;
//! * is orthogonal to the kick (⟨δv, v₀⟩ = 0): the member's kinetic energy
//!   is exactly (1 + ε) E_kick, with no cross term of order √ε;
//! * is ε small in energy: with the default ε = 10⁻⁸ every member's energy
//!   is within 10⁻⁸ of member 0's, so every time scale of the Hertz chain
//!   (∝ E^{−1/5} at fixed masses) moves by 2·10⁻⁹ — far below any
//!   statistical error — while the relative velocity differences,
//!   √(ε/N) ≈ 1.6·10⁻⁵ for N = 38 (an energy-norm distance of 10⁻⁴),
//!   grow to order one in about ln(10⁴)/λ ≈ 4.5 ms (the growth is slower,
//!   0.7 per ms, while the first solitary wave is intact): the members
//!   decorrelate before the 20–50 ms of the SW → QEQ transition.
//!
//! The random numbers are SplitMix64 (Steele, Lea & Flood 2014) seeded with
//! `seed ⊕ (m · 0x9E3779B97F4A7C15)`, one 64-bit draw per grain in grain
//! order, mapped to [−1, 1) by its top 53 bits: integer arithmetic and
//! IEEE operations only (no libm), so a member's initial state is the same
//! on every machine, and any member can be rerun alone from
//! (config, ε, seed, m).

use chain_physics::Chain;

/// The default ε: the perturbation's kinetic energy over the kick energy.
pub const DEFAULT_PERTURBATION: f64 = 1e-8;

/// The most members one run takes (the state is K × N; the run record
/// lists a few numbers per member).
pub const MAX_MEMBERS: u32 = 4096;

/// The largest ε: a perturbation of at most the kick's own energy. Past it
/// the members are other systems, not realisations of this one, and the
/// automatic step (set by the kick speed) no longer resolves their contacts.
pub const MAX_PERTURBATION: f64 = 1.0;

/// How member m's initial state is derived, for the run record.
pub const DERIVATION: &str = "member 0: the config's initial velocities v0; member m >= 1: \
    v0 + s*P(u), u_i = (top 53 bits of SplitMix64 draw i) * 2^-52 - 1 for grains i = 1..N in \
    order, SplitMix64 seeded with seed XOR (m * 0x9E3779B97F4A7C15); P removes the components \
    along (1,...,1) and along v0 in the inner product sum_i m_i a_i b_i (Gram-Schmidt, in that \
    order); s = sqrt(2 * perturbation * E_kick / sum_i m_i P(u)_i^2), E_kick = sum_i m_i v0_i^2 / 2 \
    (chain-sim/src/ensemble.rs)";

/// SplitMix64: a tiny, well-mixed 64-bit generator.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [−1, 1), from the top 53 bits (exact in f64).
    pub fn next_symmetric(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 52) as f64) - 1.0
    }
}

fn dot(m: &[f64], a: &[f64], b: &[f64]) -> f64 {
    m.iter().zip(a).zip(b).map(|((m, a), b)| m * a * b).sum()
}

/// The perturbation δv of member m ≥ 1 (member 0: zeros), N values.
pub fn perturbation(chain: &Chain, v0: &[f64], epsilon: f64, seed: u64, member: u32) -> Vec<f64> {
    let n = chain.len();
    if member == 0 || epsilon == 0.0 {
        return vec![0.0; n];
    }
    let masses = chain.masses();
    let mut rng = SplitMix64::new(seed ^ (member as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let mut u: Vec<f64> = (0..n).map(|_| rng.next_symmetric()).collect();
    // Gram–Schmidt against the uniform motion, then against the kick's
    // part orthogonal to it.
    let ones = vec![1.0; n];
    let total_mass = dot(masses, &ones, &ones);
    let mean = dot(masses, &u, &ones) / total_mass;
    u.iter_mut().for_each(|ui| *ui -= mean);
    let kick_mean = dot(masses, v0, &ones) / total_mass;
    let w: Vec<f64> = v0.iter().map(|v| v - kick_mean).collect();
    let ww = dot(masses, &w, &w);
    if ww > 0.0 {
        let c = dot(masses, &u, &w) / ww;
        u.iter_mut().zip(&w).for_each(|(ui, wi)| *ui -= c * wi);
    }
    let e_kick = 0.5 * dot(masses, v0, v0);
    let uu = dot(masses, &u, &u);
    // NaN-safe: a zero (or NaN) norm or kick energy leaves the member unperturbed.
    if uu.is_nan() || e_kick.is_nan() || uu <= 0.0 || e_kick <= 0.0 {
        return vec![0.0; n];
    }
    let s = (2.0 * epsilon * e_kick / uu).sqrt();
    u.iter().map(|ui| s * ui).collect()
}

/// The initial velocities of members `0..k` (or of the listed members).
pub fn initial_velocities(
    chain: &Chain,
    v0: &[f64],
    epsilon: f64,
    seed: u64,
    members: &[u32],
) -> Vec<Vec<f64>> {
    members
        .iter()
        .map(|&m| {
            let dv = perturbation(chain, v0, epsilon, seed, m);
            v0.iter().zip(&dv).map(|(v, d)| v + d).collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chain() -> (Chain, Vec<f64>) {
        let masses: Vec<f64> = (0..38).map(|i| 7.0 + (i % 3) as f64).collect();
        let a = vec![1.0; 39];
        let mut v0 = vec![0.0; 38];
        v0[0] = 9.899e-5;
        (Chain::new(masses, a), v0)
    }

    /// Zero momentum, orthogonal to the kick, kinetic energy ε·E_kick: to
    /// 1e-12 relative.
    #[test]
    fn perturbation_has_zero_momentum_and_the_asked_energy() {
        let (chain, v0) = chain();
        let m = chain.masses();
        let e_kick = 0.5 * dot(m, &v0, &v0);
        for member in 1..20 {
            for eps in [1e-8, 1e-3] {
                let dv = perturbation(&chain, &v0, eps, 42, member);
                let p: f64 = m.iter().zip(&dv).map(|(m, d)| m * d).sum();
                let p_scale: f64 = m.iter().zip(&dv).map(|(m, d)| (m * d).abs()).sum();
                assert!(p.abs() <= 1e-12 * p_scale, "member {member}: momentum {p}");
                let e = 0.5 * dot(m, &dv, &dv);
                assert!(
                    (e / (eps * e_kick) - 1.0).abs() < 1e-12,
                    "member {member}: {e}"
                );
                let cross = dot(m, &dv, &v0);
                assert!(cross.abs() <= 1e-12 * (2.0 * e * 2.0 * e_kick).sqrt());
                // The member's kinetic energy is exactly (1 + ε) E_kick.
                let v: Vec<f64> = v0.iter().zip(&dv).map(|(a, b)| a + b).collect();
                let ek = 0.5 * dot(m, &v, &v);
                assert!((ek / ((1.0 + eps) * e_kick) - 1.0).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn members_differ_and_repeat() {
        let (chain, v0) = chain();
        let a = perturbation(&chain, &v0, 1e-8, 7, 3);
        assert_eq!(a, perturbation(&chain, &v0, 1e-8, 7, 3));
        assert_ne!(a, perturbation(&chain, &v0, 1e-8, 7, 4));
        assert_ne!(a, perturbation(&chain, &v0, 1e-8, 8, 3));
        assert!(
            perturbation(&chain, &v0, 1e-8, 7, 0)
                .iter()
                .all(|d| *d == 0.0)
        );
    }

    /// The generator against its published reference outputs.
    #[test]
    fn splitmix64_reference_values() {
        let mut r = SplitMix64::new(1234567);
        assert_eq!(r.next_u64(), 6457827717110365317);
        assert_eq!(r.next_u64(), 3203168211198807973);
        let mut r = SplitMix64::new(0);
        for _ in 0..1000 {
            let u = r.next_symmetric();
            assert!((-1.0..1.0).contains(&u));
        }
    }
}
