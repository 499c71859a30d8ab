//! Eq. (2) of the paper: the prefactor D of a contact from the elastic
//! constants of the two bodies, and the exact clock scaling of homogeneous
//! chains that follows from it.
//!
//! D = ¾ [(1 − σ₁²)/Y₁ + (1 − σ₂²)/Y₂] in mm µs² mg⁻¹ for Y in GPa
//! (1 GPa = 1 mg mm⁻¹ µs⁻²). A wall of a material enters with its own Y and
//! σ; only its radius is infinite ([`crate::hertz::effective_radius_on_wall`]).
//!
//! **Clock scaling.** In a homogeneous chain (grains and walls of one
//! material, one radius R) kicked with v₀, m ẍ = (5/2) a δ^{3/2} with
//! m ∝ ρR³ and a ∝ √R/D has one time scale T, fixed by m v₀/T ∝ a (v₀T)^{3/2}:
//! T ∝ (ρD)^{2/5} at fixed R and v₀. Two such chains of different
//! materials are exact time-rescalings of each other by the
//! [`clock_factor`] (ρD/ρD_ref)^{2/5}.
//!
//! ```
//! use chain_physics::elastic::{compliance, contact_d, rho_d, clock_factor};
//!
//! // Stainless steel: Y = 193 GPa, σ = 0.305, ρ = 7.82 mg/mm³.
//! let c = compliance(193.0, 0.305);
//! let d = contact_d(c, c);
//! assert!((d - 0.0071).abs() < 1e-4);          // the paper's D_g
//! assert!((rho_d(7.82, d) - 0.0551).abs() < 1e-4); // Table I's ρD
//! assert_eq!(clock_factor(0.0551, 0.0551), 1.0);
//! ```

/// (1 − σ²)/Y: one body's half of the bracket in Eq. (2), mm µs² mg⁻¹.
#[inline]
pub fn compliance(youngs_gpa: f64, poisson: f64) -> f64 {
    (1.0 - poisson * poisson) / youngs_gpa
}

/// D = ¾ (c₁ + c₂), Eq. (2), from the two bodies' [`compliance`]s.
#[inline]
pub fn contact_d(compliance_1: f64, compliance_2: f64) -> f64 {
    0.75 * (compliance_1 + compliance_2)
}

/// ρD, (mm/µs)⁻²: the material constant that sets the clock.
#[inline]
pub fn rho_d(density_mg_per_mm3: f64, d: f64) -> f64 {
    density_mg_per_mm3 * d
}

/// The exponent of the clock scaling, T ∝ (ρD)^{2/5}.
pub const CLOCK_EXPONENT: f64 = 0.4;

/// (ρD/ρD_ref)^{2/5}: how much slower a homogeneous chain of ρD runs than
/// one of ρD_ref at the same kick and radius.
#[inline]
pub fn clock_factor(rho_d: f64, rho_d_ref: f64) -> f64 {
    (rho_d / rho_d_ref).powf(CLOCK_EXPONENT)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hertz;

    /// The clock factor is the time scale of the equations of motion: a
    /// two-body contact time at fixed v₀ and R scales with it exactly.
    #[test]
    fn clock_factor_scales_the_contact_time() {
        let (r, v) = (6.0, 9.899e-5);
        let contact = |density: f64, youngs: f64, poisson: f64| {
            let c = compliance(youngs, poisson);
            let d = contact_d(c, c);
            let m = density * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
            let a = hertz::prefactor(d, hertz::effective_radius(r, r));
            (
                hertz::contact_time(hertz::reduced_mass(m, m), a, v),
                rho_d(density, d),
            )
        };
        let (t_steel, rd_steel) = contact(7.82, 193.0, 0.305);
        let (t_ptfe, rd_ptfe) = contact(2.2, 0.5, 0.46);
        let f = clock_factor(rd_ptfe, rd_steel);
        assert!((t_ptfe / t_steel / f - 1.0).abs() < 1e-12, "{f}");
    }
}
