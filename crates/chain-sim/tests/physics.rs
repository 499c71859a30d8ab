//! Physics against exact results: two-body Hertz collisions, complete
//! velocity transfer, energy and momentum conservation, the exact scaling
//! symmetry of the Hertz law, the virial theorem. Every test runs on every
//! kernel (see `integrator::velocity_verlet`).

use chain_physics::hertz;
use chain_sim::engine::kernel::KernelRequest;
use chain_sim::integrator::velocity_verlet::advance_exact_portable;
use chain_sim::integrator::{ChainState, Integrator, Kernel, VelocityVerlet};
use chain_sim::materials::lookup;
use chain_sim::{Chain, RunConfig, Simulation};

const V0: f64 = 9.899e-5;
const KERNELS: [Kernel; 3] = [Kernel::Avx512, Kernel::Avx2, Kernel::Exact];

fn steel_mass(r: f64) -> f64 {
    lookup("stainless-steel").unwrap().density_mg_per_mm3 * 4.0 / 3.0
        * std::f64::consts::PI
        * r.powi(3)
}

/// One grain between two walls, kicked towards the right one: a
/// sphere-on-flat collision. The walls touch the grain at rest, so the
/// contact starts at once, and ends when the grain is back at x = 0.
fn single_grain_collision(d_w: f64, kernel: Kernel) {
    let r = 6.0;
    let m = steel_mass(r);
    let a = hertz::prefactor(d_w, hertz::effective_radius_on_wall(r));
    let v = 2.0 * V0;
    let delta_max = (5.0 * m * v * v / (4.0 * (r.sqrt() / d_w))).powf(0.4);
    let t_c = hertz::CONTACT_TIME_FACTOR * delta_max / v;
    // The two forms of δ_max agree (k = √R/D_w, a = 2k/5).
    assert!((hertz::max_overlap(m, a, v) / delta_max - 1.0).abs() < 1e-14);

    let dt = t_c / 20_000.0;
    let mut state = ChainState::new(&[m], &[a, a], &[v]);
    let mut vv = VelocityVerlet::with_kernel(kernel);
    let (mut t, mut x_max) = (0.0, 0.0f64);
    let (mut x_prev, mut v_prev) = (0.0, v);
    loop {
        vv.advance(&mut state, dt, 1);
        t += dt;
        let (x, vel) = (state.x()[0], state.v()[0]);
        x_max = x_max.max(x);
        if x < 0.0 {
            // Linear interpolation to the zero crossing.
            let frac = x_prev / (x_prev - x);
            let t_cross = t - dt + frac * dt;
            let v_cross = v_prev + frac * (vel - v_prev);
            assert!(
                (x_max / delta_max - 1.0).abs() < 1e-7,
                "δ_max {x_max} vs {delta_max}"
            );
            assert!((t_cross / t_c - 1.0).abs() < 1e-6, "t_c {t_cross} vs {t_c}");
            assert!(
                (v_cross / -v - 1.0).abs() < 1e-7,
                "exit speed {v_cross} vs {}",
                -v
            );
            return;
        }
        assert!(t < 2.0 * t_c, "the grain never left the wall");
        x_prev = x;
        v_prev = vel;
    }
}

#[test]
fn single_grain_on_a_steel_wall_is_a_hertz_collision() {
    let steel = lookup("stainless-steel").unwrap();
    for kernel in KERNELS {
        single_grain_collision(steel.prefactor_with(steel), kernel);
    }
}

#[test]
fn single_grain_on_a_soft_wall_d_w_19_is_a_hertz_collision() {
    for kernel in KERNELS {
        single_grain_collision(19.0, kernel);
    }
}

/// Two equal grains, free ends: the kicked one stops, the other leaves with
/// its velocity; momentum is conserved to rounding at every step.
#[test]
fn two_equal_grains_exchange_their_velocities() {
    let steel = lookup("stainless-steel").unwrap();
    let r = 6.0;
    let m = steel_mass(r);
    let a = hertz::prefactor(steel.prefactor_with(steel), hertz::effective_radius(r, r));
    let t_c = hertz::contact_time(hertz::reduced_mass(m, m), a, V0);
    for kernel in KERNELS {
        let mut state = ChainState::new(&[m, m], &[0.0, a, 0.0], &[V0, 0.0]);
        let p0 = state.momentum();
        let mut vv = VelocityVerlet::with_kernel(kernel);
        let dt = t_c / 5000.0;
        for _ in 0..6000 {
            vv.advance(&mut state, dt, 1);
            assert!(
                (state.momentum() - p0).abs() <= 1e-13 * p0,
                "momentum drifted"
            );
        }
        let [v1, v2] = [state.v()[0], state.v()[1]];
        assert!(v1.abs() < 1e-7 * V0, "the kicked grain keeps {v1}");
        assert!(
            (v2 / V0 - 1.0).abs() < 1e-7,
            "the struck grain leaves with {v2}"
        );
        // Free flight afterwards: both keep their velocities exactly.
        let before = state.v().to_vec();
        vv.advance(&mut state, dt, 1000);
        assert_eq!(state.v(), &before[..]);
    }
}

fn config(json: &str) -> RunConfig {
    RunConfig::from_json(json, "test").unwrap()
}

fn steel_chain(n: usize, left: &str, right: &str, t_end: f64, sample: f64, dt: &str) -> RunConfig {
    config(&format!(
        r#"{{"grains": [{{"count": {n}, "radius_mm": 6.0, "material": "stainless-steel"}}],
            "walls": {{"left": {left}, "right": {right}}},
            "kicks": [{{"grain": 1, "v_mm_per_us": {V0}}}],
            "dt_us": {dt}, "t_end_us": {t_end}, "sample_every_us": {sample}}}"#
    ))
}

/// N = 38 steel chain with soft walls, auto time step: energy is conserved
/// to 1e-6 through the ISW, its rebounds and the start of quasi-equilibrium.
#[test]
fn auto_dt_keeps_energy_error_below_1e_6_in_a_soft_wall_chain() {
    let cfg = steel_chain(
        38,
        r#"{"d_w": 19.0}"#,
        r#"{"d_w": 19.0}"#,
        30_000.0,
        10.0,
        "\"auto\"",
    );
    for exact in [false, true] {
        let mut sim =
            Simulation::with_kernel(&cfg, "test", KernelRequest::from_exact(exact)).unwrap();
        while sim.has_next() {
            sim.advance_to_next_sample("test").unwrap();
        }
        let err = sim.max_rel_energy_error();
        assert!(err > 0.0 && err <= 1e-6, "max |ΔE/E| = {err}");
        assert!(sim.summary().energy_checks > 1000);
    }
}

/// Every step exchanges equal and opposite momentum at a contact, so the
/// chain's momentum changes exactly by the wall impulses the kernel sums.
#[test]
fn momentum_changes_by_the_wall_impulses() {
    let cfg = steel_chain(
        38,
        r#"{"material": "stainless-steel"}"#,
        r#"{"d_w": 5.0}"#,
        20_000.0,
        10.0,
        "\"auto\"",
    );
    for exact in [false, true] {
        let mut sim =
            Simulation::with_kernel(&cfg, "test", KernelRequest::from_exact(exact)).unwrap();
        let p0 = sim.state().momentum();
        while sim.has_next() {
            sim.advance_to_next_sample("test").unwrap();
        }
        let [left, right] = sim.state().wall_impulse();
        assert!(
            left > 0.0 && right < 0.0,
            "walls push inwards: {left} {right}"
        );
        let dp = sim.state().momentum() - p0;
        let scale = left.abs() + right.abs();
        assert!(
            (dp - (left + right)).abs() < 1e-10 * scale,
            "Δp = {dp}, impulses {left} + {right}"
        );
    }
}

/// Hertz scaling: multiplying every initial velocity by s rescales time by
/// s^{-1/5} and displacements by s^{4/5}. With s = 32 both factors are
/// powers of two (1/2 and 16), and with dt halved every floating-point
/// operation of the integrator scales exactly, so the two runs agree bit for
/// bit: x'(t/2) = 16 x(t), v'(t/2) = 32 v(t).
#[test]
fn kick_times_32_is_time_over_2_and_displacement_times_16_exactly() {
    let base = steel_chain(
        38,
        r#"{"material": "stainless-steel"}"#,
        r#"{"d_w": 19.0}"#,
        4000.0,
        1.0,
        "0.01",
    );
    let mut scaled = base.clone();
    scaled.kicks[0].v_mm_per_us *= 32.0;
    scaled.t_end_us /= 2.0;
    scaled.sample_every_us /= 2.0;
    scaled.dt_us = chain_sim::TimeStep::Fixed(0.005);
    let cpu = chain_sim::engine::cpu::Cpu::this();
    for request in [
        KernelRequest::Exact,
        KernelRequest::Avx2,
        KernelRequest::Avx512,
    ] {
        if let Err(why) = request.resolve(&cpu) {
            eprintln!("{why}: its scaling symmetry is not run here");
            continue;
        }
        let mut a = Simulation::with_kernel(&base, "base", request).unwrap();
        let mut b = Simulation::with_kernel(&scaled, "scaled", request).unwrap();
        assert_eq!(a.plan.steps_per_sample, b.plan.steps_per_sample);
        assert_eq!(b.state().overlap_floor(), 16.0 * a.state().overlap_floor());
        let mut moved = 0;
        while a.has_next() {
            a.advance_to_next_sample("base").unwrap();
            b.advance_to_next_sample("scaled").unwrap();
            assert_eq!(b.t_us() * 2.0, a.t_us());
            for i in 0..38 {
                assert_eq!(
                    b.state().x()[i],
                    16.0 * a.state().x()[i],
                    "x of grain {} at {} µs",
                    i + 1,
                    a.t_us()
                );
                assert_eq!(
                    b.state().v()[i],
                    32.0 * a.state().v()[i],
                    "v of grain {} at {} µs",
                    i + 1,
                    a.t_us()
                );
            }
            moved += a.state().x().iter().filter(|x| **x != 0.0).count();
        }
        assert!(moved > 38 * 1000, "the wave must have crossed the chain");
    }
}

/// The portable and AVX2 builds of the exact kernel are bit-identical, and
/// the AVX-512 and AVX2 kernels agree with them to rounding over a short
/// run.
#[test]
fn kernels_agree() {
    let cfg = steel_chain(
        38,
        r#"{"material": "stainless-steel"}"#,
        r#"{"d_w": 19.0}"#,
        10.0,
        10.0,
        "\"auto\"",
    );
    let chain = Chain::from_config(&cfg, "test").unwrap();
    let new_state = || ChainState::from_chain(chain.physics(), &chain.v0);
    let dt = 0.05;
    let steps = 20_000; // 1000 µs: the wave is half-way down the chain
    let mut portable = new_state();
    advance_exact_portable(&mut portable, dt, steps);
    let mut exact = new_state();
    VelocityVerlet::with_kernel(Kernel::Exact).advance(&mut exact, dt, steps);
    assert_eq!(portable.x(), exact.x());
    assert_eq!(portable.v(), exact.v());
    for kernel in [Kernel::Avx512, Kernel::Avx2] {
        let mut fast = new_state();
        VelocityVerlet::with_kernel(kernel).advance(&mut fast, dt, steps);
        let v_scale = V0;
        for i in 0..38 {
            assert!(
                (fast.v()[i] - exact.v()[i]).abs() < 1e-9 * v_scale,
                "{kernel:?}: grain {}",
                i + 1
            );
        }
    }
}

/// Virial theorem for a potential of degree 5/2: the long-time average of
/// K/E is 5/9. The N = 38 steel chain is in quasi-equilibrium after some
/// 20–50 ms; average over 100–400 ms.
#[test]
fn long_time_average_of_k_over_e_is_five_ninths() {
    let cfg = steel_chain(
        38,
        r#"{"material": "stainless-steel"}"#,
        r#"{"material": "stainless-steel"}"#,
        400_000.0,
        5.0,
        "\"auto\"",
    );
    let mut sim = Simulation::new(&cfg, "test").unwrap();
    let e0 = sim.initial_energy().total_mg_mm2_per_us2;
    let (mut sum, mut count) = (0.0, 0u64);
    while sim.has_next() {
        sim.advance_to_next_sample("test").unwrap();
        if sim.t_us() >= 100_000.0 {
            sum += sim.state().energy().kinetic_mg_mm2_per_us2 / e0;
            count += 1;
        }
    }
    let mean = sum / count as f64;
    assert!(
        (mean / (5.0 / 9.0) - 1.0).abs() < 0.02,
        "⟨K⟩/E = {mean}, expected 5/9 = 0.5556"
    );
}

/// The presets are the paper's systems and the next study's. Each must
/// resolve, and the automatic time step must hold |ΔE/E| ≤ 1e-6 (the
/// balance with the energy dissipated to 3e-6) on each through its first
/// 30 ms on its own clock (the steel clock stretched by the clock factor;
/// the toy models run on steel's), which covers the ISW, its wall rebounds
/// and the collisions of the toy model's waves.
#[test]
fn every_preset_resolves_and_auto_dt_holds_energy_to_1e_6() {
    assert!(chain_sim::presets::all().len() >= 40);
    for preset in chain_sim::presets::all() {
        let name = preset.name.as_str();
        let mut cfg = preset.config.clone();
        let clock = Chain::from_config(&cfg, name)
            .unwrap()
            .clock()
            .map_or(1.0, |c| c.factor);
        cfg.t_end_us = cfg.t_end_us.min(30_000.0 * clock);
        let mut sim = Simulation::new(&cfg, name).unwrap();
        while sim.has_next() {
            sim.advance_to_next_sample(name).unwrap();
        }
        let err = sim.max_rel_energy_error();
        // A damped run's balance E + W_dissipated − E₀ closes to about the
        // conservative scheme's error (1.1e-6 measured on damped-n38-e0.95:
        // tests/loads.rs says why).
        let bound = if sim.chain.loads.damping.is_empty() {
            1e-6
        } else {
            3e-6
        };
        assert!(err <= bound, "{name}: max |ΔE/E| = {err:.3e}");
    }
}

/// The collision-time constant C = (4/5)Γ(2/5)Γ(1/2)/Γ(9/10) of
/// `chain_physics::hertz` is the 2.94328 that docs/data-contract.md quotes
/// for the automatic time step (chain-physics checks C by quadrature).
#[test]
fn the_documented_contact_time_factor() {
    assert!((hertz::CONTACT_TIME_FACTOR - 2.94328).abs() < 1e-5);
    let doc =
        std::fs::read_to_string(chain_testkit::repo_root().join("docs/data-contract.md")).unwrap();
    assert!(
        doc.contains("t_c = 2.94328·δ_max/v"),
        "the contract quotes C"
    );
}
