//! Grids of JSON pointers: the runs' descriptions differ from the preset's
//! in exactly the pointed fields, names tell pointers apart, the steel
//! clock follows the grains, and each mistake is one line naming the
//! pointer.

use super::*;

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

/// A 2 × 3 grid over a wall and a count gives 6 runs whose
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
    // A sweep without pointers: runs named and run by their overrides
    // alone (the shipped sweeps are compared whole in tests/plan.rs).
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
