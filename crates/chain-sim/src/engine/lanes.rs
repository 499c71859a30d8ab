//! The lanes engine: any number of members of one chain, one per SIMD
//! lane in groups of 8 lanes ([`crate::integrator::ensemble`]), laid out
//! for the threads that run them; each member bit-identical to a single
//! run of the same kernel.

use chain_io::EnergyRecord;

use super::kernel::Kernel;
use super::{Engine, EngineId, EngineKind};
use crate::integrator::ensemble::{self, EnsembleState, Group, Shared};

pub(crate) struct LanesEngine {
    state: EnsembleState,
    kernel: Kernel,
}

impl LanesEngine {
    /// The members at displacements `x0` (the touching positions, or a
    /// static state with the walls moved in) with velocities `v0s[slot]`,
    /// in groups laid out for `threads` threads ([`ensemble::layout`]).
    pub fn new(
        kernel: Kernel,
        physics: &chain_physics::Chain,
        x0: &[f64],
        v0s: &[Vec<f64>],
        threads: usize,
    ) -> LanesEngine {
        let widths = ensemble::layout(v0s.len(), threads, kernel);
        LanesEngine {
            state: EnsembleState::laid_out(physics, x0, v0s, widths),
            kernel,
        }
    }
}

impl Engine for LanesEngine {
    fn raise_overlap_floor(&mut self, speed: f64) {
        self.state.raise_overlap_floor(speed);
    }

    fn id(&self) -> EngineId {
        EngineId {
            kind: EngineKind::Lanes,
            kernel: self.kernel,
        }
    }

    fn members(&self) -> usize {
        self.state.members()
    }

    fn advance(&mut self, dt: f64, steps: u64) {
        self.state.advance(self.kernel, dt, steps);
    }

    fn energy(&self, slot: usize) -> EnergyRecord {
        self.state.energy(slot)
    }

    fn total_energies(&self, out: &mut Vec<f64>) {
        self.state.total_energies(out);
    }

    fn wall_impulse(&self, slot: usize) -> [f64; 2] {
        self.state.wall_impulse(slot)
    }

    fn is_finite(&self) -> bool {
        self.state.is_finite()
    }

    fn x_of(&self, slot: usize, out: &mut [f64]) {
        self.state.x_of(slot, out);
    }

    fn v_of(&self, slot: usize, out: &mut [f64]) {
        self.state.v_of(slot, out);
    }

    fn all_xv(&self, x: &mut [f64], v: &mut [f64]) {
        self.state.x_all(x);
        self.state.v_all(v);
    }

    fn restore(&mut self, slot: usize, x: &[f64], v: &[f64], wall_impulse: [f64; 2]) {
        self.state.restore(slot, x, v, wall_impulse);
    }

    fn parts(&self) -> usize {
        self.state.groups()
    }

    fn split(&mut self, dt: f64) -> Option<(Shared<'_>, Vec<Group<'_>>)> {
        Some(self.state.split(self.kernel, dt))
    }
}
