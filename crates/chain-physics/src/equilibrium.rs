//! What statistical mechanics predicts for a Hertz chain at equilibrium,
//! the values the long-time measurements are compared with.
//!
//! * **Virial theorem.** For a potential homogeneous of degree n in the
//!   overlaps, bounded motion has 2⟨K⟩ = n⟨V⟩, so ⟨K⟩/E = n/(n + 2): 5/9
//!   for the Hertz n = 5/2 ([`VIRIAL_KINETIC_FRACTION`]).
//! * **Kinetic-energy fluctuation.** In the microcanonical ensemble of N
//!   grains with the Hertz potential, the relative fluctuation of the total
//!   kinetic energy is κ_eq = √(8/(9N + 10)) ([`kappa_eq`]; Przedborski,
//!   Sen & Harroun, "Fluctuations in Hertz chains at equilibrium").
//!
//! ```
//! use chain_physics::equilibrium::{kappa_eq, VIRIAL_KINETIC_FRACTION};
//! assert_eq!(VIRIAL_KINETIC_FRACTION, 5.0 / 9.0);
//! assert!((kappa_eq(38) - 0.1508).abs() < 1e-4);
//! ```

/// The degree of the Hertz potential in the overlap, V ∝ δ^{5/2}.
pub const HERTZ_DEGREE: f64 = 2.5;

/// ⟨K⟩/E = n/(n + 2) = 5/9 for n = 5/2.
pub const VIRIAL_KINETIC_FRACTION: f64 = HERTZ_DEGREE / (HERTZ_DEGREE + 2.0);

/// κ_eq = √(8/(9N + 10)), the equilibrium relative fluctuation of the
/// kinetic energy of N Hertz grains.
pub fn kappa_eq(grains: u32) -> f64 {
    (8.0 / (9.0 * grains as f64 + 10.0)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn virial_fraction_is_five_ninths_exactly() {
        assert_eq!(VIRIAL_KINETIC_FRACTION, 5.0 / 9.0);
    }

    #[test]
    fn kappa_eq_falls_as_one_over_root_n() {
        // Large N: κ_eq → √(8/9N).
        let n = 1_000_000;
        assert!((kappa_eq(n) / (8.0 / (9.0 * n as f64)).sqrt() - 1.0).abs() < 1e-5);
        assert_eq!(kappa_eq(10), 0.08f64.sqrt());
    }
}
