//! Gravity, damping and static loads on the general engine, against
//! their exact results: the restitution of a damped linear spring
//! (e = exp(−πζ/√(1−ζ²)), whatever the speed), a restitution asked for
//! and given back, the v^{1/5} law of viscoelastic Hertz contacts, a
//! precompressed chain or gravity column at rest, the normal modes of a
//! precompressed linear chain, the energy balance of damped runs, and the
//! scheme's second order by step halving.

mod common;

use chain_physics::dissipation;
use chain_physics::statics;
use chain_sim::engine::kernel::Kernel;
use chain_sim::engine::{self, EngineId, EngineKind};
use chain_sim::{RunConfig, Simulation};
use common::{config, grain_mass, run_to_end};

const GENERAL: EngineId = EngineId {
    kind: EngineKind::General,
    kernel: Kernel::Exact,
};

/// The velocity one grain leaves the right wall with, kicked at `v` into
/// it from the touching position, the wall's contact of law (p, k) with
/// `damping` (a JSON object) and the left end free; the run lasts two
/// undamped contact times, so the grain has left.
fn bounce(p: f64, k: f64, damping: &str, v: f64, per: f64) -> (f64, Simulation) {
    let m = grain_mass();
    let t_c = chain_physics::power_law::contact_time(p, m, k, v);
    let every = t_c / 50.0;
    let cfg = config(&format!(
        r#"{{"grains": [{{"count": 1, "radius_mm": 6.0, "material": "stainless-steel", "exponent": {p}, "stiffness": {k}}}],
            "walls": {{"left": {{"free": true}}, "right": {{"material": "stainless-steel"}}}},
            "damping": {damping}, "dt_us": {},
            "kicks": [{{"grain": 1, "v_mm_per_us": {v}}}], "t_end_us": {}, "sample_every_us": {every}}}"#,
        every / (per / 50.0).round(),
        100.0 * every
    ));
    let mut sim = Simulation::new(&cfg, "test").unwrap();
    assert_eq!(sim.selection().id, GENERAL);
    run_to_end(&mut sim);
    let mut vel = [0.0];
    sim.member_v(0, &mut vel);
    (-vel[0] / v, sim)
}

/// A linear spring (p = 1) with viscous damping, unclamped: e =
/// exp(−πζ/√(1 − ζ²)), ζ = γ/(2√(kμ)) (μ = m against a wall), at two
/// impact speeds 100× apart. The viscous force jumps by γv when the
/// contact closes and again when it opens, and a fixed step resolves a
/// jump to first order, with a coefficient that depends on where in its
/// step the contact opens: at dt = t_c/20000 (ζ = 0.1) e is off by
/// 1.7e-5 at both speeds, at t_c/200000 by about a tenth of that (the
/// same scheme in a scratch script); held to 2.5e-5 at t_c/20000, where
/// ζ = 0.1 and 0.101 differ by 3.5e-3 in e. The energy the damping took is the kinetic
/// energy lost, to 1e-6.
#[test]
fn a_damped_linear_spring_has_the_damped_oscillators_restitution_at_any_speed() {
    let k = 1.0;
    let m = grain_mass();
    let gamma = 2.0 * 0.1 * (k * m).sqrt();
    let exact = dissipation::linear_restitution(k, m, gamma);
    assert!((exact - 0.7292).abs() < 1e-4, "{exact}");
    let damping = format!(r#"{{"model": "viscous", "gamma": {gamma}, "clamp": false}}"#);
    for v in [1e-4, 1e-2] {
        let (e, sim) = bounce(1.0, k, &damping, v, 20000.0);
        assert!((e - exact).abs() < 2.5e-5, "v {v}: e {e} vs {exact}");
        let lost = 0.5 * m * v * v * (1.0 - e * e);
        let dissipated = sim.dissipated(0).unwrap();
        assert!(
            (dissipated / lost - 1.0).abs() < 1e-6,
            "{dissipated} vs {lost}"
        );
    }
}

/// `"restitution": e` sets γ so that the two-body collision has it:
/// exactly for the unclamped linear spring (any speed), and at the kick's
/// speed for a clamped Hertz contact (γ from the integrated collision).
/// At dt = t_c/20000 the viscous jumps leave |e − 0.8| = 6.9e-6 (linear,
/// both speeds) and |e − 0.9| = 4.5e-6 (Hertz); held to 1e-5.
#[test]
fn a_restitution_asked_for_is_given_back() {
    for v in [1e-4, 3e-3] {
        let (e, _) = bounce(
            1.0,
            1.0,
            r#"{"model": "viscous", "restitution": 0.8, "clamp": false}"#,
            v,
            20000.0,
        );
        assert!((e - 0.8).abs() < 1e-5, "linear, v {v}: {e}");
    }
    // Hertz: the segment's default law, k = (5/2) a of steel on steel.
    let v = 1e-4;
    let (a, sim) = {
        let cfg = config(
            r#"{"grains": [{"count": 1, "radius_mm": 6.0, "material": "stainless-steel"}],
                "walls": {"left": {"free": true}, "right": {"material": "stainless-steel"}},
                "t_end_us": 1.0, "sample_every_us": 1.0}"#,
        );
        let sim = Simulation::new(&cfg, "test").unwrap();
        (
            sim.chain.contacts.last().unwrap().a_mg_per_sqrt_mm_per_us2,
            sim,
        )
    };
    let t_c = chain_physics::hertz::contact_time(sim.chain.physics().masses()[0], a, v);
    let every = t_c / 50.0;
    let cfg = config(&format!(
        r#"{{"grains": [{{"count": 1, "radius_mm": 6.0, "material": "stainless-steel"}}],
            "walls": {{"left": {{"free": true}}, "right": {{"material": "stainless-steel"}}}},
            "damping": {{"model": "viscous", "restitution": 0.9}}, "dt_us": {},
            "kicks": [{{"grain": 1, "v_mm_per_us": {v}}}], "t_end_us": {}, "sample_every_us": {every}}}"#,
        every / 400.0,
        100.0 * every
    ));
    let mut sim = Simulation::new(&cfg, "test").unwrap();
    run_to_end(&mut sim);
    let mut vel = [0.0];
    sim.member_v(0, &mut vel);
    let e = -vel[0] / v;
    assert!((e - 0.9).abs() < 1e-5, "Hertz viscous: {e}");
    let d = sim.chain.contacts.last().unwrap().damping.clone().unwrap();
    assert_eq!(d.impact_speed_mm_per_us, Some(1e-4));
    assert!(d.clamp && d.gamma > 0.0);
}

/// Hertz with viscoelastic damping, F_d = γ δ^{1/2} δ̇: at small damping
/// 1 − e ∝ v^{1/5} (Ramírez et al., PRE 60, 4465, 1999), so 32× the speed
/// doubles 1 − e. γ is set for e = 0.998 at v = 1e-4; at 32e-4 the
/// measured (1 − e) ratio is 1.9975, held to 2 within 1 %; viscous damping
/// would give 1/2 (1 − e ∝ v^{−1/5}).
#[test]
fn viscoelastic_hertz_loses_in_proportion_to_the_fifth_root_of_the_speed() {
    let run = |v: f64| {
        let cfg = config(&format!(
            r#"{{"grains": [{{"count": 1, "radius_mm": 6.0, "material": "stainless-steel"}}],
                "walls": {{"left": {{"free": true}}, "right": {{"material": "stainless-steel"}}}},
                "damping": {{"model": "viscoelastic", "restitution": 0.998, "impact_speed_mm_per_us": 1e-4}},
                "kicks": [{{"grain": 1, "v_mm_per_us": {v}}}], "t_end_us": 400.0, "sample_every_us": 4.0}}"#
        ));
        let mut sim = Simulation::new(&cfg, "test").unwrap();
        run_to_end(&mut sim);
        let mut vel = [0.0];
        sim.member_v(0, &mut vel);
        -vel[0] / v
    };
    let (slow, fast) = (run(1e-4), run(32e-4));
    assert!((slow - 0.998).abs() < 1e-5, "{slow}");
    let ratio = (1.0 - fast) / (1.0 - slow);
    assert!((ratio / 2.0 - 1.0).abs() < 0.01, "(1 − e) ratio {ratio}");
}

/// The largest |v| of any grain, and the largest relative deviation of a
/// contact force from `expected`, over a run sampled every sample.
fn stillness(sim: &mut Simulation, expected: &[f64]) -> (f64, f64) {
    let physics = sim.chain.physics();
    let n = sim.chain.len();
    let (mut x, mut v) = (vec![0.0; n], vec![0.0; n]);
    let (mut v_max, mut f_err) = (0.0f64, 0.0f64);
    loop {
        sim.member_x(0, &mut x);
        sim.member_v(0, &mut v);
        v_max = v.iter().fold(v_max, |m, v| m.max(v.abs()));
        for (k, want) in expected.iter().enumerate() {
            if *want > 0.0 {
                let f = physics.law(k).force(physics.overlap_at(&x, k));
                f_err = f_err.max((f / want - 1.0).abs());
            }
        }
        if !sim.has_next() {
            return (v_max, f_err);
        }
        sim.advance_to_next_sample("test").unwrap();
    }
}

/// A precompressed steel chain (N = 10, F0 = 10 N, steel walls), not
/// kicked, stays at rest over 10⁵ steps: every contact carries F0 to
/// 1e-12, and no grain moves faster than 1e-12 of the speed δ₀ω an
/// oscillation as large as the static overlap would have (measured:
/// ≤ 4.6e-14 of δ₀ω, forces within 2.7e-15). With gravity on a column (left end free) each
/// contact carries the weight of the grains above it, the same way.
#[test]
fn a_precompressed_chain_or_a_gravity_column_stays_at_rest() {
    let cases = [
        (
            r#""precompression": {"force_n": 10.0}"#,
            r#"{"material": "stainless-steel"}"#,
            10.0e-3,
            0.0,
        ),
        (
            r#""gravity_mm_per_us2": 9.81e-9"#,
            r#"{"free": true}"#,
            0.0,
            9.81e-9,
        ),
        (
            r#""gravity_mm_per_us2": 9.81e-9, "precompression": {"force_n": 0.5}"#,
            r#"{"material": "stainless-steel"}"#,
            0.5e-3,
            9.81e-9,
        ),
    ];
    for (load, left, f0, g) in cases {
        let json = |t_end: f64, every: f64| {
            format!(
                r#"{{"grains": [{{"count": 10, "radius_mm": 6.0, "material": "stainless-steel"}}],
                    "walls": {{"left": {left}, "right": {{"material": "stainless-steel"}}}},
                    {load}, "t_end_us": {t_end}, "sample_every_us": {every}}}"#
            )
        };
        let probe = Simulation::new(&config(&json(1.0, 1.0)), "test").unwrap();
        let dt = probe.plan.dt_us;
        let mut sim = Simulation::new(&config(&json(1.05e5 * dt, 1.05e3 * dt)), "test").unwrap();
        assert!(sim.plan.steps() >= 100_000, "{} steps", sim.plan.steps());
        // Static loads and gravity run on the Hertz engines.
        assert_ne!(sim.selection().id.kind, EngineKind::General, "{load}");
        let m = sim.chain.physics().masses().to_vec();
        let expected = statics::contact_forces(&m, f0, g, [f0 > 0.0, true]).unwrap();
        // The weight checks itself: contact N carries F0 + g Σ m.
        let total: f64 = m.iter().sum();
        assert!((expected[10] - (f0 + g * total)).abs() <= 1e-15 * expected[10]);
        let physics = sim.chain.physics();
        let law = physics.law(5);
        let delta0 = (expected[5] / law.stiffness).powf(1.0 / law.exponent);
        let stiffness = statics::linearised_stiffness(law.exponent, law.stiffness, delta0);
        let speed = delta0 * (stiffness / m[0]).sqrt();
        let (v_max, f_err) = stillness(&mut sim, &expected);
        assert!(
            v_max < 1e-12 * speed,
            "{load}: |v| {v_max:e} vs δ₀ω {speed:e}"
        );
        assert!(f_err < 1e-12, "{load}: force off by {f_err:e}");
    }
}

/// A precompressed linear chain (p = 1, N = 8 equal grains, walls of the
/// same spring) started in normal mode n oscillates at ω_n =
/// 2√(k/m) sin(nπ/(2(N+1))): measured from 20 periods of a grain's
/// displacement (zero crossings interpolated), within 1.8e-7 for every n
/// at the automatic step, held to 1e-6; and within 3.6e-10 (held to 1e-9) of velocity
/// Verlet's own frequency of that mode, cos(ω̃dt) = 1 − (ω_n dt)²/2.
#[test]
fn a_precompressed_linear_chain_rings_at_its_normal_modes() {
    let n = 8;
    let k = 2.0;
    let cfg = config(&format!(
        r#"{{"grains": [{{"count": {n}, "radius_mm": 6.0, "material": "stainless-steel", "exponent": 1, "stiffness": {k}}}],
            "walls": {{"left": {{"material": "stainless-steel"}}, "right": {{"material": "stainless-steel"}}}},
            "precompression": {{"force_n": 1.0}}, "t_end_us": 1.0, "sample_every_us": 1.0}}"#
    ));
    let sim = Simulation::new(&cfg, "test").unwrap();
    let physics = sim.chain.physics();
    let m = physics.masses()[0];
    let dt = sim.plan.dt_us;
    let x0 = sim.chain.loads.x0.clone();
    let delta0 = physics.overlap_at(&x0, 3);
    assert!((k * delta0 / 1e-3 - 1.0).abs() < 1e-12);
    for mode in 1..=n {
        let omega = statics::normal_mode_frequency(k, m, mode, n);
        let shape = |i: usize| (std::f64::consts::PI * (mode * i) as f64 / (n + 1) as f64).sin();
        let start: Vec<f64> = (0..n)
            .map(|i| x0[i] + 0.1 * delta0 * shape(i + 1))
            .collect();
        let mut e = engine::build(GENERAL, &physics, &start, &[vec![0.0; n]]);
        // The grain with the largest share of this mode.
        let j = (0..n)
            .max_by(|a, b| shape(a + 1).abs().total_cmp(&shape(b + 1).abs()))
            .unwrap();
        let mut x = vec![0.0; n];
        let (mut prev, mut t) = (start[j] - x0[j], 0.0);
        let mut crossings = Vec::new();
        let period = 2.0 * std::f64::consts::PI / omega;
        while crossings.len() < 41 {
            e.advance(dt, 1);
            t += dt;
            e.x_of(0, &mut x);
            let u = x[j] - x0[j];
            if (prev > 0.0) != (u > 0.0) {
                crossings.push(t - dt + dt * prev / (prev - u));
            }
            prev = u;
            assert!(t < 30.0 * period, "mode {mode}: too few crossings");
        }
        let measured = std::f64::consts::PI * 40.0 / (crossings[40] - crossings[0]);
        assert!(
            (measured / omega - 1.0).abs() < 1e-6,
            "mode {mode}: ω {measured} vs {omega}"
        );
        let verlet = (1.0 - 0.5 * (omega * dt).powi(2)).acos() / dt;
        assert!(
            (measured / verlet - 1.0).abs() < 1e-9,
            "mode {mode}: ω {measured} vs Verlet's {verlet}"
        );
    }
}

/// A damped, kicked Hertz chain (N = 10, e = 0.9 on every contact, steel
/// walls) loses almost all its energy in 3 ms, and E + W_dissipated stays
/// E₀ to about the conservative scheme's own error at the automatic step:
/// measured |ΔE|/E₀ 1.2e-6 viscoelastic, 1.1e-6 viscous (whose jump γ δ̇
/// at every contact closing is resolved to first order), the undamped
/// chain's |ΔE/E| 4.4e-7; held to 3e-6 (damped) and 1e-6 (undamped). The
/// record's summary gives the same balance.
#[test]
fn the_energy_balance_of_a_damped_run_closes() {
    let cfg = |damping: &str| {
        config(&format!(
            r#"{{"grains": [{{"count": 10, "radius_mm": 6.0, "material": "stainless-steel"}}],
                "walls": {{"left": {{"material": "stainless-steel"}}, "right": {{"material": "stainless-steel"}}}},
                {damping} "kicks": [{{"grain": 1, "v_mm_per_us": 1e-4}}], "t_end_us": 3000.0, "sample_every_us": 10.0}}"#
        ))
    };
    for (model, bound) in [("viscoelastic", 3e-6), ("viscous", 3e-6)] {
        let damped = cfg(&format!(
            r#""damping": {{"model": "{model}", "restitution": 0.9}},"#
        ));
        let mut sim = Simulation::new(&damped, "test").unwrap();
        run_to_end(&mut sim);
        let e0 = sim.initial_energy().total_mg_mm2_per_us2;
        let summary = sim.summary();
        let lost = summary.dissipated_mg_mm2_per_us2.unwrap();
        assert!(lost > 0.5 * e0, "{model}: dissipated {lost} of {e0}");
        let balance = (summary.final_energy.total_mg_mm2_per_us2 + lost - e0) / e0;
        assert!(balance.abs() < bound, "{model}: balance {balance:e}");
        assert!(sim.max_rel_energy_error() < bound);
    }
    let mut plain = Simulation::new(&cfg(""), "test").unwrap();
    run_to_end(&mut plain);
    assert!(plain.max_rel_energy_error() < 1e-6);
    assert_eq!(plain.summary().dissipated_mg_mm2_per_us2, None);
}

/// The damped scheme is second order: a precompressed linear chain with
/// viscous damping (contacts never open, so the motion is smooth) run at
/// dt, dt/2 and dt/4 to the same time: the differences of the final
/// states fall by 4 per halving (measured 4.003, and 4.002 for the
/// energy dissipated); a first-order scheme
/// would give 2. Held to [3.6, 4.4].
#[test]
fn the_damped_scheme_is_second_order() {
    let final_state = |dt: f64| {
        let cfg = config(&format!(
            r#"{{"grains": [{{"count": 5, "radius_mm": 6.0, "material": "stainless-steel", "exponent": 1, "stiffness": 2.0}}],
                "walls": {{"left": {{"material": "stainless-steel"}}, "right": {{"material": "stainless-steel"}}}},
                "precompression": {{"force_n": 1.0}},
                "damping": {{"model": "viscous", "gamma": 5.0, "clamp": false}},
                "kicks": [{{"grain": 1, "v_mm_per_us": 1e-5}}], "dt_us": {dt}, "t_end_us": 400.0, "sample_every_us": 400.0}}"#
        ));
        let mut sim = Simulation::new(&cfg, "test").unwrap();
        run_to_end(&mut sim);
        let mut v = vec![0.0; 5];
        sim.member_v(0, &mut v);
        (v, sim.dissipated(0).unwrap())
    };
    let runs: Vec<_> = [0.4, 0.2, 0.1].iter().map(|&dt| final_state(dt)).collect();
    let diff = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    let (d1, d2) = (diff(&runs[0].0, &runs[1].0), diff(&runs[1].0, &runs[2].0));
    let ratio = d1 / d2;
    assert!(
        (3.6..=4.4).contains(&ratio),
        "velocity differences {d1:e}, {d2:e}: {ratio}"
    );
    let (w1, w2) = (runs[0].1 - runs[1].1, runs[1].1 - runs[2].1);
    let ratio = w1 / w2;
    assert!(
        (3.6..=4.4).contains(&ratio),
        "dissipated differences {w1:e}, {w2:e}: {ratio}"
    );
}

/// Bad loads get one line naming the field, and nothing runs.
#[test]
fn bad_loads_are_refused_by_field() {
    let base = |extra: &str, left: &str| {
        format!(
            r#"{{"grains": [{{"count": 3, "radius_mm": 6.0, "material": "stainless-steel"}}],
                "walls": {{"left": {left}, "right": {{"material": "stainless-steel"}}}},
                {extra} "t_end_us": 10.0, "sample_every_us": 1.0}}"#
        )
    };
    let steel = r#"{"material": "stainless-steel"}"#;
    for (extra, left, needle) in [
        (
            r#""damping": {"model": "viscous", "gamma": -1},"#,
            steel,
            "damping.gamma",
        ),
        (
            r#""damping": {"model": "viscous", "restitution": 1.5},"#,
            steel,
            "damping.restitution",
        ),
        (
            r#""damping": {"model": "viscous", "restitution": 0},"#,
            steel,
            "damping.restitution",
        ),
        (
            r#""damping": {"model": "sticky", "gamma": 1},"#,
            steel,
            "damping.model",
        ),
        (
            r#""damping": {"model": "viscous", "gamma": 1, "restitution": 0.5},"#,
            steel,
            "damping.gamma",
        ),
        (
            r#""damping": {"model": "viscous", "restitution": 0.5},"#,
            steel,
            "impact_speed_mm_per_us",
        ),
        (
            r#""precompression": {"force_n": -1},"#,
            steel,
            "precompression.force_n",
        ),
        (
            r#""precompression": {"force_n": 1},"#,
            r#"{"free": true}"#,
            "precompression",
        ),
        (
            r#""gravity_mm_per_us2": -1e-8,"#,
            r#"{"free": true}"#,
            "gravity_mm_per_us2",
        ),
        (
            r#""gravity_mm_per_us2": 1e300,"#,
            steel,
            "gravity_mm_per_us2",
        ),
    ] {
        let text = base(extra, left);
        let err = match RunConfig::from_json(&text, "cfg.json") {
            Ok(cfg) => Simulation::new(&cfg, "cfg.json")
                .err()
                .expect(extra)
                .to_string(),
            Err(e) => e.to_string(),
        };
        assert!(err.contains(needle), "{extra}: {err}");
        assert!(!err.contains('\n') && err.chars().count() <= 200, "{err}");
    }
}

/// Without any load a run is what it was: the same engine, records
/// without the new fields, and the Hertz engines' trajectories.
#[test]
fn without_loads_nothing_changes() {
    let cfg = config(
        r#"{"grains": [{"count": 5, "radius_mm": 6.0, "material": "stainless-steel"}],
            "walls": {"left": {"material": "stainless-steel"}, "right": {"d_w": 19.0}},
            "kicks": [{"grain": 1, "v_mm_per_us": 1e-4}], "t_end_us": 10.0, "sample_every_us": 1.0}"#,
    );
    let sim = Simulation::new(&cfg, "test").unwrap();
    assert_ne!(sim.selection().id.kind, EngineKind::General);
    let record = sim.record(&cfg, serde_json::Value::Null, "test");
    let text = serde_json::to_string(&record).unwrap();
    for absent in ["gravity", "precompression", "damping", "dissipated", "x_mm"] {
        assert!(!text.contains(absent), "{absent} in {text}");
    }
}

/// A damped, precompressed run restored from a snapshot halfway goes on
/// bit for bit as the run that never stopped, the energy dissipated
/// included: the scheme's state is x, v and that sum.
#[test]
fn a_damped_run_resumes_bit_for_bit() {
    let cfg = config(
        r#"{"grains": [{"count": 6, "radius_mm": 6.0, "material": "stainless-steel"}],
            "walls": {"left": {"material": "stainless-steel"}, "right": {"d_w": 19.0}},
            "precompression": {"force_n": 0.5}, "gravity_mm_per_us2": 1e-8,
            "damping": {"model": "viscous", "restitution": 0.8},
            "kicks": [{"grain": 1, "v_mm_per_us": 1e-4}], "t_end_us": 400.0, "sample_every_us": 8.0}"#,
    );
    let mut whole = Simulation::new(&cfg, "test").unwrap();
    run_to_end(&mut whole);
    let mut first = Simulation::new(&cfg, "test").unwrap();
    for _ in 0..25 {
        first.advance_to_next_sample("test").unwrap();
    }
    let state = first.snapshot();
    let mut rest = Simulation::new(&cfg, "test").unwrap();
    rest.restore(&state).unwrap();
    run_to_end(&mut rest);
    let (mut a, mut b) = (vec![0.0; 6], vec![0.0; 6]);
    whole.member_v(0, &mut a);
    rest.member_v(0, &mut b);
    assert_eq!(a, b);
    whole.member_x(0, &mut a);
    rest.member_x(0, &mut b);
    assert_eq!(a, b);
    assert_eq!(whole.dissipated(0), rest.dissipated(0));
    assert!(whole.dissipated(0).unwrap() > 0.0);
    let mut undamped_state = state.clone();
    undamped_state.dissipated.clear();
    let mut refused = Simulation::new(&cfg, "test").unwrap();
    assert!(refused.restore(&undamped_state).is_err());
}

/// Static loads and gravity run on the Hertz engines, the walls in their
/// slots and gravity an increment after each kick: a kicked
/// precompressed Hertz chain, a kicked column under gravity, and both, on
/// the single-chain exact kernel, are the general engine's runs bit for
/// bit (x, v, wall impulses, energies: the general engine's p = 3/2 form
/// and kicks are that kernel's arithmetic), and an ensemble's members on
/// the lanes engine are single runs of the same kernel, bit for bit, for
/// every kernel this CPU has, with the lanes' energies each member's.
#[test]
fn loaded_hertz_chains_run_on_the_hertz_engines_bit_for_bit() {
    for (load, left) in [
        (
            r#""precompression": {"force_n": 2.0}"#,
            r#"{"material": "stainless-steel"}"#,
        ),
        (r#""gravity_mm_per_us2": 1e-6"#, r#"{"free": true}"#),
        (
            r#""gravity_mm_per_us2": -1e-6, "precompression": {"force_n": 2.0}"#,
            r#"{"material": "stainless-steel"}"#,
        ),
    ] {
        loaded_chain_bit_for_bit(load, left);
    }
}

fn loaded_chain_bit_for_bit(load: &str, left: &str) {
    use chain_sim::engine::cpu::Cpu;
    let cfg = config(&format!(
        r#"{{"grains": [{{"count": 9, "radius_mm": 6.0, "material": "stainless-steel"}}],
            "walls": {{"left": {left}, "right": {{"d_w": 19.0}}}}, {load},
            "kicks": [{{"grain": 1, "v_mm_per_us": 1e-4}}], "t_end_us": 300.0, "sample_every_us": 10.0}}"#
    ));
    let sim = Simulation::new(&cfg, "test").unwrap();
    assert_ne!(sim.selection().id.kind, EngineKind::General, "{load}");
    let physics = sim.chain.physics();
    let x0 = sim.chain.loads.x0.clone();
    let v0 = vec![sim.chain.v0.clone()];
    let (dt, steps) = (sim.plan.dt_us, 20_000);
    let end = |id: EngineId, v0s: &[Vec<f64>]| {
        let mut e = engine::build(id, &physics, &x0, v0s);
        e.advance(dt, steps);
        let (mut x, mut v) = (vec![0.0; 9 * v0s.len()], vec![0.0; 9 * v0s.len()]);
        e.all_xv(&mut x, &mut v);
        let mut totals = Vec::new();
        e.total_energies(&mut totals);
        let each: Vec<f64> = (0..v0s.len())
            .map(|m| e.energy(m).total_mg_mm2_per_us2)
            .collect();
        assert_eq!(totals, each, "{load}: {id:?}'s energies");
        (x, v, e.wall_impulse(0), e.energy(0))
    };
    let single = |kernel| EngineId {
        kind: EngineKind::Single,
        kernel,
    };
    let general = end(GENERAL, &v0);
    let exact = end(single(Kernel::Exact), &v0);
    assert_eq!(general.0, exact.0, "{load}");
    assert_eq!(general.1, exact.1, "{load}");
    assert_eq!(general.2, exact.2, "{load}");
    assert_eq!(general.3, exact.3, "{load}");
    assert!(exact.0.iter().any(|x| *x != 0.0));
    let cpu = Cpu::this();
    let perturbed: Vec<Vec<f64>> = (0..5)
        .map(|m| {
            let mut v = sim.chain.v0.clone();
            v[8] = -1e-6 * m as f64;
            v
        })
        .collect();
    for kernel in Kernel::available(&cpu) {
        let lanes = end(
            EngineId {
                kind: EngineKind::Lanes,
                kernel,
            },
            &perturbed,
        );
        for (m, vm) in perturbed.iter().enumerate() {
            let one = end(single(kernel), std::slice::from_ref(vm));
            assert_eq!(
                lanes.0[9 * m..9 * (m + 1)],
                one.0[..],
                "{load}: {kernel:?} member {m}"
            );
            assert_eq!(
                lanes.1[9 * m..9 * (m + 1)],
                one.1[..],
                "{load}: {kernel:?} member {m}"
            );
        }
    }
}

/// The damped scheme's state does not depend on how its steps are
/// blocked: one block of 2 steps is 2 blocks of 1, and 4000 steps are
/// blocks of 1, 999 and 3000, bit for bit (x, v, wall impulses, energy
/// dissipated), for both members of an ensemble, for viscous (clamped
/// and not) and viscoelastic damping with gravity, on contacts whose
/// exponents take each of the engine's forms (1, 3/2, 2, 5/2, powi,
/// powf) in runs of one law and one damping, a wall contact undamped.
#[test]
fn damped_steps_do_not_depend_on_how_they_are_blocked() {
    use chain_physics::Chain;
    use chain_physics::dissipation::{Damping, Model};
    use chain_physics::power_law::Law;
    let n = 12;
    let masses: Vec<f64> = (0..n).map(|i| 6.0 + (i % 3) as f64).collect();
    let exponents = [1.0, 1.5, 2.0, 2.5, 3.0, 2.4];
    let laws: Vec<Law> = (0..=n)
        .map(|k| Law {
            exponent: exponents[(k / 2) % exponents.len()],
            stiffness: 300.0 + 10.0 * (k % 4) as f64,
        })
        .collect();
    let v0: Vec<f64> = (0..n)
        .map(|i| if i % 2 == 0 { 1e-4 } else { -0.7e-4 })
        .collect();
    let mut v1 = vec![0.0; n];
    v1[0] = 1e-4;
    let dampings = [
        (Model::Viscous, 0.3, true),
        (Model::Viscous, 0.3, false),
        (Model::Viscoelastic, 2.0, true),
    ];
    for (model, gamma, clamp) in dampings {
        let mut per = vec![
            Some(Damping {
                model,
                gamma,
                clamp
            });
            n + 1
        ];
        per[n] = None;
        let chain = Chain::with_laws(masses.clone(), laws.clone())
            .with_damping(per)
            .with_gravity(3e-7);
        let state = |blocks: &[u64]| {
            let mut e = engine::build(GENERAL, &chain, &vec![0.0; n], &[v0.clone(), v1.clone()]);
            for &steps in blocks {
                e.advance(0.02, steps);
            }
            let (mut x, mut v) = (vec![0.0; n], vec![0.0; n]);
            let mut bits = Vec::new();
            for slot in 0..2 {
                e.x_of(slot, &mut x);
                e.v_of(slot, &mut v);
                let [left, right] = e.wall_impulse(slot);
                let dissipated = e.dissipated(slot);
                assert!(dissipated > 0.0, "{model:?}: nothing dissipated");
                let ends = [left, right, dissipated];
                bits.extend(x.iter().chain(&v).chain(&ends).map(|z| z.to_bits()));
            }
            bits
        };
        let name = format!("{model:?}, clamp {clamp}");
        assert_eq!(state(&[2]), state(&[1, 1]), "{name}: 2 steps");
        assert_eq!(state(&[4000]), state(&[1, 999, 3000]), "{name}: 4000 steps");
    }
}
