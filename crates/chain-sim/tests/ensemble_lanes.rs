//! The ensemble kernels against the single-chain kernels, bit for bit.

use chain_sim::integrator::ensemble::{EnsembleKernel, EnsembleState};
use chain_sim::integrator::{ChainState, Integrator, Kernel, VelocityVerlet};
use chain_sim::{Chain, Overrides, Plan, RunConfig, load_config};

fn preset(name: &str) -> (Chain, Plan) {
    let loaded = load_config(&format!("preset:{name}"), &Overrides::default()).unwrap();
    let chain = Chain::from_config(&loaded.config, "test").unwrap();
    let plan = Plan::from_config(&loaded.config, &chain, "test").unwrap();
    let _: &RunConfig = &loaded.config;
    (chain, plan)
}

/// Member m's initial velocities: the kick plus a small deterministic
/// perturbation of every grain (not the production derivation; any state
/// will do for bit-identity).
fn members(chain: &Chain, k: usize) -> Vec<Vec<f64>> {
    (0..k)
        .map(|m| {
            chain
                .v0
                .iter()
                .enumerate()
                .map(|(i, v)| {
                    v + if m == 0 {
                        0.0
                    } else {
                        1e-9 * ((m * 31 + i * 17) % 13) as f64 - 6e-9
                    }
                })
                .collect()
        })
        .collect()
}

fn compare(name: &str, k: usize, blocks: &[u64], single: Kernel, lanes: EnsembleKernel) {
    let (chain, plan) = preset(name);
    let v0 = members(&chain, k);
    let mut ens = EnsembleState::new(&chain.masses(), &chain.prefactors(), &v0);
    for &steps in blocks {
        ens.advance(lanes, plan.dt_us, steps);
    }
    let n = chain.len();
    let (mut x, mut v) = (vec![0.0; n], vec![0.0; n]);
    for (m, vm) in v0.iter().enumerate() {
        let mut s = ChainState::new(&chain.masses(), &chain.prefactors(), vm);
        let mut vv = VelocityVerlet::with_kernel(single);
        for &steps in blocks {
            vv.advance(&mut s, plan.dt_us, steps);
        }
        ens.x_of(m, &mut x);
        ens.v_of(m, &mut v);
        for i in 0..n {
            assert_eq!(
                x[i].to_bits(),
                s.x()[i].to_bits(),
                "{name} member {m} grain {} x",
                i + 1
            );
            assert_eq!(
                v[i].to_bits(),
                s.v()[i].to_bits(),
                "{name} member {m} grain {} v",
                i + 1
            );
        }
        let (a, b) = (ens.wall_impulse(m), s.wall_impulse());
        assert_eq!(
            a[0].to_bits(),
            b[0].to_bits(),
            "{name} member {m} left impulse"
        );
        assert_eq!(
            a[1].to_bits(),
            b[1].to_bits(),
            "{name} member {m} right impulse"
        );
        assert_eq!(ens.overlap_floor(m), s.overlap_floor());
    }
}

#[test]
fn exact_lanes_are_bit_identical_to_single_exact_runs() {
    // 11 members: one full group and a partial one.
    let long: Vec<u64> = std::iter::repeat_n(1024, 300)
        .chain([700, 1, 1024])
        .collect();
    compare(
        "steel-n38-dw-19",
        11,
        &long,
        Kernel::Exact,
        EnsembleKernel::Exact,
    );
    compare(
        "toy-n39-3-rubber",
        5,
        &[1024, 333, 1024],
        Kernel::Exact,
        EnsembleKernel::Exact,
    );
}

#[test]
fn fast_lanes_are_bit_identical_to_single_fast_runs() {
    if !std::arch::is_x86_feature_detected!("avx512f") {
        eprintln!("no AVX-512 here: the fast lanes are the exact lanes (tested above)");
        return;
    }
    let long: Vec<u64> = std::iter::repeat_n(1024, 300)
        .chain([700, 1, 1024])
        .collect();
    compare(
        "steel-n38-dw-19",
        9,
        &long,
        Kernel::Fastest,
        EnsembleKernel::Fast,
    );
    compare(
        "homogeneous-n38-teflon",
        8,
        &[1024, 55, 1024],
        Kernel::Fastest,
        EnsembleKernel::Fast,
    );
}

#[test]
#[ignore]
fn speed() {
    for (name, k) in [("steel-n38-dw-19", 32usize), ("sweep-steel-n320", 32)] {
        let (chain, plan) = preset(name);
        let v0 = members(&chain, k);
        for kernel in [EnsembleKernel::Fast, EnsembleKernel::Exact] {
            let mut ens = EnsembleState::new(&chain.masses(), &chain.prefactors(), &v0);
            let t = std::time::Instant::now();
            let blocks = 100;
            for _ in 0..blocks {
                ens.advance(kernel, plan.dt_us, 1024);
            }
            let ns = t.elapsed().as_secs_f64() * 1e9
                / (blocks as f64 * 1024.0 * k as f64 * chain.len() as f64);
            println!("{name} K={k} {kernel:?}: {ns:.3} ns per member-grain-step");
        }
        let mut s = ChainState::new(&chain.masses(), &chain.prefactors(), &chain.v0);
        let mut vv = VelocityVerlet::with_kernel(Kernel::Fastest);
        let t = std::time::Instant::now();
        for _ in 0..1000 {
            vv.advance(&mut s, plan.dt_us, 1024);
        }
        let ns = t.elapsed().as_secs_f64() * 1e9 / (1000.0 * 1024.0 * chain.len() as f64);
        println!("{name} single fastest: {ns:.3} ns per grain-step");
    }
}
