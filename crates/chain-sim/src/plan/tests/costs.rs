//! What a plan costs: calibration runs, the estimates adding up, and the
//! report counting shards.

use super::*;
use crate::plan::estimate::{CalibrationRun, calibration_run};

#[test]
fn calibration_runs_are_short_and_like_the_part() {
    let s = sweep(LONG).unwrap();
    let r = &s.runs[0];
    assert_eq!(r.shape.steps, 100_000_000_000);
    assert_eq!(r.shape.steps_per_sample, 1_000_000);
    let shard = Part {
        run: r,
        shard: Some((8, 15)),
    };
    assert_eq!(
        CalibrationKey::of(&shard),
        CalibrationKey {
            grains: 38,
            members: 8,
            steps_per_sample: 4096
        }
    );
    let CalibrationRun {
        args,
        grain_steps,
        slot_grain_steps,
    } = calibration_run(&r.whole(), 1e8, false);
    // 1e8 / (38 * 32) = 82 237 steps, 20 samples of 4096 steps
    assert_eq!(grain_steps, 20 * 4096 * 38 * 32);
    assert_eq!(slot_grain_steps, grain_steps);
    assert_eq!(
        args.join(" "),
        format!(
            "run preset:steel-n38-dw-19 --dt-us 1e-5 --sample-every-us {} --t-end-us {} --members 32 --seed 1",
            number(4096.0 * 1e-5),
            number(20.0 * 4096.0 * 1e-5)
        )
    );
    // a shard's: as many members, from member 0, in lanes
    let c = calibration_run(&shard, 1e8, false);
    assert!(
        c.args
            .join(" ")
            .ends_with("--members 32 --seed 1 --only-members 0-7")
    );
    assert_eq!(c.grain_steps, (328_948 / 4096) * 4096 * 38 * 8);
    // 3 members fill a group of 8 on the AVX-512 kernel, a unit of 4 on
    // the exact one: the speed is per lane, as the price counts them
    let three = Part {
        run: r,
        shard: Some((0, 2)),
    };
    let c = calibration_run(&three, 1e8, false);
    assert_eq!(c.slot_grain_steps, c.grain_steps / 3 * 8);
    let c = calibration_run(&three, 1e8, true);
    assert_eq!(c.slot_grain_steps, c.grain_steps / 3 * 4);
    assert_eq!(three.cost(true).slots, 4);
    // the calibration run itself is a valid run of that many steps
    let one = &sweep(&format!(
        r#"{{"groups": [{{"presets": ["steel-n38-dw-19"], "overrides": {{"dt_us": 1e-5,
            "sample_every_us": {}, "t_end_us": {}}}}}]}}"#,
        args[5], args[7]
    ))
    .unwrap()
    .runs[0];
    assert_eq!(one.grain_steps() * 32, grain_steps);
}

#[test]
fn estimates_add_up() {
    let s = sweep(
        r#"{"groups": [{"presets": ["steel-n38-dw-19", "sweep-steel-n010"],
            "overrides": {"t_end_us": 1000}, "analyses": ["vmax", "ke-density"]}]}"#,
    )
    .unwrap();
    let sizing = Sizing::default();
    let p = whole(&s);
    let est = estimate(&p, "d", &sizing, &|_| 2.0);
    let t = totals(&est, None);
    assert_eq!((t.runs, t.parts, t.shards), (2, 2, 0));
    assert_eq!(
        t.grain_steps,
        s.runs[0].grain_steps() + s.runs[1].grain_steps()
    );
    assert!((t.seconds - t.grain_steps as f64 * 2e-9).abs() < 1e-12);
    assert!((t.documented_seconds[1] - t.grain_steps as f64 * 1.3e-9).abs() < 1e-12);
    assert_eq!(t.steps_submitted, 6, "2 trajectories, 4 tables");
    assert_eq!((t.trajectory_files, t.table_files), (2, 4));
    let r = &s.runs[0];
    let ke = &est[0].outputs[2];
    assert_eq!(ke.rows, r.shape.samples * 38);
    let opts = ReportOptions {
        cores: Some(4),
        sizing: Sizing {
            exact: true,
            ..sizing
        },
        ..Default::default()
    };
    let speeds = [(
        "all".to_owned(),
        Speed {
            ns_per_grain_step: 2.0,
            how: "given".into(),
        },
    )];
    let text = report(&s, "d", &est, &speeds, &opts);
    assert!(text.contains("steel-n38-dw-19_t1000"), "{text}");
    assert!(text.contains("kernel exact"), "{text}");
    assert!(text.contains("submitted: 1 job"), "{text}");
    assert!(text.contains("on 4 CPUs"), "{text}");
    assert!(!text.contains("limit:"), "{text}");
    let j = report_json(&s, "d", &est, &speeds, &opts);
    assert_eq!(j["totals"]["job_steps"], 6);
    assert_eq!(j["runs"][1]["grains"], 10);
    assert_eq!(j["runs"][1]["shards"], serde_json::Value::Null);
}

#[test]
fn the_report_counts_shards() {
    let s = sweep(LONG).unwrap();
    let sizing = Sizing {
        max_step_hours: Some(24.0),
        exact: true,
        ns_per_grain_step: None,
    };
    let p = parts(&s, &sizing).unwrap();
    let est = estimate(&p, "d", &sizing, &|p| p.engine(true).ns_per_grain_step());
    let t = totals(&est, None);
    assert_eq!((t.runs, t.split_runs, t.shards, t.parts), (1, 1, 4, 4));
    assert_eq!(t.members, 32);
    assert_eq!(t.steps, 100_000_000_000, "the run's steps, once");
    assert_eq!(t.steps_submitted, 12, "per shard: a trajectory, two tables");
    assert_eq!(t.over_limit, 0);
    let opts = ReportOptions {
        sizing,
        ..Default::default()
    };
    let text = report(&s, "d", &est, &[], &opts);
    assert!(
        text.contains("limit: 24 h per step: 1 run split into 4 shards of members"),
        "{text}"
    );
    assert!(text.contains("   4×8 "), "{text}");
    assert!(text.contains("(1 runs in 4 shards)"), "{text}");
    assert!(
        text.contains("nothing combines the shards' tables yet"),
        "{text}"
    );
    let j = report_json(&s, "d", &est, &[], &opts);
    let shards = j["runs"][0]["shards"].as_array().unwrap();
    assert_eq!(shards.len(), 4);
    assert_eq!(shards[3]["members"], serde_json::json!([24, 31]));
    assert_eq!(j["runs"][0]["files"].as_array().unwrap().len(), 12);
    assert_eq!(j["runs"][0]["command"], serde_json::Value::Null);
    // calibrated slower than documented: the shards (16 h sized) would take
    // 25 h here, and the plan says how to size them by this speed
    let slow = estimate(&p, "d", &sizing, &|_| 3.0);
    let text = report(&s, "d", &slow, &[], &opts);
    assert!(
        text.contains("note: at the speeds above 4 steps would outlast the 24 h limit"),
        "{text}"
    );
    assert!(!report(&s, "d", &est, &[], &opts).contains("would outlast"));
}

#[test]
fn the_report_prices_the_temporary_file_of_a_run_not_kept() {
    // One analysis each: the trajectory is not kept. A fluctuation's run
    // goes into its energy series, a vmax's into its trajectory.
    let s = sweep(
        r#"{"groups": [
            {"presets": ["sweep-steel-n038"], "overrides": {"t_end_us": 1000}, "members": 4,
             "analyses": ["fluctuation"]},
            {"presets": ["steel-n38-dw-19"], "overrides": {"t_end_us": 1000}, "members": 4,
             "analyses": ["vmax"]},
            {"presets": ["steel-n38-dw-5"], "overrides": {"t_end_us": 1000},
             "analyses": ["vmax", "energy"]}]}"#,
    )
    .unwrap();
    let p = whole(&s);
    let (series, trajectory, kept) = (&p[0], &p[1], &p[2]);
    assert!(series.writes_energy_series() && !trajectory.writes_energy_series());
    assert!(kept.run.keep && !kept.writes_energy_series());
    let c = series.cost(false);
    // A row per sample and member, against a row per sample, member and grain.
    assert_eq!(series.temporary_bytes(), c.clone().energies_only().bytes);
    assert_eq!(trajectory.temporary_bytes(), trajectory.cost(false).bytes);
    assert!(trajectory.temporary_bytes() > 10 * series.temporary_bytes());
    assert_eq!(kept.temporary_bytes(), 0);

    let est = estimate(&p, "d", &Sizing::default(), &|_| 2.0);
    let t = totals(&est, None);
    assert_eq!(t.largest_temporary, trajectory.temporary_bytes());
    assert_eq!(t.largest_temporary_part, trajectory.id());
    let text = report(&s, "d", &est, &[], &ReportOptions::default());
    let line = format!(
        "temporary: ≈ {} in TMPDIR while {} runs",
        crate::cost::bytes(t.largest_temporary),
        trajectory.id()
    );
    assert!(text.contains(&line), "{line}\n{text}");
    let j = report_json(&s, "d", &est, &[], &ReportOptions::default());
    assert_eq!(j["totals"]["largest_temporary_bytes"], t.largest_temporary);
    assert_eq!(j["totals"]["largest_temporary_step"], trajectory.id());

    // Every trajectory kept: no temporary line.
    let kept_only = sweep(
        r#"{"groups": [{"presets": ["steel-n38-dw-5"], "overrides": {"t_end_us": 1000},
            "analyses": ["vmax", "energy"]}]}"#,
    )
    .unwrap();
    let p = whole(&kept_only);
    let est = estimate(&p, "d", &Sizing::default(), &|_| 2.0);
    let text = report(&kept_only, "d", &est, &[], &ReportOptions::default());
    assert!(!text.contains("temporary:"), "{text}");
}
