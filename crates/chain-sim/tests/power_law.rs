//! Power-law contacts F = k δ^p on the general engine, against the exact
//! two-body results of `chain_physics::power_law`: the contact duration,
//! the exit speed, the speed-independence of p = 1, the scaling symmetry,
//! energy conservation, and agreement with the Hertz exact engine at
//! p = 3/2.

use chain_physics::Chain;
use chain_physics::power_law::{self, Law};
use chain_sim::engine::kernel::{Kernel, KernelRequest};
use chain_sim::engine::{self, EngineId, EngineKind};
use chain_sim::{RunConfig, Simulation};

const GENERAL: EngineId = EngineId {
    kind: EngineKind::General,
    kernel: Kernel::Exact,
};

const EXPONENTS: [f64; 4] = [1.0, 1.5, 2.5, 4.0];

fn law(p: f64, k: f64) -> Law {
    Law {
        exponent: p,
        stiffness: k,
    }
}

/// A collision measured on the general engine.
struct Collision {
    /// Its duration over the exact t_c.
    duration_error: f64,
    /// The exit speed over the entry speed, minus 1.
    exit_speed_error: f64,
    /// The largest |ΔE/E| during it.
    energy_error: f64,
    duration: f64,
}

/// One grain of mass `m` between two walls of law (p, k), kicked at `v`
/// into the right one from the touching position, stepped by t_c/`per`
/// until it is back at x = 0 (the crossing interpolated linearly).
fn wall_collision(p: f64, k: f64, m: f64, v: f64, per: f64) -> Collision {
    wall_collision_on(GENERAL, p, k, m, v, per)
}

/// [`wall_collision`] on the engine `id`.
fn wall_collision_on(id: EngineId, p: f64, k: f64, m: f64, v: f64, per: f64) -> Collision {
    let chain = Chain::with_laws(vec![m], vec![law(p, k); 2]);
    // A wall is infinitely heavy: the reduced mass is the grain's.
    let t_c = power_law::contact_time(p, m, k, v);
    let dt = t_c / per;
    let mut e = engine::build(id, &chain, &[0.0], &[vec![v]]);
    let e0 = e.energy(0).total_mg_mm2_per_us2;
    let (mut x, mut vel) = ([0.0], [0.0]);
    let (mut x_prev, mut v_prev, mut t) = (0.0, v, 0.0);
    let mut energy_error = 0.0f64;
    loop {
        e.advance(dt, 1);
        t += dt;
        e.x_of(0, &mut x);
        e.v_of(0, &mut vel);
        let de = e.energy(0).total_mg_mm2_per_us2 / e0 - 1.0;
        energy_error = energy_error.max(de.abs());
        if x[0] < 0.0 {
            let frac = x_prev / (x_prev - x[0]);
            let duration = t - dt + frac * dt;
            let v_exit = v_prev + frac * (vel[0] - v_prev);
            return Collision {
                duration_error: duration / t_c - 1.0,
                exit_speed_error: -v_exit / v - 1.0,
                energy_error,
                duration,
            };
        }
        assert!(t < 2.0 * t_c, "p = {p}: the grain never left the wall");
        (x_prev, v_prev) = (x[0], vel[0]);
    }
}

/// The duration of a wall collision is t_c of `power_law` for p ∈ {1,
/// 3/2, 5/2, 4}, to the scheme's second-order error c(p)·(dt/t_c)². At
/// dt = t_c/2000 (2.5e-7) the measured relative errors are −1.03e-7,
/// −1.28e-7, −1.74e-7, −2.40e-7; halving dt divides each by 4.00. For
/// p = 1 velocity Verlet's frequency is known exactly, cos(ω̃h) =
/// 1 − (ωh)²/2, so the duration is short by (ωh)²/24 = 1.028e-7 with
/// ω = π/t_c: held to 1 %. The exit speed is the entry speed to 1e-9
/// (measured ≤ 2.6e-10: the scheme is time-reversible). The energy error
/// peaks at (ωh)²/4 = 6.17e-7 for p = 1 (held to 1 %) and stays below
/// 1e-6 for the others (measured 3.6e-7, 4.9e-7, 8.2e-7).
#[test]
fn a_grain_on_a_power_law_wall_lasts_t_c_and_leaves_at_its_entry_speed() {
    let (m, v) = (7.0, 1e-4);
    let omega_h = std::f64::consts::PI / 2000.0;
    for p in EXPONENTS {
        let k = 3.0e3;
        let coarse = wall_collision(p, k, m, v, 2000.0);
        let fine = wall_collision(p, k, m, v, 4000.0);
        eprintln!(
            "p = {p}: t_c {:+.3e} (dt/2: {:+.3e}), exit speed {:+.2e}, |ΔE/E| {:.4e}",
            coarse.duration_error,
            fine.duration_error,
            coarse.exit_speed_error,
            coarse.energy_error
        );
        assert!(
            coarse.duration_error.abs() < (1.0f64 / 2000.0).powi(2),
            "p = {p}: t_c off by {:e}",
            coarse.duration_error
        );
        let order = coarse.duration_error / fine.duration_error;
        assert!(
            (3.9..4.1).contains(&order),
            "p = {p}: halving dt divided the t_c error by {order}"
        );
        assert!(
            coarse.exit_speed_error.abs() < 1e-9,
            "p = {p}: exit speed off by {:e}",
            coarse.exit_speed_error
        );
        if p == 1.0 {
            let expected = -omega_h * omega_h / 24.0;
            assert!(
                (coarse.duration_error / expected - 1.0).abs() < 0.01,
                "p = 1: t_c off by {:e}, expected {expected:e}",
                coarse.duration_error
            );
            let peak = omega_h * omega_h / 4.0;
            assert!(
                (coarse.energy_error / peak - 1.0).abs() < 0.01,
                "p = 1: |ΔE/E| = {:e}, expected {peak:e}",
                coarse.energy_error
            );
        } else {
            assert!(
                coarse.energy_error < 1e-6,
                "p = {p}: |ΔE/E| = {:e}",
                coarse.energy_error
            );
        }
    }
}

/// An exponent without a closed form of its own (p = 2.4: `powf` on the
/// exact kernel, the series of four at a time on the avx2 one) lasts t_c
/// and leaves at its entry speed on both kernels, as the other exponents
/// do, and the two kernels' durations agree to 1e-12 (their forces differ
/// by at most 6·10⁻¹⁵ of the force at these overlaps; measured: 4e-16).
#[test]
fn a_real_exponent_lasts_t_c_on_both_kernels_of_the_general_engine() {
    let (m, v, p, k) = (7.0, 1e-4, 2.4, 3.0e3);
    let exact = wall_collision(p, k, m, v, 2000.0);
    let mut kernels = vec![(Kernel::Exact, exact.duration)];
    if Kernel::Avx2
        .unavailable(&chain_sim::engine::cpu::Cpu::this())
        .is_none()
    {
        let id = EngineId {
            kind: EngineKind::General,
            kernel: Kernel::Avx2,
        };
        let coarse = wall_collision_on(id, p, k, m, v, 2000.0);
        let fine = wall_collision_on(id, p, k, m, v, 4000.0);
        let order = coarse.duration_error / fine.duration_error;
        assert!(coarse.duration_error.abs() < (1.0f64 / 2000.0).powi(2));
        assert!((3.9..4.1).contains(&order), "halving dt: {order}");
        assert!(coarse.exit_speed_error.abs() < 1e-9);
        assert!(coarse.energy_error < 1e-6);
        let apart = coarse.duration / exact.duration - 1.0;
        eprintln!("p = 2.4: avx2 against exact durations {apart:+.1e}");
        assert!(apart.abs() < 1e-12, "{apart:e}");
        kernels.push((Kernel::Avx2, coarse.duration));
    } else {
        eprintln!("avx2 skipped: this CPU lacks AVX2 or FMA");
    }
    assert!(exact.duration_error.abs() < (1.0f64 / 2000.0).powi(2));
    assert!(exact.exit_speed_error.abs() < 1e-9);
    eprintln!("{kernels:?}");
}

/// A linear spring (p = 1) lasts π √(μ/k) whatever the speed: at 1e-5
/// and 1e-2 mm/µs within (dt/t_c)² of it, and the two durations equal to
/// 1e-12 (the same steps on a trajectory scaled by 1000).
#[test]
fn a_linear_spring_lasts_half_a_period_at_any_speed() {
    let (m, k) = (7.0f64, 3.0e3);
    let half_period = std::f64::consts::PI * (m / k).sqrt();
    let slow = wall_collision(1.0, k, m, 1e-5, 2000.0);
    let fast = wall_collision(1.0, k, m, 1e-2, 2000.0);
    for c in [&slow, &fast] {
        assert!(
            (c.duration / half_period - 1.0).abs() < 2.5e-7,
            "{} vs {half_period}",
            c.duration
        );
    }
    // The same steps at any speed: p = 1 is linear, so the two runs are
    // one trajectory scaled by 1000, and so are their crossings.
    assert!((slow.duration / fast.duration - 1.0).abs() < 1e-12);
}

/// Three grains between walls with p = 5/2, and the same with every
/// velocity × 4: with dt × 4^{(1−p)/(1+p)} the scaled run at step n is the
/// base run at step n with x × 4^{2/(p+1)} and v × 4^{2/(p+1) −
/// (1−p)/(1+p)}, to rounding (the factors are not powers of two, so not
/// bit for bit): within 1e-12 of the largest |x| and |v| over 4000 steps.
#[test]
fn scaling_the_velocities_by_4_scales_time_and_overlap_as_the_exponent_says() {
    let p = 2.5;
    let chain = Chain::with_laws(vec![5.0, 7.0, 6.0], vec![law(p, 2.0e3); 4]);
    let v0 = vec![1e-4, 0.0, -3e-5];
    let s = 4.0f64;
    let time = s.powf(power_law::time_scale_exponent(p));
    let length = s.powf(2.0 / (p + 1.0));
    let speed = length / time;
    assert!((speed / s - 1.0).abs() < 1e-14, "v scales as s itself");
    let dt = 0.05;
    let mut a = engine::build(
        GENERAL,
        &chain,
        &vec![0.0; v0.len()],
        std::slice::from_ref(&v0),
    );
    let scaled: Vec<f64> = v0.iter().map(|v| v * s).collect();
    let mut b = engine::build(GENERAL, &chain, &vec![0.0; scaled.len()], &[scaled]);
    let (mut xa, mut xb, mut va, mut vb) = ([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]);
    let (mut worst_x, mut worst_v, mut x_max) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..40 {
        a.advance(dt, 100);
        b.advance(dt * time, 100);
        a.x_of(0, &mut xa);
        b.x_of(0, &mut xb);
        a.v_of(0, &mut va);
        b.v_of(0, &mut vb);
        for i in 0..3 {
            x_max = x_max.max(xa[i].abs());
            worst_x = worst_x.max((xb[i] / length - xa[i]).abs());
            worst_v = worst_v.max((vb[i] / speed - va[i]).abs());
        }
    }
    eprintln!(
        "scaling: x {:.2e} of |x|max, v {:.2e} of v0",
        worst_x / x_max,
        worst_v / 1e-4
    );
    let delta_max = power_law::max_overlap(p, 5.0, 2.0e3, 1e-4);
    assert!(x_max > 0.5 * delta_max, "the grains must have collided");
    assert!(worst_x < 1e-12 * x_max, "x off by {worst_x:e} of {x_max:e}");
    assert!(worst_v < 1e-12 * 1e-4, "v off by {worst_v:e}");
}

/// p = 3/2 on the general engine is the single-chain Hertz exact kernel
/// bit for bit: the same force c·(δ·√δ) (the general engine's form for
/// p = 3/2, with k = c = (5/2) a), the same kicks and wall impulses, the
/// same overlap floor. Blocks of 100 steps, compared after each: the
/// displacements, velocities, energies and wall impulses are equal.
#[test]
fn three_halves_on_the_general_engine_is_the_hertz_exact_engine() {
    let masses: Vec<f64> = (0..10).map(|i| 6.0 + (i % 3) as f64).collect();
    let a: Vec<f64> = (0..11).map(|k| 90.0 + 3.0 * (k % 4) as f64).collect();
    let chain = Chain::new(masses, a);
    let mut v0 = vec![0.0; 10];
    v0[0] = 1e-4;
    v0[6] = -4e-5;
    let single = EngineId {
        kind: EngineKind::Single,
        kernel: Kernel::Exact,
    };
    let mut h = engine::build(
        single,
        &chain,
        &vec![0.0; v0.len()],
        std::slice::from_ref(&v0),
    );
    let mut g = engine::build(GENERAL, &chain, &vec![0.0; v0.len()], &[v0]);
    let (mut xh, mut xg, mut vh, mut vg) = ([0.0; 10], [0.0; 10], [0.0; 10], [0.0; 10]);
    let mut x_max = 0.0f64;
    let bits = |z: &[f64]| z.iter().map(|z| z.to_bits()).collect::<Vec<_>>();
    for block in 0..50 {
        h.advance(0.02, 100);
        g.advance(0.02, 100);
        h.x_of(0, &mut xh);
        g.x_of(0, &mut xg);
        h.v_of(0, &mut vh);
        g.v_of(0, &mut vg);
        x_max = xh.iter().fold(x_max, |m, x| m.max(x.abs()));
        assert_eq!(bits(&xg), bits(&xh), "x after block {block}");
        assert_eq!(bits(&vg), bits(&vh), "v after block {block}");
        let (ih, ig) = (h.wall_impulse(0), g.wall_impulse(0));
        assert_eq!(bits(&ig), bits(&ih), "wall impulses after block {block}");
    }
    assert!(x_max > 1e-4, "the grains must have moved: {x_max:e}");
    let (eh, eg) = (h.energy(0), g.energy(0));
    assert_eq!(
        eg.total_mg_mm2_per_us2.to_bits(),
        eh.total_mg_mm2_per_us2.to_bits(),
        "energies {} and {}",
        eg.total_mg_mm2_per_us2,
        eh.total_mg_mm2_per_us2
    );
}

fn config(json: &str) -> RunConfig {
    RunConfig::from_json(json, "test").unwrap()
}

/// A config with p = 5/2 runs on the general engine, its automatic step
/// is t_c/2000 of the power-law collision of the stiffest contact at the
/// kick speed, and its energy is conserved to the scheme's error; the same
/// config without a law still takes a Hertz engine.
#[test]
fn a_power_law_config_runs_on_the_general_engine_with_its_own_t_c() {
    let json = |law: &str| {
        format!(
            r#"{{"grains": [{{"count": 4, "radius_mm": 6.0, "material": "stainless-steel"{law}}}],
               "walls": {{"left": {{"material": "stainless-steel"}}, "right": {{"free": true}}}},
               "kicks": [{{"grain": 1, "v_mm_per_us": 1e-4}}], "t_end_us": 600.0, "sample_every_us": 2.0}}"#
        )
    };
    let cfg = config(&json(r#", "exponent": 2.5, "stiffness": 1e4"#));
    let mut sim = Simulation::with_kernel(&cfg, "test", KernelRequest::Fastest).unwrap();
    assert_eq!(sim.selection().id, GENERAL, "p = 5/2 has a form: exact");
    assert!(sim.selection().reason.contains("power-law contacts"));
    let physics = sim.chain.physics();
    // The stiffest contact at 1e-4 mm/µs: grain–grain (μ = m/2) here.
    let m = physics.masses()[0];
    let t_c = power_law::contact_time(2.5, m / 2.0, 1e4, 1e-4);
    assert_eq!(sim.plan.shortest_collision_time_us, Some(t_c));
    let steps = (2.0 / (t_c / 2000.0)).ceil();
    assert_eq!(sim.plan.dt_us, 2.0 / steps);
    while sim.has_next() {
        sim.advance_to_next_sample("test").unwrap();
    }
    let worst = sim.max_rel_energy_error();
    assert!(worst > 0.0 && worst < 1e-6, "|ΔE/E| = {worst:e}");

    let hertz = config(&json(""));
    let sim = Simulation::with_kernel(&hertz, "test", KernelRequest::Exact).unwrap();
    assert_eq!(sim.selection().id.kind, EngineKind::Single);
    assert!(sim.chain.contacts.iter().all(|c| c.exponent.is_none()));
    // `exponent` 1.5 alone is the Hertz law of the materials.
    let same = config(&json(r#", "exponent": 1.5"#));
    let same = Simulation::with_kernel(&same, "test", KernelRequest::Exact).unwrap();
    assert_eq!(same.chain.contacts, sim.chain.contacts);
}

/// Two segments, p = 5/2 on the left and Hertz on the right: the left
/// wall and the left segment's contacts take its law, so does the
/// interface (the left segment's law), and the right segment's contacts
/// and wall stay Hertz with nothing recorded; the chain runs on general.
#[test]
fn an_interface_takes_the_left_segments_law() {
    let cfg = config(
        r#"{"grains": [{"count": 3, "radius_mm": 6.0, "material": "stainless-steel", "exponent": 2.5, "stiffness": 1e4},
                       {"count": 2, "radius_mm": 6.0, "material": "stainless-steel"}],
            "walls": {"left": {"material": "stainless-steel"}, "right": {"d_w": 19.0}},
            "kicks": [{"grain": 1, "v_mm_per_us": 1e-4}], "t_end_us": 10.0, "sample_every_us": 1.0}"#,
    );
    let sim = Simulation::with_kernel(&cfg, "test", KernelRequest::Exact).unwrap();
    let chain = &sim.chain;
    let law = |k: usize| (chain.contact(k).exponent, chain.contact(k).stiffness);
    for k in 0..=3 {
        assert_eq!(law(k), (Some(2.5), Some(1e4)), "contact {k}");
    }
    for k in 4..=5 {
        assert_eq!(law(k), (None, None), "contact {k}");
    }
    let physics = chain.physics();
    assert_eq!(physics.law(3).exponent, 2.5);
    assert_eq!(physics.law(4).exponent, 1.5);
    assert_eq!(
        physics.law(4).stiffness,
        2.5 * chain.contact(4).a_mg_per_sqrt_mm_per_us2
    );
    assert_eq!(sim.selection().id, GENERAL, "p = 5/2 has a form: exact");
}

/// `"contacts"` sets the law of single contacts and ranges over the
/// segments': here the interface (contact 2) and the left wall (contact
/// 0) of a Hertz chain; the rest stays Hertz with nothing recorded, the
/// runs of identical contacts merge again, and a free end, a contact past
/// N or a bad exponent are refused by field.
#[test]
fn contacts_override_single_contacts_and_ranges() {
    let json = |contacts: &str, left: &str| {
        format!(
            r#"{{"grains": [{{"count": 4, "radius_mm": 6.0, "material": "stainless-steel"}}],
               "walls": {{"left": {left}, "right": {{"d_w": 19.0}}}},
               "contacts": {contacts},
               "kicks": [{{"grain": 1, "v_mm_per_us": 1e-4}}], "t_end_us": 10.0, "sample_every_us": 1.0}}"#
        )
    };
    let steel = r#"{"material": "stainless-steel"}"#;
    let cfg = config(&json(
        r#"[{"contact": 2, "exponent": 2.5, "stiffness": 1e4}, {"from": 0, "to": 0, "exponent": 1, "stiffness": 50}]"#,
        steel,
    ));
    let sim = Simulation::new(&cfg, "test").unwrap();
    let physics = sim.chain.physics();
    assert_eq!(physics.law(0), law(1.0, 50.0));
    assert_eq!(physics.law(2), law(2.5, 1e4));
    for k in [1, 3, 4] {
        assert_eq!(physics.law(k).exponent, 1.5, "contact {k}");
        assert_eq!(sim.chain.contact(k).exponent, None, "contact {k}");
    }
    // wall, 1, interface, 3, wall: five records (1 and 3 cannot merge).
    assert_eq!(sim.chain.contacts.len(), 5);
    assert_eq!(sim.selection().id, GENERAL, "p = 5/2 has a form: exact");
    let same = config(&json(
        r#"[{"from": 1, "to": 3, "exponent": 1.5, "stiffness": 7.0}]"#,
        steel,
    ));
    let sim = Simulation::new(&same, "test").unwrap();
    assert_eq!(
        sim.chain.contact(1).count,
        3,
        "one run of three overridden contacts"
    );
    for (contacts, left, needle) in [
        (
            r#"[{"contact": 0, "exponent": 2, "stiffness": 1}]"#,
            r#"{"free": true}"#,
            "free end",
        ),
        (
            r#"[{"contact": 5, "exponent": 2, "stiffness": 1}]"#,
            steel,
            "contacts[0].contact",
        ),
        (
            r#"[{"from": 3, "to": 1, "exponent": 2, "stiffness": 1}]"#,
            steel,
            "contacts[0].from",
        ),
        (
            r#"[{"contact": 1, "exponent": 0, "stiffness": 1}]"#,
            steel,
            "contacts[0].exponent",
        ),
        (
            r#"[{"contact": 1, "from": 1, "to": 2, "exponent": 2, "stiffness": 1}]"#,
            steel,
            "contacts[0].contact",
        ),
    ] {
        let err = Simulation::new(&config(&json(contacts, left)), "cfg.json")
            .err()
            .expect(contacts)
            .to_string();
        assert!(err.contains(needle), "{contacts}: {err}");
    }
}
