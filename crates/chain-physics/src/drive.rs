//! Prescribed motion of a wall or a grain: a drive sets its target's
//! position and velocity as functions of the time τ since the drive
//! started, and the rest of the chain answers. TaperChain's sine, cosine
//! and polynomial motions, a constant-velocity piston, and a frozen grain
//! (held where it is, then released) are each one [`Motion`].
//!
//! Every motion is a displacement X(τ) from where the target was when the
//! drive started, with X(0) = 0 (so a drive never makes its target jump),
//! and its velocity V(τ) = X'(τ):
//!
//! | motion | X(τ) | V(τ) |
//! |---|---|---|
//! | displacement sine A, ω, φ | A [sin(ωτ + φ) − sin φ] | A ω cos(ωτ + φ) |
//! | velocity sine A, ω, φ | (A/ω) [cos φ − cos(ωτ + φ)] (A τ sin φ at ω = 0) | A sin(ωτ + φ) |
//! | displacement poly c₁, c₂, … | Σ_{j≥1} c_j τ^j | Σ_{j≥1} j c_j τ^{j−1} |
//! | velocity poly c₀, c₁, … | Σ_j c_j τ^{j+1}/(j + 1) | Σ_j c_j τ^j |
//! | frozen | 0 | 0 |
//!
//! ω = 2π f with f in Hz is 2π f · 10⁻⁶ per µs ([`omega_per_us`]);
//! amplitudes are mm (displacement) or mm/µs (velocity), and a poly's c_j
//! mm/µs^j (displacement) or mm/µs^{j+1} (velocity).
//!
//! **Work.** What a drive does to the chain is the work of the force it
//! needs to impose its motion: on a wall, ∫ F_contact dx (the wall
//! pushes on its contact with the compressive force F, the left wall to
//! the right); on a grain of mass m, whose motion the chain's force F_c
//! and gravity m g would otherwise set, the driver supplies m a − F_c −
//! m g, so its work over an interval is ΔK − ∫ (F_c + m g) dx
//! ([`grain_work`]). With these, E + W_dissipated − W_drive is what a
//! driven, damped chain conserves.
//!
//! ```
//! use chain_physics::drive::{Motion, Profile};
//!
//! // A piston: the wall moves in at 0.01 mm/µs from the drive's start.
//! let piston = Motion::Velocity(Profile::Poly(vec![0.01]));
//! assert_eq!(piston.velocity(50.0), 0.01);
//! assert!((piston.displacement(50.0) - 0.5).abs() < 1e-15);
//! // A wiggle of 1 µm at 1 kHz.
//! let w = std::f64::consts::TAU * 1e3 * 1e-6;
//! let wiggle = Motion::Displacement(Profile::Sine { amplitude: 1e-3, omega: w, phase: 0.0 });
//! assert_eq!(wiggle.displacement(0.0), 0.0);
//! assert!((wiggle.velocity(0.0) - 1e-3 * w).abs() < 1e-18);
//! ```

/// ω in rad/µs for a frequency of `hz` hertz.
pub fn omega_per_us(hz: f64) -> f64 {
    std::f64::consts::TAU * hz * 1e-6
}

/// A function of τ: a sine or a polynomial.
#[derive(Debug, Clone, PartialEq)]
pub enum Profile {
    /// A sin(ω τ + φ), ω in rad/µs.
    Sine {
        /// A, in the unit of the profile (mm, or mm/µs).
        amplitude: f64,
        /// ω in rad/µs.
        omega: f64,
        /// φ in rad.
        phase: f64,
    },
    /// Σ_j c_j τ^j, c₀ first.
    Poly(Vec<f64>),
}

/// What a drive does to its target.
#[derive(Debug, Clone, PartialEq)]
pub enum Motion {
    /// The profile is the displacement from the start (a displacement
    /// poly's c₀ is not used: X(0) = 0; callers refuse c₀ ≠ 0).
    Displacement(Profile),
    /// The profile is the velocity.
    Velocity(Profile),
    /// Held still where it is.
    Frozen,
}

impl Motion {
    /// X(τ): the displacement since the drive started, X(0) = 0.
    pub fn displacement(&self, tau: f64) -> f64 {
        match self {
            Motion::Frozen => 0.0,
            Motion::Displacement(Profile::Sine {
                amplitude,
                omega,
                phase,
            }) => amplitude * ((omega * tau + phase).sin() - phase.sin()),
            Motion::Velocity(Profile::Sine {
                amplitude,
                omega,
                phase,
            }) => {
                if *omega == 0.0 {
                    amplitude * tau * phase.sin()
                } else {
                    amplitude / omega * (phase.cos() - (omega * tau + phase).cos())
                }
            }
            // Horner over c_j τ^j, j ≥ 1.
            Motion::Displacement(Profile::Poly(c)) => {
                c.iter().skip(1).rev().fold(0.0, |acc, cj| (acc + cj) * tau)
            }
            // Horner over c_j τ^{j+1}/(j + 1).
            Motion::Velocity(Profile::Poly(c)) => c
                .iter()
                .enumerate()
                .rev()
                .fold(0.0, |acc, (j, cj)| (acc + cj / (j + 1) as f64) * tau),
        }
    }

    /// V(τ) = X'(τ).
    pub fn velocity(&self, tau: f64) -> f64 {
        match self {
            Motion::Frozen => 0.0,
            Motion::Displacement(Profile::Sine {
                amplitude,
                omega,
                phase,
            }) => amplitude * omega * (omega * tau + phase).cos(),
            Motion::Velocity(Profile::Sine {
                amplitude,
                omega,
                phase,
            }) => amplitude * (omega * tau + phase).sin(),
            Motion::Displacement(Profile::Poly(c)) => c
                .iter()
                .enumerate()
                .skip(1)
                .rev()
                .fold(0.0, |acc, (j, cj)| acc * tau + j as f64 * cj),
            Motion::Velocity(Profile::Poly(c)) => {
                c.iter().rev().fold(0.0, |acc, cj| acc * tau + cj)
            }
        }
    }
}

/// Which slot a drive moves: 0 the left wall, 1..=N a grain, N + 1 the
/// right wall (the layout of the integrators' arrays).
pub type Slot = usize;

/// A motion of one target over a window of time.
#[derive(Debug, Clone, PartialEq)]
pub struct Drive {
    /// The wall or grain it moves.
    pub slot: Slot,
    /// What it does to it.
    pub motion: Motion,
    /// The window [from, to) in µs: its start.
    pub from_us: f64,
    /// Its end (∞ for a drive that never ends).
    pub to_us: f64,
}

/// The largest speed `drives` give their targets before `t_end` µs: |A|
/// or |A ω| for a sine, the largest of 1025 samples over the window for
/// a poly (0 without drives).
pub fn largest_speed(drives: &[Drive], t_end: f64) -> f64 {
    let mut fastest = 0.0f64;
    for d in drives {
        let span = (d.to_us.min(t_end) - d.from_us).max(0.0);
        let speed = match &d.motion {
            Motion::Frozen => 0.0,
            Motion::Velocity(Profile::Sine { amplitude, .. }) => amplitude.abs(),
            Motion::Displacement(Profile::Sine {
                amplitude, omega, ..
            }) => (amplitude * omega).abs(),
            poly => (0..=1024)
                .map(|i| poly.velocity(span * i as f64 / 1024.0).abs())
                .fold(0.0, f64::max),
        };
        fastest = fastest.max(speed);
    }
    fastest
}

/// The energy a drive's errors are measured against: ½ M V² for the
/// chain's whole mass `total_mass` at the drives' [`largest_speed`] V (a
/// chain driven from rest starts with no energy of its own to compare
/// with).
pub fn energy_scale(total_mass: f64, drives: &[Drive], t_end: f64) -> f64 {
    let v = largest_speed(drives, t_end);
    0.5 * total_mass * v * v
}

/// The work a driver does on a grain of mass `m` over one step from
/// velocity `v0` to `v1`, the chain's force on it (with gravity's m g)
/// `f0` and `f1` at the ends and its displacement `dx`: ΔK − ∫ F_c dx, the
/// integral trapezoidal in the force. (In displacement rather than in
/// F·V dt, so that a step in which the grain moves freely and only then
/// takes its drive's velocity counts the jump in K, and nothing else, as
/// the drive's.)
pub fn grain_work(m: f64, (v0, v1): (f64, f64), (f0, f1): (f64, f64), dx: f64) -> f64 {
    0.5 * m * (v1 * v1 - v0 * v0) - 0.5 * (f0 + f1) * dx
}

#[cfg(test)]
mod tests {
    use super::*;

    fn motions() -> Vec<Motion> {
        let sine = |phase: f64| Profile::Sine {
            amplitude: 0.3,
            omega: 0.7,
            phase,
        };
        vec![
            Motion::Displacement(sine(0.4)),
            Motion::Velocity(sine(1.1)),
            Motion::Velocity(Profile::Sine {
                amplitude: 0.3,
                omega: 0.0,
                phase: 0.5,
            }),
            Motion::Displacement(Profile::Poly(vec![0.0, 0.5, -0.25, 0.125])),
            Motion::Velocity(Profile::Poly(vec![0.5, -0.25, 0.125])),
            Motion::Frozen,
        ]
    }

    #[test]
    fn every_motion_starts_where_its_target_is() {
        for m in motions() {
            assert_eq!(m.displacement(0.0), 0.0, "{m:?}");
        }
    }

    #[test]
    fn the_velocity_is_the_derivative_of_the_displacement() {
        // Central differences of X against V: error h²X'''/6.
        let h = 1e-4;
        for m in motions() {
            for tau in [0.0, 0.3, 1.7, 4.0] {
                let numeric = (m.displacement(tau + h) - m.displacement(tau - h)) / (2.0 * h);
                let exact = m.velocity(tau);
                assert!(
                    (numeric - exact).abs() < 1e-8,
                    "{m:?} at {tau}: {numeric} vs {exact}"
                );
            }
        }
    }

    #[test]
    fn closed_forms_at_a_point() {
        let d = Motion::Displacement(Profile::Poly(vec![0.0, 2.0, 3.0]));
        assert_eq!(d.displacement(2.0), 2.0 * 2.0 + 3.0 * 4.0);
        assert_eq!(d.velocity(2.0), 2.0 + 2.0 * 3.0 * 2.0);
        let v = Motion::Velocity(Profile::Poly(vec![2.0, 3.0]));
        assert_eq!(v.displacement(2.0), 2.0 * 2.0 + 3.0 * 4.0 / 2.0);
        assert_eq!(v.velocity(2.0), 2.0 + 3.0 * 2.0);
        assert!((omega_per_us(1e6) - std::f64::consts::TAU).abs() < 1e-15);
    }

    #[test]
    fn a_grain_driven_at_constant_velocity_against_a_constant_force_takes_its_work() {
        // F = −2 against a move of 1.5 at constant speed: the driver
        // supplies −F·Δx.
        assert_eq!(grain_work(1.0, (3.0, 3.0), (-2.0, -2.0), 1.5), 3.0);
        // Free of force, the work is the kinetic energy it gives.
        assert_eq!(grain_work(4.0, (0.0, 1.0), (0.0, 0.0), 0.5), 2.0);
    }
}
