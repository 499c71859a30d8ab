//! A thermal initial state (`chain_sim::thermal`): zero momentum and the
//! kinetic energy asked for, to 1e-12, on a chain of unequal masses; the
//! same seed the same state, another another; kicks add to it and an
//! ensemble perturbs it; bad input is refused by field.

use chain_sim::{RunConfig, Simulation};

fn config(thermal: &str, kicks: &str) -> RunConfig {
    RunConfig::from_json(
        &format!(
            r#"{{"grains": [{{"count": 38, "radius_mm": 6.0, "material": "stainless-steel",
                  "intruders": [{{"grain": 10, "mass_mg": 40.0}}, {{"grain": 20, "radius_mm": 4.0}}]}}],
                "walls": {{"left": {{"material": "stainless-steel"}}, "right": {{"d_w": 19.0}}}},
                "thermal": {thermal}, "kicks": [{kicks}], "t_end_us": 200.0, "sample_every_us": 10.0}}"#
        ),
        "test.json",
    )
    .unwrap()
}

#[test]
fn a_thermal_state_has_zero_momentum_and_the_energy_asked_for() {
    let e = 2.5e-7;
    let sim = Simulation::new(
        &config(
            &format!(r#"{{"kinetic_energy_mg_mm2_per_us2": {e}, "seed": 11}}"#),
            "",
        ),
        "test",
    )
    .unwrap();
    let physics = sim.chain.physics();
    let v = &sim.chain.v0;
    let p = physics.momentum(v);
    let scale: f64 = physics
        .masses()
        .iter()
        .zip(v)
        .map(|(m, v)| (m * v).abs())
        .sum();
    assert!(p.abs() < 1e-12 * scale, "momentum {p:e} of {scale:e}");
    assert!(
        (physics.kinetic(v) / e - 1.0).abs() < 1e-12,
        "{}",
        physics.kinetic(v)
    );
    assert!(v.iter().all(|v| *v != 0.0));
    assert_eq!(
        sim.initial_energy().kinetic_mg_mm2_per_us2,
        physics.kinetic(v)
    );
    let same = Simulation::new(
        &config(
            &format!(r#"{{"kinetic_energy_mg_mm2_per_us2": {e}, "seed": 11}}"#),
            "",
        ),
        "test",
    )
    .unwrap();
    assert_eq!(&same.chain.v0, v);
    let other = Simulation::new(
        &config(
            &format!(r#"{{"kinetic_energy_mg_mm2_per_us2": {e}, "seed": 12}}"#),
            "",
        ),
        "test",
    )
    .unwrap();
    assert_ne!(&other.chain.v0, v);
    // A kick adds to it.
    let kicked = Simulation::new(
        &config(
            &format!(r#"{{"kinetic_energy_mg_mm2_per_us2": {e}, "seed": 11}}"#),
            r#"{"grain": 1, "v_mm_per_us": 1e-4}"#,
        ),
        "test",
    )
    .unwrap();
    assert_eq!(kicked.chain.v0[0], v[0] + 1e-4);
    assert_eq!(kicked.chain.v0[1..], v[1..]);
}

#[test]
fn bad_thermal_states_are_refused_by_field() {
    for (thermal, field) in [
        (
            r#"{"kinetic_energy_mg_mm2_per_us2": 0, "seed": 1}"#,
            "thermal.kinetic_energy_mg_mm2_per_us2",
        ),
        (
            r#"{"kinetic_energy_mg_mm2_per_us2": 1e6, "seed": 1}"#,
            "thermal.kinetic_energy_mg_mm2_per_us2",
        ),
    ] {
        let err = Simulation::new(&config(thermal, ""), "test.json")
            .err()
            .unwrap()
            .to_string();
        assert!(
            err.contains(field) && !err.contains('\n') && err.len() < 200,
            "{err}"
        );
    }
    let one = RunConfig::from_json(
        r#"{"grains": [{"count": 1, "radius_mm": 6.0, "material": "stainless-steel"}],
            "walls": {"left": {"material": "stainless-steel"}, "right": {"d_w": 19.0}},
            "thermal": {"kinetic_energy_mg_mm2_per_us2": 1e-7, "seed": 1}, "t_end_us": 10.0, "sample_every_us": 1.0}"#,
        "one.json",
    )
    .unwrap();
    let err = Simulation::new(&one, "one.json").err().unwrap().to_string();
    assert!(err.contains("thermal") && err.contains("N ≥ 2"), "{err}");
    assert!(
        RunConfig::from_json(
            r#"{"grains": [{"count": 2, "radius_mm": 6.0, "material": "stainless-steel"}],
            "walls": {"left": {"material": "stainless-steel"}, "right": {"d_w": 19.0}},
            "thermal": {"temperature": 1, "seed": 1}, "t_end_us": 10.0, "sample_every_us": 1.0}"#,
            "t.json"
        )
        .is_err()
    );
}
