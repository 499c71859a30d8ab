//! Driven walls and grains against their exact results: a piston (a wall
//! at constant speed V) sends a resting grain off at 2V, as an elastic
//! collision with an infinite mass does, for a linear spring and for
//! Hertz; a frozen grain reflects a grain as a wall does and, released,
//! takes a collision as a free grain; a driven grain follows its motion;
//! a driven wall's position is in every sample; the balance E + W_d −
//! W_drive = E₀ closes to the scheme's own error, second order in dt;
//! a driven run resumes bit for bit; and bad drives are refused by field.

mod common;

use chain_sim::engine::EngineKind;
use chain_sim::{RunConfig, Simulation};
use common::{config, grain_mass, run_to_end};

fn v_of(sim: &Simulation, n: usize) -> Vec<f64> {
    let mut v = vec![0.0; n];
    sim.member_v(0, &mut v);
    v
}

fn x_of(sim: &Simulation, n: usize) -> Vec<f64> {
    let mut x = vec![0.0; n];
    sim.member_x(0, &mut x);
    x
}

/// The left wall moves in at V into one grain at rest, touching it, the
/// right end free: in the wall's frame the grain meets an infinite mass
/// at V and leaves at V, so it leaves at 2V, with K = 2 m V², all of it
/// the drive's work. Linear (p = 1, t_c = π√(m/k)) and Hertz contacts,
/// dt = t_c/2000 (automatic): |v/2V − 1| and |W/K − 1| 1.5e-7 (linear,
/// the scheme's phase error (π/2000)²/8 ≈ 3e-7 in size) and 1.8e-9
/// (Hertz), held to 3e-7; the balance 6.1e-7 and 2.7e-7, held to 1e-6.
#[test]
fn a_piston_sends_a_resting_grain_off_at_twice_its_speed() {
    let m = grain_mass();
    let speed = 1e-4;
    for (law, t_c) in [
        (
            r#", "exponent": 1.0, "stiffness": 1.0"#,
            std::f64::consts::PI * m.sqrt(),
        ),
        ("", 59.0),
    ] {
        let cfg = config(&format!(
            r#"{{"grains": [{{"count": 1, "radius_mm": 6.0, "material": "stainless-steel"{law}}}],
                "walls": {{"left": {{"material": "stainless-steel"}}, "right": {{"free": true}}}},
                "drives": [{{"target": "left-wall", "velocity": {{"poly": [{speed}]}}}}],
                "t_end_us": {}, "sample_every_us": {}}}"#,
            (3.0 * t_c).ceil(),
            (3.0 * t_c).ceil() / 30.0
        ));
        let mut sim = Simulation::new(&cfg, "test").unwrap();
        assert_eq!(sim.selection().id.kind, EngineKind::General);
        run_to_end(&mut sim);
        let v = v_of(&sim, 1)[0];
        assert!((v / (2.0 * speed) - 1.0).abs() < 3e-7, "{law}: {v}");
        let work = sim.drive_work(0).unwrap();
        let kinetic = 2.0 * m * speed * speed;
        assert!(
            (work / kinetic - 1.0).abs() < 3e-7,
            "{law}: {work} vs {kinetic}"
        );
        assert!(
            sim.max_rel_energy_error() < 1e-6,
            "{}",
            sim.max_rel_energy_error()
        );
    }
}

/// Grain 1 kicked at v into grain 2, frozen, both ends free: grain 2 is a
/// wall to it (μ = m), so it comes back at −v (measured to 2.2e-9, held
/// to 1e-7), and a frozen grain takes and gives no work (exactly 0).
/// Released as grain 1 arrives, grain 2 takes the equal-mass collision:
/// grain 1 stops (2.1e-5 v left, held to 1e-3 v), grain 2 leaves at v
/// (to 1.1e-9, held to 1e-3).
#[test]
fn a_frozen_grain_is_a_wall_until_released() {
    let v = 1e-4;
    let cfg = |frozen_to: &str| {
        config(&format!(
            r#"{{"grains": [{{"count": 2, "radius_mm": 6.0, "material": "stainless-steel"}}],
                "walls": {{"left": {{"free": true}}, "right": {{"free": true}}}},
                "kicks": [{{"grain": 1, "v_mm_per_us": {v}}}],
                "drives": [{{"target": 2, "frozen": true{frozen_to}}}],
                "t_end_us": 300, "sample_every_us": 10}}"#
        ))
    };
    let mut held = Simulation::new(&cfg(""), "test").unwrap();
    run_to_end(&mut held);
    let after = v_of(&held, 2);
    assert!((after[0] / -v - 1.0).abs() < 1e-7, "{after:?}");
    assert_eq!(after[1], 0.0);
    assert_eq!(x_of(&held, 2)[1], 0.0);
    assert_eq!(held.drive_work(0), Some(0.0));
    // Released at 0.5 µs: grain 1 is still approaching (it starts
    // touching, so the contact has barely begun).
    let mut released = Simulation::new(&cfg(r#", "to_us": 0.5"#), "test").unwrap();
    run_to_end(&mut released);
    let after = v_of(&released, 2);
    assert!(after[0].abs() < 1e-3 * v, "{after:?}");
    assert!((after[1] / v - 1.0).abs() < 1e-3, "{after:?}");
}

/// A grain driven by a displacement sine follows x(0) + A sin(ωt)
/// sample by sample, and moves with A ω cos(ωt) (within the rounding of
/// summing the steps' increments).
#[test]
fn a_driven_grain_follows_its_motion() {
    let (a, f) = (1e-4, 2000.0);
    let w = std::f64::consts::TAU * f * 1e-6;
    let cfg = config(&format!(
        r#"{{"grains": [{{"count": 3, "radius_mm": 6.0, "material": "stainless-steel"}}],
            "walls": {{"left": {{"material": "stainless-steel"}}, "right": {{"material": "stainless-steel"}}}},
            "precompression": {{"force_n": 1.0}},
            "drives": [{{"target": 2, "displacement": {{"sine": {{"amplitude": {a}, "frequency_hz": {f}}}}}}}],
            "t_end_us": 1000, "sample_every_us": 10}}"#
    ));
    let mut sim = Simulation::new(&cfg, "test").unwrap();
    let x0 = x_of(&sim, 3)[1];
    while sim.has_next() {
        sim.advance_to_next_sample("test").unwrap();
        let t = sim.t_us();
        let (x, v) = (x_of(&sim, 3)[1], v_of(&sim, 3)[1]);
        assert!(
            (x - x0 - a * (w * t).sin()).abs() < 1e-10 * (x0.abs() + a),
            "t {t}: {x}"
        );
        assert!(
            (v - a * w * (w * t).cos()).abs() < 1e-12 * a * w,
            "t {t}: {v}"
        );
    }
    assert!(
        sim.max_rel_energy_error() < 1e-6,
        "{}",
        sim.max_rel_energy_error()
    );
}

/// A precompressed, damped Hertz chain of 10 with its right wall wiggled
/// by a sine from 20 µs to 700 µs: E + W_d − W_drive = E₀ to the
/// scheme's own error (1.9e-7 at dt = 0.02 µs, held to 1e-6), and second
/// order: at dt/2 the error is a quarter (measured ratio 3.79, held to
/// [3.5, 4.5]; the wall's work as force × displacement, so the jumps of
/// its velocity where the drive starts and stops do no work).
#[test]
fn the_balance_of_a_driven_damped_chain_closes_to_second_order() {
    let run = |per: f64| {
        let cfg = config(&format!(
            r#"{{"grains": [{{"count": 10, "radius_mm": 6.0, "material": "stainless-steel"}}],
                "walls": {{"left": {{"material": "stainless-steel"}}, "right": {{"material": "stainless-steel"}}}},
                "precompression": {{"force_n": 2.0}},
                "damping": {{"model": "viscoelastic", "gamma": 50.0}},
                "kicks": [{{"grain": 1, "v_mm_per_us": 1e-4}}],
                "drives": [{{"target": "right-wall", "displacement": {{"sine": {{"amplitude": 2e-4, "frequency_hz": 5000, "phase": 0.3}}}}, "from_us": 20, "to_us": 700}}],
                "dt_us": {}, "t_end_us": 800, "sample_every_us": 10}}"#,
            10.0 / per
        ));
        let mut sim = Simulation::new(&cfg, "test").unwrap();
        run_to_end(&mut sim);
        let balance = sim.max_rel_energy_error();
        (
            balance,
            sim.drive_work(0).unwrap(),
            sim.dissipated(0).unwrap(),
        )
    };
    let (coarse, work, dissipated) = run(500.0);
    let (fine, _, _) = run(1000.0);
    assert!(work.abs() > 0.0 && dissipated > 0.0);
    let ratio = coarse / fine;
    assert!(coarse < 1e-6, "{coarse}");
    assert!((3.5..=4.5).contains(&ratio), "{coarse} / {fine} = {ratio}");
}

/// A driven wall's position is in every sample of the trajectory, as the
/// drive has it, and so are the drives' work and (with damping) the
/// energy dissipated; the trajectory reads back with them.
#[test]
fn driven_walls_are_in_every_sample() {
    let dir = chain_testkit::WorkDir::new();
    let path = dir.path("cfg.json");
    let (a, f, from) = (1e-4, 1000.0, 100.0);
    std::fs::write(
        &path,
        format!(
            r#"{{"grains": [{{"count": 4, "radius_mm": 6.0, "material": "stainless-steel"}}],
                "walls": {{"left": {{"material": "stainless-steel"}}, "right": {{"d_w": 19.0}}}},
                "precompression": {{"force_n": 1.0}},
                "drives": [{{"target": "left-wall", "displacement": {{"sine": {{"amplitude": {a}, "frequency_hz": {f}}}}}, "from_us": {from}}}],
                "t_end_us": 500, "sample_every_us": 5}}"#
        ),
    )
    .unwrap();
    let out = dir.path("t.parquet");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_chain-sim"))
        .args(["run", path.to_str().unwrap(), "-o", out.to_str().unwrap()])
        .status()
        .unwrap();
    assert!(status.success());
    let reader = chain_io::TrajectoryReader::open(out.to_str().unwrap()).unwrap();
    let rest = reader.run().walls.left.x_mm.unwrap();
    assert!(rest > 0.0, "the precompression moved the wall in");
    assert_eq!(reader.run().drives.len(), 1);
    let w = std::f64::consts::TAU * f * 1e-6;
    let mut frames = 0;
    reader
        .for_each_frame(false, false, |fr| {
            let s = fr.scalars;
            let x = s.wall_left_x_mm.expect("the left wall is driven");
            let expected = rest
                + if fr.t_us >= from {
                    a * (w * (fr.t_us - from)).sin()
                } else {
                    0.0
                };
            assert!(
                (x - expected).abs() < 1e-12,
                "t {}: {x} vs {expected}",
                fr.t_us
            );
            assert!(s.wall_right_x_mm.is_none() && s.dissipated.is_none());
            assert!(s.drive_work.is_some());
            frames += 1;
            Ok(())
        })
        .unwrap();
    assert_eq!(frames, 101);
}

/// A driven, damped run stopped and resumed from its state ends where the
/// uninterrupted run does, bit for bit: the walls follow from the step,
/// the grains and the work from the checkpoint.
#[test]
fn a_driven_run_resumes_bit_for_bit() {
    let cfg = config(
        r#"{"grains": [{"count": 5, "radius_mm": 6.0, "material": "stainless-steel"}],
            "walls": {"left": {"material": "stainless-steel"}, "right": {"d_w": 19.0}},
            "precompression": {"force_n": 0.5},
            "damping": {"model": "viscous", "gamma": 20.0},
            "drives": [{"target": "left-wall", "velocity": {"sine": {"amplitude": 1e-4, "frequency_hz": 3000}}, "to_us": 300},
                       {"target": 3, "frozen": true, "from_us": 100, "to_us": 200}],
            "kicks": [{"grain": 5, "v_mm_per_us": -1e-4}], "t_end_us": 400.0, "sample_every_us": 8.0}"#,
    );
    let mut whole = Simulation::new(&cfg, "test").unwrap();
    run_to_end(&mut whole);
    let mut first = Simulation::new(&cfg, "test").unwrap();
    for _ in 0..20 {
        first.advance_to_next_sample("test").unwrap();
    }
    let state = first.snapshot();
    let mut rest = Simulation::new(&cfg, "test").unwrap();
    rest.restore(&state).unwrap();
    run_to_end(&mut rest);
    assert_eq!(v_of(&whole, 5), v_of(&rest, 5));
    assert_eq!(x_of(&whole, 5), x_of(&rest, 5));
    assert_eq!(whole.drive_work(0), rest.drive_work(0));
    assert_eq!(whole.dissipated(0), rest.dissipated(0));
    assert_eq!(whole.max_rel_energy_error(), rest.max_rel_energy_error());
    let mut no_work = state.clone();
    no_work.drive_work.clear();
    assert!(
        Simulation::new(&cfg, "test")
            .unwrap()
            .restore(&no_work)
            .is_err()
    );
}

/// Bad drives: one line naming `drives[i].field`, nothing run.
#[test]
fn bad_drives_are_refused_by_field() {
    let base = |drives: &str, walls: &str| {
        format!(
            r#"{{"grains": [{{"count": 3, "radius_mm": 6.0, "material": "stainless-steel"}}],
                "walls": {walls}, "kicks": [{{"grain": 1, "v_mm_per_us": 1e-4}}],
                "drives": {drives}, "t_end_us": 10, "sample_every_us": 1}}"#
        )
    };
    let walls = r#"{"left": {"material": "stainless-steel"}, "right": {"d_w": 19.0}}"#;
    let free = r#"{"left": {"free": true}, "right": {"d_w": 19.0}}"#;
    for (drives, walls, field) in [
        (
            r#"[{"target": "up", "frozen": true}]"#,
            walls,
            "drives[0].target",
        ),
        (
            r#"[{"target": 4, "frozen": true}]"#,
            walls,
            "drives[0].target",
        ),
        (
            r#"[{"target": "left-wall", "velocity": {"poly": [1e-4]}}]"#,
            free,
            "drives[0].target",
        ),
        (
            r#"[{"target": 2, "velocity": {"sine": {"amplitude": 1, "frequency_hz": -1}}}]"#,
            walls,
            "drives[0].velocity.sine.frequency_hz",
        ),
        (
            r#"[{"target": "left-wall", "displacement": {"poly": [0.5, 1e-4]}}]"#,
            walls,
            "drives[0].displacement.poly[0]",
        ),
        (
            r#"[{"target": 2, "frozen": true}, {"target": 2, "velocity": {"poly": [1e-4]}, "from_us": 3}]"#,
            walls,
            "drives[1].from_us",
        ),
    ] {
        let cfg = config(&base(drives, walls));
        let err = Simulation::new(&cfg, "test.json")
            .err()
            .expect(drives)
            .to_string();
        assert!(err.contains(field), "{drives}: {err}");
        assert!(
            err.contains("test.json") && !err.contains('\n') && err.len() < 200,
            "{err}"
        );
    }
    let unknown = RunConfig::from_json(
        &base(r#"[{"target": 2, "frozen": true, "speed": 1}]"#, walls),
        "test.json",
    );
    assert!(unknown.is_err());
}
