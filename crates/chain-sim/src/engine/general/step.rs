//! The step schemes (the module doc of [`super`]): plain velocity Verlet
//! in blocks, and the damped or driven scheme step by step, with the
//! members' kicks and drifts.

use super::{GeneralEngine, Member};

impl GeneralEngine {
    /// The kick factors for `dt`, as the Hertz kernels form them, and the
    /// drives on its grid.
    pub(super) fn prepare(&mut self, dt: f64) {
        if self.dt != dt || self.full.is_empty() {
            for d in &mut self.drives {
                d.on_grid(dt);
            }
            self.full = self.inv_m.iter().map(|im| dt * im).collect();
            self.half = self.inv_m.iter().map(|im| 0.5 * dt * im).collect();
            let g = |im: &f64, h: f64| if *im > 0.0 { self.gravity * h } else { 0.0 };
            self.g_full = self.inv_m.iter().map(|im| g(im, dt)).collect();
            self.g_half = self.inv_m.iter().map(|im| g(im, 0.5 * dt)).collect();
            self.dt = dt;
        }
    }

    /// `steps` steps of the damped scheme (the module doc) for one member
    /// from step `s0`, with its drives. Each step starts from the forces
    /// at (x_n, v_n) exactly, so a block of steps gives the same state
    /// however the steps are blocked (and a checkpoint, which keeps x and
    /// v, resumes bit for bit).
    fn advance_stepwise(&self, m: &mut Member, dt: f64, s0: u64, steps: u64) {
        let right = self.n + 1;
        let (runs, k) = (&self.runs[..], &self.stiffness[..]);
        let (half, g) = (&self.half[..], &self.g_half[..]);
        let driven = !self.drives.is_empty();
        let mut power = m.current_forces(runs, k, true);
        for s in s0..s0 + steps {
            let (f_left, f_right) = (m.f[1], m.f[right]);
            if driven {
                self.hold(m, s);
            }
            m.half_kick_drift(half, g, dt);
            if driven {
                self.impose_positions(m, s, dt);
            }
            m.predicted_forces(runs, k);
            let (c_left, c_right) = (m.f[1], m.f[right]);
            m.closing_kick(half, g);
            if driven {
                self.impose_velocities(m, s + 1, dt);
            }
            m.impulse[0] += 0.5 * dt * (f_left + c_left);
            m.impulse[1] -= 0.5 * dt * (f_right + c_right);
            let now = m.current_forces(runs, k, false);
            m.dissipated += 0.5 * dt * (power + now);
            power = now;
            if driven {
                m.drive_work += self.step_work(m, s + 1);
            }
        }
    }

    /// `steps` steps of plain velocity Verlet for one member (the module
    /// doc), with gravity's term in the kicks when `GRAVITY`.
    fn advance_conservative<const GRAVITY: bool>(&self, m: &mut Member, dt: f64, steps: u64) {
        let right = self.n + 1;
        let (runs, k) = (&self.runs[..], &self.stiffness[..]);
        let (gf, gh) = (&self.g_full[..], &self.g_half[..]);
        m.forces(runs, k);
        let mut imp_left = m.impulse[0] + 0.5 * dt * m.f[1];
        let mut imp_right = m.impulse[1] - 0.5 * dt * m.f[right];
        m.kick_drift::<GRAVITY>(&self.half, gh, dt);
        for _ in 1..steps {
            m.forces(runs, k);
            imp_left += dt * m.f[1];
            imp_right -= dt * m.f[right];
            m.kick_drift::<GRAVITY>(&self.full, gf, dt);
        }
        m.forces(runs, k);
        imp_left += 0.5 * dt * m.f[1];
        imp_right -= 0.5 * dt * m.f[right];
        m.kick::<GRAVITY>(&self.half, gh);
        m.impulse = [imp_left, imp_right];
    }

    /// Every member `steps` steps: by the damped scheme, or by plain
    /// velocity Verlet with gravity's term in the kicks only where there
    /// is gravity (without it, the Hertz exact kernel's kicks).
    pub(super) fn advance_members(&self, members: &mut [Member], dt: f64, steps: u64) {
        for m in members {
            if !self.damping.is_empty() || !self.drives.is_empty() {
                self.advance_stepwise(m, dt, self.step, steps);
            } else if self.gravity != 0.0 {
                self.advance_conservative::<true>(m, dt, steps);
            } else {
                self.advance_conservative::<false>(m, dt, steps);
            }
        }
    }
}

impl Member {
    /// With damping: v_{n+½} = v_n + (dt/2m) F_n + g dt/2 into `vh`, the
    /// drift x += dt v_{n+½}, and the prediction v* = 2 v_{n+½} − v_n,
    /// over every slot but the right wall's (whose w and g are 0 like the
    /// left wall's). (The slices are cut to one length, so that the
    /// indexing needs no bounds checks.)
    #[inline(always)]
    fn half_kick_drift(&mut self, w: &[f64], g: &[f64], dt: f64) {
        let n = self.x.len() - 1;
        let (f0, f1) = (&self.f[..n], &self.f[1..=n]);
        let (x, v, w, g) = (&mut self.x[..n], &self.v[..n], &w[..n], &g[..n]);
        let (vh, predicted) = (&mut self.vh[..n], &mut self.predicted[..n]);
        for i in 0..n {
            let half = v[i] + w[i] * (f0[i] - f1[i]) + g[i];
            vh[i] = half;
            x[i] += dt * half;
            predicted[i] = 2.0 * half - v[i];
        }
    }

    /// With damping: v_{n+1} = v_{n+½} + (dt/2m) F_{n+1} + g dt/2.
    #[inline(always)]
    fn closing_kick(&mut self, w: &[f64], g: &[f64]) {
        let n = self.x.len() - 1;
        let (f0, f1) = (&self.f[..n], &self.f[1..=n]);
        let (v, vh, w, g) = (&mut self.v[..n], &self.vh[..n], &w[..n], &g[..n]);
        for i in 0..n {
            v[i] = vh[i] + w[i] * (f0[i] - f1[i]) + g[i];
        }
    }

    /// v_i += w_i (f_i − f_{i+1}) (+ g_i with `GRAVITY`); x_i += dt v_i
    /// over every slot but the right wall's.
    #[inline(always)]
    fn kick_drift<const GRAVITY: bool>(&mut self, w: &[f64], g: &[f64], dt: f64) {
        let n = self.x.len() - 1;
        let (f0, f1) = (&self.f[..n], &self.f[1..=n]);
        let (x, v, w, g) = (&mut self.x[..n], &mut self.v[..n], &w[..n], &g[..n]);
        for i in 0..n {
            let kicked = v[i] + w[i] * (f0[i] - f1[i]);
            let vi = if GRAVITY { kicked + g[i] } else { kicked };
            v[i] = vi;
            x[i] += dt * vi;
        }
    }

    /// v_i += w_i (f_i − f_{i+1}) (+ g_i with `GRAVITY`).
    #[inline(always)]
    fn kick<const GRAVITY: bool>(&mut self, w: &[f64], g: &[f64]) {
        let n = self.x.len() - 1;
        let (f0, f1) = (&self.f[..n], &self.f[1..=n]);
        let (v, w, g) = (&mut self.v[..n], &w[..n], &g[..n]);
        for i in 0..n {
            let kick = w[i] * (f0[i] - f1[i]);
            v[i] += if GRAVITY { kick + g[i] } else { kick };
        }
    }
}
