//! How fast the chain moves: the time scales the step must resolve and
//! the largest overlap a kick reaches, by two-body estimates.

use std::f64::consts::PI;

use chain_physics::drive::{Motion, Profile};
use chain_physics::hertz;
use chain_physics::power_law;

use super::Chain;

impl Chain {
    /// The shortest time the step must resolve: the two-body collision
    /// time at the largest initial speed ([`Chain::shortest_collision_time`]),
    /// half the period π√(μ/K) of every contact's small oscillation about
    /// a static state (K = p k δ₀^{p−1}), half the period of every sine
    /// drive, and 2μ/γ_eff for every damped
    /// contact (γ_eff = γ, or γ√δ for the viscoelastic model at the
    /// larger of δ₀ and δ_max); `None` when nothing moves or acts.
    pub fn shortest_time_scale(&self, v: f64) -> Option<f64> {
        let physics = self.physics();
        let mut best = collision_time_of(&physics, v);
        if self.loads.is_none() {
            return best;
        }
        let x0 = &self.loads.x0;
        let mut keep = |t: f64| {
            if t.is_finite() && t > 0.0 && best.is_none_or(|b| t < b) {
                best = Some(t);
            }
        };
        for d in &self.loads.resolved_drives {
            if let Motion::Displacement(Profile::Sine { omega, .. })
            | Motion::Velocity(Profile::Sine { omega, .. }) = d.motion
                && omega > 0.0
            {
                // Half the drive's period.
                keep(PI / omega);
            }
        }
        let stiffness = linearised_stiffnesses(&physics, x0);
        for (k, &stiff) in stiffness.iter().enumerate() {
            let law = physics.law(k);
            if law.stiffness <= 0.0 {
                continue;
            }
            let mu = physics.reduced_mass(k);
            let delta0 = physics.overlap_at(x0, k).max(0.0);
            if delta0 > 0.0 {
                keep(PI * (mu / stiff).sqrt());
            }
            if let Some(d) = physics.damping(k)
                && d.gamma > 0.0
            {
                let gamma = match d.model {
                    chain_physics::dissipation::Model::Viscous => d.gamma,
                    chain_physics::dissipation::Model::Viscoelastic => {
                        let dmax = if v > 0.0 {
                            power_law::max_overlap(law.exponent, mu, law.stiffness, v)
                        } else {
                            0.0
                        };
                        d.gamma * delta0.max(dmax).sqrt()
                    }
                };
                if gamma > 0.0 {
                    keep(2.0 * mu / gamma);
                }
            }
        }
        best
    }

    /// The shortest two-body collision time among the contacts at
    /// relative speed `v` (None when no contact can act or v = 0): Hertz's
    /// of a_k, or [`power_law::contact_time`] of each contact's law when
    /// some p ≠ 3/2.
    pub fn shortest_collision_time(&self, v: f64) -> Option<f64> {
        collision_time_of(&self.physics(), v)
    }

    /// The contact whose two-body Hertz collision at relative speed `v`
    /// compresses furthest against the radius of its smaller body: its
    /// index k (0..=N), δ_max = (½μv²/a)^{2/5} (`hertz::max_overlap`) and
    /// that radius (a grain's against a wall). `None` when no contact can
    /// act or v = 0.
    pub fn largest_overlap(&self, v: f64) -> Option<(usize, f64, f64)> {
        if v.is_nan() || v <= 0.0 {
            return None;
        }
        let n = self.len();
        let radius = |i: usize| self.grain(i).0.radius_mm;
        let mut best: Option<(usize, f64, f64)> = None;
        let mut last: Option<(f64, f64, f64, f64)> = None;
        for (k, &a) in self.prefactors.iter().enumerate() {
            if a.is_nan() || a <= 0.0 {
                continue;
            }
            let mu = match k {
                0 => hertz::reduced_mass_on_wall(self.masses[0]),
                k if k == n => hertz::reduced_mass_on_wall(self.masses[n - 1]),
                k => hertz::reduced_mass(self.masses[k - 1], self.masses[k]),
            };
            let r = match k {
                0 => radius(1),
                k if k == n => radius(n),
                k => radius(k).min(radius(k + 1)),
            };
            // Runs of identical contacts (a homogeneous chain's N − 1) cost
            // one evaluation.
            let delta = match last {
                Some((la, lmu, lr, d)) if la == a && lmu == mu && lr == r => d,
                _ => hertz::max_overlap(mu, a, v),
            };
            last = Some((a, mu, r, delta));
            if best.is_none_or(|(_, bd, br)| delta / r > bd / br) {
                best = Some((k, delta, r));
            }
        }
        best
    }
}

/// K_k = p k δ_k^{p−1} of every contact 0..=N linearised at the
/// displacements `x` (the walls where `physics` has them): the stiffness
/// of its small motions about a static state; 0 where the contact is open
/// or has no stiffness.
pub(super) fn linearised_stiffnesses(physics: &chain_physics::Chain, x: &[f64]) -> Vec<f64> {
    (0..=physics.len())
        .map(|k| {
            let law = physics.law(k);
            let delta0 = physics.overlap_at(x, k);
            if delta0 > 0.0 && law.stiffness > 0.0 {
                chain_physics::statics::linearised_stiffness(law.exponent, law.stiffness, delta0)
            } else {
                0.0
            }
        })
        .collect()
}

/// [`Chain::shortest_collision_time`] of the chain `physics`.
fn collision_time_of(physics: &chain_physics::Chain, v: f64) -> Option<f64> {
    if v <= 0.0 {
        return None;
    }
    if !physics.is_hertz() {
        return (0..=physics.len())
            .map(|k| (k, physics.law(k)))
            .filter(|(_, law)| law.stiffness > 0.0)
            .map(|(k, law)| {
                power_law::contact_time(law.exponent, physics.reduced_mass(k), law.stiffness, v)
            })
            .min_by(f64::total_cmp);
    }
    physics
        .prefactors()
        .iter()
        .enumerate()
        .filter(|(_, a)| **a > 0.0)
        .map(|(k, &a)| hertz::contact_time(physics.reduced_mass(k), a, v))
        .min_by(f64::total_cmp)
}
