//! Reading and expanding a sweep: globs, names, the order of grids,
//! members and seeds, the steel clock, trajectories kept or piped, and each
//! mistake named by its field.

use super::*;
use crate::plan::estimate::bucket;
use crate::plan::json::glob;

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
             $(THROUGH_FILE_STAGE) \"$(CHAIN_SIM) run preset:sweep-dw19-n010 $(CHAIN_SIM_FLAGS) \
             --energies-only -o -\" $(CHAIN_ANALYZE) fluctuation - --tau-us 50 -o $@ $(STAGE_END)"
        ),
        "{mk}"
    );
    assert!(mk.contains("SWEEP_RUN_1 := d/f50/sweep-dw19-n010.parquet\n"));
    // A damped run has no energy series (its balance needs the work per
    // frame): its fluctuation reads the trajectory.
    let s =
        sweep(r#"{"groups": [{"presets": ["damped-n38-e0.95"], "analyses": ["fluctuation"]}]}"#)
            .unwrap();
    let mk = makefile(&s, &whole(&s), "d", "chain-sim plan s.json").unwrap();
    assert!(
        mk.contains("$(CHAIN_SIM_FLAGS) -o -\" $(CHAIN_ANALYZE) fluctuation - -o $@")
            && !mk.contains("--energies-only"),
        "{mk}"
    );
    let e = sweep(r#"{"groups": [{"presets": ["sweep-dw19-n010"], "trajectory": "pipe"}]}"#)
        .unwrap_err();
    assert!(e.to_string().contains("has 0"), "{e}");
}

/// A piped group of several analyses: one stage, the run with `--analyze`
/// and every analysis' options prefixed with its name, a grouped target of
/// all the tables; no trajectory, no temporary file, no energy series even
/// for a `fluctuation` among them. Each analysis at most once.
#[test]
fn pipe_with_several_analyses_runs_them_in_the_simulators_process() {
    let s = sweep(
        r#"{"groups": [{"presets": ["sweep-dw19-n010"], "trajectory": "pipe",
            "analyses": ["vmax", {"analysis": "fluctuation", "args": ["--tau-us", "50",
            "--late-fraction=0.5"], "name": "f50"}]}]}"#,
    )
    .unwrap();
    let parts = whole(&s);
    let p = &parts[0];
    assert!(!p.run.keep && p.analyzes_in_process());
    assert!(!p.writes_energy_series());
    assert_eq!(p.temporary_bytes(), 0);
    assert_eq!(p.outputs("d").len(), 2);
    let mk = makefile(&s, &parts, "d", "chain-sim plan s.json").unwrap();
    assert!(
        mk.contains(
            "d/vmax/sweep-dw19-n010.parquet d/f50/sweep-dw19-n010.parquet &:  | $(CHAIN_SIM)\n\
             \t@mkdir -p d/vmax d/f50\n\
             \t$(STAGE_BEGIN) $(LAUNCH) $(CHAIN_SIM) run preset:sweep-dw19-n010 $(CHAIN_SIM_FLAGS) \
             --analyze --vmax d/vmax/sweep-dw19-n010.parquet --fluctuation \
             d/f50/sweep-dw19-n010.parquet --fluctuation-tau-us 50 \
             --fluctuation-late-fraction=0.5 $(STAGE_END)\n"
        ),
        "{mk}"
    );
    assert!(
        !mk.contains("THROUGH_FILE_STAGE") && !mk.contains("-o -"),
        "{mk}"
    );
    let e = sweep(
        r#"{"groups": [{"presets": ["sweep-dw19-n010"], "trajectory": "pipe",
            "analyses": ["vmax", {"analysis": "vmax", "name": "again"}]}]}"#,
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .contains("groups[0].trajectory: \"pipe\" runs a group's analyses in the simulator's process, each once, and this group runs vmax twice"),
        "{e}"
    );
    // Kept by default, as before: several analyses read one file.
    let s =
        sweep(r#"{"groups": [{"presets": ["sweep-dw19-n010"], "analyses": ["vmax", "energy"]}]}"#)
            .unwrap();
    assert!(s.runs[0].keep);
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
