//! `cargo bench -p chain-sim --bench kernel`: ns per grain-step of the
//! integration kernel alone (no output), for the two benchmark systems.
//!
//! `cargo bench -p chain-sim --bench kernel -- general P GAMMA STEPS
//! [KERNEL]`: the general engine alone on the system of [`general_json`]
//! instead, with KERNEL `fastest` (the default), `exact` or `avx2` (what
//! `make bench-sim` runs beside the C loop).
//!
//! `cargo bench -p chain-sim --bench kernel -- split N THREADS`: a long
//! single chain alone (N grains, every one kicked ±v0) on 1 and on
//! THREADS threads, every kernel, rounds alternating (its grains split
//! over the threads: `integrator::velocity_verlet::split`).
use std::time::Instant;

use chain_sim::engine::cpu::Cpu;
use chain_sim::engine::kernel::KernelRequest;
use chain_sim::engine::{self, ContactLaw, EngineKind, Needs};
use chain_sim::integrator::ensemble::EnsembleState;
use chain_sim::integrator::{ChainState, Integrator, Kernel, VelocityVerlet};
use chain_sim::{Chain, Plan, RunConfig};

fn system(n: usize, all_kicked: bool) -> (Chain, Plan) {
    let kicks: Vec<String> = if all_kicked {
        (1..=n)
            .map(|i| {
                format!(
                    "{{\"grain\": {i}, \"v_mm_per_us\": {}}}",
                    if i % 2 == 1 { 9.899e-5 } else { -9.899e-5 }
                )
            })
            .collect()
    } else {
        vec!["{\"grain\": 1, \"v_mm_per_us\": 9.899e-5}".into()]
    };
    let json = format!(
        r#"{{"grains": [{{"count": {n}, "radius_mm": 6.0, "material": "stainless-steel"}}],
        "walls": {{"left": {{"material": "stainless-steel"}}, "right": {{"d_w": 19.0}}}},
        "kicks": [{}], "t_end_us": 10000.0, "sample_every_us": 10.0}}"#,
        kicks.join(",")
    );
    let config = RunConfig::from_json(&json, "bench").unwrap();
    let chain = Chain::from_config(&config, "bench").unwrap();
    let plan = Plan::from_config(&config, &chain, "bench").unwrap();
    (chain, plan)
}

/// The general engine's benchmark system (bench/run.sh writes the same):
/// N = 100 steel grains (R = 6 mm) between steel walls, every grain
/// kicked, alternating ±v0, F = 10⁴ δ^p on every contact, walls included,
/// with viscous damping γ (clamped) when γ > 0.
fn general_json(p: f64, gamma: f64) -> String {
    let kicks: Vec<String> = (1..=100)
        .map(|i| {
            let v = if i % 2 == 1 { 9.899e-5 } else { -9.899e-5 };
            format!("{{\"grain\": {i}, \"v_mm_per_us\": {v}}}")
        })
        .collect();
    let damping = if gamma > 0.0 {
        format!(r#""damping": {{"model": "viscous", "gamma": {gamma}}},"#)
    } else {
        String::new()
    };
    format!(
        r#"{{"grains": [{{"count": 100, "radius_mm": 6.0, "material": "stainless-steel", "exponent": {p}, "stiffness": 1e4}}],
        "walls": {{"left": {{"material": "stainless-steel"}}, "right": {{"material": "stainless-steel"}}}},
        {damping} "kicks": [{}], "t_end_us": 30000.0, "sample_every_us": 10.0}}"#,
        kicks.join(",")
    )
}

/// `steps` steps of the general engine on [`general_json`] after 20 000
/// steps of warm-up, in blocks of 1000 (the time step: the config's auto),
/// with the kernel `request` resolves to for it (a run's own choice for
/// `fastest`).
fn general(p: f64, gamma: f64, steps: u64, request: KernelRequest) {
    let config = RunConfig::from_json(&general_json(p, gamma), "bench").unwrap();
    let chain = Chain::from_config(&config, "bench").unwrap();
    let plan = Plan::from_config(&config, &chain, "bench").unwrap();
    let physics = chain.physics();
    // A Hertz chain (p = 3/2) is priced for the general engine as a power
    // law: only this bench puts it there.
    let mut needs = Needs::of(&physics, 1);
    if needs.law == ContactLaw::Hertz {
        needs.law = ContactLaw::PowerLaw;
    }
    let id = engine::select(&needs, request, &Cpu::this())
        .expect("the general engine runs it")
        .id;
    assert_eq!(id.kind, EngineKind::General);
    let n = physics.len();
    let mut e = engine::build(id, &physics, &vec![0.0; n], std::slice::from_ref(&chain.v0));
    e.advance(plan.dt_us, 20_000);
    let t0 = Instant::now();
    let mut done = 0;
    while done < steps {
        let block = (steps - done).min(1000);
        e.advance(plan.dt_us, block);
        done += block;
    }
    let ns = t0.elapsed().as_secs_f64() * 1e9 / (done as f64 * n as f64);
    assert!(e.is_finite());
    // The energy dissipated and the kinetic energy left, as the C loop
    // prints them (W, K), to check that both integrate the same chain.
    println!(
        "general engine, p = {p}, gamma = {gamma}, kernel {}: {ns:.3} ns per grain-step, {done} steps of dt = {:e} µs (W = {:.6e}; K = {:.6e})",
        id.kernel.name(),
        plan.dt_us,
        e.dissipated(0),
        e.energy(0).kinetic_mg_mm2_per_us2
    );
}

/// A long single chain alone on 1 and on `threads` threads: 3 rounds of
/// both, alternating, each 2·10⁹ grain-steps in blocks of 1000 steps
/// after 200 steps of warm-up.
fn split(n: usize, threads: usize) {
    let (chain, plan) = system(n, true);
    for kernel in Kernel::available(&Cpu::this()).into_iter().rev() {
        let mut line = format!("N={n}, all kicked ±v0, kernel {}:", kernel.name());
        for _round in 0..3 {
            for t in [1, threads] {
                let mut state = ChainState::from_chain(chain.physics(), &chain.v0);
                let mut vv = VelocityVerlet::with_kernel(kernel);
                vv.advance_on(&mut state, plan.dt_us, 200, t);
                let steps = (2e9 as u64 / n as u64).max(1000).div_ceil(1000) * 1000;
                let t0 = Instant::now();
                for _ in 0..steps / 1000 {
                    vv.advance_on(&mut state, plan.dt_us, 1000, t);
                }
                let ns = t0.elapsed().as_secs_f64() * 1e9 / (steps as f64 * n as f64);
                line += &format!(" {t}: {ns:.3}");
            }
        }
        println!("{line} ns per grain-step");
    }
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    if args.first().map(String::as_str) == Some("general") {
        let arg = |i: usize| -> f64 { args[i].parse().expect("general P GAMMA STEPS [KERNEL]") };
        let request = match args.get(4).map(String::as_str) {
            None | Some("fastest") => KernelRequest::Fastest,
            Some("exact") => KernelRequest::Exact,
            Some("avx2") => KernelRequest::Avx2,
            Some(other) => panic!("general P GAMMA STEPS [KERNEL]: no kernel {other}"),
        };
        general(arg(1), arg(2), arg(3) as u64, request);
        return;
    }
    if args.first().map(String::as_str) == Some("split") {
        let arg = |i: usize| -> usize { args[i].parse().expect("split N THREADS") };
        split(arg(1), arg(2));
        return;
    }
    for (label, n, all) in [
        ("N=38, one end kicked", 38, false),
        ("N=1000, all kicked ±v0", 1000, true),
    ] {
        let (chain, plan) = system(n, all);
        for kernel in Kernel::available(&Cpu::this()).into_iter().rev() {
            let mut state = ChainState::from_chain(chain.physics(), &chain.v0);
            let mut vv = VelocityVerlet::with_kernel(kernel);
            // Warm up into the dynamics, then time.
            vv.advance(&mut state, plan.dt_us, 20_000);
            let target = 2e8 as u64;
            let steps = (target / n as u64).max(1000);
            let t0 = Instant::now();
            let mut done = 0;
            while done < steps {
                vv.advance(&mut state, plan.dt_us, 1000);
                done += 1000;
            }
            let ns = t0.elapsed().as_secs_f64() * 1e9 / (done as f64 * n as f64);
            println!(
                "{label}: {ns:.3} ns per grain-step (kernel {})",
                vv.kernel_name()
            );
        }
        // K members in lanes: ns per member-grain-step.
        let k = std::env::var("BENCH_MEMBERS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(32usize);
        let v0: Vec<Vec<f64>> = (0..k).map(|_| chain.v0.clone()).collect();
        let physics = chain.physics();
        for kernel in Kernel::available(&Cpu::this()).into_iter().rev() {
            let mut state = EnsembleState::new(physics.masses(), physics.prefactors(), &v0);
            state.advance(kernel, plan.dt_us, 20_000);
            let target = 2e9 as u64;
            let steps = (target / (n * k) as u64).max(1000);
            let t0 = Instant::now();
            let mut done = 0;
            while done < steps {
                state.advance(kernel, plan.dt_us, 1000);
                done += 1000;
            }
            let ns = t0.elapsed().as_secs_f64() * 1e9 / (done as f64 * (n * k) as f64);
            println!(
                "{label}, {k} members in lanes: {ns:.3} ns per member-grain-step (kernel {})",
                kernel.name()
            );
        }
    }
}
