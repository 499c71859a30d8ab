//! End to end: `chain-sim run | chain-analyze vmax | chain-fit erfc`
//! through a shell, as a user would, on N = 38 steel chains with steel and
//! soft walls; then `line` and `maxwell` on the same run's `impulse` and
//! `velocities` tables against chain-analyze's own numbers.

use std::path::Path;

use chain_io::TableReader;
use chain_testkit::{Tool, WorkDir, shell};
use serde_json::Value;

fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn config(walls: &str) -> String {
    format!(
        r#"{{"grains":[{{"count":38,"radius_mm":6.0,"material":"stainless-steel"}}],"walls":{walls},"kicks":[{{"grain":1,"v_mm_per_us":9.899e-5}}],"dt_us":"auto","t_end_us":60000.0,"sample_every_us":10.0}}"#
    )
}

/// Pipes the three stages through a shell, as a user would.
fn pipeline(dir: &WorkDir, name: &str, walls: &str, extra: &str) -> Value {
    dir.write(&format!("{name}.json"), &config(walls));
    let script = format!(
        "chain-sim run {name}.json -o - 2>/dev/null | chain-analyze vmax - -o - \
         | chain-fit erfc - {extra} -o {name}-fit.json"
    );
    shell(dir.root(), &script).ok();
    read_json(&dir.path(&format!("{name}-fit.json")))
}

fn param(r: &Value, name: &str) -> (f64, f64) {
    (
        r["parameters"][name]["value"].as_f64().unwrap(),
        r["parameters"][name]["stderr"].as_f64().unwrap(),
    )
}

#[test]
fn end_to_end_steel_chain_with_steel_and_soft_walls() {
    let dir = WorkDir::new();
    let steel = pipeline(
        &dir,
        "steel",
        r#"{"left":{"material":"stainless-steel"},"right":{"material":"stainless-steel"}}"#,
        "",
    );
    let soft = pipeline(
        &dir,
        "dw19",
        r#"{"left":{"d_w":19.0},"right":{"d_w":19.0}}"#,
        "",
    );
    let soft_env = pipeline(
        &dir,
        "dw19-env",
        r#"{"left":{"d_w":19.0},"right":{"d_w":19.0}}"#,
        "--envelope 500",
    );
    for (label, r) in [
        ("steel", &steel),
        ("D_w=19", &soft),
        ("D_w=19 envelope", &soft_env),
    ] {
        let (tau, tau_se) = param(r, "tau_star_us");
        let (sigma, _) = param(r, "sigma_us");
        let (vb, _) = param(r, "v_b");
        let (va, _) = param(r, "v_a");
        let r2 = r["statistics"]["r_squared"].as_f64().unwrap();
        println!(
            "{label}: tau* = {tau:.0} ± {tau_se:.0} us, sigma = {sigma:.0} us, v_a = {va:.3e}, \
             v_b = {vb:.3e}, R² = {r2:.3}, n = {}",
            r["statistics"]["n_points"]
        );
        assert_eq!(r["solver"]["converged"], true, "{label}");
        // The relaxation happens milliseconds to tens of milliseconds in,
        // inside the 60 ms run, over a few milliseconds.
        assert!((3_000.0..40_000.0).contains(&tau), "{label}: tau* = {tau}");
        assert!(
            (1_000.0..25_000.0).contains(&sigma),
            "{label}: sigma = {sigma}"
        );
        // From the solitary-wave level (~6e-5 mm/µs, below the 9.9e-5 kick)
        // down to a quasi-equilibrium level about half of it.
        assert!(
            va > 0.0 && (1.5e-5..4.5e-5).contains(&vb),
            "{label}: v_a {va}, v_b {vb}"
        );
        assert!(2.0 * va + vb < 9.9e-5, "{label}");
        assert!(r2 > 0.4, "{label}: R² = {r2}");
        assert_eq!(r["provenance"]["run"]["grain_count"], 38);
        let stages = r["provenance"]["stages"].as_array().unwrap();
        assert_eq!(stages.first().unwrap()["stage"], "vmax");
        assert_eq!(stages.last().unwrap()["tool"]["name"], "chain-fit");
    }
    // The same steel run through the other analyses: the line fit of the
    // cumulative wall impulse over the last 10 % must give chain-analyze's
    // own least-squares slope, and the Maxwell-Boltzmann temperature must
    // give N k_BT/2 close to the measured mean kinetic energy (Fig. 6).
    let traj = dir.str("steel.parquet");
    Tool::Sim
        .run(&["run", &dir.str("steel.json"), "-o", &traj])
        .ok();
    for analysis in ["impulse", "velocities"] {
        let out = dir.str(&format!("{analysis}.parquet"));
        Tool::Analyze.run(&[analysis, &traj, "-o", &out]).ok();
    }
    let imp = dir.path("impulse.parquet");
    let reader = TableReader::open(imp.to_str().unwrap()).unwrap();
    let result: Value = serde_json::from_str(&reader.metadata()["chain.analyze.result"]).unwrap();
    let want = result["impulse_slope_left_mg_mm_per_us2"].as_f64().unwrap();
    let from = result["from_us"].as_f64().unwrap();
    let o = Tool::Fit
        .run(&[
            "line",
            imp.to_str().unwrap(),
            "--range",
            &format!("{from}:"),
        ])
        .ok();
    let line: Value = serde_json::from_str(&o.stdout()).unwrap();
    let slope = line["parameters"]["slope"]["value"].as_f64().unwrap();
    println!("impulse slope {slope:.9e} (chain-analyze {want:.9e})");
    assert!((slope / want - 1.0).abs() < 1e-8, "{slope} vs {want}");
    let vel = dir.str("velocities.parquet");
    let o = Tool::Fit.run(&["maxwell", &vel, "--zero-mean"]).ok();
    let mb: Value = serde_json::from_str(&o.stdout()).unwrap();
    let ratio = mb["derived"]["kinetic_ratio"]["value"].as_f64().unwrap();
    println!(
        "maxwell: k_BT = {:.4e}, N k_BT/2 / <K> = {ratio:.4}, R² = {:.4}",
        mb["derived"]["kbt_mg_mm2_per_us2"]["value"]
            .as_f64()
            .unwrap(),
        mb["statistics"]["r_squared"].as_f64().unwrap()
    );
    assert!((0.9..1.1).contains(&ratio), "{ratio}");
    assert!(mb["statistics"]["r_squared"].as_f64().unwrap() > 0.95);

    // Soft walls delay the relaxation (Fig. 4a, b) and make the plain fit
    // poorer (the paper's R² ~ 0.5–0.6); the envelope recovers a good fit.
    let tau = |r: &Value| param(r, "tau_star_us");
    let ((ts, ts_se), (tw, tw_se)) = (tau(&steel), tau(&soft));
    assert!(
        tw - ts > 3.0 * (ts_se.hypot(tw_se)),
        "steel {ts} vs D_w=19 {tw}"
    );
    let r2 = |r: &Value| r["statistics"]["r_squared"].as_f64().unwrap();
    assert!(
        r2(&soft) < r2(&steel),
        "R²: soft {} vs steel {}",
        r2(&soft),
        r2(&steel)
    );
    assert!(r2(&soft_env) > r2(&soft) + 0.1);
}
