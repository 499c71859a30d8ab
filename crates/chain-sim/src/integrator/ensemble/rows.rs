//! An ensemble group's lanes read out: as rows, member by member
//! ([`write_rows`]), and as the members' total energies
//! ([`group_energies`]).

use chain_physics::hertz;

use super::LANES;
use crate::integrator::state::{Lane, displacement_is_sane};

/// Lanes to rows for one group's slots (wall, grains, wall): member l's
/// N values at l·N of `out`, for as many members as `out` holds. Each
/// slot's cache line of 8 members is read once (a gather member by member
/// reads every line 8 times; at N = 1000 that was a tenth of the kernel's
/// time at every sample).
pub(super) fn write_rows(group: &[Lane], n: usize, out: &mut [f64]) {
    let lanes = out.len() / n;
    for (i, lane) in group[1..=n].iter().enumerate() {
        for (l, &value) in lane.0[..lanes].iter().enumerate() {
            out[l * n + i] = value;
        }
    }
}

pub(super) fn lanes_finite(buf: &[Lane]) -> bool {
    buf.iter().all(|l| l.0.iter().all(|z| z.is_finite()))
}

/// Whether every displacement is finite and within the limit
/// ([`crate::integrator::state::DISPLACEMENT_LIMIT_MM`]).
pub(super) fn lanes_sane_displacements(buf: &[Lane]) -> bool {
    buf.iter()
        .all(|l| l.0.iter().all(|&z| displacement_is_sane(z)))
}

/// One group's total energies K + V, bit for bit as
/// [`EnsembleState::energy`] computes them: per lane the operations of
/// `Chain::kinetic` and `Chain::potential` in their order, for eight
/// members at once. The energy is checked at every sample, and member by
/// member (a gather of 2N strided values and N + 1 scalar roots each) it
/// cost a fifth of the kernel's time at N = 38.
pub(super) fn group_energies(
    x: &[Lane],
    v: &[Lane],
    half_mass: &[f64],
    chain: &chain_physics::Chain,
) -> [f64; LANES] {
    let a = chain.prefactors();
    let n = half_mass.len();
    let mut kinetic = [0.0; LANES];
    for (i, h) in half_mass.iter().enumerate() {
        let vi = &v[i + 1].0;
        for l in 0..LANES {
            kinetic[l] += h * vi[l] * vi[l];
        }
    }
    // Contacts 0..=N join slots k, k + 1 (the wall slots hold the walls'
    // displacements, so these are the Chain's wall overlaps exactly).
    let contact = |k: usize| -> [f64; LANES] {
        let (x0, x1) = (&x[k].0, &x[k + 1].0);
        std::array::from_fn(|l| hertz::potential(a[k], hertz::overlap(x0[l], x1[l])))
    };
    let mut potential = contact(0);
    for k in 1..n {
        let p = contact(k);
        for l in 0..LANES {
            potential[l] += p[l];
        }
    }
    let last = contact(n);
    if chain.gravity() != 0.0 {
        // V = V_elastic + V_g, each member's V_g by
        // `Chain::gravity_potential`'s own expression.
        return std::array::from_fn(|l| {
            let x_l: Vec<f64> = x[1..=n].iter().map(|s| s.0[l]).collect();
            kinetic[l] + ((potential[l] + last[l]) + chain.gravity_potential(&x_l))
        });
    }
    std::array::from_fn(|l| kinetic[l] + (potential[l] + last[l]))
}
