//! `transmission` with the real simulator: 40-grain chains with an
//! interface after grain 20, kicked on grain 1 at the paper's
//! v₀ = 9.899·10⁻⁵ mm/µs, 2 ms sampled every 2 µs (a second of wall time).
//!
//! * **Exact partition.** Σ e_i is the chain's K + V (each contact's half
//!   to each of its grains, a wall's wholly to its grain), so E_left +
//!   E_near + E_right equals the `total` column, and `chain-analyze
//!   energy`'s, to rounding (10⁻¹² of E_0 asked), and E_0 to the
//!   integrator's energy error (10⁻⁶ asked; dt = t_c/2000 gives ~2·10⁻⁷),
//!   for steel into pyrex (a mixed contact between materials) and for
//!   docs/examples/interface.json (Hertz, then F = 10⁴ δ^{2.4}: the
//!   interface found from the contact laws).
//! * **Identical media reflect nothing.** In a chain of identical grains
//!   the interface is only a name: what the incident side holds once the
//!   pulse has passed is what the kick left behind while the solitary wave
//!   formed, in the first ten grains, measured as 0.634 % of E_0 (a kick on
//!   grain 1 against a steel wall; it is not ≪ 10⁻³). So R must not depend
//!   on where the interface is named: contacts 20 and 30 give the same R to
//!   10⁻⁹ of E_0 (measured 6·10⁻¹²), any reflection at the interface would
//!   show as a difference; R < 0.0065, T > 0.993, one pulse, none reflected.
//! * **Light into heavy** (R = 3 mm into R = 6 mm steel, masses 1 : 8):
//!   part of the pulse comes back, 0 < R < 1 (measured R = 0.524,
//!   T = 0.473), as a pulse seen on the incident side: its grains run left
//!   at over 20 % of v₀ there.
//! * **Heavy into light** (R = 6 mm into R = 3 mm): the pulse crosses
//!   (T > 0.9) as a train of solitary waves: two or more separated
//!   velocity peaks on the light side (measured 6), counted here from the
//!   trajectory itself.

mod common;

use chain_io::TrajectoryReader;
use chain_io::tables::transmission::{AtFrom, InterfaceFrom, Results};
use chain_testkit::{Tool, WorkDir, repo_root};
use common::*;

const V0: f64 = 9.899e-5;

/// Two segments of 20 grains each between steel walls.
fn two_media(a: serde_json::Value, b: serde_json::Value) -> serde_json::Value {
    serde_json::json!({
        "grains": [a, b],
        "walls": {"left": {"material": "stainless-steel"},
                  "right": {"material": "stainless-steel"}},
        "kicks": [{"grain": 1, "v_mm_per_us": V0}],
        "t_end_us": 2000.0,
        "sample_every_us": 2.0,
    })
}

fn steel(r: f64) -> serde_json::Value {
    serde_json::json!({"count": 20, "radius_mm": r, "material": "stainless-steel"})
}

/// Runs `config` (JSON, or a path) into `NAME.parquet`, then transmission
/// with `args`: the table and its result.
fn run(dir: &WorkDir, name: &str, config: &str, args: &[&str]) -> (Table, Results) {
    let cfg = if config.starts_with('{') {
        dir.write(&format!("{name}.json"), config)
            .to_string_lossy()
            .into_owned()
    } else {
        config.to_owned()
    };
    let traj = dir.str(&format!("{name}.parquet"));
    let out = dir.str(&format!("{name}-tr.parquet"));
    Tool::Sim.run(&["run", &cfg, "-q", "-o", &traj]).ok();
    let mut argv = vec!["transmission", traj.as_str(), "-o", out.as_str()];
    argv.extend(args);
    Tool::Analyze.run(&argv).ok();
    let t = read_table(std::path::Path::new(&out));
    t.assert_contract(&chain_io::tables::transmission::SPEC);
    let r: Results = t.results();
    (t, r)
}

/// The velocities of trajectory `NAME.parquet` at sample time `t_us`.
fn velocities_at(dir: &WorkDir, name: &str, t_us: f64) -> Vec<f64> {
    let reader = TrajectoryReader::open(&dir.str(&format!("{name}.parquet"))).unwrap();
    let mut out = Vec::new();
    reader
        .for_each_frame(false, true, |f| {
            if f.t_us == t_us {
                out = f.v_mm_per_us.to_vec();
            }
            Ok(())
        })
        .unwrap();
    assert!(!out.is_empty(), "no sample at {t_us} µs");
    out
}

/// Every row's partition is exact and conserves E_0; the result says so.
#[track_caller]
fn assert_partition(t: &Table, r: &Results) {
    let e0 = r.pulse_mg_mm2_per_us2.unwrap();
    let (l, n, rt) = (
        t.f64("left_mg_mm2_per_us2"),
        t.f64("near_mg_mm2_per_us2"),
        t.f64("right_mg_mm2_per_us2"),
    );
    let (sum, total) = (t.f64("sum_mg_mm2_per_us2"), t.f64("total_mg_mm2_per_us2"));
    for i in 0..t.rows() {
        assert_eq!(sum[i], l[i] + n[i] + rt[i]);
        assert!((sum[i] - total[i]).abs() <= 1e-12 * e0, "row {i}");
        assert!(
            (sum[i] - e0).abs() <= 1e-6 * e0,
            "row {i}: {} vs {e0}",
            sum[i]
        );
    }
    assert!(r.max_abs_partition_error <= 1e-12, "{r:?}");
    assert!(r.max_abs_energy_error <= 1e-6, "{r:?}");
    let fractions =
        r.reflected_fraction.unwrap() + r.near_fraction.unwrap() + r.transmitted_fraction.unwrap();
    assert!((fractions - 1.0).abs() <= 1e-6, "{r:?}");
}

#[test]
fn the_partition_is_exact_and_conserves_the_pulse() {
    let dir = WorkDir::new();
    let pyrex = serde_json::json!({"count": 20, "radius_mm": 6.0, "material": "pyrex"});
    let config = two_media(steel(6.0), pyrex).to_string();
    let (t, r) = run(&dir, "pyrex", &config, &[]);
    assert_eq!(
        (r.interface_contact, r.interface_from),
        (20, InterfaceFrom::Grains)
    );
    assert_partition(&t, &r);
    // The total is `energy`'s, the chain's own K + V.
    let energy = dir.str("pyrex-energy.parquet");
    Tool::Analyze
        .run(&["energy", &dir.str("pyrex.parquet"), "-o", &energy])
        .ok();
    let e = read_table(std::path::Path::new(&energy)).f64("total_mg_mm2_per_us2");
    assert_eq!(e, t.f64("total_mg_mm2_per_us2"));

    let example = repo_root().join("docs/examples/interface.json");
    let (t, r) = run(&dir, "laws", example.to_str().unwrap(), &[]);
    assert_eq!(
        (r.interface_contact, r.interface_from),
        (20, InterfaceFrom::Laws)
    );
    assert_partition(&t, &r);
}

#[test]
fn identical_media_reflect_nothing() {
    let dir = WorkDir::new();
    let config = serde_json::json!({
        "grains": [{"count": 40, "radius_mm": 6.0, "material": "stainless-steel"}],
        "walls": {"left": {"material": "stainless-steel"},
                  "right": {"material": "stainless-steel"}},
        "kicks": [{"grain": 1, "v_mm_per_us": V0}],
        "t_end_us": 2000.0,
        "sample_every_us": 2.0,
    })
    .to_string();
    let (t, at20) = run(&dir, "hom", &config, &["--interface", "20"]);
    assert_partition(&t, &at20);
    let out = dir.str("hom-30.parquet");
    let traj = dir.str("hom.parquet");
    Tool::Analyze
        .run(&["transmission", &traj, "-o", &out, "--interface", "30"])
        .ok();
    let at30: Results = read_table(std::path::Path::new(&out)).results();
    for r in [&at20, &at30] {
        assert_eq!(r.interface_from, InterfaceFrom::Option);
        assert_eq!(r.at_from, AtFrom::FarWall, "{r:?}");
        assert!(r.reflected_fraction.unwrap() < 0.0065, "{r:?}");
        assert!(r.transmitted_fraction.unwrap() > 0.993, "{r:?}");
        assert_eq!(
            (r.reflected_pulses, r.transmitted_pulses),
            (Some(0), Some(1))
        );
    }
    let (r20, r30) = (
        at20.reflected_fraction.unwrap(),
        at30.reflected_fraction.unwrap(),
    );
    assert!((r20 - r30).abs() <= 1e-9, "{r20} {r30}");
    // Named nowhere, the chain has no interface; an interface outside the
    // grain–grain contacts, or a time outside the run, is refused.
    let no = dir.str("no.parquet");
    for (args, needle) in [
        (vec![], "no interface: every grain"),
        (vec!["--interface", "40"], "--interface"),
        (vec!["--interface", "0"], "--interface"),
        (vec!["--interface", "20", "--at-us", "2001"], "--at-us"),
        (vec!["--interface", "20", "--floor", "0"], "--floor"),
    ] {
        let mut argv = vec!["transmission", traj.as_str(), "-o", no.as_str()];
        argv.extend(args);
        Tool::Analyze
            .run(&argv)
            .one_line_error(Tool::Analyze, &[needle]);
        assert!(!std::path::Path::new(&no).exists());
    }
    // A chain of many changes (the tapered example) asks for the flag.
    let tapered = repo_root().join("docs/examples/tapered.json");
    let tp = dir.str("tapered.parquet");
    Tool::Sim
        .run(&[
            "run",
            tapered.to_str().unwrap(),
            "--t-end-us",
            "10",
            "-q",
            "-o",
            &tp,
        ])
        .ok();
    Tool::Analyze
        .run(&["transmission", &tp, "-o", &no])
        .one_line_error(Tool::Analyze, &["several interfaces", "--interface K"]);
    // At a time of one's choosing: the first sample at or after it.
    let at = dir.str("hom-at.parquet");
    Tool::Analyze
        .run(&[
            "transmission",
            &traj,
            "-o",
            &at,
            "--interface",
            "20",
            "--at-us",
            "401",
        ])
        .ok();
    let r: Results = read_table(std::path::Path::new(&at)).results();
    assert_eq!((r.at_from, r.at_us), (AtFrom::Option, Some(402.0)));
}

#[test]
fn light_into_heavy_reflects_part_of_the_pulse() {
    let dir = WorkDir::new();
    let config = two_media(steel(3.0), steel(6.0)).to_string();
    let (t, r) = run(&dir, "lh", &config, &[]);
    assert_partition(&t, &r);
    let (refl, trans) = (
        r.reflected_fraction.unwrap(),
        r.transmitted_fraction.unwrap(),
    );
    assert!(refl > 0.1 && refl < 0.9, "{r:?}");
    assert!(trans > 0.1 && trans < 0.9, "{r:?}");
    assert!(r.near_fraction.unwrap() < 0.01, "{r:?}");
    assert!(r.reflected_pulses.unwrap() >= 1, "{r:?}");
    // The reflected pulse: grains of the incident side running left.
    let v = velocities_at(&dir, "lh", r.at_us.unwrap());
    let fastest_left = v[..18].iter().copied().fold(0.0f64, f64::min);
    assert!(fastest_left < -0.2 * V0, "{fastest_left}");
}

#[test]
fn heavy_into_light_breaks_into_a_train() {
    let dir = WorkDir::new();
    let config = two_media(steel(6.0), steel(3.0)).to_string();
    let (t, r) = run(&dir, "hl", &config, &[]);
    assert_partition(&t, &r);
    assert_eq!(r.at_from, AtFrom::FarWall, "{r:?}");
    assert!(r.transmitted_fraction.unwrap() > 0.9, "{r:?}");
    assert!(r.transmitted_pulses.unwrap() >= 2, "{r:?}");
    // Counted from the trajectory: velocity peaks on the light side (grains
    // 23..40) of at least 5 % of its fastest grain, each a local maximum.
    let v = velocities_at(&dir, "hl", r.at_us.unwrap());
    let light = &v[22..];
    let top = light.iter().copied().fold(0.0f64, f64::max);
    let peaks = (1..light.len() - 1)
        .filter(|&i| light[i] >= 0.05 * top && light[i] > light[i - 1] && light[i] >= light[i + 1])
        .count();
    assert!(peaks >= 2, "{peaks} peaks: {light:?}");
}
