//! The binary on runs beyond the plain Hertz chain: analyses that apply
//! the Hertz law themselves refuse power-law contacts, `energy` closes the
//! balance of damped and gravity runs, and `forces` carries the static load
//! and splits the damping.

mod common;

use chain_testkit::{Tool, WorkDir};

/// An analysis that applies the Hertz law itself (walls, impulse) refuses
/// a run with power-law contacts in one line; one that sums each
/// contact's own potential (summary's energies) reads it.
#[test]
fn hertz_only_analyses_refuse_power_law_contacts() {
    let dir = WorkDir::new();
    dir.write(
        "p52.json",
        r#"{"grains": [{"count": 3, "radius_mm": 6.0, "material": "stainless-steel", "exponent": 2.5, "stiffness": 10000.0}], "walls": {"left": {"material": "stainless-steel"}, "right": {"d_w": 19.0}}, "kicks": [{"grain": 1, "v_mm_per_us": 1e-4}], "t_end_us": 100.0, "sample_every_us": 1.0}"#,
    );
    Tool::Sim
        .run_in(dir.root(), &["run", "p52.json", "-q", "-o", "t.parquet"])
        .ok();
    for analysis in ["walls", "impulse"] {
        let ran = Tool::Analyze.run_in(dir.root(), &[analysis, "t.parquet", "-o", "out.parquet"]);
        ran.one_line_error(
            Tool::Analyze,
            &["t.parquet", "assumes Hertz contacts", "p = 2.5"],
        );
        assert!(
            !dir.path("out.parquet").exists(),
            "{analysis} left its output"
        );
    }
    Tool::Analyze
        .run_in(dir.root(), &["summary", "t.parquet", "-o", "s.json"])
        .ok();
}

/// A damped run's trajectory carries the energy dissipated at every
/// sample, and `energy` closes the balance on it sample by sample: W_d
/// starts at 0 and never falls, E + W_d − E_ref stays within the
/// simulator's reported error (1e-6 and less at the automatic step, held
/// to 3e-6) while E itself falls by a good part; a gravity column's
/// V_g is its own column, negative (the grains rest below the touching
/// positions), and its balance is its energy error. The analyses that
/// model neither refuse both runs in one line.
#[test]
fn energy_closes_the_balance_of_damped_and_gravity_runs() {
    let dir = WorkDir::new();
    for (preset, damped) in [("damped-n38-e0.95", true), ("gravity-column-n38", false)] {
        let traj = format!("{preset}.parquet");
        Tool::Sim
            .run_in(
                dir.root(),
                &[
                    "run",
                    &format!("preset:{preset}"),
                    "--t-end-us",
                    "3000",
                    "-q",
                    "-o",
                    &traj,
                ],
            )
            .ok();
        Tool::Analyze
            .run_in(dir.root(), &["energy", &traj, "-o", "e.parquet"])
            .ok();
        let table = common::read_table(&dir.path("e.parquet"));
        table.assert_contract(&chain_io::tables::energy::SPEC);
        let (w, balance) = (
            table.f64("dissipated_mg_mm2_per_us2"),
            table.f64("balance_error"),
        );
        let (total, vg) = (
            table.f64("total_mg_mm2_per_us2"),
            table.f64("gravity_potential_mg_mm2_per_us2"),
        );
        let worst = balance.iter().fold(0.0f64, |m, b| m.max(b.abs()));
        assert!(worst < 3e-6, "{preset}: balance {worst:e}");
        let result = table.result();
        if damped {
            assert_eq!(w[0], 0.0);
            assert!(w.windows(2).all(|p| p[1] >= p[0]), "{preset}: W_d falls");
            assert!(
                total[total.len() - 1] < 0.8 * total[0],
                "{preset}: E hardly fell"
            );
            assert!(vg.iter().all(|v| *v == 0.0));
            assert_eq!(result["max_abs_balance_error"].as_f64(), Some(worst));
        } else {
            assert!(w.iter().all(|w| *w == 0.0));
            assert!(vg.iter().all(|v| *v < 0.0), "{preset}: V_g");
            assert!(result.get("max_abs_balance_error").is_none());
        }
        for analysis in ["walls", "impulse", "ergodicity"] {
            let ran = Tool::Analyze.run_in(dir.root(), &[analysis, &traj, "-o", "out.parquet"]);
            let what = if damped { "damping" } else { "gravity" };
            ran.one_line_error(Tool::Analyze, &[&traj, "does not model this run's", what]);
            assert!(
                !dir.path("out.parquet").exists(),
                "{analysis} left its output"
            );
        }
    }
}

/// `forces` against exact results: a precompressed chain at rest carries
/// F0 on every contact (10 N = 0.01 mg·mm/µs²) to 1e-12 at every sample,
/// with no damping share; a damped run's forces are the elastic force
/// plus the damping's share, exactly, and never negative (clamped). Bad
/// contact lists are one line.
#[test]
fn forces_carry_the_static_load_and_split_the_damping() {
    let dir = WorkDir::new();
    dir.write(
        "pre.json",
        r#"{"grains": [{"count": 5, "radius_mm": 6.0, "material": "stainless-steel"}],
            "walls": {"left": {"material": "stainless-steel"}, "right": {"material": "stainless-steel"}},
            "precompression": {"force_n": 10.0}, "damping": {"model": "viscous", "gamma": 3.0},
            "t_end_us": 50.0, "sample_every_us": 5.0}"#,
    );
    Tool::Sim
        .run_in(dir.root(), &["run", "pre.json", "-q", "-o", "pre.parquet"])
        .ok();
    Tool::Analyze
        .run_in(dir.root(), &["forces", "pre.parquet", "-o", "f.parquet"])
        .ok();
    let table = common::read_table(&dir.path("f.parquet"));
    table.assert_contract(&chain_io::tables::forces::SPEC);
    assert_eq!(table.rows(), 11 * 6);
    for (f, d) in table
        .f64("force_mg_mm_per_us2")
        .iter()
        .zip(table.f64("damping_force_mg_mm_per_us2"))
    {
        assert!((f / 0.01 - 1.0).abs() < 1e-12, "{f}");
        assert!(d.abs() < 1e-12 * 0.01, "{d}");
    }
    Tool::Sim
        .run_in(
            dir.root(),
            &[
                "run",
                "preset:damped-n38-e0.95",
                "--t-end-us",
                "2000",
                "-q",
                "-o",
                "d.parquet",
            ],
        )
        .ok();
    Tool::Analyze
        .run_in(
            dir.root(),
            &[
                "forces",
                "d.parquet",
                "-o",
                "g.parquet",
                "--contacts",
                "0-3,38",
                "--to-us",
                "500",
            ],
        )
        .ok();
    let table = common::read_table(&dir.path("g.parquet"));
    assert_eq!(table.rows(), 51 * 5);
    let (f, e, d) = (
        table.f64("force_mg_mm_per_us2"),
        table.f64("elastic_force_mg_mm_per_us2"),
        table.f64("damping_force_mg_mm_per_us2"),
    );
    assert!(d.iter().any(|d| *d != 0.0), "the damping acts somewhere");
    for ((f, e), d) in f.iter().zip(&e).zip(&d) {
        assert!(*f >= 0.0 && f - e == *d, "{f} {e} {d}");
    }
    assert_eq!(
        table.result()["contacts"],
        serde_json::json!([0, 1, 2, 3, 38])
    );
    for (list, needle) in [
        ("3-1", "--contacts"),
        ("0,39", "contact 39 is not one of 0..=38"),
    ] {
        let ran = Tool::Analyze.run_in(
            dir.root(),
            &["forces", "d.parquet", "-o", "h.parquet", "--contacts", list],
        );
        ran.one_line_error(Tool::Analyze, &[needle]);
        assert!(!dir.path("h.parquet").exists());
    }
}
