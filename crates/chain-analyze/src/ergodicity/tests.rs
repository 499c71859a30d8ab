//! Exact checks of the grain energies (by hand, and Σ e_i = E) and of
//! the line fit.

use super::stats::LineFit;
use super::*;

#[test]
fn grain_energies_split_contacts_and_give_walls_to_their_grain() {
    let chain = Chain::new(vec![1.0, 2.0, 3.0], vec![5.0, 7.0, 11.0, 13.0]);
    // δ_0 = 0.01 (left wall), δ_1 = −0.03, δ_2 = 0.05, δ_3 = −0.03.
    let x = [-0.01, 0.02, -0.03];
    let v = [0.3, -0.2, 0.1];
    let mut e = [0.0; 3];
    grain_energies(&chain, &x, &v, &mut e);
    let v0 = 5.0 * 0.01f64.powf(2.5);
    let v2 = 11.0 * 0.05f64.powf(2.5);
    assert!((e[0] - (0.045 + v0)).abs() < 1e-15);
    assert!((e[1] - (0.04 + 0.5 * v2)).abs() < 1e-15);
    assert!((e[2] - (0.015 + 0.5 * v2)).abs() < 1e-15);
    let sum: f64 = e.iter().sum();
    assert!((sum / chain.energy(&x, &v) - 1.0).abs() < 1e-14);
}

#[test]
fn grain_energies_of_power_law_contacts_sum_to_the_chains_energy() {
    use chain_physics::power_law::Law;
    let law = |exponent, stiffness| Law {
        exponent,
        stiffness,
    };
    let laws = vec![law(1.0, 5.0), law(2.5, 7.0), law(4.0, 11.0), law(1.5, 13.0)];
    let chain = Chain::with_laws(vec![1.0, 2.0, 3.0], laws);
    // δ_0 = 0.01 (left wall, p = 1), δ_2 = 0.05 (p = 4); the others open.
    let x = [-0.01, 0.02, -0.03];
    let v = [0.3, -0.2, 0.1];
    let mut e = [0.0; 3];
    grain_energies(&chain, &x, &v, &mut e);
    let v0 = 5.0 * 0.01f64.powi(2) / 2.0;
    let v2 = 11.0 * 0.05f64.powi(5) / 5.0;
    assert!((e[0] - (0.045 + v0)).abs() < 1e-15, "{e:?}");
    assert!((e[1] - (0.04 + 0.5 * v2)).abs() < 1e-15, "{e:?}");
    assert!((e[2] - (0.015 + 0.5 * v2)).abs() < 1e-15, "{e:?}");
    let sum: f64 = e.iter().sum();
    assert!((sum / chain.energy(&x, &v) - 1.0).abs() < 1e-14);
}

#[test]
fn the_line_fit_is_exact_on_a_line() {
    let mut f = LineFit::default();
    for i in 0..10 {
        f.push(i as f64, 3.0 + 0.5 * i as f64);
    }
    let (s, c, r2) = f.line().unwrap();
    assert!((s - 0.5).abs() < 1e-14 && (c - 3.0).abs() < 1e-13 && (r2 - 1.0).abs() < 1e-14);
    let mut g = LineFit::default();
    for (t, r) in [(0.0, 1.0), (1.0, -1.0), (2.0, 1.0), (3.0, -1.0)] {
        g.push(t, r);
    }
    // slope −0.4, R² = 0.2 (by hand: c_tr = −2, c_tt = 5, c_rr = 4).
    let (s, _, r2) = g.line().unwrap();
    assert!((s + 0.4).abs() < 1e-15 && (r2 - 0.2).abs() < 1e-15);
}
