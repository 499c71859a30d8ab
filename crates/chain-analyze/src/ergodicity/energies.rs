//! Each grain's energy e_i, with the contacts' potential shared so that
//! the grains' energies sum to the chain's E = K + V.

use chain_physics::{Chain, hertz, power_law};

/// Every grain's energy e_i into `out` (length N): m_i v_i²/2, half of each
/// grain–grain contact's potential (a δ^{5/2}, or k δ^{p+1}/(p+1) for a
/// power law), all of a wall contact's.
/// Σ e_i = `chain.energy(x, v)` up to rounding.
pub fn grain_energies(chain: &Chain, x: &[f64], v: &[f64], out: &mut [f64]) {
    let n = chain.len();
    let a = chain.prefactors();
    let m = chain.masses();
    // Each contact's V by its own law (Hertz a δ^{5/2} unless the run set
    // a power law).
    let potential = |k: usize, delta: f64| match chain.laws() {
        None => hertz::potential(a[k], delta),
        Some(laws) => power_law::potential(laws[k].exponent, laws[k].stiffness, delta),
    };
    for i in 0..n {
        out[i] = 0.5 * m[i] * v[i] * v[i];
    }
    out[0] += potential(0, Chain::left_overlap(x));
    out[n - 1] += potential(n, Chain::right_overlap(x));
    for k in 1..n {
        let half = 0.5 * potential(k, hertz::overlap(x[k - 1], x[k]));
        out[k - 1] += half;
        out[k] += half;
    }
}
