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

mod avx512;
pub mod ensemble;
pub mod state;
pub mod velocity_verlet;

pub use state::ChainState;
pub use velocity_verlet::{Kernel, VelocityVerlet};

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

/// The scheme named in a config (`None` is the default).
/// `exact` asks for the bit-reproducible variant where a scheme has one.
pub fn by_name(name: Option<&str>, exact: bool) -> Option<Box<dyn Integrator + Send>> {
    let kernel = if exact {
        Kernel::Exact
    } else {
        Kernel::Fastest
    };
    match name.unwrap_or("velocity-verlet") {
        "velocity-verlet" | "verlet" => Some(Box::new(VelocityVerlet::with_kernel(kernel))),
        _ => None,
    }
}

/// The names `by_name` knows, for error messages.
pub const KNOWN: &[&str] = &["velocity-verlet"];
