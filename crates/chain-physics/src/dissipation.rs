//! Dissipation on a contact: a damping force beside the elastic law
//! F_el = k δ^p ([`crate::power_law`]), and the two-body restitution it
//! gives.
//!
//! * **Models** ([`Model`]): `viscous`, F_d = γ δ̇ (γ in mg/µs), and
//!   `viscoelastic`, F_d = γ δ^{1/2} δ̇ (γ in mg·mm^{−1/2}/µs; for Hertz
//!   contacts the Kuwabara–Kono form). δ̇ > 0 while the bodies approach,
//!   so F_d adds to the repulsion on the way in and subtracts on the way
//!   out.
//! * **Clamp** ([`Damping::clamp`]): by default the contact force
//!   F = F_el + F_d is never attractive, F = max(0, F_el + F_d), as
//!   LAMMPS's `limit_damping`; unclamped, a receding contact may pull
//!   until δ returns to 0.
//! * **Power.** The contact force does work −F δ̇ on the relative motion;
//!   −F_el δ̇ is −dV/dt, and the rest, F_d,eff δ̇ with F_d,eff = F − F_el
//!   (the clamp included), is the power dissipated, never negative:
//!   γ δ̇² (times δ^{1/2}) unclamped, and −F_el δ̇ ≥ 0 while the clamp
//!   holds (only on the way out, δ̇ < 0).
//! * **Restitution of a linear spring** (p = 1, viscous, unclamped): the
//!   relative motion μ δ̈ = −k δ − γ δ̇ is a damped oscillator with
//!   ζ = γ/(2√(kμ)); the bodies part when δ returns to 0, after half a
//!   damped period, with e = exp(−πζ/√(1 − ζ²)) whatever the impact speed
//!   ([`linear_restitution`], and its inverse [`linear_gamma`]).
//! * **Any other law** ([`restitution`]): the two-body collision
//!   integrated numerically (RK4, [`RESTITUTION_STEPS`] steps per contact
//!   time); e then depends on the impact speed, except for the linear
//!   spring. For Hertz with viscoelastic damping 1 − e ∝ v^{1/5} at small
//!   damping (Ramírez, Pöschel, Brilliantov and Schwager, PRE 60, 4465,
//!   1999). [`gamma_for_restitution`] inverts it at a stated speed.
//!
//! ```
//! use chain_physics::dissipation::{self, Damping, Model};
//! // A linear spring (k = 4, μ = 1) with γ for e = 0.8: exactly 0.8 back.
//! let gamma = dissipation::linear_gamma(4.0, 1.0, 0.8);
//! assert!((dissipation::linear_restitution(4.0, 1.0, gamma) - 0.8).abs() < 1e-15);
//! // The same collision integrated numerically agrees.
//! let d = Damping { model: Model::Viscous, gamma, clamp: false };
//! let e = dissipation::restitution(1.0, 4.0, d, 1.0, 0.5);
//! assert!((e - 0.8).abs() < 1e-7, "{e}");
//! ```

use std::f64::consts::PI;

use crate::power_law;

/// How the damping force depends on the overlap and its rate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Model {
    /// F_d = γ δ̇.
    Viscous,
    /// F_d = γ δ^{1/2} δ̇.
    Viscoelastic,
}

impl Model {
    /// `viscous` or `viscoelastic`, as configs and records name it.
    pub fn name(self) -> &'static str {
        match self {
            Model::Viscous => "viscous",
            Model::Viscoelastic => "viscoelastic",
        }
    }

    /// The model a config or record names.
    pub fn from_name(name: &str) -> Option<Model> {
        match name {
            "viscous" => Some(Model::Viscous),
            "viscoelastic" => Some(Model::Viscoelastic),
            _ => None,
        }
    }
}

/// One contact's damping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Damping {
    /// How the force depends on the overlap and its rate.
    pub model: Model,
    /// γ ≥ 0: mg/µs (viscous) or mg·mm^{−1/2}/µs (viscoelastic).
    pub gamma: f64,
    /// Whether the total force is clamped at zero (never attractive).
    pub clamp: bool,
}

impl Damping {
    /// F_d for overlap `delta` > 0 closing at `rate` = δ̇.
    #[inline]
    pub fn force(&self, delta: f64, rate: f64) -> f64 {
        match self.model {
            Model::Viscous => self.gamma * rate,
            Model::Viscoelastic => self.gamma * delta.sqrt() * rate,
        }
    }

    /// The whole contact force for elastic force `elastic` (k δ^p, 0 when
    /// open) at overlap `delta` and rate `rate`: F_el + F_d while the
    /// contact is closed (δ > 0), clamped at 0 when [`Damping::clamp`];
    /// 0 when open.
    #[inline]
    pub fn total(&self, elastic: f64, delta: f64, rate: f64) -> f64 {
        if delta <= 0.0 {
            return 0.0;
        }
        let f = elastic + self.force(delta, rate);
        if self.clamp { f.max(0.0) } else { f }
    }
}

/// e = exp(−πζ/√(1 − ζ²)), ζ = γ/(2√(kμ)), of a linear spring with
/// viscous damping, unclamped; 0 at or past critical damping (ζ ≥ 1: the
/// bodies never part at a positive speed).
pub fn linear_restitution(k: f64, reduced_mass_mg: f64, gamma: f64) -> f64 {
    let zeta = gamma / (2.0 * (k * reduced_mass_mg).sqrt());
    if zeta >= 1.0 {
        return 0.0;
    }
    (-PI * zeta / (1.0 - zeta * zeta).sqrt()).exp()
}

/// The γ of [`linear_restitution`] for restitution `e` in (0, 1]:
/// ζ = −ln e / √(π² + ln² e), γ = 2ζ√(kμ).
pub fn linear_gamma(k: f64, reduced_mass_mg: f64, e: f64) -> f64 {
    let l = e.ln();
    let zeta = -l / (PI * PI + l * l).sqrt();
    2.0 * zeta * (k * reduced_mass_mg).sqrt()
}

/// RK4 steps per undamped two-body contact time in [`restitution`].
pub const RESTITUTION_STEPS: usize = 20_000;

/// The restitution e = (parting speed)/(impact speed) of two bodies of
/// reduced mass μ meeting at `v` > 0 on the law F = k δ^p with `damping`:
/// μ δ̈ = −F(δ, δ̇) from δ = 0, δ̇ = v, integrated by RK4 with
/// [`RESTITUTION_STEPS`] steps per undamped contact time, until δ returns
/// to 0 or (clamped) the force returns to 0, after which the bodies fly
/// apart at the speed they have. The last step is taken again in 1024
/// parts and the end interpolated linearly within the last of them.
pub fn restitution(p: f64, k: f64, damping: Damping, reduced_mass_mg: f64, v: f64) -> f64 {
    let t_c = power_law::contact_time(p, reduced_mass_mg, k, v);
    let h = t_c / RESTITUTION_STEPS as f64;
    // The contact acts from δ = 0 on while the bodies approach: the
    // viscous force is γv at once.
    let accel = |d: f64, r: f64| -> f64 {
        if d < 0.0 || (d == 0.0 && r <= 0.0) {
            return 0.0;
        }
        let f = power_law::force(p, k, d) + damping.force(d, r);
        -(if damping.clamp { f.max(0.0) } else { f }) / reduced_mass_mg
    };
    let step = |d: f64, r: f64, h: f64| -> (f64, f64) {
        let (k1d, k1r) = (r, accel(d, r));
        let (k2d, k2r) = (
            r + 0.5 * h * k1r,
            accel(d + 0.5 * h * k1d, r + 0.5 * h * k1r),
        );
        let (k3d, k3r) = (
            r + 0.5 * h * k2r,
            accel(d + 0.5 * h * k2d, r + 0.5 * h * k2r),
        );
        let (k4d, k4r) = (r + h * k3r, accel(d + h * k3d, r + h * k3r));
        (
            d + h / 6.0 * (k1d + 2.0 * k2d + 2.0 * k3d + k4d),
            r + h / 6.0 * (k1r + 2.0 * k2r + 2.0 * k3r + k4r),
        )
    };
    // The collision has ended at (d, r): δ back to 0, or (clamped) the
    // force back to 0 on the way out.
    let ended = |d: f64, r: f64| {
        d <= 0.0
            || (damping.clamp && r < 0.0 && power_law::force(p, k, d) + damping.force(d, r) <= 0.0)
    };
    let (mut d, mut r) = (0.0f64, v);
    // Overdamped collisions end within a few contact times or never part
    // (e = 0 then).
    for _ in 0..(50 * RESTITUTION_STEPS) {
        let (nd, nr) = step(d, r, h);
        if ended(nd, nr) {
            // The step that ends it again in 1024 parts (the force is not
            // smooth where the contact opens), the last one interpolated.
            let sub = h / 1024.0;
            for _ in 0..1024 {
                let (sd, sr) = step(d, r, sub);
                if sd <= 0.0 {
                    let s = d / (d - sd);
                    return -(r + s * (sr - r)) / v;
                }
                if ended(sd, sr) {
                    return -sr / v;
                }
                (d, r) = (sd, sr);
            }
            return -r / v;
        }
        (d, r) = (nd, nr);
    }
    0.0
}

/// The γ for which [`restitution`] at impact speed `v` is `e` in (0, 1):
/// [`linear_gamma`] for a linear spring unclamped (exact), otherwise
/// bisection on γ (e falls monotonically as γ grows) to a relative 1e-12.
/// `None` when no γ reaches e (a clamped contact's e has a floor).
pub fn gamma_for_restitution(
    p: f64,
    k: f64,
    model: Model,
    clamp: bool,
    reduced_mass_mg: f64,
    v: f64,
    e: f64,
) -> Option<f64> {
    if e >= 1.0 {
        return Some(0.0);
    }
    if p == 1.0 && model == Model::Viscous && !clamp {
        return Some(linear_gamma(k, reduced_mass_mg, e));
    }
    let e_of = |gamma: f64| {
        restitution(
            p,
            k,
            Damping {
                model,
                gamma,
                clamp,
            },
            reduced_mass_mg,
            v,
        )
    };
    // A first bracket from the linear spring of the same contact time.
    let t_c = power_law::contact_time(p, reduced_mass_mg, k, v);
    let k_lin = reduced_mass_mg * (PI / t_c).powi(2);
    let mut hi = linear_gamma(k_lin, reduced_mass_mg, e);
    if model == Model::Viscoelastic {
        hi /= power_law::max_overlap(p, reduced_mass_mg, k, v).sqrt();
    }
    let mut lo = 0.0;
    let mut grown = 0;
    while e_of(hi) > e {
        lo = hi;
        hi *= 2.0;
        grown += 1;
        if grown > 60 {
            return None;
        }
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if e_of(mid) > e {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * hi {
            break;
        }
    }
    let gamma = 0.5 * (lo + hi);
    ((e_of(gamma) - e).abs() < 1e-6).then_some(gamma)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_linear_formula_inverts_and_matches_the_integration() {
        for e in [0.1, 0.5, 0.9, 0.999] {
            let g = linear_gamma(3.0, 2.0, e);
            assert!((linear_restitution(3.0, 2.0, g) - e).abs() < 1e-14);
            let d = Damping {
                model: Model::Viscous,
                gamma: g,
                clamp: false,
            };
            // The unclamped force jumps to 0 where the contact opens, which
            // the last substep resolves to first order: 2.7e-8 of e at
            // e = 0.1 (ζ = 0.59), less for weaker damping.
            for v in [1e-3, 1.0] {
                let got = restitution(1.0, 3.0, d, 2.0, v);
                assert!((got / e - 1.0).abs() < 1e-7, "e {e} v {v}: {got}");
            }
        }
        assert_eq!(linear_restitution(1.0, 1.0, 2.0), 0.0);
    }

    #[test]
    fn an_undamped_collision_returns_its_speed() {
        let d = Damping {
            model: Model::Viscous,
            gamma: 0.0,
            clamp: true,
        };
        for p in [1.0, 1.5, 2.5, 4.0] {
            let e = restitution(p, 2.0, d, 1.5, 0.3);
            assert!((e - 1.0).abs() < 1e-9, "p {p}: {e}");
        }
    }

    #[test]
    fn bisection_finds_gamma_for_clamped_and_nonlinear_contacts() {
        for (p, model, clamp) in [
            (1.5, Model::Viscous, true),
            (1.5, Model::Viscoelastic, true),
            (1.0, Model::Viscous, true),
            (2.5, Model::Viscous, false),
        ] {
            let g = gamma_for_restitution(p, 5.0, model, clamp, 1.0, 0.2, 0.7).unwrap();
            let d = Damping {
                model,
                gamma: g,
                clamp,
            };
            let e = restitution(p, 5.0, d, 1.0, 0.2);
            assert!((e - 0.7).abs() < 1e-9, "p {p} {model:?}: {e}");
        }
    }

    #[test]
    fn the_clamp_never_pulls() {
        let d = Damping {
            model: Model::Viscous,
            gamma: 10.0,
            clamp: true,
        };
        assert_eq!(d.total(1.0, 0.1, -1.0), 0.0);
        assert_eq!(d.total(1.0, -0.1, 1.0), 0.0);
        let free = Damping { clamp: false, ..d };
        assert_eq!(free.total(1.0, 0.1, -1.0), -9.0);
    }
}
