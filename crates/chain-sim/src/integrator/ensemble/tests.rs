//! The ensemble layout, read-out and energies against their definitions.

use super::*;

/// The layouts share ⌈K/4⌉ vectors out evenly, and `runs` cuts them
/// where the layout meant: K = 8 on 2 threads is 4 + 4.
#[test]
fn layouts_balance_the_vectors_over_the_threads() {
    let four_wide = [Kernel::Exact, Kernel::Portable];
    for kernel in four_wide {
        assert_eq!(layout(8, 1, kernel), [LANES]);
        assert_eq!(layout(8, 2, kernel), [HALF, HALF]);
        assert_eq!(layout(5, 2, kernel), [HALF, HALF]);
        assert_eq!(layout(3, 2, kernel), [HALF]);
        assert_eq!(layout(11, 1, kernel), [LANES, HALF]);
        assert_eq!(layout(19, 2, kernel), [LANES, HALF, LANES]);
        assert_eq!(layout(32, 2, kernel), [LANES; 4]);
        assert_eq!(layout(12, 3, kernel), [HALF; 3]);
    }
    let v0 = |k: usize| vec![vec![0.0; 2]; k];
    let (masses, a) = ([1.0, 1.0], [1.0, 1.0, 1.0]);
    for (k, threads, counts) in [
        (8, 2, vec![1, 1]),
        (19, 2, vec![2, 1]),
        (19, 3, vec![1, 1, 1]),
        (32, 2, vec![2, 2]),
        (32, 3, vec![2, 2, 1]),
        (3, 2, vec![1]),
    ] {
        let mut s = EnsembleState::new_for(&masses, &a, &v0(k), Kernel::Exact, threads);
        let (_, groups) = s.split(Kernel::Exact, 0.1);
        assert_eq!(runs(&groups, threads), counts, "K = {k}, {threads} threads");
        let members: usize = groups.iter().map(|g| g.len()).sum();
        assert_eq!(members, k);
    }
}

/// The lanes' total energies are each member's `energy(m).total`, bit
/// for bit, also for a partly filled last group.
#[test]
fn total_energies_are_the_members_energies_bit_for_bit() {
    let masses = [1.0, 2.5, 0.7, 1.3];
    let a = [0.9, 1.1, 0.4, 2.0, 0.6];
    let v0: Vec<Vec<f64>> = (0..11)
        .map(|m| {
            (0..4)
                .map(|i| 1e-3 * ((m * 7 + i * 3) % 5) as f64 - 2e-3)
                .collect()
        })
        .collect();
    let mut s = EnsembleState::new(&masses, &a, &v0);
    s.advance(Kernel::Exact, 0.05, 300);
    let mut totals = Vec::new();
    s.total_energies(&mut totals);
    assert_eq!(totals.len(), 11);
    for (m, t) in totals.iter().enumerate() {
        assert_eq!(
            t.to_bits(),
            s.energy(m).total_mg_mm2_per_us2.to_bits(),
            "member {m}"
        );
    }
    assert!(totals.iter().any(|&t| t > 0.0));
}

/// All members at once, member-major, are each member's x_of / v_of.
#[test]
fn x_all_and_v_all_are_the_members_rows() {
    let masses = [1.0, 2.5, 0.7];
    let a = [0.9, 1.1, 0.4, 2.0];
    let v0: Vec<Vec<f64>> = (0..10)
        .map(|m| {
            (0..3)
                .map(|i| 1e-3 * ((m * 5 + i) % 7) as f64 - 3e-3)
                .collect()
        })
        .collect();
    let mut s = EnsembleState::new(&masses, &a, &v0);
    s.advance(Kernel::Exact, 0.05, 200);
    let (mut xs, mut vs) = (vec![0.0; 30], vec![0.0; 30]);
    s.x_all(&mut xs);
    s.v_all(&mut vs);
    for m in 0..10 {
        let (mut x, mut v) = (vec![0.0; 3], vec![0.0; 3]);
        s.x_of(m, &mut x);
        s.v_of(m, &mut v);
        assert_eq!(&xs[m * 3..m * 3 + 3], &x[..], "member {m}");
        assert_eq!(&vs[m * 3..m * 3 + 3], &v[..], "member {m}");
    }
    assert!(xs.iter().any(|&x| x != 0.0));
}
