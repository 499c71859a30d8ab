//! `lyapunov` with the real simulator: ensembles of 9 members (seed 1, the
//! exact kernel) whose members 1..8 differ from member 0 by a perturbation
//! of ε = 10⁻²⁰ (d₀ = √ε = 10⁻¹⁰: 16 e-folds before the fit's end at
//! d = 10⁻³), 20 ms sampled every 10 µs.
//!
//! * **A linear chain has λ = 0.** 38 steel grains on linear springs
//!   (p = 1, k = 5.9 mg/µs², about the stiffness of the Hertz contacts at
//!   1 N) under a static load of 10 N, kicked with 10⁻⁵ mm/µs: the kick's
//!   compressions (≈ v √(m/k) ≈ 3·10⁻⁴ mm) stay below the static overlap
//!   (1.7·10⁻³ mm), so no contact opens and the chain is harmonic. Its
//!   linearised motion conserves the energy norm exactly (velocity Verlet
//!   conserves a nearby quadratic form: no drift), so d_m only wobbles.
//!   Criterion ("consistent with zero"): |λ| ≤ 3 sem and |λ|·T ≤ 0.05 over
//!   the T = 20 ms window (the distance changes by under 5 % at that rate),
//!   and |λ| below 10⁻³ of the Hertz chain's.
//! * **The paper's chain is chaotic.** N = 38 steel grains between rubber
//!   walls (D_w = 19, preset steel-n38-dw-19) at the paper's kick: every
//!   member's distance reaches 10⁻³ (saturation is of order 1), λ > 0 by
//!   more than 10 standard errors, and the members' rates agree to within
//!   20 % of λ (one exponent, not a spread of transients).

mod common;

use chain_io::tables::lyapunov::Results;
use chain_testkit::{Tool, WorkDir};
use common::*;

/// `lyapunov` of a 9-member ensemble of `config` (a path or preset:NAME).
fn exponent(dir: &WorkDir, config: &str, name: &str) -> Results {
    let traj = dir.path(&format!("{name}.parquet"));
    let out = dir.path(&format!("{name}-lyapunov.parquet"));
    let (traj, out) = (traj.to_str().unwrap(), out.to_str().unwrap());
    Tool::Sim
        .run(&[
            "run",
            config,
            "--members",
            "9",
            "--seed",
            "1",
            "--perturbation",
            "1e-20",
            "--exact",
            "--t-end-us",
            "20000",
            "--sample-every-us",
            "10",
            "-q",
            "-o",
            traj,
        ])
        .ok();
    Tool::Analyze.run(&["lyapunov", traj, "-o", out]).ok();
    let t = read_table(std::path::Path::new(out));
    t.assert_contract(&chain_io::tables::lyapunov::SPEC);
    assert_eq!(t.rows(), 2001 * 8, "{name}: samples × perturbed members");
    let r: Results = t.results();
    assert_eq!((r.members, r.per_member.len()), (9, 8));
    assert_close(r.initial_distance, r.per_member[0].initial_distance, 1e-9);
    eprintln!(
        "{name}: λ = {} ± {} /µs, d0 = {}, decorrelation {:?} µs, saturated {}",
        r.lambda_per_us,
        r.lambda_sem_per_us.unwrap(),
        r.initial_distance,
        r.decorrelation_us,
        r.saturated_members
    );
    r
}

#[test]
fn a_linear_chain_has_none_and_the_papers_chain_a_positive_exponent() {
    let dir = WorkDir::new();
    let linear = serde_json::json!({
        "grains": [{"count": 38, "radius_mm": 6.0, "material": "stainless-steel",
                    "exponent": 1, "stiffness": 5.9}],
        "walls": {"left": {"material": "stainless-steel"},
                  "right": {"material": "stainless-steel"}},
        "precompression": {"force_n": 10.0},
        "kicks": [{"grain": 1, "v_mm_per_us": 1e-5}],
        "dt_us": "auto",
        "t_end_us": 20000.0,
        "sample_every_us": 10.0,
    });
    let cfg = dir.write("linear.json", &linear.to_string());
    let lin = exponent(&dir, cfg.to_str().unwrap(), "linear");
    let hertz = exponent(&dir, "preset:steel-n38-dw-19", "dw19");

    let (l, sem) = (lin.lambda_per_us, lin.lambda_sem_per_us.unwrap());
    let window = lin.per_member[0].fit_to_us - lin.per_member[0].fit_from_us;
    assert_eq!(lin.saturated_members, 0);
    assert!(l.abs() <= 3.0 * sem, "linear: λ = {l} ± {sem}");
    assert!(l.abs() * window <= 0.05, "linear: λ·T = {}", l * window);

    let (h, hsem) = (hertz.lambda_per_us, hertz.lambda_sem_per_us.unwrap());
    assert_eq!(hertz.saturated_members, 8);
    assert!(h > 10.0 * hsem, "Hertz: λ = {h} ± {hsem}");
    assert!(l.abs() < 1e-3 * h, "linear {l} against Hertz {h}");
    for m in &hertz.per_member {
        assert!((m.lambda_per_us / h - 1.0).abs() < 0.2, "{m:?}");
    }
    // The decorrelation time is ln(1/d0)/λ.
    let d = hertz.decorrelation_us.unwrap();
    assert_close(d, (1.0 / hertz.initial_distance).ln() / h, 1e-12);
}
