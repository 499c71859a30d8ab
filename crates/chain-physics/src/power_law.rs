//! Power-law contacts: F = k δ^p for δ > 0, the law of which Hertz
//! ([`crate::hertz`]) is the case p = 3/2, k = (5/2) a.
//!
//! * the force is F = k δ^p ([`force`]) and the potential
//!   V = k δ^{p+1}/(p+1) ([`potential`]), both zero for δ ≤ 0: a
//!   compressive-only contact (p = 1 is a linear spring that does not
//!   pull);
//! * two bodies of reduced mass μ meeting at relative speed v compress to
//!   δ_max = (q μ v²/(2k))^{1/q}, q = p + 1 ([`max_overlap`]), from
//!   ½μv² = k δ_max^q/q;
//! * and part after t_c = 2 (δ_max/v) · (1/q) B(1/q, 1/2)
//!   ([`contact_time`]), from dδ/dt = v √(1 − (δ/δ_max)^q):
//!   t_c = 2 (δ_max/v) ∫₀¹ dx/√(1 − x^q), and the substitution u = x^q
//!   turns the integral into a Beta function. For p = 1 that is
//!   π √(μ/k), half the period of the spring; for p = 3/2 it is
//!   [`crate::hertz::CONTACT_TIME_FACTOR`] · δ_max/v.
//! * **Scaling.** Multiplying every velocity by s multiplies every overlap
//!   by s^{2/(p+1)} and every time by s^{(1−p)/(1+p)}
//!   ([`time_scale_exponent`]): the equations of motion m ẍ = k δ^p are
//!   invariant under x → λx, t → τt with λ = τ^{2/(1−p)}.
//!
//! ```
//! use chain_physics::power_law;
//! // A linear spring: half a period, whatever the impact speed.
//! let (mu, k) = (2.0f64, 8.0);
//! let half_period = std::f64::consts::PI * (mu / k).sqrt();
//! for v in [1e-4, 1e-2, 1.0] {
//!     let t = power_law::contact_time(1.0, mu, k, v);
//!     assert!((t / half_period - 1.0).abs() < 1e-14, "{t}");
//! }
//! ```

/// The exponent of the Hertz law, F = (5/2) a δ^{3/2}.
pub const HERTZ_EXPONENT: f64 = 1.5;

/// One contact's law, F = k δ^p: `exponent` p > 0 and `stiffness` k ≥ 0
/// (0 at a free end) in mg·mm^{1−p}·µs⁻² (1 N/m^p = 10^{−3(p+1)} of them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Law {
    /// p > 0.
    pub exponent: f64,
    /// k ≥ 0 in mg·mm^{1−p}·µs⁻².
    pub stiffness: f64,
}

impl Law {
    /// The Hertz contact of prefactor a: p = 3/2, k = (5/2) a.
    pub fn hertz(a: f64) -> Law {
        Law {
            exponent: HERTZ_EXPONENT,
            stiffness: crate::hertz::force_coefficient(a),
        }
    }

    /// True for p = 3/2.
    pub fn is_hertz(&self) -> bool {
        self.exponent == HERTZ_EXPONENT
    }

    /// The Hertz prefactor a = k/(5/2) of the same stiffness (what a Hertz
    /// engine integrates when p = 3/2; positive exactly when k is).
    pub fn hertz_prefactor(&self) -> f64 {
        self.stiffness / 2.5
    }

    /// F = k δ^p for δ > 0, else 0.
    #[inline]
    pub fn force(&self, delta: f64) -> f64 {
        force(self.exponent, self.stiffness, delta)
    }

    /// V = k δ^{p+1}/(p+1) for δ > 0, else 0.
    #[inline]
    pub fn potential(&self, delta: f64) -> f64 {
        potential(self.exponent, self.stiffness, delta)
    }
}

/// F = k δ^p for δ > 0, else 0 (also for a NaN δ).
#[inline]
pub fn force(p: f64, k: f64, delta: f64) -> f64 {
    if delta > 0.0 { k * delta.powf(p) } else { 0.0 }
}

/// V = k δ^{p+1}/(p+1) for δ > 0, else 0.
#[inline]
pub fn potential(p: f64, k: f64, delta: f64) -> f64 {
    if delta > 0.0 {
        k * delta.powf(p + 1.0) / (p + 1.0)
    } else {
        0.0
    }
}

/// The largest overlap of a two-body collision, mm:
/// δ_max = (q μ v²/(2k))^{1/q}, q = p + 1.
pub fn max_overlap(p: f64, reduced_mass_mg: f64, k: f64, v_mm_per_us: f64) -> f64 {
    let q = p + 1.0;
    (q * reduced_mass_mg * v_mm_per_us * v_mm_per_us / (2.0 * k)).powf(1.0 / q)
}

/// C(p) = (2/q) B(1/q, 1/2), q = p + 1, in t_c = C(p) · δ_max / v.
pub fn contact_time_factor(p: f64) -> f64 {
    let q = p + 1.0;
    2.0 / q * beta(1.0 / q, 0.5)
}

/// The duration of a two-body collision, µs: C(p) · δ_max / |v|.
pub fn contact_time(p: f64, reduced_mass_mg: f64, k: f64, v_mm_per_us: f64) -> f64 {
    contact_time_factor(p) * max_overlap(p, reduced_mass_mg, k, v_mm_per_us) / v_mm_per_us.abs()
}

/// The exponent e of the time scale s^e when every velocity is scaled by
/// s: (1 − p)/(1 + p) (−1/5 for Hertz, 0 for a linear spring).
pub fn time_scale_exponent(p: f64) -> f64 {
    (1.0 - p) / (1.0 + p)
}

/// B(a, b) = Γ(a)Γ(b)/Γ(a + b) for a, b > 0.
pub fn beta(a: f64, b: f64) -> f64 {
    (ln_gamma(a) + ln_gamma(b) - ln_gamma(a + b)).exp()
}

/// ln Γ(x) for x > 0: Lanczos (g = 7, 9 terms), about 1e-15 relative,
/// with the reflection formula below 1/2.
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut sum = C[0];
    for (i, c) in C.iter().enumerate().skip(1) {
        sum += c / (x + i as f64);
    }
    let t = x + G + 0.5;
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + sum.ln()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hertz;

    /// 2 ∫₀¹ dx/√(1 − x^q) by Simpson in u with x = 1 − u² (smooth).
    fn contact_integral(q: f64) -> f64 {
        let g = |u: f64| {
            if u == 0.0 {
                return 2.0 / q.sqrt();
            }
            let x: f64 = 1.0 - u * u;
            2.0 * u / (1.0 - x.powf(q)).sqrt()
        };
        let n = 20_000;
        let h = 1.0 / n as f64;
        let mut sum = g(0.0) + g(1.0);
        for i in 1..n {
            sum += if i % 2 == 1 { 4.0 } else { 2.0 } * g(i as f64 * h);
        }
        2.0 * sum * h / 3.0
    }

    #[test]
    fn the_beta_form_is_the_collision_integral() {
        for p in [1.0, 1.5, 2.5, 4.0] {
            let closed = contact_time_factor(p);
            let numeric = contact_integral(p + 1.0);
            assert!(
                (closed / numeric - 1.0).abs() < 1e-10,
                "p = {p}: {closed} vs {numeric}"
            );
        }
        assert!((contact_time_factor(1.0) - std::f64::consts::PI).abs() < 1e-14);
        assert!((contact_time_factor(1.5) / hertz::CONTACT_TIME_FACTOR - 1.0).abs() < 1e-14);
    }

    #[test]
    fn hertz_is_the_case_three_halves() {
        let (a, mu, v) = (0.37, 2.5, 3e-3);
        let k = hertz::force_coefficient(a);
        for d in [1e-9, 1e-4, 0.3] {
            assert!((force(1.5, k, d) / hertz::force(a, d) - 1.0).abs() < 1e-14);
            assert!((potential(1.5, k, d) / hertz::potential(a, d) - 1.0).abs() < 1e-14);
        }
        assert!((max_overlap(1.5, mu, k, v) / hertz::max_overlap(mu, a, v) - 1.0).abs() < 1e-14);
        assert!((contact_time(1.5, mu, k, v) / hertz::contact_time(mu, a, v) - 1.0).abs() < 1e-13);
        assert_eq!(force(2.0, k, -1e-3), 0.0);
        assert_eq!(force(2.0, k, f64::NAN), 0.0);
    }

    #[test]
    fn gamma_at_known_points() {
        let pi = std::f64::consts::PI;
        assert!((ln_gamma(0.5) - pi.sqrt().ln()).abs() < 1e-14);
        assert!(ln_gamma(1.0).abs() < 1e-14 && ln_gamma(2.0).abs() < 1e-14);
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-13);
        assert!((ln_gamma(0.1) - 9.513_507_698_668_732f64.ln()).abs() < 1e-13);
    }

    #[test]
    fn times_scale_with_the_speed_as_the_exponent_says() {
        let (mu, k) = (3.0, 5.0);
        for p in [1.0, 1.5, 2.5, 4.0] {
            let (t1, t2) = (contact_time(p, mu, k, 1e-3), contact_time(p, mu, k, 4e-3));
            let expected = 4f64.powf(time_scale_exponent(p));
            assert!((t2 / t1 / expected - 1.0).abs() < 1e-13, "p = {p}");
        }
    }
}
