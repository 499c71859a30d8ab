//! The single-chain engine: one member, velocity Verlet over the padded
//! lanes of [`ChainState`] ([`crate::integrator::velocity_verlet`]); a
//! long chain splits its grains over the run's threads
//! ([`crate::integrator::velocity_verlet::split`]), its bits the same
//! whatever the threads.

use chain_io::EnergyRecord;

use super::kernel::Kernel;
use super::{Engine, EngineId, EngineKind};
use crate::integrator::{ChainState, Integrator, VelocityVerlet};

pub(crate) struct SingleEngine {
    state: ChainState,
    scheme: VelocityVerlet,
    kernel: Kernel,
    /// The threads a long chain's blocks may split over.
    threads: usize,
}

impl SingleEngine {
    /// The chain at displacements `x0` (the touching positions, or a
    /// static state with the walls moved in) with velocities `v0`, its
    /// blocks on up to `threads` threads.
    pub fn new(
        kernel: Kernel,
        physics: &chain_physics::Chain,
        x0: &[f64],
        v0: &[f64],
        threads: usize,
    ) -> SingleEngine {
        SingleEngine {
            state: ChainState::from_chain_at(physics.clone(), x0, v0),
            scheme: VelocityVerlet::with_kernel(kernel),
            kernel,
            threads,
        }
    }
}

impl Engine for SingleEngine {
    fn raise_overlap_floor(&mut self, speed: f64) {
        self.state.raise_overlap_floor(speed);
    }

    fn id(&self) -> EngineId {
        EngineId {
            kind: EngineKind::Single,
            kernel: self.kernel,
        }
    }

    fn members(&self) -> usize {
        1
    }

    fn advance(&mut self, dt: f64, steps: u64) {
        self.scheme
            .advance_on(&mut self.state, dt, steps, self.threads);
    }

    fn energy(&self, _slot: usize) -> EnergyRecord {
        self.state.energy()
    }

    fn total_energies(&self, out: &mut Vec<f64>) {
        out.clear();
        out.push(self.state.energy().total_mg_mm2_per_us2);
    }

    fn wall_impulse(&self, _slot: usize) -> [f64; 2] {
        self.state.wall_impulse()
    }

    fn is_finite(&self) -> bool {
        self.state.is_finite()
    }

    fn x_of(&self, _slot: usize, out: &mut [f64]) {
        out.copy_from_slice(self.state.x());
    }

    fn v_of(&self, _slot: usize, out: &mut [f64]) {
        out.copy_from_slice(self.state.v());
    }

    fn all_xv(&self, x: &mut [f64], v: &mut [f64]) {
        x.copy_from_slice(self.state.x());
        v.copy_from_slice(self.state.v());
    }

    fn restore(&mut self, _slot: usize, x: &[f64], v: &[f64], wall_impulse: [f64; 2]) {
        self.state.restore(x, v, wall_impulse);
    }

    fn variant(&self) -> &'static str {
        self.scheme.variant()
    }

    fn chain_state(&self) -> Option<&ChainState> {
        Some(&self.state)
    }
}
