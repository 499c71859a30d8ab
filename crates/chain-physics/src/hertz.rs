//! The Hertz contact law between two elastic spheres, or a sphere and a
//! flat wall, as the toolkit uses it (Eq. (1) of the paper).
//!
//! Positions are displacements from the barely-touching rest positions, a
//! wall has displacement 0, and contact k joins body k (on its left) and
//! body k + 1. Then
//!
//! * the overlap is δ = x_left − x_right ([`overlap`]);
//! * the potential is V = a δ^{5/2} for δ > 0 and nothing otherwise
//!   ([`potential`]);
//! * the compressive force is F = dV/dδ = (5/2) a δ^{3/2} ([`force`]); it
//!   pushes the left body left and the right body right;
//! * the prefactor is a = 2/(5D) · √R_eff with D of Eq. (2)
//!   ([`prefactor`], [`crate::elastic::contact_d`]) and
//!   R_eff = R_i R_j/(R_i + R_j), or R against a wall (R → ∞ for the wall)
//!   ([`effective_radius`], [`effective_radius_on_wall`]).
//!
//! Two bodies of reduced mass μ ([`reduced_mass`], [`reduced_mass_on_wall`])
//! meeting at relative speed v compress to the largest overlap given by
//! ½μv² = a δ_max^{5/2} ([`max_overlap`]) and part after
//! t_c = C · δ_max / v ([`contact_time`]) with their relative velocity
//! reversed, where C = 2 ∫₀¹ dx/√(1 − x^{5/2}) = (4/5)Γ(2/5)Γ(1/2)/Γ(9/10)
//! ([`CONTACT_TIME_FACTOR`]).
//!
//! In the sphere-on-flat notation F = k δ^{3/2}, k = √R/D_w, a = (2/5)k and
//! δ_max = (5mv²/(4k))^{2/5}: the same formulas.
//!
//! The functions spell out the floating-point expression every kernel of
//! the toolkit uses (δ·√δ, then the coefficient), so that a scalar
//! reference and a vector kernel agree to the last bit.
//!
//! ```
//! use chain_physics::hertz;
//!
//! // A steel sphere (R = 6 mm) on a steel one: R_eff = 3 mm, D = 0.0071.
//! let a = hertz::prefactor(0.0071, hertz::effective_radius(6.0, 6.0));
//! let delta = 1e-3;
//! assert!((hertz::potential(a, delta) / (a * delta.powf(2.5)) - 1.0).abs() < 1e-15);
//! assert!((hertz::force(a, delta) - 2.5 * a * delta.powf(1.5)).abs() < 1e-15);
//! assert_eq!(hertz::force(a, -delta), 0.0); // apart: no force
//! ```

/// C in t_c = C · δ_max / v.
pub const CONTACT_TIME_FACTOR: f64 = 2.943_275_184_324_704_7;

/// The overlap δ = x_left − x_right of a contact (a wall has x = 0);
/// positive means compressed.
#[inline(always)]
pub fn overlap(x_left: f64, x_right: f64) -> f64 {
    x_left - x_right
}

/// V = a δ^{5/2} for δ > 0, else 0 (also for a NaN δ). Branch-free, so
/// that loops over contacts vectorise.
#[inline(always)]
pub fn potential(a: f64, delta: f64) -> f64 {
    let d = delta.max(0.0);
    a * d * d * d.sqrt()
}

/// The coefficient c = (5/2) a of the force c δ^{3/2}.
#[inline(always)]
pub fn force_coefficient(a: f64) -> f64 {
    2.5 * a
}

/// c · δ^{3/2} for a closed contact (δ ≥ 0), computed as c·(δ·√δ): the
/// kernels' expression.
#[inline(always)]
pub fn closed_force(c: f64, delta: f64) -> f64 {
    c * (delta * delta.sqrt())
}

/// The magnitude of the compressive force, (5/2) a δ^{3/2} for δ > 0, else 0.
#[inline(always)]
pub fn force(a: f64, delta: f64) -> f64 {
    closed_force(force_coefficient(a), delta.max(0.0))
}

/// a = 2/(5D) · √R_eff, Eq. (1), in mg mm^{-1/2} µs⁻² for D in mm µs² mg⁻¹.
#[inline]
pub fn prefactor(d: f64, radius_eff_mm: f64) -> f64 {
    2.0 / (5.0 * d) * radius_eff_mm.sqrt()
}

/// R_eff = R₁R₂/(R₁ + R₂) of two spheres.
#[inline]
pub fn effective_radius(r1_mm: f64, r2_mm: f64) -> f64 {
    r1_mm * r2_mm / (r1_mm + r2_mm)
}

/// R_eff of a sphere of radius R on a flat wall: the limit R₂ → ∞, R.
#[inline]
pub fn effective_radius_on_wall(r_mm: f64) -> f64 {
    r_mm
}

/// μ = m₁m₂/(m₁ + m₂) of two grains.
#[inline]
pub fn reduced_mass(m1_mg: f64, m2_mg: f64) -> f64 {
    m1_mg * m2_mg / (m1_mg + m2_mg)
}

/// μ of a grain against a fixed wall (infinitely heavy): its own mass.
#[inline]
pub fn reduced_mass_on_wall(m_mg: f64) -> f64 {
    m_mg
}

/// The largest overlap of a two-body collision, mm: ½μv² = a δ_max^{5/2}.
pub fn max_overlap(reduced_mass_mg: f64, a: f64, v_mm_per_us: f64) -> f64 {
    (0.5 * reduced_mass_mg * v_mm_per_us * v_mm_per_us / a).powf(0.4)
}

/// The duration of a two-body collision, µs: t_c = C · δ_max / |v|.
pub fn contact_time(reduced_mass_mg: f64, a: f64, v_mm_per_us: f64) -> f64 {
    CONTACT_TIME_FACTOR * max_overlap(reduced_mass_mg, a, v_mm_per_us) / v_mm_per_us.abs()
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
    }

    /// The force is minus the derivative of the potential (central
    /// differences), so the law conserves energy.
    #[test]
    fn force_is_the_derivative_of_the_potential() {
        let a = 0.37;
        for &d in &[1e-6, 3e-4, 2e-2, 0.7] {
            let h = 1e-6 * d;
            let dv = (potential(a, d + h) - potential(a, d - h)) / (2.0 * h);
            assert!((dv / force(a, d) - 1.0).abs() < 1e-8, "δ = {d}");
        }
        assert_eq!(potential(a, -1.0), 0.0);
        assert_eq!(potential(a, f64::NAN), 0.0);
        assert_eq!(force(a, -1.0), 0.0);
    }

    /// The exact scaling symmetry of the law: δ → λδ multiplies V by
    /// λ^{5/2}, exactly for λ = 4 (a power of two with an exact root).
    #[test]
    fn scaling_by_powers_of_four_is_exact() {
        let a = 1.234_567;
        for &d in &[1e-5, 0.003_21, 0.5] {
            assert_eq!(potential(a, 4.0 * d), 32.0 * potential(a, d));
            assert_eq!(force(a, 4.0 * d), 8.0 * force(a, d));
        }
    }

    /// Energy conservation at the deepest point: ½μv² = a δ_max^{5/2}.
    #[test]
    fn max_overlap_stores_the_kinetic_energy() {
        let (mu, a, v) = (3.5, 0.8, 2e-4);
        let d = max_overlap(mu, a, v);
        assert!((potential(a, d) / (0.5 * mu * v * v) - 1.0).abs() < 1e-14);
        assert!((contact_time(mu, a, -v) - CONTACT_TIME_FACTOR * d / v).abs() < 1e-12);
    }

    #[test]
    fn wall_limits() {
        assert_eq!(effective_radius(6.0, 6.0), 3.0);
        assert_eq!(effective_radius_on_wall(6.0), 6.0);
        assert_eq!(reduced_mass(2.0, 2.0), 1.0);
        assert_eq!(reduced_mass_on_wall(2.0), 2.0);
        // R₂ → ∞ approaches the wall value.
        assert!((effective_radius(6.0, 1e15) - 6.0).abs() < 1e-12);
    }
}
