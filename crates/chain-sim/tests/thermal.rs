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

/// A precompressed steel chain with harmonic thermal displacements of
/// energy `e` (and velocities of kinetic energy `e`).
fn displaced(e: f64, seed: u64) -> Simulation {
    thermal_precompressed(e, seed, true)
}

fn thermal_precompressed(e: f64, seed: u64, displacements: bool) -> Simulation {
    let text = format!(
        r#"{{"grains": [{{"count": 38, "radius_mm": 6.0, "material": "stainless-steel"}}],
            "walls": {{"left": {{"material": "stainless-steel"}}, "right": {{"material": "stainless-steel"}}}},
            "precompression": {{"force_n": 1.0}},
            "thermal": {{"kinetic_energy_mg_mm2_per_us2": {e}, "seed": {seed}, "displacements": {displacements}}},
            "t_end_us": 100.0, "sample_every_us": 10.0}}"#
    );
    Simulation::new(
        &RunConfig::from_json(&text, "test.json").unwrap(),
        "test.json",
    )
    .unwrap()
}

/// About the static state the potential above it is ½uᵀKu + O(u³) (the
/// gradient vanishes there): the drawn displacements hold E of it to
/// leading order, and the anharmonic rest falls as √E (the cubic term
/// over the quadratic one), so a hundredth of the energy leaves a tenth
/// of the relative deviation.
#[test]
fn thermal_displacements_hold_the_harmonic_energy_to_leading_order() {
    let deviation = |e: f64| {
        let sim = displaced(e, 5);
        let rest = sim.chain.rest_energy(&sim.chain.physics());
        let start = sim.initial_energy();
        assert!((start.kinetic_mg_mm2_per_us2 / e - 1.0).abs() < 1e-12);
        (start.potential_mg_mm2_per_us2 - rest) / e - 1.0
    };
    // Along one draw (one seed) u grows as √E exactly, so the deviation
    // is a√E + bE + …: at these energies the quartic part is under 1 %.
    let (big, small) = (deviation(1e-8), deviation(1e-10));
    assert!(big.abs() < 5e-3 && small.abs() < 5e-4, "{big:e} {small:e}");
    let ratio = big / small;
    eprintln!("harmonic deviations: {big:e} at E = 1e-8, {small:e} at 1e-10 (ratio {ratio:.4})");
    assert!(
        (ratio / 10.0 - 1.0).abs() < 0.05,
        "deviations {big:e}, {small:e}: ratio {ratio}"
    );
    // The same seed draws the same state, with the velocities of the seed
    // without displacements.
    let (a, b) = (displaced(1e-8, 5), displaced(1e-8, 5));
    assert_eq!(a.chain.loads.x0, b.chain.loads.x0);
    assert_ne!(a.chain.loads.x0, displaced(1e-8, 6).chain.loads.x0);
    let still = thermal_precompressed(1e-8, 5, false);
    assert_eq!(a.chain.v0, still.chain.v0);
    assert_ne!(a.chain.loads.x0, still.chain.loads.x0);
}

#[test]
fn thermal_displacements_need_a_static_load_and_closed_contacts() {
    let bad = |extra: &str, e: f64| {
        let text = format!(
            r#"{{"grains": [{{"count": 10, "radius_mm": 6.0, "material": "stainless-steel"}}],
                "walls": {{"left": {{"material": "stainless-steel"}}, "right": {{"material": "stainless-steel"}}}}
                {extra},
                "thermal": {{"kinetic_energy_mg_mm2_per_us2": {e}, "seed": 1, "displacements": true}},
                "t_end_us": 100.0, "sample_every_us": 10.0}}"#
        );
        Simulation::new(&RunConfig::from_json(&text, "t.json").unwrap(), "t.json")
            .err()
            .unwrap()
            .to_string()
    };
    let e = bad("", 1e-8);
    assert!(
        e.contains("thermal.displacements") && e.contains("static load"),
        "{e}"
    );
    let e = bad(r#", "precompression": {"force_n": 1.0}"#, 1.0);
    assert!(
        e.contains("thermal.displacements") && e.contains("opens contact"),
        "{e}"
    );
}
