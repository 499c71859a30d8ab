//! `waves` against Nesterenko's solitary wave, with the real simulator:
//! long chains of the paper's steel grains (R = 6 mm, steel walls) kicked
//! on grain 1.
//!
//! * **Scaling.** The Hertz chain has no scale of its own: multiplying
//!   every velocity by s multiplies every time by s^{−1/5}
//!   (`chain_physics::power_law::time_scale_exponent`), so the solitary
//!   wave's speed goes exactly as V_s ∝ v_m^{1/5} and its amplitude as
//!   v_m ∝ v₀. Three kicks spanning a factor 100 must give the exponent
//!   1/5 and one ratio v_m/v₀. What is not scale-free is the sampling
//!   (1 µs whatever the kick) and the step (t_c/2000 rounded down to fit
//!   the sample): the peak times are refined by parabolas through the
//!   samples around them, whose error is a small part of the sample
//!   interval on each grain and averages out over the 80 grains of the
//!   fit, and the step's phase error is (dt/t_c)² ≈ 2.5·10⁻⁷. Tolerance:
//!   2·10⁻⁴ on the exponent (0.1 % of 1/5) and 10⁻⁴ relative on v_m/v₀; a
//!   speed off by 0.2 % at one end of the range (a wrong amplitude
//!   estimate, a biased track) moves the exponent by 4·10⁻⁴.
//! * **Nesterenko's speed.** The continuum solution's speed at the
//!   measured amplitude, V_N = (16/25)^{1/5} c^{4/5} v_m^{1/5} with
//!   c² = 2E/(πρ(1−ν²)) computed here from Table I's steel (not from
//!   chain-physics), against the measured time of flight at the paper's
//!   kick v₀ = 9.899·10⁻⁵ mm/µs. The long-wavelength equation keeps the
//!   terms to second order in the grain spacing over the wave's width
//!   (about five grains), so the discrete chain's wave differs from it by
//!   a fraction of a percent (measured: V_s = 0.41602 mm/µs, 0.78 % below
//!   V_N = 0.41929): tolerance 1.5 %, while an amplitude taken as the kick
//!   itself (v_m = v₀, V_N = 0.4527) or a c off by √2 fails it.

mod common;

use chain_io::tables::waves::Results;
use chain_testkit::{Tool, WorkDir};
use common::*;

const V0: f64 = 9.899e-5;
const GRAINS: u32 = 120;
const MARGIN: &str = "20";

/// Table I's stainless steel: E (GPa), ν, ρ (mg/mm³); R = 6 mm.
const E: f64 = 193.0;
const NU: f64 = 0.305;
const RHO: f64 = 7.82;
const R: f64 = 6.0;

/// The first-pass results of `waves` on the steel chain kicked with `v0`,
/// run until the wave has crossed it (about 0.42 mm/µs at V0).
fn wave(dir: &WorkDir, v0: f64) -> Results {
    let speed = 0.42 * (v0 / V0).powf(0.2);
    let t_end = (1.1 * GRAINS as f64 * 2.0 * R / speed).ceil();
    let config = serde_json::json!({
        "grains": [{"count": GRAINS, "radius_mm": R, "material": "stainless-steel"}],
        "walls": {"left": {"material": "stainless-steel"},
                  "right": {"material": "stainless-steel"}},
        "kicks": [{"grain": 1, "v_mm_per_us": v0}],
        "dt_us": "auto",
        "t_end_us": t_end,
        "sample_every_us": 1.0,
    });
    let name = format!("kick-{v0:e}");
    let cfg = dir.write(&format!("{name}.json"), &config.to_string());
    let traj = dir.path(&format!("{name}.parquet"));
    let out = dir.path(&format!("{name}-waves.parquet"));
    let (cfg, traj, out) = (
        cfg.to_str().unwrap(),
        traj.to_str().unwrap(),
        out.to_str().unwrap(),
    );
    Tool::Sim.run(&["run", cfg, "-q", "-o", traj]).ok();
    Tool::Analyze
        .run(&["waves", traj, "-o", out, "--margin", MARGIN])
        .ok();
    let t = read_table(std::path::Path::new(out));
    t.assert_contract(&chain_io::tables::waves::SPEC);
    let r: Results = t.results();
    assert!(r.first_pass_complete, "{name}: {r:?}");
    assert_eq!(r.fit_grains, GRAINS - 40);
    // A steady wave: every fitted grain peaks at the same velocity.
    assert!(r.amplitude_rel_std.unwrap() < 1e-4, "{name}: {r:?}");
    r
}

/// Least-squares slope of y against x.
fn slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

#[test]
fn speed_goes_as_the_fifth_root_of_the_amplitude() {
    let dir = WorkDir::new();
    let kicks = [V0 / 10.0, V0, V0 * 10.0];
    let results: Vec<Results> = kicks.iter().map(|&v| wave(&dir, v)).collect();
    let ln_vm: Vec<f64> = results
        .iter()
        .map(|r| r.amplitude_mm_per_us.unwrap().ln())
        .collect();
    let ln_v: Vec<f64> = results
        .iter()
        .map(|r| r.speed_mm_per_us.unwrap().ln())
        .collect();
    let exponent = slope(&ln_vm, &ln_v);
    eprintln!(
        "V_s ∝ v_m^{exponent:.8}: {:?}",
        results
            .iter()
            .map(|r| (r.amplitude_mm_per_us.unwrap(), r.speed_mm_per_us.unwrap()))
            .collect::<Vec<_>>()
    );
    assert!((exponent - 0.2).abs() < 2e-4, "exponent {exponent}");
    let ln_v0: Vec<f64> = kicks.iter().map(|v| v.ln()).collect();
    let by_kick = slope(&ln_v0, &ln_v);
    assert!(
        (by_kick - 0.2).abs() < 2e-4,
        "exponent against v0 {by_kick}"
    );
    let ratio0 = results[0].amplitude_mm_per_us.unwrap() / kicks[0];
    for (r, v0) in results.iter().zip(kicks) {
        let ratio = r.amplitude_mm_per_us.unwrap() / v0;
        assert!(
            (ratio / ratio0 - 1.0).abs() < 1e-4,
            "v_m/v0 {ratio} vs {ratio0}"
        );
    }
}

#[test]
fn speed_at_the_papers_kick_is_nesterenkos() {
    let dir = WorkDir::new();
    let r = wave(&dir, V0);
    let v_m = r.amplitude_mm_per_us.unwrap();
    let c = (2.0 * E / (std::f64::consts::PI * RHO * (1.0 - NU * NU))).sqrt();
    let v_n = (16.0f64 / 25.0).powf(0.2) * c.powf(0.8) * v_m.powf(0.2);
    let speed = r.speed_mm_per_us.unwrap();
    eprintln!(
        "v_m = {v_m} mm/µs ({} v0), V_s = {speed} mm/µs, Nesterenko {v_n} mm/µs, ratio {}",
        v_m / V0,
        speed / v_n
    );
    assert_close(r.nesterenko_speed_mm_per_us.unwrap(), v_n, 1e-12);
    assert!((speed / v_n - 1.0).abs() < 0.015, "V_s {speed}, V_N {v_n}");
    assert_close(r.speed_over_nesterenko.unwrap(), speed / v_n, 1e-12);
    // The fit spans the interior grains' peaks, in order.
    assert!(r.fit_from_us.unwrap() < r.fit_to_us.unwrap());
    assert!(r.fit_to_us.unwrap() <= r.first_pass_end_us.unwrap());
}
