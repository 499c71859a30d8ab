//! The chain as the trajectory's `chain.run` record describes it: masses and
//! contact prefactors, and the sums every analysis needs. Nothing here is
//! re-derived from defaults.

use chain_io::{ContactKind, RunRecord};

/// Masses and prefactors of an N-grain chain, laid out for tight loops.
#[derive(Debug, Clone)]
pub struct Chain {
    /// Number of grains N.
    pub n: usize,
    /// m_i in mg, grain 1 first.
    pub mass_mg: Vec<f64>,
    /// m_i / 2, for K = Σ (m_i/2) v_i².
    half_mass: Vec<f64>,
    /// a_k of contacts 0..=N (0 at a free end).
    pub a: Vec<f64>,
    /// Whether contact 0 / contact N is a real wall (a free end never counts).
    pub left_wall: bool,
    pub right_wall: bool,
}

/// Counts of closed contacts (δ > 0) in one sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ContactCount {
    pub grain_grain: u32,
    pub grain_wall: u32,
}

impl Chain {
    pub fn from_run(run: &RunRecord) -> Chain {
        let n = run.grain_count as usize;
        let mass_mg = run.masses_mg();
        let half_mass = mass_mg.iter().map(|m| 0.5 * m).collect();
        let a = run.prefactors();
        let wall = |k: usize| {
            run.contacts
                .get(k)
                .map(|c| c.kind != ContactKind::FreeEnd && c.a_mg_per_sqrt_mm_per_us2 > 0.0)
                .unwrap_or(false)
        };
        Chain {
            n,
            mass_mg,
            half_mass,
            left_wall: wall(0),
            right_wall: wall(n),
            a,
        }
    }

    /// Mean grain mass in mg.
    pub fn mean_mass(&self) -> f64 {
        self.mass_mg.iter().sum::<f64>() / self.n as f64
    }

    /// K = Σ m_i v_i² / 2.
    #[inline]
    pub fn kinetic(&self, v: &[f64]) -> f64 {
        let mut k = 0.0;
        for (h, v) in self.half_mass.iter().zip(v) {
            k += h * v * v;
        }
        k
    }

    /// Overlap of the left wall contact, δ_0 = 0 − x_1.
    #[inline]
    pub fn left_overlap(x: &[f64]) -> f64 {
        -x[0]
    }

    /// Overlap of the right wall contact, δ_N = x_N − 0.
    #[inline]
    pub fn right_overlap(x: &[f64]) -> f64 {
        x[x.len() - 1]
    }

    /// V = Σ_k a_k δ_k^{5/2} over the N+1 contacts with δ_k > 0.
    ///
    /// Branch-free (δ clamped at 0, and 0^{5/2} = 0): whether a contact is
    /// closed is a coin toss in a chain, and the loop vectorises.
    #[inline]
    pub fn potential(&self, x: &[f64]) -> f64 {
        let n = self.n;
        #[inline(always)]
        fn term(a: f64, d: f64) -> f64 {
            let d = d.max(0.0);
            a * d * d * d.sqrt()
        }
        let mut v =
            term(self.a[0], Self::left_overlap(x)) + term(self.a[n], Self::right_overlap(x));
        let a = &self.a[1..n];
        for (w, a) in x.windows(2).zip(a) {
            v += term(*a, w[0] - w[1]);
        }
        v
    }

    /// Closed contacts (δ > 0) among grains and against real walls.
    #[inline]
    pub fn contacts(&self, x: &[f64]) -> ContactCount {
        let mut gg = 0u32;
        for w in x.windows(2) {
            gg += (w[0] - w[1] > 0.0) as u32;
        }
        let gw = (self.left_wall && Self::left_overlap(x) > 0.0) as u32
            + (self.right_wall && Self::right_overlap(x) > 0.0) as u32;
        ContactCount {
            grain_grain: gg,
            grain_wall: gw,
        }
    }

    /// Forces of the walls on the end grains: (left ≥ 0, right ≤ 0),
    /// F = 5/2·a·δ^{3/2}.
    #[inline]
    pub fn wall_forces(&self, x: &[f64]) -> (f64, f64) {
        let dl = Self::left_overlap(x);
        let dr = Self::right_overlap(x);
        let fl = if dl > 0.0 {
            2.5 * self.a[0] * dl * dl.sqrt()
        } else {
            0.0
        };
        let fr = if dr > 0.0 {
            -2.5 * self.a[self.n] * dr * dr.sqrt()
        } else {
            0.0
        };
        (fl, fr)
    }
}

/// The virial share of kinetic energy for V ∝ δ^n: n/(n+2) = 5/9 for n = 5/2.
pub const VIRIAL_KINETIC_FRACTION: f64 = 5.0 / 9.0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_match_chain_io() {
        let run = RunRecord::synthetic(&[1.0, 2.0, 3.0], &[5.0, 7.0, 11.0, 13.0], 1.0);
        let chain = Chain::from_run(&run);
        let x = [-0.01, 0.02, -0.03];
        let v = [0.3, -0.2, 0.1];
        let law = run.chain();
        assert!((chain.kinetic(&v) - law.kinetic(&v)).abs() < 1e-15);
        assert!((chain.potential(&x) - law.potential(&x)).abs() < 1e-15);
        // δ_0 = 0.01 > 0 (left wall), δ_1 = −0.03, δ_2 = 0.05 > 0, δ_3 = −0.03.
        assert_eq!(
            chain.contacts(&x),
            ContactCount {
                grain_grain: 1,
                grain_wall: 1
            }
        );
        let (fl, fr) = chain.wall_forces(&x);
        assert!((fl - 2.5 * 5.0 * 0.01f64.powf(1.5)).abs() < 1e-15);
        assert_eq!(fr, 0.0);
    }

    #[test]
    fn free_ends_never_count() {
        let run = RunRecord::synthetic(&[1.0, 1.0], &[0.0, 1.0, 0.0], 1.0);
        let chain = Chain::from_run(&run);
        let c = chain.contacts(&[-1.0, 1.0]);
        assert_eq!(c.grain_wall, 0);
        assert_eq!(chain.wall_forces(&[-1.0, 1.0]), (0.0, 0.0));
    }
}
