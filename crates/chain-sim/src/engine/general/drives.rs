//! The drives on the step grid ([`StepDrive`]): where a driven wall is,
//! what a driven grain holds over a step, and the work the drives do.

use chain_physics::drive::{self, Motion};

use super::{GeneralEngine, Member};

/// A drive on the step grid (the module doc).
#[derive(Debug, Clone)]
pub(super) struct StepDrive {
    pub(super) slot: usize,
    pub(super) motion: Motion,
    pub(super) from_us: f64,
    pub(super) to_us: f64,
    pub(super) from_step: u64,
    /// `u64::MAX` for a drive that never ends.
    pub(super) to_step: u64,
}

impl StepDrive {
    /// Whether it holds the state at step `s`.
    pub(super) fn holds(&self, s: u64) -> bool {
        self.from_step <= s && s < self.to_step
    }

    /// τ at step `s` (≥ from_step).
    fn tau(&self, s: u64, dt: f64) -> f64 {
        (s - self.from_step) as f64 * dt
    }

    /// `from_us` and `to_us` on the grid of `dt`: the first step at or
    /// after each (a time within 10⁻⁹ of a step counts as on it; a window
    /// that starts after 0 never holds step 0).
    pub(super) fn on_grid(&mut self, dt: f64) {
        let step_at = |t: f64| {
            let q = t / dt;
            let r = q.round();
            if (q - r).abs() <= 1e-9 * r.max(1.0) {
                r as u64
            } else {
                q.ceil() as u64
            }
        };
        self.from_step = if self.from_us > 0.0 {
            step_at(self.from_us).max(1)
        } else {
            0
        };
        self.to_step = if self.to_us.is_finite() {
            step_at(self.to_us).max(self.from_step + 1)
        } else {
            u64::MAX
        };
    }
}

impl GeneralEngine {
    /// A driven wall's x and v at step `s` (slot 0 or N + 1): its rest
    /// position plus what each of its drives moved it by then, and the
    /// velocity of the drive that holds it (0 when none does).
    pub(super) fn wall_at(&self, slot: usize, s: u64, dt: f64) -> (f64, f64) {
        let rest = self.physics.wall_x()[if slot == 0 { 0 } else { 1 }];
        let (mut x, mut v) = (rest, 0.0);
        for d in self
            .drives
            .iter()
            .filter(|d| d.slot == slot && s >= d.from_step)
        {
            let last = s.min(d.to_step - 1);
            x += d.motion.displacement(d.tau(last, dt));
            if d.holds(s) {
                v = d.motion.velocity(d.tau(s, dt));
            }
        }
        (x, v)
    }

    /// Whether `slot` is a wall.
    fn is_wall(&self, slot: usize) -> bool {
        slot == 0 || slot == self.n + 1
    }

    /// At the start of step s → s + 1: keeps each grain that ends the
    /// step driven its x, v and chain force (with gravity) in `m.held`, in
    /// drive order, and each driven wall its force on the chain and x in
    /// `m.held_walls`.
    pub(super) fn hold(&self, m: &mut Member, s: u64) {
        m.held.clear();
        for d in &self.drives {
            let j = d.slot;
            if !self.is_wall(j) && d.holds(s + 1) {
                m.held.push((m.x[j], m.v[j], self.chain_force(m, j)));
            }
        }
        m.held_walls.clear();
        for &w in &self.driven_walls {
            m.held_walls.push((self.wall_force(m, w), m.x[w]));
        }
    }

    /// The force wall `slot` exerts on the chain: its contact's
    /// compressive force, + (to the right) from the left wall.
    fn wall_force(&self, m: &Member, slot: usize) -> f64 {
        if slot == 0 { m.f[1] } else { -m.f[slot] }
    }

    /// The force on grain j from its contacts and gravity.
    fn chain_force(&self, m: &Member, j: usize) -> f64 {
        (m.f[j] - m.f[j + 1]) + self.gravity * self.physics.masses()[j - 1]
    }

    /// After the drift of step s → s + 1: the driven walls and grains
    /// where their drives put them at s + 1, their predicted velocities
    /// their drives' (the module doc).
    pub(super) fn impose_positions(&self, m: &mut Member, s: u64, dt: f64) {
        for &w in &self.driven_walls {
            let (x, v) = self.wall_at(w, s + 1, dt);
            m.x[w] = x;
            m.predicted[w] = v;
        }
        let mut held = 0;
        for d in &self.drives {
            let j = d.slot;
            if !self.is_wall(j) && d.holds(s + 1) {
                if d.holds(s) {
                    let moved = d.motion.displacement(d.tau(s + 1, dt))
                        - d.motion.displacement(d.tau(s, dt));
                    m.x[j] = m.held[held].0 + moved;
                }
                m.predicted[j] = d.motion.velocity(d.tau(s + 1, dt));
                held += 1;
            }
        }
    }

    /// After the closing kick: the driven walls and grains at their
    /// drives' velocities at step `s`.
    pub(super) fn impose_velocities(&self, m: &mut Member, s: u64, dt: f64) {
        for &w in &self.driven_walls {
            m.v[w] = self.wall_at(w, s, dt).1;
        }
        for d in &self.drives {
            let j = d.slot;
            if !self.is_wall(j) && d.holds(s) {
                m.v[j] = d.motion.velocity(d.tau(s, dt));
            }
        }
    }

    /// The drives' work over the step that ends at step `s`: a wall's
    /// force (trapezoidal) times its displacement over the step, a
    /// grain's [`drive::grain_work`]. (Over the steps where a drive starts
    /// or ends a wall does not move, so its velocity's jump there does no
    /// work.)
    pub(super) fn step_work(&self, m: &Member, s: u64) -> f64 {
        let mut work = 0.0;
        for (&w, &(f0, x0)) in self.driven_walls.iter().zip(&m.held_walls) {
            work += 0.5 * (f0 + self.wall_force(m, w)) * (m.x[w] - x0);
        }
        let mut held = 0;
        for d in &self.drives {
            let j = d.slot;
            if !self.is_wall(j) && d.holds(s) {
                let (x0, v0, f0) = m.held[held];
                let mass = self.physics.masses()[j - 1];
                work += drive::grain_work(
                    mass,
                    (v0, m.v[j]),
                    (f0, self.chain_force(m, j)),
                    m.x[j] - x0,
                );
                held += 1;
            }
        }
        work
    }
}
