//! End to end with the real simulator: `chain-sim run … -o - | chain-analyze
//! … - -o …`, checking physics with exact or known answers. Both binaries
//! are the ones cargo built beside this test (chain-testkit's `Tool`).

mod common;

use std::path::Path;
use std::process::Stdio;

use chain_io::tables;
use chain_testkit::{Tool, WorkDir};
use common::*;

/// `chain-sim run CONFIG -o - | chain-analyze ARGS… - -o OUT`, checked for
/// success on both sides.
fn pipeline(dir: &WorkDir, config: &serde_json::Value, args: &[&str], out: &Path) {
    let cfg = dir.write(
        "config.json",
        &serde_json::to_string_pretty(config).unwrap(),
    );
    let mut sim = Tool::Sim
        .command()
        .args(["run", cfg.to_str().unwrap(), "-o", "-"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let sim_out = sim.stdout.take().unwrap();
    let analyze = Tool::Analyze
        .command()
        .args(&args[..1])
        .arg("-")
        .args(["-o", out.to_str().unwrap()])
        .args(&args[1..])
        .stdin(sim_out)
        .output()
        .unwrap();
    let sim = sim.wait_with_output().unwrap();
    assert!(
        sim.status.success(),
        "chain-sim: {}",
        String::from_utf8_lossy(&sim.stderr)
    );
    assert!(
        analyze.status.success(),
        "chain-analyze {args:?}: {}",
        String::from_utf8_lossy(&analyze.stderr)
    );
}

/// Stainless steel (Table I): Y = 193 GPa, σ = 0.305, ρ = 7.82 mg/mm³.
const Y: f64 = 193.0;
const SIGMA: f64 = 0.305;
const RHO: f64 = 7.82;
const V0: f64 = 9.899e-5;

/// The exact Hertz contact time of a steel sphere of radius `r` on a steel
/// wall at speed `v`: t_c = 2.94328·δ_max/v, δ_max = (5mv²/(4k))^{2/5},
/// k = √R/D_w, D_w = ¾·2(1−σ²)/Y.
fn steel_wall_contact_time(r: f64, v: f64) -> f64 {
    let d_w = 0.75 * 2.0 * (1.0 - SIGMA * SIGMA) / Y;
    let m = RHO * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let k = r.sqrt() / d_w;
    let delta_max = (5.0 * m * v * v / (4.0 * k)).powf(0.4);
    2.94328 * delta_max / v
}

fn single_grain(t_end: f64, sample_every: f64, dt: serde_json::Value) -> serde_json::Value {
    serde_json::json!({
        "grains": [{"count": 1, "radius_mm": 6.0, "material": "stainless-steel"}],
        "walls": {"left": {"material": "stainless-steel"}, "right": {"material": "stainless-steel"}},
        "kicks": [{"grain": 1, "v_mm_per_us": V0}],
        "dt_us": dt,
        "t_end_us": t_end,
        "sample_every_us": sample_every,
    })
}

/// A single grain between two identical walls that touch it at rest: it
/// goes from one wall contact straight into the other, so v² repeats with
/// every contact, period t_c: the DCT of v² peaks at 1/t_c.
#[test]
fn dct_of_a_single_grain_peaks_at_the_inverse_hertz_contact_time() {
    let dir = WorkDir::new();
    let out = dir.path("dct.parquet");
    let t_end = 20_000.0;
    pipeline(
        &dir,
        &single_grain(t_end, 1.0, "auto".into()),
        &["spectrum", "--grain", "1"],
        &out,
    );
    let t = read_table(&out);
    let r: tables::spectrum::Results = t.results();
    let t_c = steel_wall_contact_time(6.0, V0);
    let f_c = 1e6 / t_c;
    let peak = r.peak_frequency_hz.unwrap();
    let resolution = r.resolution_hz;
    assert_close(resolution, 1e6 / (2.0 * (t_end + 1.0)), 1e-9);
    assert!(
        (peak - f_c).abs() <= 1.5 * resolution,
        "peak {peak} Hz, 1/t_c = {f_c} Hz (t_c = {t_c} µs), resolution {resolution} Hz"
    );
    // Nothing below the cut was written.
    assert!(t.f64("frequency_hz").iter().all(|&f| f >= 200.0));
}

/// The simulator checks the energy every `energy_check_every_steps` (64)
/// steps: with dt = 0.05 µs and a sample every 3.2 µs (64 steps) its checks
/// are the samples, so the largest sampled error must be the reported one.
#[test]
fn energy_error_is_what_the_simulator_reported() {
    let dir = WorkDir::new();
    let out = dir.path("energy.parquet");
    pipeline(
        &dir,
        &single_grain(1024.0, 3.2, 0.05.into()),
        &["energy"],
        &out,
    );
    let t = read_table(&out);
    let r: tables::energy::Results = t.results();
    let ours = r.max_abs_rel_energy_error;
    let reported = r.reported_max_rel_energy_error.unwrap();
    let run: chain_io::RunRecord = serde_json::from_str(&t.metadata[chain_io::RUN_KEY]).unwrap();
    assert_eq!(
        run.summary.energy_check_every_steps, 64,
        "the premise of this test"
    );
    assert_eq!(run.steps_per_sample, 64);
    assert!(reported > 0.0);
    assert!(
        (ours - reported).abs() <= 1e-6 * reported + 1e-15,
        "sampled {ours:e}, reported {reported:e}"
    );
}

/// The virial theorem for V ∝ δ^{5/2}: ⟨K⟩/E = 5/9 over a long run of an
/// N = 38 steel chain between steel walls.
#[test]
fn mean_kinetic_fraction_is_five_ninths() {
    let dir = WorkDir::new();
    let out = dir.path("energy.parquet");
    let config = serde_json::json!({
        "grains": [{"count": 38, "radius_mm": 6.0, "material": "stainless-steel"}],
        "walls": {"left": {"material": "stainless-steel"}, "right": {"material": "stainless-steel"}},
        "kicks": [{"grain": 1, "v_mm_per_us": V0}],
        "dt_us": "auto",
        "t_end_us": 200_000.0,
        "sample_every_us": 10.0,
    });
    pipeline(&dir, &config, &["energy"], &out);
    let r: tables::energy::Results = read_table(&out).results();
    let frac = r.mean_kinetic_fraction.unwrap();
    assert!(
        (frac / (5.0 / 9.0) - 1.0).abs() < 0.02,
        "⟨K⟩/E = {frac}, expected 5/9 within 2 %"
    );
}

/// The sampled impulse integral against the simulator's step-by-step one.
#[test]
fn sampled_wall_impulse_matches_the_exact_one() {
    let dir = WorkDir::new();
    let out = dir.path("impulse.parquet");
    pipeline(
        &dir,
        &single_grain(2000.0, 1.0, "auto".into()),
        &["impulse", "--last-fraction", "1"],
        &out,
    );
    let r: tables::impulse::Results = read_table(&out).results();
    for (side, ours, exact) in [
        (
            "left",
            r.impulse_total_left_mg_mm_per_us,
            r.reported_impulse_left_mg_mm_per_us,
        ),
        (
            "right",
            r.impulse_total_right_mg_mm_per_us,
            r.reported_impulse_right_mg_mm_per_us,
        ),
    ] {
        assert!(exact.abs() > 0.0);
        // 1 µs samples on a 68 µs contact: see docs/analyses.md, Accuracy.
        assert!(
            (ours / exact - 1.0).abs() < 2e-3,
            "{side}: sampled {ours}, exact {exact}"
        );
    }
}

/// Every analysis runs on a real trajectory from a pipe.
#[test]
fn every_analysis_runs_on_a_simulated_chain() {
    let dir = WorkDir::new();
    let config = serde_json::json!({
        "grains": [{"count": 5, "radius_mm": 6.0, "material": "stainless-steel"}],
        "walls": {"left": {"material": "stainless-steel"}, "right": {"d_w": 19.0}},
        "kicks": [{"grain": 1, "v_mm_per_us": V0}],
        "dt_us": "auto",
        "t_end_us": 3000.0,
        "sample_every_us": 1.0,
    });
    for args in [
        vec!["energy"],
        vec!["ke-density"],
        vec!["vmax"],
        vec!["fluctuation"],
        vec!["velocities"],
        vec!["contacts"],
        vec!["impulse"],
        vec!["spectrum", "--grain", "3"],
    ] {
        let out = dir.path(&format!("{}.parquet", args[0]));
        pipeline(&dir, &config, &args, &out);
        let t = read_table(&out);
        let run: chain_io::RunRecord =
            serde_json::from_str(&t.metadata[chain_io::RUN_KEY]).unwrap();
        assert_eq!(run.grain_count, 5);
        let spec = tables::ALL.iter().find(|s| s.name == args[0]).unwrap();
        t.assert_contract(spec);
        assert!(t.rows() > 0);
    }
}
