//! The ensemble kernels against the single-chain kernels, bit for bit.

use chain_sim::engine::kernel::KernelRequest;
use chain_sim::integrator::ensemble::EnsembleState;
use chain_sim::integrator::{ChainState, Integrator, Kernel, VelocityVerlet};
use chain_sim::{Chain, Overrides, Plan, RunConfig, Simulation, SimulationOptions, load_config};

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

fn compare(name: &str, k: usize, blocks: &[u64], single: Kernel, lanes: Kernel) {
    compare_laid_out(name, k, blocks, single, lanes, 1);
}

/// As [`compare`], the members laid out for `threads` threads (half
/// groups where that balances them).
fn compare_laid_out(
    name: &str,
    k: usize,
    blocks: &[u64],
    single: Kernel,
    lanes: Kernel,
    threads: usize,
) {
    let (chain, plan) = preset(name);
    let v0 = members(&chain, k);
    let mut ens = EnsembleState::new_for(&chain.masses(), &chain.prefactors(), &v0, lanes, threads);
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
    compare("steel-n38-dw-19", 11, &long, Kernel::Exact, Kernel::Exact);
    compare(
        "toy-n39-3-rubber",
        5,
        &[1024, 333, 1024],
        Kernel::Exact,
        Kernel::Exact,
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
    compare("steel-n38-dw-19", 9, &long, Kernel::Avx512, Kernel::Avx512);
    compare(
        "homogeneous-n38-teflon",
        8,
        &[1024, 55, 1024],
        Kernel::Avx512,
        Kernel::Avx512,
    );
}

#[test]
fn avx2_lanes_are_bit_identical_to_single_avx2_runs() {
    if !(std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma"))
    {
        eprintln!("no AVX2 and FMA here: the AVX2 lanes are the exact lanes (tested above)");
        return;
    }
    let long: Vec<u64> = std::iter::repeat_n(1024, 300)
        .chain([700, 1, 1024])
        .collect();
    // 11 members: one full group and a partial one.
    compare("steel-n38-dw-19", 11, &long, Kernel::Avx2, Kernel::Avx2);
    compare(
        "homogeneous-n38-teflon",
        8,
        &[1024, 55, 1024],
        Kernel::Avx2,
        Kernel::Avx2,
    );
    compare(
        "toy-n39-3-rubber",
        5,
        &[1024, 333, 1024],
        Kernel::Avx2,
        Kernel::Avx2,
    );
}

/// Chains of 1, 2, 3 and 5 grains (the lanes sweep's first and last
/// contacts meet or nearly), every kernel this CPU runs: each member
/// bit-identical to its single run.
#[test]
fn short_chains_are_bit_identical_lanes_and_single() {
    let cpu = chain_sim::engine::cpu::Cpu::this();
    for n in [1usize, 2, 3, 5] {
        let masses: Vec<f64> = (0..n).map(|i| 1.0 + 0.3 * i as f64).collect();
        let a: Vec<f64> = (0..=n).map(|k| 0.8 + 0.1 * k as f64).collect();
        let v0: Vec<Vec<f64>> = (0..3)
            .map(|m| {
                (0..n)
                    .map(|i| 1e-3 * (1 + m + i) as f64 * if i % 2 == 0 { 1.0 } else { -1.0 })
                    .collect()
            })
            .collect();
        for kernel in Kernel::available(&cpu) {
            let mut ens = EnsembleState::new(&masses, &a, &v0);
            for steps in [100, 1, 37] {
                ens.advance(kernel, 0.01, steps);
            }
            for (m, vm) in v0.iter().enumerate() {
                let mut s = ChainState::new(&masses, &a, vm);
                let mut vv = VelocityVerlet::with_kernel(kernel);
                for steps in [100, 1, 37] {
                    vv.advance(&mut s, 0.01, steps);
                }
                let (mut x, mut v) = (vec![0.0; n], vec![0.0; n]);
                ens.x_of(m, &mut x);
                ens.v_of(m, &mut v);
                let bits = |z: &[f64]| z.iter().map(|z| z.to_bits()).collect::<Vec<_>>();
                let case = format!("{kernel:?}, N = {n}, member {m}");
                assert_eq!(bits(&x), bits(s.x()), "{case}: x");
                assert_eq!(bits(&v), bits(s.v()), "{case}: v");
                assert_eq!(
                    bits(&ens.wall_impulse(m)),
                    bits(&s.wall_impulse()),
                    "{case}"
                );
                assert!(x.iter().any(|&x| x != 0.0), "{case}: nothing moved");
            }
        }
    }
}

/// The ensemble kernels in half groups (4 members in a group's low
/// lanes, as the layout for 2 threads lays out K = 8 and K = 5) and in
/// mixed layouts are bit-identical to single runs of the same kernel,
/// the portable kernel to single exact runs too.
#[test]
fn half_groups_are_bit_identical_to_single_runs() {
    use chain_sim::integrator::ensemble::{HALF, LANES, layout};
    let blocks = [1024, 333, 1024, 1, 700];
    let mut kernels = vec![
        (Kernel::Exact, Kernel::Exact),
        (Kernel::Portable, Kernel::Portable),
        (Kernel::Exact, Kernel::Portable),
    ];
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        kernels.push((Kernel::Avx2, Kernel::Avx2));
    } else {
        eprintln!("no AVX2 and FMA here: the AVX2 half groups are not tested");
    }
    for (single, lanes) in kernels {
        assert_eq!(layout(8, 2, lanes), [HALF, HALF]);
        assert_eq!(layout(5, 2, lanes), [HALF, HALF]);
        assert_eq!(layout(19, 2, lanes), [LANES, HALF, LANES]);
        for (k, threads) in [(8, 2), (5, 2), (19, 2), (11, 1), (3, 3)] {
            compare_laid_out("steel-n38-dw-19", k, &blocks, single, lanes, threads);
        }
    }
}

/// K = 8 and K = 5 split over 2 threads (two half groups, one each) give
/// every member's rows, energy checks and wall impulses bit for bit as 1
/// thread, for every kernel this CPU runs.
#[test]
fn small_ensembles_split_over_two_threads_bit_for_bit() {
    let mut kernels = vec![KernelRequest::Exact, KernelRequest::Portable];
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        kernels.push(KernelRequest::Avx2);
    }
    for kernel in kernels {
        for k in [8, 5] {
            let mut serial = simulation_on("steel-n38-dw-19", k, 10.0, 40, kernel, 1);
            let reference = serial_rows(&mut serial);
            assert!(reference.iter().any(|&b| b != 0));
            let mut sim = simulation_on("steel-n38-dw-19", k, 10.0, 40, kernel, 2);
            let rows = threaded_rows(&mut sim, &[1, 7, 3]);
            let case = format!("{kernel:?}, K = {k}");
            assert!(rows == reference, "{case}: the rows differ");
            assert_eq!(sim.snapshot(), serial.snapshot(), "{case}");
            assert_eq!(
                sim.max_rel_energy_error().to_bits(),
                serial.max_rel_energy_error().to_bits(),
                "{case}"
            );
        }
    }
}

/// An ensemble of `k` members of `name`, `samples` samples every
/// `every_us`.
fn simulation(
    name: &str,
    k: i64,
    every_us: f64,
    samples: u64,
    exact: bool,
    threads: usize,
) -> Simulation {
    let kernel = KernelRequest::from_exact(exact);
    simulation_on(name, k, every_us, samples, kernel, threads)
}

/// As [`simulation`], on the kernel `kernel` asks for.
fn simulation_on(
    name: &str,
    k: i64,
    every_us: f64,
    samples: u64,
    kernel: KernelRequest,
    threads: usize,
) -> Simulation {
    let overrides = Overrides {
        members: Some(k),
        sample_every_us: Some(every_us),
        t_end_us: Some(every_us * (samples - 1) as f64),
        ..Overrides::default()
    };
    let loaded = load_config(&format!("preset:{name}"), &overrides).unwrap();
    let options = SimulationOptions {
        kernel,
        threads,
        ..SimulationOptions::default()
    };
    Simulation::with_options(&loaded.config, "test", options).unwrap()
}

/// Every sample's rows, sample by sample: the serial reference.
fn serial_rows(sim: &mut Simulation) -> Vec<u64> {
    let kn = sim.chain.len() * sim.members().len();
    let (mut x, mut v) = (vec![0.0; kn], vec![0.0; kn]);
    let mut rows = Vec::new();
    while sim.has_next() {
        sim.advance_to_next_sample("test").unwrap();
        sim.all_xv(&mut x, &mut v);
        rows.extend(x.iter().chain(&v).map(|z| z.to_bits()));
    }
    rows
}

/// The same samples through `advance_samples`, in calls of `counts`
/// samples (cycled) until the last sample.
fn threaded_rows(sim: &mut Simulation, counts: &[u64]) -> Vec<u64> {
    let kn = sim.chain.len() * sim.members().len();
    let mut rows = Vec::new();
    for &count in counts.iter().cycle() {
        let count = count.min(sim.plan.samples - 1 - sim.sample());
        if count == 0 {
            break;
        }
        let (mut x, mut v) = (
            vec![0.0; kn * count as usize],
            vec![0.0; kn * count as usize],
        );
        sim.advance_samples(count, &mut x, &mut v, "test").unwrap();
        for (xs, vs) in x.chunks(kn).zip(v.chunks(kn)) {
            rows.extend(xs.iter().chain(vs).map(|z| z.to_bits()));
        }
    }
    rows
}

/// The groups of 8 members shared out over threads give every member's
/// trajectory, energy checks and wall impulses bit for bit as the serial
/// loop: 19 members (two full groups and a partial one) over 1, 2 and 3
/// threads, with samples of fewer and of more steps than an energy-check
/// block (339 and 1695), for both kernels.
#[test]
fn threads_change_nothing_bit_for_bit() {
    for exact in [true, false] {
        for (every_us, samples) in [(10.0, 40), (50.0, 9)] {
            let mut serial = simulation("steel-n38-dw-19", 19, every_us, samples, exact, 1);
            let reference = serial_rows(&mut serial);
            assert!(reference.iter().any(|&b| b != 0));
            for threads in [1, 2, 3] {
                let mut sim = simulation("steel-n38-dw-19", 19, every_us, samples, exact, threads);
                let rows = threaded_rows(&mut sim, &[1, 7, 3]);
                let case = format!("exact {exact}, every {every_us} µs, {threads} threads");
                assert_eq!(rows.len(), reference.len(), "{case}");
                assert!(rows == reference, "{case}: the rows differ");
                assert_eq!(sim.snapshot(), serial.snapshot(), "{case}");
                assert_eq!(
                    sim.max_rel_energy_error().to_bits(),
                    serial.max_rel_energy_error().to_bits(),
                    "{case}"
                );
                assert!(!sim.has_next());
            }
        }
    }
}

/// A state that stops being finite is refused at the same sample, with
/// the same line, whichever threads ran it.
#[test]
fn a_blow_up_is_the_same_error_on_any_threads() {
    let overrides = Overrides {
        members: Some(17),
        dt_us: Some("40".into()),
        t_end_us: Some(20000.0),
        sample_every_us: Some(40.0),
        ..Overrides::default()
    };
    let loaded = load_config("preset:steel-n38-dw-19", &overrides).unwrap();
    let error = |threads: usize| {
        let options = SimulationOptions {
            threads,
            ..SimulationOptions::default()
        };
        let mut sim = Simulation::with_options(&loaded.config, "test", options).unwrap();
        let kn = sim.chain.len() * 17;
        let count = sim.plan.samples - 1;
        let (mut x, mut v) = (
            vec![0.0; kn * count as usize],
            vec![0.0; kn * count as usize],
        );
        let e = sim
            .advance_samples(count, &mut x, &mut v, "test")
            .expect_err("dt = 40 µs blows up");
        (e.to_string(), sim.sample())
    };
    let (line, at) = error(1);
    assert!(line.contains("no longer finite"), "{line}");
    assert!(at < 500, "stopped at sample {at}");
    assert_eq!(error(2), (line.clone(), at));
    assert_eq!(error(3), (line, at));
}

/// This thread's time on a CPU so far, s (Linux: /proc/thread-self/schedstat,
/// ns), so that time stolen by other processes does not count; the wall
/// clock elsewhere.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    Some(stat.split_whitespace().next()?.parse::<f64>().ok()? * 1e-9)
}

/// `work` timed on this thread's CPU time where the system says it, else
/// on the wall clock, s: the least of 5 rounds (a machine shared with
/// other work slows some rounds, never speeds one up).
fn timed(mut work: impl FnMut()) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let (t, c) = (std::time::Instant::now(), cpu_seconds());
        work();
        best = best.min(match (c, cpu_seconds()) {
            (Some(a), Some(b)) => b - a,
            _ => t.elapsed().as_secs_f64(),
        });
    }
    best
}

/// K = 8 on one thread (one group) against K = 8 laid out for two (two
/// half groups, one per thread), each thread's on-CPU time its own: the
/// two threads' speed-up is the one thread's time over the slower
/// thread's, what two free cores give (time stolen by other processes on
/// a shared machine does not count).
fn split_speed(name: &str, chain: &Chain, dt: f64, kernel: Kernel) {
    let v0 = members(chain, 8);
    let blocks = 40;
    let work = 1e-9 * blocks as f64 * 1024.0 * 8.0 * chain.len() as f64;
    let mut one = EnsembleState::new_for(&chain.masses(), &chain.prefactors(), &v0, kernel, 1);
    let t1 = timed(|| {
        for _ in 0..blocks {
            one.advance(kernel, dt, 1024);
        }
    });
    let mut two = EnsembleState::new_for(&chain.masses(), &chain.prefactors(), &v0, kernel, 2);
    let (shared, groups) = two.split(kernel, dt);
    let shared = &shared;
    let times: Vec<f64> = std::thread::scope(|scope| {
        let handles: Vec<_> = groups
            .into_iter()
            .map(|mut g| {
                scope.spawn(move || {
                    timed(|| {
                        for _ in 0..blocks {
                            g.advance(shared, 1024);
                        }
                    })
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let t2 = times.iter().fold(0.0f64, |a, &b| a.max(b));
    println!(
        "{name} K=8 lanes {kernel:?}: 1 thread {:.3}, 2 threads ({} groups) {:.3} ns per member-grain-step: {:.2}x",
        t1 / work,
        times.len(),
        t2 / work,
        t1 / t2
    );
}

/// `cargo test --release -p chain-sim --test ensemble_lanes speed --
/// --ignored --nocapture`: ns per member-grain-step of each kernel on
/// this CPU (on-CPU time), the lanes (K = 32; K = 8 on one and on two
/// threads) and the single chain.
#[test]
#[ignore]
fn speed() {
    for (name, k) in [("steel-n38-dw-19", 32usize), ("sweep-steel-n320", 32)] {
        let (chain, plan) = preset(name);
        let v0 = members(&chain, k);
        let cpu = chain_sim::engine::cpu::Cpu::this();
        for kernel in Kernel::available(&cpu) {
            let mut ens = EnsembleState::new(&chain.masses(), &chain.prefactors(), &v0);
            let blocks = 20;
            let s = timed(|| {
                for _ in 0..blocks {
                    ens.advance(kernel, plan.dt_us, 1024);
                }
            });
            let ns = s * 1e9 / (blocks as f64 * 1024.0 * k as f64 * chain.len() as f64);
            println!("{name} K={k} lanes {kernel:?}: {ns:.3} ns per member-grain-step");
        }
        for kernel in Kernel::available(&cpu) {
            split_speed(name, &chain, plan.dt_us, kernel);
        }
        for kernel in Kernel::available(&cpu) {
            let mut s = ChainState::new(&chain.masses(), &chain.prefactors(), &chain.v0);
            let mut vv = VelocityVerlet::with_kernel(kernel);
            let blocks = 6_000_000 / (1024 * chain.len());
            let t = timed(|| {
                for _ in 0..blocks {
                    vv.advance(&mut s, plan.dt_us, 1024);
                }
            });
            let ns = t * 1e9 / (blocks as f64 * 1024.0 * chain.len() as f64);
            println!("{name} single {kernel:?}: {ns:.3} ns per grain-step");
        }
    }
}
