//! Static loads: the chain at rest under a precompression F0 and gravity,
//! and the small oscillations about that state.
//!
//! * **Forces.** With gravity g (mm/µs², + towards the right wall) every
//!   grain feels m_i g; at rest the contacts balance it: contact k (between
//!   grain k and k + 1, walls at 0 and N + 1) carries
//!   F_k = F0 + g M_{≤k} for g ≥ 0 and F0 + |g| M_{>k} for g < 0, where
//!   M_{≤k} is the mass of grains 1..=k: each contact holds the
//!   precompression plus the weight of the grains above it
//!   ([`contact_forces`]). Grain i's balance F_{i−1} − F_i + m_i g = 0
//!   holds by construction.
//! * **Overlaps** δ_k = (F_k/k_k)^{1/p_k} ([`overlaps`]).
//! * **Positions**, as displacements from the touching (uncompressed)
//!   positions: x_{k+1} = x_k − δ_k from the left wall's x_L
//!   ([`positions`]). Both walls present: they move in symmetrically,
//!   x_L = S/2 and x_R = −S/2 with S = Σ δ_k; one end free: the wall at the
//!   other end stays at 0.
//! * **Small oscillations.** About a precompressed state a contact is a
//!   spring of stiffness K = p k δ₀^{p−1} ([`linearised_stiffness`]); a
//!   chain of N equal masses m and springs K between fixed walls has the
//!   normal modes ω_n = 2√(K/m) sin(nπ/(2(N+1))), n = 1..=N
//!   ([`normal_mode_frequency`]), below the cutoff 2√(K/m).
//!
//! ```
//! use chain_physics::statics;
//! // Two grains of 1 mg, F0 = 2 and g = 1 towards the right: 2, 3, 4.
//! let f = statics::contact_forces(&[1.0, 1.0], 2.0, 1.0, [true, true]).unwrap();
//! assert_eq!(f, vec![2.0, 3.0, 4.0]);
//! ```

/// The force each contact 0..=N carries at rest (mg·mm/µs²) under the
/// precompression `f0` ≥ 0 and gravity `g`, for `masses` m_1..m_N;
/// `walls` says which ends have a wall. An error line when a free end
/// would have to carry a force (the chain would fall or spring apart).
pub fn contact_forces(
    masses: &[f64],
    f0: f64,
    g: f64,
    walls: [bool; 2],
) -> Result<Vec<f64>, String> {
    let n = masses.len();
    let mut below = Vec::with_capacity(n + 1);
    let mut sum = 0.0;
    below.push(0.0);
    for m in masses {
        sum += m;
        below.push(sum);
    }
    let total = sum;
    let forces: Vec<f64> = (0..=n)
        .map(|k| {
            if g >= 0.0 {
                f0 + g * below[k]
            } else {
                f0 + (-g) * (total - below[k])
            }
        })
        .collect();
    for (side, k) in [("left", 0), ("right", n)] {
        let has = if k == 0 { walls[0] } else { walls[1] };
        if !has && forces[k] != 0.0 {
            return Err(format!(
                "the {side} end is free but would carry {} mg·mm/µs² at rest (the precompression or the weight): give it a wall",
                forces[k]
            ));
        }
    }
    Ok(forces)
}

/// δ_k = (F_k/k_k)^{1/p_k} for each contact's `(exponent, stiffness)`;
/// 0 where F_k = 0.
pub fn overlaps(laws: &[(f64, f64)], forces: &[f64]) -> Vec<f64> {
    laws.iter()
        .zip(forces)
        .map(|(&(p, k), &f)| if f > 0.0 { (f / k).powf(1.0 / p) } else { 0.0 })
        .collect()
}

/// The displacements x_1..x_N and the wall positions [x_L, x_R] of the
/// state with contact overlaps `overlaps` (N + 1 of them), as the module
/// doc places them.
pub fn positions(overlaps: &[f64], walls: [bool; 2]) -> (Vec<f64>, [f64; 2]) {
    let n = overlaps.len() - 1;
    let squeeze: f64 = overlaps.iter().sum();
    let left = match walls {
        [true, true] => 0.5 * squeeze,
        [false, true] => squeeze,
        _ => 0.0,
    };
    let mut x = Vec::with_capacity(n);
    let mut at = left;
    for d in &overlaps[..n] {
        at -= d;
        x.push(at);
    }
    let right = at - overlaps[n];
    (x, [left, right])
}

/// K = p k δ₀^{p−1}: the stiffness of F = k δ^p for small motions about
/// δ₀ > 0.
pub fn linearised_stiffness(p: f64, k: f64, delta0: f64) -> f64 {
    p * k * delta0.powf(p - 1.0)
}

/// ω_n = 2√(K/m) sin(nπ/(2(N+1))): normal mode n of N equal masses `m`
/// joined by springs `k`, fixed at both ends (rad/µs).
pub fn normal_mode_frequency(k: f64, m: f64, n: usize, grains: usize) -> f64 {
    2.0 * (k / m).sqrt() * (n as f64 * std::f64::consts::PI / (2.0 * (grains as f64 + 1.0))).sin()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_grain_balances() {
        let m = [1.0, 2.0, 3.0];
        for g in [0.5, -0.5, 0.0] {
            let f = contact_forces(&m, 1.5, g, [true, true]).unwrap();
            for i in 0..3 {
                assert!(
                    (f[i] - f[i + 1] + m[i] * g).abs() < 1e-15,
                    "g {g} grain {}",
                    i + 1
                );
            }
        }
        assert!(contact_forces(&m, 1.0, 0.0, [false, true]).is_err());
        assert!(contact_forces(&m, 0.0, 1.0, [false, true]).is_ok());
        assert!(contact_forces(&m, 0.0, 1.0, [true, false]).is_err());
    }

    #[test]
    fn positions_give_back_the_overlaps() {
        let d = [0.1, 0.2, 0.3, 0.4];
        let (x, w) = positions(&d, [true, true]);
        assert!((w[0] - 0.5).abs() < 1e-15 && (w[1] + 0.5).abs() < 1e-15);
        assert!((w[0] - x[0] - 0.1).abs() < 1e-15);
        assert!((x[0] - x[1] - 0.2).abs() < 1e-15);
        assert!((x[2] - w[1] - 0.4).abs() < 1e-15);
        let (_, w) = positions(&[0.0, 0.2, 0.3], [false, true]);
        assert!(w[1].abs() < 1e-16);
    }
}
