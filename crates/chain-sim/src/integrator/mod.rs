//! Time integrators, one file each, behind one interface.
//!
//! Every scheme advances a [`ChainState`] by whole steps of a fixed `dt`,
//! starting and ending *synchronised* (positions and velocities at the same
//! instant, contact forces consistent with the positions), so that the
//! driver can sample, check energy and switch schemes between calls.
//!
//! | scheme | file | order | notes |
//! |---|---|---|---|
//! | velocity Verlet | [`velocity_verlet`] | 2 | symplectic, time-reversible; the paper's scheme |

mod avx2;
pub(crate) mod avx2_pow;
mod avx512;
pub mod ensemble;
pub mod state;
pub mod velocity_verlet;

pub use crate::engine::kernel::Kernel;
pub use state::ChainState;
pub use velocity_verlet::VelocityVerlet;

/// A time-stepping scheme for the Hertzian chain.
pub trait Integrator {
    /// The name recorded in a trajectory's metadata (`velocity-verlet`).
    fn name(&self) -> &'static str;

    /// The compiled variant that runs on this machine (recorded beside the
    /// name: results are bit-identical for the same name and variant).
    fn variant(&self) -> &'static str;

    /// Advances `state` by `steps` steps of `dt_us`. On entry and on exit
    /// the state is synchronised.
    fn advance(&mut self, state: &mut ChainState, dt_us: f64, steps: u64);
}

/// The canonical name of the scheme a config names (`None` is the
/// default), or `None` for a scheme there is not. The engines
/// ([`crate::engine`]) integrate it.
pub fn scheme(name: Option<&str>) -> Option<&'static str> {
    match name.unwrap_or("velocity-verlet") {
        "velocity-verlet" | "verlet" => Some("velocity-verlet"),
        _ => None,
    }
}

/// The names `scheme` knows, for error messages.
pub const KNOWN: &[&str] = &["velocity-verlet"];
