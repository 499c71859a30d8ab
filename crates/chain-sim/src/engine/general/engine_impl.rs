//! The [`Engine`] interface of the general engine.
use chain_io::EnergyRecord;

use super::{GeneralEngine, overlap_floor};
use crate::engine::kernel::Kernel;
use crate::engine::{Engine, EngineId, EngineKind};
use crate::integrator::state::displacement_is_sane;

impl Engine for GeneralEngine {
    fn raise_overlap_floor(&mut self, speed: f64) {
        let floor = overlap_floor(&self.physics, &[speed]);
        for m in &mut self.members {
            m.floor = m.floor.max(floor);
        }
    }

    fn id(&self) -> EngineId {
        EngineId {
            kind: EngineKind::General,
            kernel: self.kernel,
        }
    }

    fn members(&self) -> usize {
        self.members.len()
    }

    fn advance(&mut self, dt: f64, steps: u64) {
        if steps == 0 {
            return;
        }
        self.prepare(dt);
        let mut members = std::mem::take(&mut self.members);
        self.advance_members(&mut members, dt, steps);
        self.members = members;
        self.step += steps;
    }

    /// The walls of every member where their drives have them at `step`.
    fn seek(&mut self, step: u64, dt: f64) {
        self.prepare(dt);
        self.step = step;
        let right = self.n + 1;
        let walls = [self.wall_at(0, step, dt), self.wall_at(right, step, dt)];
        for m in &mut self.members {
            (m.x[0], m.v[0]) = walls[0];
            (m.x[right], m.v[right]) = walls[1];
        }
    }

    fn drive_work(&self, slot: usize) -> f64 {
        self.members[slot].drive_work
    }

    fn restore_drive_work(&mut self, slot: usize, work: f64) {
        self.members[slot].drive_work = work;
    }

    fn wall_x_of(&self, slot: usize) -> [f64; 2] {
        let m = &self.members[slot];
        [m.x[0], m.x[self.n + 1]]
    }

    fn energy(&self, slot: usize) -> EnergyRecord {
        let m = &self.members[slot];
        let kinetic = self.physics.kinetic(&m.v[1..=self.n]);
        let potential = self
            .physics
            .potential_walls_at(&m.x[1..=self.n], [m.x[0], m.x[self.n + 1]]);
        EnergyRecord {
            kinetic_mg_mm2_per_us2: kinetic,
            potential_mg_mm2_per_us2: potential,
            total_mg_mm2_per_us2: kinetic + potential,
        }
    }

    /// E + W_dissipated − W_drive: what the scheme conserves.
    fn total_energies(&self, out: &mut Vec<f64>) {
        out.clear();
        out.extend((0..self.members.len()).map(|s| {
            let m = &self.members[s];
            self.energy(s).total_mg_mm2_per_us2 + m.dissipated - m.drive_work
        }));
    }

    fn dissipated(&self, slot: usize) -> f64 {
        self.members[slot].dissipated
    }

    fn restore_dissipated(&mut self, slot: usize, dissipated: f64) {
        self.members[slot].dissipated = dissipated;
    }

    fn wall_impulse(&self, slot: usize) -> [f64; 2] {
        self.members[slot].impulse
    }

    fn is_finite(&self) -> bool {
        self.members.iter().all(|m| {
            m.x.iter().all(|&z| displacement_is_sane(z)) && m.v.iter().all(|z| z.is_finite())
        })
    }

    fn x_of(&self, slot: usize, out: &mut [f64]) {
        out.copy_from_slice(&self.members[slot].x[1..=self.n]);
    }

    fn v_of(&self, slot: usize, out: &mut [f64]) {
        out.copy_from_slice(&self.members[slot].v[1..=self.n]);
    }

    fn all_xv(&self, x: &mut [f64], v: &mut [f64]) {
        let n = self.n;
        for (s, m) in self.members.iter().enumerate() {
            x[s * n..(s + 1) * n].copy_from_slice(&m.x[1..=n]);
            v[s * n..(s + 1) * n].copy_from_slice(&m.v[1..=n]);
        }
    }

    fn restore(&mut self, slot: usize, x: &[f64], v: &[f64], wall_impulse: [f64; 2]) {
        let n = self.n;
        let m = &mut self.members[slot];
        m.x[1..=n].copy_from_slice(x);
        m.v[1..=n].copy_from_slice(v);
        m.impulse = wall_impulse;
    }

    fn variant(&self) -> &'static str {
        // Exact: plain IEEE arithmetic (no fused multiply-add), correctly
        // rounded square roots, `powi` and `powf`, no target-feature
        // build. AVX2: the same, but the powers `powf` would take.
        match self.kernel {
            Kernel::Avx2 => "avx2",
            _ => "exact",
        }
    }
}
