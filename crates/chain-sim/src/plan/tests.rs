use super::estimate::{CalibrationRun, bucket, calibration_run};
use super::json::glob;
use super::*;
use crate::error::SimError;

fn sweep(text: &str) -> Result<Sweep, SimError> {
    parse(text, "s.json")
}

fn whole(s: &Sweep) -> Vec<Part<'_>> {
    parts(s, &Sizing::default()).expect("few parts")
}

#[test]
fn glob_matches_stars_only() {
    assert!(glob("steel-n38-dw-*", "steel-n38-dw-19"));
    assert!(glob("*-n38-*", "homogeneous-n38-pvc"));
    assert!(glob("toy-n39-3-rubber", "toy-n39-3-rubber"));
    assert!(!glob("steel-n38-dw-*", "sweep-dw19-n038"));
    assert!(!glob("a*b*c", "acb"));
    assert!(glob("a*b*c", "axbyc"));
    assert!(!glob("ab*ba", "aba"));
}

#[test]
fn numbers_and_names() {
    assert_eq!(number(50000.0), "50000");
    assert_eq!(number(1e6), "1e6");
    assert_eq!(number(1e-5), "1e-5");
    assert_eq!(number(0.0071), "0.0071");
    assert_eq!(number(3994325.872), "3994325.872");
    for x in [1e-5, 2.5e-7, 1e6, 3994325.872, 0.1 + 0.2] {
        assert_eq!(number(x).parse::<f64>().unwrap(), x, "{x} round-trips");
    }
    assert_eq!(bucket(339), 256);
    assert_eq!(bucket(1_000_000), 4096);
    assert_eq!(bucket(0), 1);
}

#[test]
fn grid_list_members_seeds_expand_in_order() {
    let s = sweep(
        r#"{"groups": [{"presets": ["steel-n38-dw-19"],
            "overrides": [{"t_end_us": [1000, 2000], "dt_us": ["auto", 1e-3]},
                          {"sample_every_us": 5}],
            "members": [2, 4], "seeds": [7], "analyses": ["vmax", "energy"]}]}"#,
    )
    .unwrap();
    let ids: Vec<&str> = s.runs.iter().map(|r| r.id.as_str()).collect();
    assert_eq!(
        ids,
        [
            "steel-n38-dw-19_t1000_dtauto_m2_seed7",
            "steel-n38-dw-19_t1000_dtauto_m4_seed7",
            "steel-n38-dw-19_t1000_dt0.001_m2_seed7",
            "steel-n38-dw-19_t1000_dt0.001_m4_seed7",
            "steel-n38-dw-19_t2000_dtauto_m2_seed7",
            "steel-n38-dw-19_t2000_dtauto_m4_seed7",
            "steel-n38-dw-19_t2000_dt0.001_m2_seed7",
            "steel-n38-dw-19_t2000_dt0.001_m4_seed7",
            "steel-n38-dw-19_every5_m2_seed7",
            "steel-n38-dw-19_every5_m4_seed7",
        ]
    );
    let r = &s.runs[3];
    assert!(r.keep, "two analyses: kept");
    assert_eq!(
        r.sim_args().join(" "),
        "run preset:steel-n38-dw-19 --t-end-us 1000 --dt-us 0.001 --members 4 --seed 7"
    );
    // 1000 µs at dt 1e-3, a sample every 10 µs (the preset's)
    assert_eq!(r.shape.steps, 1_000_000);
    assert_eq!(r.shape.samples, 101);
    assert_eq!((r.shape.members, r.shape.ensemble), (4, true));
    assert_eq!(r.grain_steps(), 1_000_000 * 38 * 4);
    let out = r.outputs("d");
    assert_eq!(
        out[0].path,
        "d/trajectories/steel-n38-dw-19_t1000_dt0.001_m4_seed7.parquet"
    );
    assert_eq!(out[0].rows, 101 * 38 * 4);
    assert_eq!(
        out[0].bytes_per_row, 32,
        "the ensemble schema: t_us f64, member u32, grain u32, x f64, v f64"
    );
    assert_eq!(
        out[0].disk_bytes,
        101 * 38 * 4 * crate::cost::DISK_BYTES_PER_ENSEMBLE_ROW
    );
    assert_eq!(out[1].kind, "vmax");
    assert_eq!(out[1].rows, 101 * 4, "a row per sample and member");
    let vmax = crate::cost::schema_bytes(&table_spec("vmax").unwrap().schema());
    assert_eq!(out[1].bytes_per_row, vmax);
    assert!(vmax >= 20, "t_us, vmax f64, grain u32 at least");
}

#[test]
fn a_configs_own_ensemble_counts() {
    let dir = std::env::temp_dir().join(format!("plan-ens-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("ens.json");
    let text = crate::presets::get("toy-n39-3-rubber").unwrap().json();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["ensemble"] = serde_json::json!({"members": 5, "seed": 2});
    v["t_end_us"] = serde_json::json!(100.0);
    std::fs::write(&path, v.to_string()).unwrap();
    let s = load(path.to_str().unwrap()).unwrap();
    let r = &s.runs[0];
    assert_eq!(
        (r.member_count(), r.shape.ensemble, r.members),
        (5, true, None)
    );
    assert_eq!(r.outputs("d")[0].rows, r.shape.samples * 39 * 5);
    // a shard of it runs the config's ensemble with --only-members
    let p = Part {
        run: r,
        shard: Some((0, 1)),
    };
    assert!(p.sim_args().join(" ").ends_with("--only-members 0-1"));
    std::fs::remove_dir_all(&dir).unwrap();
}

fn chain_sim_steel_clock(config: &str, t: f64, e: f64) -> (f64, f64) {
    crate::steel_clock::on_steel_clock(config, &crate::Overrides::default(), t, e).unwrap()
}

#[test]
fn steel_clock_scales_times_by_the_clock_factor() {
    let s = sweep(
        r#"{"groups": [{"presets": ["homogeneous-n38-teflon", "homogeneous-n38-stainless-steel"],
            "steel_clock": true, "overrides": {"t_end_us": 20000, "sample_every_us": 10}}]}"#,
    )
    .unwrap();
    // As `chain-sim run --steel-clock`: the factor applied as a double
    // (3.994325871986718…, not its 10 digits), with steel's samples.
    let (t, e) = chain_sim_steel_clock("preset:homogeneous-n38-teflon", 20000.0, 10.0);
    assert_eq!(s.runs[0].t_end_us, Some(t));
    assert_eq!(s.runs[0].sample_every_us, Some(e));
    assert!((t / 20000.0 - 3.994325872).abs() < 1e-9, "{t}");
    assert_ne!(t, 79886.51744, "rounded to 10 digits");
    assert_eq!(s.runs[0].id, "homogeneous-n38-teflon_t20000_every10");
    assert_eq!(s.runs[1].t_end_us, Some(20000.0));
    assert_eq!(s.runs[0].shape.samples, s.runs[1].shape.samples);
    assert_eq!(
        s.runs[0].shape.steps_per_sample,
        s.runs[1].shape.steps_per_sample
    );
    let e = sweep(r#"{"groups": [{"presets": ["toy-*"], "steel_clock": true}]}"#).unwrap_err();
    assert!(e.to_string().contains("no clock factor"), "{e}");
}

#[test]
fn pipe_and_keep() {
    let s = sweep(
        r#"{"groups": [{"presets": ["sweep-dw19-n010"],
            "analyses": [{"analysis": "fluctuation", "args": ["--tau-us", "50"], "name": "f50"}]}]}"#,
    )
    .unwrap();
    let r = &s.runs[0];
    assert!(!r.keep);
    let out = r.outputs("d");
    assert_eq!(out.len(), 1);
    assert_eq!(out[0].path, "d/f50/sweep-dw19-n010.parquet");
    assert_eq!(out[0].rows, (r.shape.t_last_us / 50.0) as u64);
    let mk = makefile(&s, &whole(&s), "d", "chain-sim plan s.json").unwrap();
    assert!(
        mk.contains(
            "d/f50/sweep-dw19-n010.parquet:  | $(CHAIN_SIM) $(CHAIN_ANALYZE)\n\t$(STAGE_BEGIN) $(LAUNCH) \
             $(PIPE_STAGE) \"$(CHAIN_SIM) run preset:sweep-dw19-n010 $(CHAIN_SIM_FLAGS) -o - | \
             $(CHAIN_ANALYZE) fluctuation - --tau-us 50 -o $@\" $(STAGE_END)"
        ),
        "{mk}"
    );
    assert!(mk.contains("SWEEP_RUN_1 := d/f50/sweep-dw19-n010.parquet\n"));
    let e = sweep(r#"{"groups": [{"presets": ["sweep-dw19-n010"], "trajectory": "pipe"}]}"#)
        .unwrap_err();
    assert!(e.to_string().contains("has 0"), "{e}");
}

/// `lyapunov` measures every member's distance from member 0: a row per
/// sample of each of the K − 1 others (chain-analyze's `lyapunov.rs`),
/// none for member 0.
#[test]
fn lyapunov_has_a_row_per_sample_of_each_perturbed_member() {
    let s = sweep(
        r#"{"groups": [{"presets": ["steel-n38-dw-19"], "overrides": {"t_end_us": 1000},
            "members": [2, 5], "analyses": ["lyapunov", "vmax"]}]}"#,
    )
    .unwrap();
    for (r, k) in s.runs.iter().zip([2u64, 5]) {
        assert_eq!((r.shape.members, r.shape.samples), (k, 101));
        let out = r.outputs("d");
        let rows = |kind: &str| out.iter().find(|o| o.kind == kind).unwrap().rows;
        assert_eq!(rows("lyapunov"), 101 * (k - 1), "{}", r.id);
        assert_eq!(rows("vmax"), 101 * k, "{}", r.id);
    }
    // one member has nothing to measure from member 0; a shard without
    // member 0 would fail: both refused in one line
    let one = sweep(r#"{"groups": [{"presets": ["steel-n38-dw-19"], "analyses": ["lyapunov"]}]}"#)
        .unwrap();
    let e = parts(&one, &Sizing::default()).unwrap_err().to_string();
    assert!(
        e.contains("groups[0]") && e.contains("give `members`"),
        "{e}"
    );
    let long = sweep(&LONG.replace(r#"["vmax", "energy"]"#, r#"["lyapunov"]"#)).unwrap();
    let exact = Sizing {
        max_step_hours: Some(24.0),
        exact: true,
        ..Default::default()
    };
    let e = parts(&long, &exact).unwrap_err().to_string();
    assert!(e.contains("shards of members") && !e.contains('\n'), "{e}");
    assert!(parts(&long, &Sizing::default()).is_ok(), "unsplit, it runs");
}

#[test]
fn kept_runs_make_one_rule_per_file() {
    let s = sweep(
        r#"{"groups": [{"presets": ["steel-n38-dw-5"], "overrides": {"t_end_us": 1000},
            "analyses": ["vmax"], "trajectory": "keep"}]}"#,
    )
    .unwrap();
    let mk = makefile(&s, &whole(&s), "o/x/", "chain-sim plan s.json").unwrap();
    assert!(
        mk.contains(
            "o/x/trajectories/steel-n38-dw-5_t1000.parquet:  | $(CHAIN_SIM)\n\t$(STAGE_BEGIN) \
             $(LAUNCH) $(CHAIN_SIM) run preset:steel-n38-dw-5 --t-end-us 1000 $(CHAIN_SIM_FLAGS) \
             -o $@ $(STAGE_END)\n"
        ),
        "{mk}"
    );
    assert!(mk.contains(
        "o/x/vmax/steel-n38-dw-5_t1000.parquet: o/x/trajectories/steel-n38-dw-5_t1000.parquet \
         | $(CHAIN_ANALYZE)\n\t$(STAGE_BEGIN) $(LAUNCH) $(CHAIN_ANALYZE) vmax $< -o $@ $(STAGE_END)\n"
    ), "{mk}");
    assert!(mk.contains("SWEEP_DIR := o/x\n"), "{mk}");
    assert!(mk.contains("SWEEP_RUNS := 1\n"));
    assert!(
        mk.starts_with("# Generated by `chain-sim plan s.json`:"),
        "{mk}"
    );
}

/// The paper's literal step, 1 s: 10^11 steps.
const LONG: &str = r#"{"groups": [{"presets": ["steel-n38-dw-19"],
    "overrides": {"dt_us": 1e-5}, "members": 32, "seeds": 1, "analyses": ["vmax", "energy"]}]}"#;

fn ids(parts: &[Part]) -> Vec<String> {
    parts.iter().map(|p| p.id()).collect()
}

#[test]
fn runs_past_the_limit_split_into_shards_of_whole_lanes() {
    let s = sweep(LONG).unwrap();
    let r = &s.runs[0];
    // 10^11 × 38 × 32 member-grain-steps: 16.9 h at the documented 0.5 ns
    // (fastest, lanes), 64 h at 1.9 (exact, lanes)
    let fastest = Sizing {
        max_step_hours: Some(24.0),
        ..Default::default()
    };
    assert_eq!(split::split(r, &fastest).len(), 1, "16.9 h fits");
    let exact = Sizing {
        exact: true,
        ..fastest
    };
    let p = split::split(r, &exact);
    assert_eq!(
        ids(&p),
        (0..4)
            .map(|i| format!("{}_members{}-{}", r.id, 8 * i, 8 * i + 7))
            .collect::<Vec<_>>(),
        "16 members would take 32 h: 4 shards of 8 (16 h each)"
    );
    assert!(p.iter().all(|x| !exact.over(x)));
    assert_eq!(p[0].shard, Some((0, 7)), "member 0 in the first");
    let args = p[1].sim_args().join(" ");
    assert!(
        args.ends_with("--members 32 --seed 1 --only-members 8-15"),
        "{args}"
    );
    // the whole run is past chain-sim run's 10^14 grain-steps; a shard is not
    assert!(r.whole().sim_args().contains(&"--allow-large".to_owned()));
    assert!(!args.contains("--allow-large"));
    // a shard's files: its members' rows
    let out = p[1].outputs("d");
    assert_eq!(
        out[0].path,
        format!("d/trajectories/{}_members8-15.parquet", r.id)
    );
    assert_eq!(out[0].rows, r.shape.samples * 38 * 8);
    assert_eq!(out[1].path, format!("d/vmax/{}_members8-15.parquet", r.id));
    assert_eq!(out[1].rows, r.shape.samples * 8);
    // every shard one make target, its analyses reading it
    let mk = makefile(&s, &p, "d", "x").unwrap();
    assert!(mk.contains("SWEEP_RUNS := 4\n"), "{mk}");
    assert!(mk.contains(&format!(
        "# shard 2: {}_members8-15 (group 1; 8 members of 32,",
        r.id
    )));
    assert!(mk.contains(&format!(
        "d/energy/{id}_members24-31.parquet: d/trajectories/{id}_members24-31.parquet | $(CHAIN_ANALYZE)",
        id = r.id
    )));
    assert_eq!(mk.matches("--only-members").count(), 4);
}

#[test]
fn shards_are_even_and_fall_back_to_one_member() {
    let s = sweep(
        r#"{"groups": [{"presets": ["steel-n38-dw-19"], "overrides": {"dt_us": 1e-5},
            "members": 40}]}"#,
    )
    .unwrap();
    let r = &s.runs[0];
    // 1 ns: a member-grain-step of 10^11 × 38 is 1.056 h; 8 members 8.4 h
    let at = |h: f64| Sizing {
        max_step_hours: Some(h),
        ns_per_grain_step: Some(1.0),
        exact: false,
    };
    let sizes = |h: f64| -> Vec<u64> {
        split::split(r, &at(h))
            .iter()
            .map(|p| p.members())
            .collect()
    };
    assert_eq!(sizes(50.0), [40], "42 h fits");
    // 24 members (25.3 h) fit a 26 h limit: two shards, as even as whole
    // groups allow
    assert_eq!(sizes(26.0), [24, 16]);
    assert_eq!(sizes(9.0), [8, 8, 8, 8, 8]);
    // not even 8 members (8.4 h) fit 5 h: one member each (1.06 h)
    assert_eq!(sizes(5.0), vec![1; 40]);
    let one = split::split(r, &at(0.5));
    assert_eq!(one.len(), 40);
    assert!(
        at(0.5).over(&one[0]),
        "a member alone is past 0.5 h: flagged"
    );
    // no limit, or one member: never split
    assert_eq!(split::split(r, &Sizing::default()).len(), 1);
}

#[test]
fn mistakes_name_the_field() {
    let cases = [
        (r#"{"groups": []}"#, "groups: expected a non-empty list"),
        (r#"{"group": []}"#, ": group: unknown key"),
        (r#"{"groups": [{}]}"#, "groups[0]: no systems"),
        (
            r#"{"groups": [{"presets": ["nope-*"]}]}"#,
            "groups[0].presets[0]: no preset matches",
        ),
        (
            r#"{"groups": [{"presets": ["toy-*"], "overrides": {"t_end_us": [1, -2]}}]}"#,
            "groups[0].overrides.t_end_us[1]: expected a number > 0",
        ),
        (
            r#"{"groups": [{"presets": ["toy-*"], "overrides": {"dt": 1}}]}"#,
            "groups[0].overrides.dt: unknown key",
        ),
        (
            r#"{"groups": [{"presets": ["toy-*"], "overrides": {"dt_us": "fast"}}]}"#,
            "expected a number > 0 or \"auto\"",
        ),
        (
            r#"{"groups": [{"presets": ["toy-*"], "members": 0}]}"#,
            "groups[0].members: expected a whole number from 1 to 4096",
        ),
        (
            r#"{"groups": [{"presets": ["toy-*"], "seeds": 1}]}"#,
            "give `members` too",
        ),
        (
            r#"{"groups": [{"presets": ["toy-*"], "analyses": ["vmx"]}]}"#,
            "groups[0].analyses[0]: unknown analysis `vmx`",
        ),
        (
            r#"{"groups": [{"presets": ["toy-*"], "analyses": [{"analysis": "vmax", "args": ["a b"]}]}]}"#,
            "groups[0].analyses[0].args[0]: `a b`: an argument may hold only",
        ),
        (
            r#"{"groups": [{"presets": ["toy-*"], "analyses": [{"analysis": "vmax", "args": ["-o", "x"]}]}]}"#,
            "leave out -o",
        ),
        (
            r#"{"groups": [{"presets": ["toy-*"], "analyses": ["vmax", "vmax"]}]}"#,
            "a second analysis named `vmax`",
        ),
        (
            r#"{"groups": [{"presets": ["toy-*"], "analyses": [{"analysis": "vmax", "name": "log"}]}]}"#,
            "cannot name an output folder",
        ),
        (
            r#"{"groups": [{"presets": ["toy-n39-3-rubber", "toy-*"]}]}"#,
            "run `toy-n39-3-rubber` twice",
        ),
        (
            r#"{"groups": [{"configs": ["my chain.json"]}]}"#,
            "a config path may hold only",
        ),
        (
            r#"{"groups": [{"configs": ["absent.json"]}]}"#,
            "absent.json: cannot read",
        ),
        (
            r#"{"groups": [{"presets": ["toy-*"], "overrides": {"sample_every_us": 1e9}}]}"#,
            "longer than the run",
        ),
        (
            r#"{"groups": [{"presets": ["toy-*"], "trajectory": "tee"}]}"#,
            "expected \"keep\" or \"pipe\"",
        ),
        (
            r#"{"max_step_hours": 0, "groups": [{"presets": ["toy-*"]}]}"#,
            "max_step_hours: expected a number > 0, got 0",
        ),
        ("{", "not JSON"),
        // the types: an object, never serde's list form of a struct; a key once
        (
            r#"{"groups": [["toy-*"]]}"#,
            "groups[0]: invalid type: sequence, expected an object",
        ),
        (
            r#"{"groups": [{"presets": ["toy-*"], "presets": ["toy-*"]}]}"#,
            "groups[0]: duplicate field `presets`",
        ),
        (
            r#"{"groups": [{"presets": ["toy-*"], "analyses": [{"analysis": "vmax", "arg": []}]}]}"#,
            "groups[0].analyses[0].arg: unknown key; known: analysis, args, name",
        ),
        (
            r#"{"groups": [{"presets": ["toy-*"], "members": [1, 0]}]}"#,
            "groups[0].members[1]: expected a whole number from 1 to 4096, got 0",
        ),
    ];
    for (text, want) in cases {
        let e = sweep(text).expect_err(text).to_string();
        assert!(e.starts_with("s.json"), "{text}: {e}");
        assert!(e.contains(want), "{text}: want `{want}` in `{e}`");
        assert!(!e.contains('\n'), "one line: {e}");
    }
}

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

/// The leaves where two JSON trees differ, as pointers.
fn differences(a: &serde_json::Value, b: &serde_json::Value, at: &str, out: &mut Vec<String>) {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let keys: std::collections::BTreeSet<&String> = x.keys().chain(y.keys()).collect();
            for k in keys {
                let (u, v) = (x.get(k), y.get(k));
                let null = Value::Null;
                differences(
                    u.unwrap_or(&null),
                    v.unwrap_or(&null),
                    &format!("{at}/{k}"),
                    out,
                );
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                differences(u, v, &format!("{at}/{i}"), out);
            }
        }
        (x, y) if x != y => out.push(at.to_owned()),
        _ => {}
    }
}

/// The description a run of a sweep gets, as `chain-sim run` reads it.
fn described(r: &RunSpec) -> serde_json::Value {
    let overrides = crate::Overrides {
        set: r
            .set
            .iter()
            .map(|s| (s.pointer.clone(), s.value.clone()))
            .collect(),
        ..Default::default()
    };
    crate::load_config(&r.config, &overrides).unwrap().as_given
}

/// Issue 20, 4: a 2 × 3 grid over a wall and a count gives 6 runs whose
/// descriptions differ from the preset's in exactly those fields, each
/// planned at its own size.
#[test]
fn a_grid_over_a_wall_and_a_count_gives_six_runs_differing_in_those_fields() {
    let s = sweep(
        r#"{"groups": [{"presets": ["steel-n38-dw-19"], "analyses": ["vmax"],
            "overrides": {"/walls/right/d_w": [1, 5], "/grains/0/count": [10, 20, 40]}}]}"#,
    )
    .unwrap();
    let ids: Vec<&str> = s.runs.iter().map(|r| r.id.as_str()).collect();
    assert_eq!(
        ids,
        [
            "steel-n38-dw-19_d_w1_count10",
            "steel-n38-dw-19_d_w1_count20",
            "steel-n38-dw-19_d_w1_count40",
            "steel-n38-dw-19_d_w5_count10",
            "steel-n38-dw-19_d_w5_count20",
            "steel-n38-dw-19_d_w5_count40",
        ],
        "pointers in the file's order, the first varying slowest"
    );
    let base = crate::load_config("preset:steel-n38-dw-19", &crate::Overrides::default())
        .unwrap()
        .as_given;
    for (r, (count, d_w)) in
        s.runs
            .iter()
            .zip([(10, 1), (20, 1), (40, 1), (10, 5), (20, 5), (40, 5)])
    {
        let got = described(r);
        let mut diff = Vec::new();
        differences(&base, &got, "", &mut diff);
        assert_eq!(diff, ["/grains/0/count", "/walls/right/d_w"], "{}", r.id);
        assert_eq!(got["grains"][0]["count"], count);
        assert_eq!(got["walls"]["right"]["d_w"], d_w);
        assert_eq!(r.shape.grains, count, "priced at its own size");
        assert_eq!(
            r.sim_args().join(" "),
            format!(
                "run preset:steel-n38-dw-19 --set /walls/right/d_w={d_w} --set /grains/0/count={count}"
            )
        );
    }
    assert_eq!(s.runs[2].grain_steps(), 4 * s.runs[0].grain_steps());
    let mk = makefile(&s, &whole(&s), "d", "test").unwrap();
    assert!(
        mk.contains("--set /walls/right/d_w=5 --set /grains/0/count=40 "),
        "{mk}"
    );
}

#[test]
fn zipped_lists_pair_their_values() {
    let s = sweep(
        r#"{"groups": [{"presets": ["steel-n38-dw-19"], "overrides": {"t_end_us": 1000,
            "/walls/right/d_w": [1, 5, 9.5], "/grains/0/count": [10, 20, 40], "combine": "zip"}}]}"#,
    )
    .unwrap();
    let ids: Vec<&str> = s.runs.iter().map(|r| r.id.as_str()).collect();
    assert_eq!(
        ids,
        [
            "steel-n38-dw-19_t1000_d_w1_count10",
            "steel-n38-dw-19_t1000_d_w5_count20",
            "steel-n38-dw-19_t1000_d_w9.5_count40",
        ]
    );
    assert_eq!(described(&s.runs[2])["walls"]["right"]["d_w"], 9.5);
    assert_eq!(s.runs[2].t_end_us, Some(1000.0));
}

#[test]
fn pointer_names_tell_pointers_apart_and_strings_go_as_they_are() {
    let s = sweep(
        r#"{"groups": [{"presets": ["steel-n38-dw-19"], "overrides": {
            "/walls/left/d_w": 3, "/walls/right/d_w": 5, "/kicks/0/v_mm_per_us": 1e-4,
            "/name": "plain"}}]}"#,
    )
    .unwrap();
    assert_eq!(
        s.runs[0].id,
        "steel-n38-dw-19_left-d_w3_right-d_w5_v_mm_per_us0.0001_nameplain"
    );
    assert_eq!(described(&s.runs[0])["name"], "plain");
}

#[test]
fn a_pointer_changing_the_grains_changes_the_steel_clock() {
    let s = sweep(
        r#"{"groups": [{"presets": ["homogeneous-n38-teflon"], "steel_clock": true,
            "overrides": {"t_end_us": 20000, "sample_every_us": 10,
                          "/grains/0/material": ["teflon", "stainless-steel"]}}]}"#,
    )
    .unwrap();
    assert_eq!(
        s.runs[1].id,
        "homogeneous-n38-teflon_t20000_every10_materialstainless-steel"
    );
    assert_eq!(s.runs[1].t_end_us, Some(20000.0), "steel: the factor is 1");
    assert_eq!(s.runs[1].sample_every_us, Some(10.0));
    assert_ne!(s.runs[0].t_end_us, Some(20000.0), "teflon's own clock");
    assert_eq!(s.runs[0].shape.samples, s.runs[1].shape.samples);
}

#[test]
fn pointer_mistakes_are_one_line_naming_the_pointer() {
    let group = |o: &str| {
        format!(r#"{{"groups": [{{"presets": ["steel-n38-dw-19"], "overrides": {o}}}]}}"#)
    };
    // 101³ points: refused before they are made.
    let big = format!(
        r#"{{"/walls/right/d_w": [{0}], "/walls/left/d_w": [{0}], "/grains/0/count": [{0}]}}"#,
        (1..=101)
            .map(|i| i.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let cases = [
        (
            r#"{"/walls/rigt/d_w": [1, 19]}"#,
            "/walls/rigt/d_w = 1 (run steel-n38-dw-19_d_w1): names no field: /walls has no `rigt`",
        ),
        (
            r#"{"/walls/right/dw": 1}"#,
            "/walls/right/dw = 1 (run steel-n38-dw-19_dw1): walls.right.dw: unknown field `dw`",
        ),
        (
            r#"{"/grains/0/count": ["ten"]}"#,
            "/grains/0/count = ten (run steel-n38-dw-19_countten): grains[0].count: invalid type: string",
        ),
        (
            r#"{"/grains/0/count": [10, -3]}"#,
            "/grains/0/count = -3 (run steel-n38-dw-19_count-3): grains[0].count: must be",
        ),
        (
            r#"{"/grains/7/count": 10}"#,
            "/grains/7/count = 10 (run steel-n38-dw-19_count10): names no field: /grains has no `7`",
        ),
        (
            r#"{"/walls/right/d_w": {"a": 1}}"#,
            "groups[0].overrides./walls/right/d_w: expected a number, a string or true/false",
        ),
        (
            r#"{"/walls/right/material": "rubber hard"}"#,
            "/walls/right/material: `rubber hard`: a value may hold only",
        ),
        (r#"{"/name": "19"}"#, "\"19\" would reach the run as JSON"),
        (
            r#"{"/walls//d_w": 1}"#,
            "groups[0].overrides./walls//d_w: `/walls//d_w`: a pointer is",
        ),
        (
            r#"{"walls/right/d_w": 1}"#,
            "groups[0].overrides.walls/right/d_w: unknown key",
        ),
        (
            r#"{"/t_end_us": 1}"#,
            "groups[0].overrides./t_end_us: /t_end_us has its own key: give \"t_end_us\"",
        ),
        (
            big.as_str(),
            "groups[0].overrides: 1030301 combinations, more than 1000000 runs",
        ),
        (
            r#"{"t_end_us": 1, "t_end_us": 2}"#,
            "groups[0].overrides.t_end_us: given twice",
        ),
        (
            r#"{"/walls/right/d_w": [1, 2], "/grains/0/count": [3, 4, 5], "combine": "zip"}"#,
            "groups[0].overrides.combine: \"zip\" pairs lists of one length (or single values); these have 2, 3",
        ),
        (
            r#"{"/walls/right/d_w": 1, "combine": "pairs"}"#,
            "groups[0].overrides.combine: expected \"grid\" or \"zip\"",
        ),
        (
            r#"{"/walls/right/d_w": [1, 1.0]}"#,
            "run `steel-n38-dw-19_d_w1` twice",
        ),
        (
            r#"{"/walls/right/material": "rubber-hard-and-a-very-long-name-indeed-longer-than-anyone-would-type-xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx"}"#,
            "/walls/right/material = rubber-hard-and",
        ),
    ];
    for (o, want) in cases {
        let text = group(o);
        let e = sweep(&text).expect_err(&text).to_string();
        assert!(e.starts_with("s.json: "), "{text}: {e}");
        assert!(e.contains(want), "{o}: want `{want}` in `{e}`");
        assert!(!e.contains('\n'), "one line: {e}");
        assert!(
            e.chars().count() <= 200,
            "short: {} chars: {e}",
            e.chars().count()
        );
    }
}

#[test]
fn old_sweeps_name_and_run_as_before() {
    // The names and arguments of main before pointers (the shipped sweeps
    // are compared whole in tests/plan.rs).
    let s = sweep(
        r#"{"groups": [{"presets": ["steel-n38-dw-19"], "steel_clock": false,
            "overrides": {"dt_us": ["auto", 1e-5], "sample_every_us": 10, "t_end_us": 1000}}]}"#,
    )
    .unwrap();
    assert_eq!(s.runs[1].id, "steel-n38-dw-19_t1000_every10_dt1e-5");
    assert_eq!(
        s.runs[1].sim_args().join(" "),
        "run preset:steel-n38-dw-19 --t-end-us 1000 --sample-every-us 10 --dt-us 1e-5"
    );
    assert!(s.runs.iter().all(|r| r.set.is_empty()));
}
