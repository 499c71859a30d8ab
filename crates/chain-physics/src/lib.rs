//! The physics of the chain toolkit in one place: the Hertz contact law and
//! the exact results the simulator, the analyses and the tests are held to.
//!
//! | module | what | paper |
//! |---|---|---|
//! | [`hertz`] | overlap, potential a δ^{5/2}, force (5/2) a δ^{3/2}, the prefactor a, effective radius, reduced mass, two-body collision (δ_max, t_c, the time above a fraction of δ_max) | Eq. (1) |
//! | [`power_law`] | F = k δ^p, V = k δ^{p+1}/(p+1), the two-body collision for any p (δ_max, t_c with a Beta function), the time-scaling exponent | the next study |
//! | [`dissipation`] | viscous and viscoelastic damping, the clamp, the two-body restitution (exact for a linear spring, integrated otherwise) and the γ that gives a restitution | the next study |
//! | [`drive`] | prescribed motion of a wall or grain (sine, polynomial, frozen) as X(τ), V(τ); the work a driver does | the next study |
//! | [`statics`] | the chain at rest under a precompression and gravity: contact forces, overlaps, positions; normal modes about it | the next study |
//! | [`elastic`] | D from two materials, ρD, the clock factor (ρD/ρD_ref)^{2/5} | Eq. (2), Sec. III |
//! | [`chain`] | a chain's masses and prefactors and the sums over it: K, V, wall forces, contacts | Sec. II |
//! | [`equilibrium`] | the virial ⟨K⟩/E = 5/9, κ_eq = √(8/(9N+10)) | Sec. III |
//!
//! Every other crate calls these functions rather than writing the law
//! again: the kernels of `chain-sim` keep their own lane layouts, but
//! their scalar reference and their tests use this crate.
//!
//! # Example
//!
//! A steel grain kicked into a steel wall: how deep and how long.
//!
//! ```
//! use chain_physics::{elastic, hertz};
//!
//! let steel = elastic::compliance(193.0, 0.305);
//! let d_w = elastic::contact_d(steel, steel);
//! let a = hertz::prefactor(d_w, hertz::effective_radius_on_wall(6.0));
//! let m = 7.82 * 4.0 / 3.0 * std::f64::consts::PI * 6.0f64.powi(3);
//! let mu = hertz::reduced_mass_on_wall(m);
//! let t_c = hertz::contact_time(mu, a, 9.899e-5);
//! assert!((t_c - 68.0).abs() < 1.0, "{t_c}"); // µs
//! ```

#![warn(missing_docs)]

pub mod chain;
pub mod dissipation;
pub mod drive;
pub mod elastic;
pub mod equilibrium;
pub mod hertz;
pub mod power_law;
pub mod statics;

pub use chain::{Chain, ContactCount, Side};
