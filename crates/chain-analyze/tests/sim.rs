//! End to end with the real simulator: `chain-sim run … -o - | chain-analyze
//! … - -o …`, checking physics with exact or known answers. Both binaries
//! are the ones cargo built beside this test (chain-testkit's `Tool`).

mod common;

use std::path::Path;
use std::process::Stdio;

use chain_io::tables;
use chain_testkit::{Tool, WorkDir, shell};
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

/// A single steel grain between steel walls that touch it at rest, kicked at
/// v0: every wall-contact episode is a free two-body Hertz bounce, so its
/// duration is t_c (computed here from the elastic constants, not from
/// chain-physics), its impulse 2mv0, its peak δ_max and its speeds v0.
#[test]
fn wall_episodes_of_a_single_grain_are_hertz_bounces() {
    let dir = WorkDir::new();
    let out = dir.path("walls.parquet");
    pipeline(
        &dir,
        &single_grain(400.0, 1.0, 0.01.into()),
        &["walls"],
        &out,
    );
    let t = read_table(&out);
    let r: tables::walls::Results = t.results();
    let t_c = steel_wall_contact_time(6.0, V0);
    let m = RHO * 4.0 / 3.0 * std::f64::consts::PI * 216.0;
    let d_w = 0.75 * 2.0 * (1.0 - SIGMA * SIGMA) / Y;
    let delta_max = (5.0 * m * V0 * V0 / (4.0 * 6.0f64.sqrt() / d_w)).powf(0.4);
    let (wall, start, dur) = (t.u32("wall"), t.f64("start_us"), t.f64("duration_us"));
    let (imp, peak, cens) = (
        t.f64("impulse_mg_mm_per_us"),
        t.f64("peak_overlap_mm"),
        t.u32("censored"),
    );
    let (vin, vout, ht) = (
        t.f64("speed_in_mm_per_us"),
        t.f64("speed_out_mm_per_us"),
        t.f64("hertz_time_us"),
    );
    // 400 µs / 68 µs: 5 complete bounces, right first, and one cut at the end.
    assert_eq!(wall.len(), 6, "{wall:?} {dur:?}");
    assert_eq!((r.episodes_right, r.episodes_left, r.censored), (3, 3, 1));
    let mut worst = [0.0f64; 5];
    for i in 0..6 {
        if cens[i] != 0 {
            assert_eq!(cens[i], tables::walls::OPEN_AT_END);
            continue;
        }
        let k = (start[i] / t_c).round();
        // Rows: wall 0 episodes, then wall 1; the right wall at even k.
        assert_eq!(wall[i], u32::from((k as u32).is_multiple_of(2)), "row {i}");
        for (j, (got, want)) in [
            (start[i], k * t_c),
            (dur[i], t_c),
            (imp[i], 2.0 * m * V0),
            (peak[i], delta_max),
            (vin[i].min(vout[i]), V0),
        ]
        .into_iter()
        .enumerate()
        {
            let rel = if j == 0 {
                (got - want).abs() / t_c
            } else {
                (got / want - 1.0).abs()
            };
            worst[j] = worst[j].max(rel);
        }
        assert_close(ht[i], t_c, 1e-4);
    }
    // Measured (1 µs samples, t_c = 68 µs): start 6.6e-6 t_c, duration
    // 1.7e-6 (the constant 2.94328 here is rounded at that level), impulse
    // 3.3e-5, peak (the sampled maximum) 1.5e-4, speeds 3.4e-5.
    for (j, tol) in [3e-5, 2e-5, 1e-4, 5e-4, 1e-4].into_iter().enumerate() {
        assert!(
            worst[j] < tol,
            "quantity {j}: worst relative error {:e}",
            worst[j]
        );
    }
    assert_eq!(r.far_wall, Some(tables::walls::Wall::Right));
    assert_eq!(r.isw_complete, Some(true));
    assert_close(r.isw_dwell_us.unwrap(), t_c, 2e-4);
    assert_close(r.hertz_contact_time_us.unwrap(), t_c, 1e-4);
    assert_close(r.isw_half_width_over_hertz.unwrap(), 1.0, 1e-3);
    assert_eq!(r.sample_interval_us, 1.0);
}

/// `chain-sim run --energies-only` writes each member's K and V alone, and
/// `fluctuation` and `energy` read that series to the tables they write
/// from the whole trajectory of the same run, byte for byte (both read
/// from stdin, so that the stage records name the same input); a reader of
/// the grains refuses the series in one line, writing nothing.
#[test]
fn fluctuation_and_energy_of_the_energy_series_are_those_of_the_trajectory() {
    let dir = WorkDir::new();
    let run = "chain-sim run preset:steel-n38-dw-19 --t-end-us 3000 --sample-every-us 5 \
               --members 4 -q";
    shell(dir.root(), &format!("{run} -o traj.parquet")).ok();
    shell(
        dir.root(),
        &format!("{run} --energies-only -o series.parquet"),
    )
    .ok();
    let (traj, series) = (
        std::fs::metadata(dir.path("traj.parquet")).unwrap().len(),
        std::fs::metadata(dir.path("series.parquet")).unwrap().len(),
    );
    assert!(series * 10 < traj, "series {series} B, trajectory {traj} B");
    for input in ["traj", "series"] {
        shell(
            dir.root(),
            &format!(
                "chain-analyze fluctuation - --tau-us 100 -o kappa-{input}.parquet < {input}.parquet"
            ),
        )
        .ok();
        shell(
            dir.root(),
            &format!("chain-analyze energy - -o energy-{input}.parquet < {input}.parquet"),
        )
        .ok();
    }
    assert_eq!(
        std::fs::read(dir.path("energy-traj.parquet")).unwrap(),
        std::fs::read(dir.path("energy-series.parquet")).unwrap()
    );
    // With gravity the series' V holds V_g, which energy keeps apart: it
    // asks for the trajectory.
    shell(
        dir.root(),
        "chain-sim run preset:gravity-column-n38 --t-end-us 100 --energies-only -q -o g.parquet",
    )
    .ok();
    let err = shell(
        dir.root(),
        "chain-analyze energy g.parquet -o never.parquet",
    )
    .fails_with(1);
    assert!(err.contains("g.parquet: an energy series"), "{err}");
    let from_traj = std::fs::read(dir.path("kappa-traj.parquet")).unwrap();
    assert_eq!(
        from_traj,
        std::fs::read(dir.path("kappa-series.parquet")).unwrap()
    );
    let t = read_table(&dir.path("kappa-traj.parquet"));
    assert!(t.rows() >= 4 * 29, "{} windows", t.rows());
    // Straight from the simulator, through a pipe: the same table.
    shell(
        dir.root(),
        &format!(
            "{run} --energies-only -o - | chain-analyze fluctuation - --tau-us 100 -o piped.parquet"
        ),
    )
    .ok();
    assert_eq!(from_traj, std::fs::read(dir.path("piped.parquet")).unwrap());
    // Every reader of the grains refuses it, in one line, writing nothing.
    for args in [
        "chain-analyze vmax series.parquet -o never.parquet",
        "chain-analyze many series.parquet --fluctuation never.parquet --contacts never2.parquet",
        "chain-analyze summary series.parquet -o never.json",
        "chain-sim continue series.parquet --t-end-us 4000 -q -o never.parquet",
    ] {
        let ran = shell(dir.root(), args);
        let err = ran.fails_with(1);
        assert!(
            err.contains("series.parquet: an energy series") && err.lines().count() == 1,
            "{args}: {err}"
        );
    }
    for never in ["never.parquet", "never2.parquet", "never.json"] {
        assert!(!dir.path(never).exists(), "{never}");
    }
    // Refused before the first step: a damped run (its balance needs the
    // work per frame) and a checkpointed one.
    let ran = shell(
        dir.root(),
        "chain-sim run preset:damped-n38-e0.95 --t-end-us 100 --energies-only -q -o d.parquet",
    );
    assert!(ran.fails_with(1).contains("damps or drives"));
    let ran = shell(
        dir.root(),
        &format!("{run} --energies-only --checkpoint-every 10 -o c.parquet"),
    );
    assert!(ran.fails_with(2).contains("--checkpoint-every"));
    assert!(!dir.path("d.parquet").exists() && !dir.path("c.parquet").exists());
}
