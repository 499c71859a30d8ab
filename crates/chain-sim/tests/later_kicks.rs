//! Kicks after the start (`"at_us"` on a kick): exact results.
//!
//! * Time translation: a chain at rest kicked at t₁ runs, from t₁ on, bit
//!   for bit as the same chain kicked at 0 (velocity Verlet is invariant
//!   under a shift of the clock by whole steps, and nothing moves before).
//! * The energy a kick gives is ½ m ((v + Δv)² − v²) at its sample, and
//!   the energy check closes over it.
//! * An ensemble's members, threads, a checkpoint's resume and a
//!   continuation all see the kick at the same step.
//! * A kick off the sample grid is refused, naming its field.

use chain_sim::engine::kernel::KernelRequest;
use chain_sim::{Chain, RunConfig};
use chain_sim::{Simulation, SimulationOptions};

const GRAINS: &str = r#"[{"count": 10, "radius_mm": 6.0, "material": "stainless-steel"}]"#;
const WALLS: &str =
    r#"{"left": {"material": "stainless-steel"}, "right": {"material": "stainless-steel"}}"#;
const V0: f64 = 9.899e-5;

fn config(kicks: &str, t_end: f64, extra: &str) -> RunConfig {
    let text = format!(
        r#"{{"grains": {GRAINS}, "walls": {WALLS}, "kicks": [{kicks}],
            "t_end_us": {t_end}, "sample_every_us": 10.0 {extra}}}"#
    );
    RunConfig::from_json(&text, "test.json").unwrap()
}

/// Every sample's (x, v) of every member, sample-major.
fn samples(sim: &mut Simulation) -> Vec<(Vec<f64>, Vec<f64>)> {
    let kn = sim.chain.len() * sim.members().len();
    let mut out = Vec::new();
    let (mut x, mut v) = (vec![0.0; kn], vec![0.0; kn]);
    sim.all_xv(&mut x, &mut v);
    out.push((x.clone(), v.clone()));
    while sim.has_next() {
        sim.advance_to_next_sample("test.json").unwrap();
        sim.all_xv(&mut x, &mut v);
        out.push((x.clone(), v.clone()));
    }
    out
}

/// The same, through `advance_samples` (threads share the members).
fn samples_threaded(sim: &mut Simulation) -> Vec<(Vec<f64>, Vec<f64>)> {
    let kn = sim.chain.len() * sim.members().len();
    let count = sim.plan.samples - 1;
    let (mut x0, mut v0) = (vec![0.0; kn], vec![0.0; kn]);
    sim.all_xv(&mut x0, &mut v0);
    let (mut x, mut v) = (
        vec![0.0; kn * count as usize],
        vec![0.0; kn * count as usize],
    );
    sim.advance_samples(count, &mut x, &mut v, "test.json")
        .unwrap();
    std::iter::once((x0, v0))
        .chain(
            x.chunks(kn)
                .zip(v.chunks(kn))
                .map(|(x, v)| (x.to_vec(), v.to_vec())),
        )
        .collect()
}

fn sim(config: &RunConfig, kernel: &str, threads: usize) -> Simulation {
    let options = SimulationOptions {
        kernel: match kernel {
            "exact" => KernelRequest::Exact,
            "portable" => KernelRequest::Portable,
            _ => KernelRequest::Fastest,
        },
        threads,
        ..SimulationOptions::default()
    };
    Simulation::with_options(config, "test.json", options).unwrap()
}

#[test]
fn a_chain_at_rest_kicked_later_runs_as_if_kicked_at_zero_bit_for_bit() {
    for kernel in ["exact", "fastest", "portable"] {
        let late = config(
            &format!(r#"{{"grain": 1, "v_mm_per_us": {V0}, "at_us": 500}}"#),
            2500.0,
            "",
        );
        let early = config(
            &format!(r#"{{"grain": 1, "v_mm_per_us": {V0}}}"#),
            2000.0,
            "",
        );
        let (mut a, mut b) = (sim(&late, kernel, 1), sim(&early, kernel, 1));
        assert_eq!(a.plan.dt_us, b.plan.dt_us, "the later kick sets the step");
        let (late, early) = (samples(&mut a), samples(&mut b));
        assert!(
            late[..50]
                .iter()
                .all(|(x, v)| x.iter().chain(v).all(|z| *z == 0.0))
        );
        assert_eq!(late.len(), early.len() + 50);
        for (s, (l, e)) in late[50..].iter().zip(&early).enumerate() {
            assert!(l == e, "{kernel}: sample {s} after the kick differs");
        }
        let (ea, eb) = (a.summary(), b.summary());
        assert_eq!(
            ea.final_energy.total_mg_mm2_per_us2.to_bits(),
            eb.final_energy.total_mg_mm2_per_us2.to_bits()
        );
        let given = ea.later_kicks_energy_mg_mm2_per_us2.unwrap();
        let half_mv2 = 0.5 * a.chain.physics().masses()[0] * V0 * V0;
        assert!(
            (given / half_mv2 - 1.0).abs() < 1e-15,
            "{given} vs {half_mv2}"
        );
        assert!(
            ea.max_rel_energy_error < 1e-6,
            "{}",
            ea.max_rel_energy_error
        );
    }
}

#[test]
fn a_kick_on_a_moving_chain_gives_half_m_times_the_change_of_v_squared() {
    let dv = -5e-5;
    let c = config(
        &format!(
            r#"{{"grain": 1, "v_mm_per_us": {V0}}}, {{"grain": 7, "v_mm_per_us": {dv}, "at_us": 300}}"#
        ),
        1000.0,
        "",
    );
    let mut s = sim(&c, "exact", 1);
    let run = samples(&mut s);
    let m = s.chain.physics().masses()[6];
    // v just before the kick is v at sample 30 less Δv (to rounding).
    let v_after = run[30].1[6];
    let v_before = v_after - dv;
    let expected = 0.5 * m * (v_after * v_after - v_before * v_before);
    let given = s.summary().later_kicks_energy_mg_mm2_per_us2.unwrap();
    let e0 = s.initial_energy().total_mg_mm2_per_us2;
    // The kick's energy is a total change: K changes, V does not (x is
    // kept), so it is the kinetic change to rounding of E.
    assert!(
        (given - expected).abs() < 1e-12 * e0,
        "{given:e} vs {expected:e}"
    );
    assert!(given.abs() > 1e-3 * e0, "the kick must change E measurably");
    // The check compares with E(0) + the kick's energy: had it not, the
    // error would be |given|/E(0).
    let err = s.max_rel_energy_error();
    assert!(err < 1e-6 && err < 1e-3 * (given / e0).abs(), "{err:e}");
}

#[test]
fn threads_members_and_the_sample_at_the_kick_agree() {
    let kicks = format!(
        r#"{{"grain": 1, "v_mm_per_us": {V0}}}, {{"grain": 10, "v_mm_per_us": -5e-5, "at_us": 500}}"#
    );
    for kernel in ["exact", "fastest"] {
        let c = config(&kicks, 1500.0, r#", "ensemble": {"members": 8}"#);
        let one = samples(&mut sim(&c, kernel, 1));
        let two = samples_threaded(&mut sim(&c, kernel, 2));
        assert!(one == two, "{kernel}: two threads differ from one");
        // The sample at the kick holds the kicked velocity: grain 10 of
        // every member jumps by Δv there and not before.
        let n = 10;
        for m in 0..8 {
            let (before, at) = (one[49].1[m * n + 9], one[50].1[m * n + 9]);
            assert!(
                before.abs() < 1e-5 && (at + 5e-5).abs() < 1e-5,
                "{before} {at}"
            );
        }
        // Member 3 of the ensemble is member 3 of a run of 4.
        let c4 = config(&kicks, 1500.0, r#", "ensemble": {"members": 4}"#);
        let four = samples(&mut sim(&c4, kernel, 1));
        for (a, b) in one.iter().zip(&four) {
            assert_eq!(a.0[3 * n..4 * n], b.0[3 * n..4 * n]);
        }
    }
}

#[test]
fn a_resume_across_a_kick_is_the_run_in_one_go() {
    let kicks = format!(
        r#"{{"grain": 1, "v_mm_per_us": {V0}}}, {{"grain": 4, "v_mm_per_us": 3e-5, "at_us": 400}}"#
    );
    for (at, extra) in [
        (20u64, ""),
        (40, ""),
        (60, r#", "ensemble": {"members": 3}"#),
    ] {
        let c = config(&kicks, 1000.0, extra);
        let mut whole = sim(&c, "exact", 1);
        let all = samples(&mut whole);
        let mut first = sim(&c, "exact", 1);
        for _ in 0..at {
            first.advance_to_next_sample("test.json").unwrap();
        }
        let state = first.snapshot();
        let mut resumed = sim(&c, "exact", 1);
        resumed.restore(&state).unwrap();
        let rest = samples(&mut resumed);
        assert!(rest[..] == all[at as usize..], "resumed at sample {at}");
        let (a, b) = (whole.summary(), resumed.summary());
        assert_eq!(
            a.later_kicks_energy_mg_mm2_per_us2,
            b.later_kicks_energy_mg_mm2_per_us2
        );
        assert_eq!(a.max_rel_energy_error, b.max_rel_energy_error);
    }
}

#[test]
fn kicks_off_the_sample_grid_or_before_the_start_are_refused() {
    for (at, says) in [
        ("505", "kicks[1].at_us: must be a sample time"),
        ("-10", "kicks[1].at_us: must be a sample time"),
        ("0.001", "kicks[1].at_us: must be a sample time"),
    ] {
        let text = format!(
            r#"{{"grains": {GRAINS}, "walls": {WALLS},
                "kicks": [{{"grain": 1, "v_mm_per_us": {V0}}}, {{"grain": 2, "v_mm_per_us": 1e-5, "at_us": {at}}}],
                "t_end_us": 1000.0, "sample_every_us": 10.0}}"#
        );
        let e = RunConfig::from_json(&text, "bad.json")
            .map_err(|e| e.to_string())
            .and_then(|c| Chain::from_config(&c, "bad.json").map_err(|e| e.to_string()))
            .unwrap_err();
        assert!(e.contains(says), "{at}: {e}");
        assert!(!e.contains('\n') && e.len() < 200, "{e}");
    }
    // A kick after the end is kept for a continuation, and does nothing.
    let c = config(
        &format!(
            r#"{{"grain": 1, "v_mm_per_us": {V0}}}, {{"grain": 2, "v_mm_per_us": 1e-5, "at_us": 5000}}"#
        ),
        1000.0,
        "",
    );
    let plain = config(
        &format!(r#"{{"grain": 1, "v_mm_per_us": {V0}}}"#),
        1000.0,
        "",
    );
    assert!(samples(&mut sim(&c, "exact", 1)) == samples(&mut sim(&plain, "exact", 1)));
    // An ensemble of a chain at rest until a later kick would be K copies
    // of one run: refused.
    let c = config(
        &format!(r#"{{"grain": 1, "v_mm_per_us": {V0}, "at_us": 100}}"#),
        1000.0,
        r#", "ensemble": {"members": 4}"#,
    );
    let e = Simulation::new(&c, "rest.json").err().unwrap().to_string();
    assert!(e.contains("ensemble") && e.contains("at rest"), "{e}");
}
