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

/// W(f) = 2 ∫_f^1 dx/√(1 − x^{5/2}) for f in [0, 1): the time a two-body
/// collision spends with δ ≥ f·δ_max, in units of δ_max/|v| (energy
/// conservation: dδ/dt = v √(1 − (δ/δ_max)^{5/2})). W(0) is
/// [`CONTACT_TIME_FACTOR`]; W(1/2) ≈ 1.914, so the overlap's full width at
/// half maximum is about 65 % of t_c. Composite Simpson in u with
/// x = 1 − u² (a smooth integrand), 4096 intervals: 1e-10 relative.
pub fn width_factor(fraction: f64) -> f64 {
    let f = fraction.clamp(0.0, 1.0);
    let top = (1.0 - f).sqrt();
    if top == 0.0 {
        return 0.0;
    }
    let g = |u: f64| {
        if u == 0.0 {
            // lim 2u/√(1 − (1 − u²)^{5/2}) = 2/√(5/2).
            return 2.0 / 2.5f64.sqrt();
        }
        let x = 1.0 - u * u;
        2.0 * u / (1.0 - x * x * x.sqrt()).sqrt()
    };
    let n = 4096;
    let h = top / n as f64;
    let mut sum = g(0.0) + g(top);
    for i in 1..n {
        sum += if i % 2 == 1 { 4.0 } else { 2.0 } * g(i as f64 * h);
    }
    2.0 * sum * h / 3.0
}

/// How long a two-body collision keeps δ ≥ `fraction`·δ_max, µs:
/// W(f)·δ_max/|v| ([`width_factor`]); `fraction` = 0 gives [`contact_time`].
pub fn overlap_width(reduced_mass_mg: f64, a: f64, v_mm_per_us: f64, fraction: f64) -> f64 {
    width_factor(fraction) * max_overlap(reduced_mass_mg, a, v_mm_per_us) / v_mm_per_us.abs()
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

    /// The two-body contact time and impulse of a grain bouncing off a Hertz
    /// wall, against a direct numerical integration of m δ'' = −(5/2) a δ^{3/2}
    /// from δ = 0, δ' = v (RK4, the exit located by cubic Hermite
    /// interpolation): t_c to 1e-6 relative, the exit speed v (so the
    /// impulse ∫F dt = 2mv) to 1e-9. Cases: unit values and a steel grain
    /// (R = 6 mm) on a D_w = 19 wall at the kick speed (the paper's soft wall).
    #[test]
    fn wall_contact_time_and_impulse_by_integration() {
        let steel_mass = 7.82 * 4.0 / 3.0 * std::f64::consts::PI * 216.0;
        let cases = [
            (1.0, 1.0, 1.0),
            (
                steel_mass,
                prefactor(19.0, effective_radius_on_wall(6.0)),
                9.899e-5,
            ),
        ];
        for (m, a, v) in cases {
            let tc = contact_time(reduced_mass_on_wall(m), a, v);
            let acc = |d: f64| -force(a, d) / m;
            let h = tc / 200_000.0;
            let (mut t, mut d, mut u) = (0.0f64, 0.0f64, v);
            let mut impulse = 0.0;
            // Where δ crosses δ_max/2 going up and down (linear between
            // steps: the step is 1/200 000 of t_c).
            let half = 0.5 * max_overlap(m, a, v);
            let mut above: Option<f64> = None;
            let mut width = None;
            loop {
                // RK4 on (δ, δ').
                let (k1d, k1u) = (u, acc(d));
                let (k2d, k2u) = (u + 0.5 * h * k1u, acc(d + 0.5 * h * k1d));
                let (k3d, k3u) = (u + 0.5 * h * k2u, acc(d + 0.5 * h * k2d));
                let (k4d, k4u) = (u + h * k3u, acc(d + h * k3d));
                let dn = d + h / 6.0 * (k1d + 2.0 * k2d + 2.0 * k3d + k4d);
                let un = u + h / 6.0 * (k1u + 2.0 * k2u + 2.0 * k3u + k4u);
                impulse += h / 6.0 * (k1u + 2.0 * k2u + 2.0 * k3u + k4u) * -m;
                let cross = t + h * (half - d) / (dn - d);
                if d < half && dn >= half {
                    above = Some(cross);
                } else if d >= half && dn < half {
                    width = above.map(|t0| cross - t0);
                }
                if dn <= 0.0 && t > 0.5 * tc {
                    // The exit: the root of the cubic Hermite between steps.
                    let p = |s: f64| {
                        let (s2, s3) = (s * s, s * s * s);
                        (2.0 * s3 - 3.0 * s2 + 1.0) * d
                            + (s3 - 2.0 * s2 + s) * h * u
                            + (-2.0 * s3 + 3.0 * s2) * dn
                            + (s3 - s2) * h * un
                    };
                    let (mut lo, mut hi) = (0.0, 1.0);
                    for _ in 0..60 {
                        let mid = 0.5 * (lo + hi);
                        if p(mid) > 0.0 { lo = mid } else { hi = mid }
                    }
                    let t_exit = t + lo * h;
                    assert!(
                        (t_exit / tc - 1.0).abs() < 1e-6,
                        "m = {m}: integrated {t_exit}, analytic {tc}"
                    );
                    assert!((un / -v - 1.0).abs() < 1e-9, "exit speed {un}, in {v}");
                    // The impulse of the wall (−m Δδ' summed): 2mv.
                    assert!((impulse / (2.0 * m * v) - 1.0).abs() < 1e-9, "{impulse}");
                    let w = width.expect("crossed half the peak twice");
                    let want = overlap_width(m, a, v, 0.5);
                    assert!((w / want - 1.0).abs() < 1e-6, "width {w}, analytic {want}");
                    break;
                }
                (t, d, u) = (t + h, dn, un);
                assert!(t < 2.0 * tc, "no exit");
            }
        }
        // The steel grain on the D_w = 19 wall at v0: about 1.6 ms.
        let a = prefactor(19.0, effective_radius_on_wall(6.0));
        let tc = contact_time(steel_mass, a, 9.899e-5);
        assert!((tc - 1600.0).abs() < 20.0, "{tc}");
    }

    #[test]
    fn width_factor_limits() {
        assert!((width_factor(0.0) / CONTACT_TIME_FACTOR - 1.0).abs() < 1e-9);
        assert_eq!(width_factor(1.0), 0.0);
        let w = width_factor(0.5);
        assert!(w > 1.9 && w < 1.93, "{w}");
        assert!(
            (overlap_width(2.0, 3.0, -0.5, 0.0) / contact_time(2.0, 3.0, 0.5) - 1.0).abs() < 1e-9
        );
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
