//! A chain of N grains between two walls as the contact law sees it:
//! masses m_1..m_N and the N + 1 contact prefactors a_0..a_N, contact k
//! joining grain k and grain k + 1, where "grain 0" and "grain N + 1" are
//! the walls (displacement 0). A free end is a contact with a = 0.
//!
//! [`Chain`] holds them and computes the sums every stage needs from the
//! displacements `x` and velocities `v` of grains 1..N (slices of length
//! N): kinetic and potential energy, wall overlaps and forces, and the
//! number of closed contacts.
//!
//! ```
//! use chain_physics::Chain;
//!
//! // One grain of 10 mg between walls with a = 2; pressed 0.5 mm into the
//! // right wall and moving at 0.5 mm/µs.
//! let chain = Chain::new(vec![10.0], vec![2.0, 2.0]);
//! assert_eq!(chain.kinetic(&[0.5]), 1.25);
//! assert_eq!(chain.potential(&[0.5]), 2.0 * 0.5f64.powf(2.5));
//! let (left, right) = chain.wall_forces(&[0.5]);
//! assert_eq!(left, 0.0);
//! assert!(right < 0.0); // the right wall pushes left
//! ```

use crate::dissipation::Damping;
use crate::drive::Drive;
use crate::hertz;
use crate::power_law::Law;

/// Masses and contact prefactors of an N-grain chain.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// m_i in mg, grain 1 first.
    mass_mg: Vec<f64>,
    /// m_i / 2, for K = Σ (m_i/2) v_i².
    half_mass: Vec<f64>,
    /// a_k of contacts 0..=N (0 at a free end).
    a: Vec<f64>,
    /// The law F = k δ^p of each contact 0..=N, for a chain built
    /// [`Chain::with_laws`] with some p ≠ 3/2; `None` for an all-Hertz
    /// chain (whose sums are then the Hertz functions' exactly).
    laws: Option<Vec<Law>>,
    /// The damping of each contact 0..=N, for a chain built
    /// [`Chain::with_damping`] with some; `None` when conservative.
    damping: Option<Vec<Option<Damping>>>,
    /// The walls' displacements [x_L, x_R] from the touching positions
    /// (both 0 unless a static load moved them in: [`crate::statics`]).
    wall_x: [f64; 2],
    /// Gravity g, mm/µs², + towards the right wall: each grain feels m_i g
    /// and V gains −Σ m_i g x_i.
    gravity: f64,
    /// Prescribed motions of walls and grains ([`crate::drive`]).
    drives: Vec<Drive>,
}

/// Closed contacts (δ > 0) in one configuration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ContactCount {
    /// Contacts between neighbouring grains.
    pub grain_grain: u32,
    /// Grain–wall contacts; a free end (a = 0) never counts.
    pub grain_wall: u32,
}

impl Chain {
    /// `masses` of grains 1..=N, `prefactors` a_0..a_N (N + 1 of them).
    ///
    /// # Panics
    /// If there are no grains or the counts do not match: callers validate
    /// records first and report bad ones as errors.
    pub fn new(masses: Vec<f64>, prefactors: Vec<f64>) -> Chain {
        assert!(
            !masses.is_empty() && prefactors.len() == masses.len() + 1,
            "a chain of N ≥ 1 grains has N + 1 contacts"
        );
        let half_mass = masses.iter().map(|m| 0.5 * m).collect();
        Chain {
            mass_mg: masses,
            half_mass,
            a: prefactors,
            laws: None,
            damping: None,
            wall_x: [0.0; 2],
            gravity: 0.0,
            drives: Vec::new(),
        }
    }

    /// This chain with each contact's damping (N + 1 entries, `None` for
    /// an undamped one); all `None` keeps it conservative.
    ///
    /// # Panics
    /// If the count is not N + 1.
    pub fn with_damping(mut self, damping: Vec<Option<Damping>>) -> Chain {
        assert_eq!(damping.len(), self.a.len(), "one damping per contact");
        self.damping = damping.iter().any(|d| d.is_some()).then_some(damping);
        self
    }

    /// This chain with its walls at displacements [x_L, x_R].
    pub fn with_walls_at(mut self, wall_x: [f64; 2]) -> Chain {
        self.wall_x = wall_x;
        self
    }

    /// This chain under gravity `g` (mm/µs², + towards the right wall).
    pub fn with_gravity(mut self, g: f64) -> Chain {
        self.gravity = g;
        self
    }

    /// This chain with its walls and grains driven by `drives`.
    pub fn with_drives(mut self, drives: Vec<Drive>) -> Chain {
        self.drives = drives;
        self
    }

    /// The drives of walls and grains (empty when nothing is driven).
    pub fn drives(&self) -> &[Drive] {
        &self.drives
    }

    /// The damping of contact k, if any.
    pub fn damping(&self, k: usize) -> Option<Damping> {
        self.damping.as_ref().and_then(|d| d[k])
    }

    /// The walls' displacements [x_L, x_R].
    pub fn wall_x(&self) -> [f64; 2] {
        self.wall_x
    }

    /// Gravity, mm/µs² (+ towards the right wall).
    pub fn gravity(&self) -> f64 {
        self.gravity
    }

    /// True when no contact is damped.
    pub fn is_conservative(&self) -> bool {
        self.damping.is_none()
    }

    /// True for the paper's setting: conservative, no gravity, both walls
    /// at 0 (what every analysis written before static loads assumes).
    pub fn is_plain(&self) -> bool {
        self.is_conservative()
            && self.gravity == 0.0
            && self.wall_x == [0.0; 2]
            && self.drives.is_empty()
    }

    /// What makes this chain not [`Chain::is_plain`], for messages:
    /// `damping`, `gravity`, `moved walls`, `drives`, joined by `, `.
    pub fn beyond_plain(&self) -> String {
        let mut what = Vec::new();
        if !self.is_conservative() {
            what.push("damping");
        }
        if self.gravity != 0.0 {
            what.push("gravity");
        }
        if self.wall_x != [0.0; 2] {
            what.push("walls moved in by a static load");
        }
        if !self.drives.is_empty() {
            what.push("drives");
        }
        what.join(", ")
    }

    /// `masses` of grains 1..=N and the law F = k δ^p of each contact
    /// 0..=N (stiffness 0 at a free end). When every p is 3/2 this is
    /// `Chain::new` with a_k = k_k/(5/2); otherwise the prefactors are
    /// those nominal a_k (0 exactly at a free end) and V, the wall forces
    /// and [`Chain::law`] use each contact's law.
    ///
    /// # Panics
    /// As [`Chain::new`].
    pub fn with_laws(masses: Vec<f64>, laws: Vec<Law>) -> Chain {
        let prefactors = laws.iter().map(Law::hertz_prefactor).collect();
        let mut chain = Chain::new(masses, prefactors);
        if laws.iter().any(|l| !l.is_hertz()) {
            chain.laws = Some(laws);
        }
        chain
    }

    /// The law of contact k: its own, or Hertz p = 3/2, k = (5/2) a_k.
    pub fn law(&self, k: usize) -> Law {
        match &self.laws {
            Some(laws) => laws[k],
            None => Law::hertz(self.a[k]),
        }
    }

    /// Every contact's law when some p ≠ 3/2; `None` for all Hertz.
    pub fn laws(&self) -> Option<&[Law]> {
        self.laws.as_deref()
    }

    /// True when every contact is Hertz (p = 3/2).
    pub fn is_hertz(&self) -> bool {
        self.laws.is_none()
    }

    /// N.
    pub fn len(&self) -> usize {
        self.mass_mg.len()
    }

    /// Always false: a chain has a grain.
    pub fn is_empty(&self) -> bool {
        self.mass_mg.is_empty()
    }

    /// The grains' masses (mg), left to right.
    pub fn masses(&self) -> &[f64] {
        &self.mass_mg
    }

    /// a_0..a_N.
    pub fn prefactors(&self) -> &[f64] {
        &self.a
    }

    /// Mean grain mass, mg.
    pub fn mean_mass(&self) -> f64 {
        self.mass_mg.iter().sum::<f64>() / self.len() as f64
    }

    /// Whether contact 0 (left) / N (right) is a wall rather than a free end.
    pub fn has_wall(&self, side: Side) -> bool {
        self.a[self.contact_of(side)] > 0.0
    }

    /// The contact index of a wall: 0 or N.
    pub fn contact_of(&self, side: Side) -> usize {
        match side {
            Side::Left => 0,
            Side::Right => self.len(),
        }
    }

    /// Reduced mass of the two bodies of contact k (a wall is infinitely heavy).
    pub fn reduced_mass(&self, k: usize) -> f64 {
        let n = self.len();
        match k {
            0 => hertz::reduced_mass_on_wall(self.mass_mg[0]),
            k if k == n => hertz::reduced_mass_on_wall(self.mass_mg[n - 1]),
            k => hertz::reduced_mass(self.mass_mg[k - 1], self.mass_mg[k]),
        }
    }

    /// Overlap of contact k for displacements `x` of grains 1..=N.
    #[inline]
    pub fn overlap(x: &[f64], k: usize) -> f64 {
        let left = if k == 0 { 0.0 } else { x[k - 1] };
        let right = if k == x.len() { 0.0 } else { x[k] };
        hertz::overlap(left, right)
    }

    /// Overlap of the left wall contact, δ_0 = 0 − x_1.
    #[inline]
    pub fn left_overlap(x: &[f64]) -> f64 {
        hertz::overlap(0.0, x[0])
    }

    /// Overlap of the right wall contact, δ_N = x_N − 0.
    #[inline]
    pub fn right_overlap(x: &[f64]) -> f64 {
        hertz::overlap(x[x.len() - 1], 0.0)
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

    /// V = Σ_k a_k δ_k^{5/2} over the N + 1 contacts, summed in contact order
    /// (Σ_k k_k δ_k^{p_k+1}/(p_k+1) for a chain of power laws), with the
    /// walls where they are and gravity's −Σ m_i g x_i.
    #[inline]
    pub fn potential(&self, x: &[f64]) -> f64 {
        self.potential_walls_at(x, self.wall_x)
    }

    /// V with the walls at `wall_x` (where drives have moved them).
    #[inline]
    pub fn potential_walls_at(&self, x: &[f64], wall_x: [f64; 2]) -> f64 {
        if wall_x != [0.0; 2] || self.gravity != 0.0 {
            return self.elastic_potential_walls_at(x, wall_x) + self.gravity_potential(x);
        }
        self.contact_potential(x)
    }

    /// V of the contacts with both walls at 0.
    #[inline]
    fn contact_potential(&self, x: &[f64]) -> f64 {
        let n = self.len();
        if let Some(laws) = &self.laws {
            let mut v = laws[0].potential(Self::left_overlap(x));
            for (w, law) in x.windows(2).zip(&laws[1..n]) {
                v += law.potential(hertz::overlap(w[0], w[1]));
            }
            return v + laws[n].potential(Self::right_overlap(x));
        }
        let mut v = hertz::potential(self.a[0], Self::left_overlap(x));
        for (w, a) in x.windows(2).zip(&self.a[1..n]) {
            v += hertz::potential(*a, hertz::overlap(w[0], w[1]));
        }
        v + hertz::potential(self.a[n], Self::right_overlap(x))
    }

    /// K + V.
    pub fn energy(&self, x: &[f64], v: &[f64]) -> f64 {
        self.kinetic(v) + self.potential(x)
    }

    /// The overlap of contact k with the walls where they are
    /// ([`Chain::wall_x`]).
    #[inline]
    pub fn overlap_at(&self, x: &[f64], k: usize) -> f64 {
        let left = if k == 0 { self.wall_x[0] } else { x[k - 1] };
        let right = if k == x.len() { self.wall_x[1] } else { x[k] };
        hertz::overlap(left, right)
    }

    /// The elastic potential Σ_k V_k(δ_k), the walls where they are.
    pub fn elastic_potential(&self, x: &[f64]) -> f64 {
        self.elastic_potential_walls_at(x, self.wall_x)
    }

    /// The elastic potential with the walls at `wall_x` (where drives
    /// have moved them).
    pub fn elastic_potential_walls_at(&self, x: &[f64], wall_x: [f64; 2]) -> f64 {
        if wall_x == [0.0; 2] {
            return self.contact_potential(x);
        }
        let n = self.len();
        (0..=n)
            .map(|k| {
                let left = if k == 0 { wall_x[0] } else { x[k - 1] };
                let right = if k == n { wall_x[1] } else { x[k] };
                self.potential_of_contact(k, hertz::overlap(left, right))
            })
            .sum()
    }

    /// V_k(δ): the potential of contact k (0..=N) at overlap δ by its own
    /// law. An all-Hertz chain's terms are the Hertz functions' (as in
    /// [`Chain::potential`] with the walls at 0), every engine's the same
    /// bits.
    #[inline]
    pub fn potential_of_contact(&self, k: usize, delta: f64) -> f64 {
        match &self.laws {
            Some(laws) => laws[k].potential(delta),
            None => hertz::potential(self.a[k], delta),
        }
    }

    /// −Σ m_i g x_i: the potential of gravity, 0 at the touching positions.
    pub fn gravity_potential(&self, x: &[f64]) -> f64 {
        if self.gravity == 0.0 {
            return 0.0;
        }
        -self.gravity * self.mass_mg.iter().zip(x).map(|(m, x)| m * x).sum::<f64>()
    }

    /// Σ m_i v_i, mg mm/µs.
    pub fn momentum(&self, v: &[f64]) -> f64 {
        self.mass_mg.iter().zip(v).map(|(m, v)| m * v).sum()
    }

    /// Forces of the walls on the end grains, (left ≥ 0, right ≤ 0).
    #[inline]
    pub fn wall_forces(&self, x: &[f64]) -> (f64, f64) {
        let n = self.len();
        let (left, right) = (self.overlap_at(x, 0), self.overlap_at(x, n));
        if let Some(laws) = &self.laws {
            return (laws[0].force(left), 0.0 - laws[n].force(right));
        }
        (
            hertz::force(self.a[0], left),
            // 0 − F rather than −F: an open contact gives +0, not −0.
            0.0 - hertz::force(self.a[n], right),
        )
    }

    /// Closed contacts (δ > 0) among grains and against walls.
    #[inline]
    pub fn contacts(&self, x: &[f64]) -> ContactCount {
        let mut gg = 0u32;
        for w in x.windows(2) {
            gg += (hertz::overlap(w[0], w[1]) > 0.0) as u32;
        }
        let n = self.len();
        let gw = (self.has_wall(Side::Left) && self.overlap_at(x, 0) > 0.0) as u32
            + (self.has_wall(Side::Right) && self.overlap_at(x, n) > 0.0) as u32;
        ContactCount {
            grain_grain: gg,
            grain_wall: gw,
        }
    }
}

/// Which wall.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    /// The wall at the left end (slot 0).
    Left,
    /// The wall at the right end (slot N + 1).
    Right,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_over_three_grains() {
        let chain = Chain::new(vec![1.0, 2.0, 3.0], vec![5.0, 7.0, 11.0, 13.0]);
        let x = [-0.01, 0.02, -0.03];
        let v = [0.3, -0.2, 0.1];
        assert!((chain.kinetic(&v) - (0.5 * 0.09 + 1.0 * 0.04 + 1.5 * 0.01)).abs() < 1e-16);
        // δ_0 = 0.01 (left wall), δ_1 = −0.03, δ_2 = 0.05, δ_3 = −0.03.
        let expected = 5.0 * 0.01f64.powf(2.5) + 11.0 * 0.05f64.powf(2.5);
        assert!((chain.potential(&x) - expected).abs() < 1e-15);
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
        for k in 0..=3 {
            let d = Chain::overlap(&x, k);
            assert_eq!(d, [0.01, -0.03, 0.05, -0.03][k], "contact {k}");
        }
        assert_eq!(chain.reduced_mass(0), 1.0);
        assert_eq!(chain.reduced_mass(1), 2.0 / 3.0);
        assert_eq!(chain.reduced_mass(3), 3.0);
    }

    #[test]
    fn power_laws_sum_their_own_potential_and_wall_forces() {
        let law = |p: f64, k: f64| Law {
            exponent: p,
            stiffness: k,
        };
        let laws = vec![law(1.0, 4.0), law(2.5, 6.0), law(4.0, 3.0)];
        let chain = Chain::with_laws(vec![1.0, 2.0], laws.clone());
        assert!(!chain.is_hertz());
        assert_eq!(chain.law(1), laws[1]);
        // δ_0 = 0.1, δ_1 = −0.1 − 0.2 < 0, δ_2 = 0.2.
        let x = [-0.1, 0.2];
        let expected = 4.0 * 0.01 / 2.0 + 3.0 * 0.2f64.powi(5) / 5.0;
        assert!((chain.potential(&x) - expected).abs() < 1e-16);
        let (fl, fr) = chain.wall_forces(&x);
        assert!((fl - 0.4).abs() < 1e-16);
        assert!((fr + 3.0 * 0.2f64.powi(4)).abs() < 1e-16);
        assert_eq!(chain.contacts(&x).grain_wall, 2);
        // A free end (k = 0) is no wall for any p.
        let free = Chain::with_laws(vec![1.0], vec![law(2.5, 0.0), law(2.5, 1.0)]);
        assert!(!free.has_wall(Side::Left) && free.has_wall(Side::Right));
        assert_eq!(free.contacts(&[-1.0]).grain_wall, 0);
    }

    #[test]
    fn all_hertz_laws_are_the_prefactor_chain() {
        let laws = vec![Law::hertz(2.0), Law::hertz(4.0)];
        let chain = Chain::with_laws(vec![3.0], laws);
        assert!(chain.is_hertz());
        assert_eq!(chain, Chain::new(vec![3.0], vec![2.0, 4.0]));
        assert_eq!(chain.law(1), Law::hertz(4.0));
    }

    #[test]
    fn free_ends_never_count() {
        let chain = Chain::new(vec![1.0, 1.0], vec![0.0, 1.0, 0.0]);
        assert_eq!(chain.contacts(&[-1.0, 1.0]).grain_wall, 0);
        assert_eq!(chain.wall_forces(&[-1.0, 1.0]), (0.0, 0.0));
        assert!(!chain.has_wall(Side::Left));
    }
}
