//! Exact results for one Hertz contact, used to choose time steps and to
//! test the integrator.
//!
//! Two bodies with reduced mass μ meet at relative speed v. With the
//! potential V = a δ^{5/2}, energy conservation ½μv² = a δ_max^{5/2} gives
//! the largest overlap, and the contact lasts
//! t_c = 2 ∫₀^{δ_max} dδ / √(v² − 2aδ^{5/2}/μ) = C · δ_max / v,
//! with C = 2 ∫₀¹ dx/√(1 − x^{5/2}) = (4/5)·Γ(2/5)Γ(1/2)/Γ(9/10) = 2.94327518…
//! The bodies separate with their relative speed reversed.
//!
//! In the sphere-on-flat notation F = k δ^{3/2}, k = √R/D_w, a = (2/5)k,
//! and δ_max = (5mv²/(4k))^{2/5}: the same formula.

/// C in t_c = C · δ_max / v.
pub const CONTACT_TIME_FACTOR: f64 = 2.943_275_184_324_704_7;

/// The largest overlap, mm.
pub fn max_overlap(reduced_mass_mg: f64, a: f64, v_mm_per_us: f64) -> f64 {
    (0.5 * reduced_mass_mg * v_mm_per_us * v_mm_per_us / a).powf(0.4)
}

/// The duration of the contact, µs.
pub fn contact_time(reduced_mass_mg: f64, a: f64, v_mm_per_us: f64) -> f64 {
    CONTACT_TIME_FACTOR * max_overlap(reduced_mass_mg, a, v_mm_per_us) / v_mm_per_us.abs()
}

/// a = 2/(5D) · √r_eff, Eq. (1).
pub fn prefactor(d: f64, radius_eff_mm: f64) -> f64 {
    2.0 / (5.0 * d) * radius_eff_mm.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The constant from a direct quadrature of 2∫₀¹ (1 − x^{5/2})^{-1/2} dx,
    /// substituting x = 1 − u² to remove the end-point singularity.
    #[test]
    fn contact_time_factor_by_quadrature() {
        let n = 200_000;
        let h = 1.0 / n as f64;
        let mut sum = 0.0;
        for i in 0..n {
            let u = (i as f64 + 0.5) * h;
            let x: f64 = 1.0 - u * u;
            // dx = 2u du; 1 − x^{5/2} ~ (5/2)u² near u = 0.
            sum += 2.0 * u / (1.0 - x.powf(2.5)).sqrt() * h;
        }
        assert!(
            (2.0 * sum - CONTACT_TIME_FACTOR).abs() < 1e-7,
            "{}",
            2.0 * sum
        );
        // The rounded value.
        assert!((CONTACT_TIME_FACTOR - 2.94328).abs() < 1e-5);
    }
}
