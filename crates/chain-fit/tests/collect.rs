//! `chain-fit collect`: one point per input (analysis tables and real
//! chain-fit results) into the x–y table that `chain-fit powerlaw` fits,
//! with its provenance; bad specs and inputs give one error line.

use chain_io::{NullPolicy, RunRecord, TableReader, Values};
use chain_testkit::synthetic::write_f64_table;
use chain_testkit::{Ran, Tool, WorkDir};
use serde_json::{Value, json};

fn run(dir: &WorkDir, args: &[&str]) -> Ran {
    Tool::Fit.run_in(dir.root(), args)
}

/// A fluctuation-like table of a chain of `n` grains whose result holds
/// κ at the end, with a stage before it.
fn fluct(dir: &WorkDir, n: usize, kappa: f64) -> String {
    let mut record = RunRecord::synthetic(&vec![2.0; n], &vec![1.0; n + 1], 10.0);
    record.name = Some(format!("chain-n{n}"));
    let stages = json!([{"tool": {"name": "chain-analyze", "version": "0"},
        "stage": "fluctuation", "input": "traj.parquet", "parameters": {}}]);
    let name = format!("fluct-n{n:03}.parquet");
    write_f64_table(
        &dir.path(&name),
        &[
            ("t_end_us", vec![100.0, 200.0]),
            ("kappa", vec![kappa, kappa]),
        ],
        vec![
            record.to_metadata(),
            ("chain.stages".into(), stages.to_string()),
            (
                "chain.analyze.result".into(),
                json!({"kappa_final": kappa}).to_string(),
            ),
        ],
    );
    name
}

fn strings(loaded: &chain_io::Loaded, name: &str) -> Vec<String> {
    match loaded.column(name) {
        Some(Values::Text(v)) => v.iter().map(|s| s.clone().unwrap()).collect(),
        other => panic!("{name}: {other:?}"),
    }
}

#[test]
fn tables_to_points_to_a_power_law() {
    let dir = WorkDir::new();
    // κ(∞) = 0.3·N^−1/2 exactly, given out of order.
    let ns = [80usize, 10, 20, 40];
    let files: Vec<String> = ns
        .iter()
        .map(|&n| fluct(&dir, n, 0.3 / (n as f64).sqrt()))
        .collect();
    let mut args = vec![
        "collect",
        "--x",
        "n",
        "--y",
        "/kappa_final",
        "-o",
        "k.parquet",
    ];
    args.extend(files.iter().map(String::as_str));
    run(&dir, &args).ok();
    let reader = TableReader::open(dir.str("k.parquet").as_str()).unwrap();
    let names: Vec<&str> = reader
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().as_str())
        .collect();
    assert_eq!(names, chain_fit::collect::COLUMNS);
    let stages = reader.stages().unwrap();
    assert_eq!(stages.len(), 1);
    assert_eq!(
        (stages[0].tool.name.as_str(), stages[0].stage.as_str()),
        ("chain-fit", "collect")
    );
    assert_eq!(stages[0].parameters["y"], "/kappa_final");
    let inputs: Vec<Value> = serde_json::from_str(&reader.metadata()["chain.fit.inputs"]).unwrap();
    assert_eq!(inputs.len(), 4);
    assert_eq!(inputs[0]["input"], files[0].as_str());
    assert_eq!(inputs[0]["run"]["name"], "chain-n80");
    assert_eq!(inputs[0]["stages"][0]["stage"], "fluctuation");
    assert!(!reader.metadata().contains_key("chain.run"));
    let loaded = reader.load(&chain_fit::collect::COLUMNS, &[]).unwrap();
    assert_eq!(loaded.rows, 4);
    let num = |c: &str| match loaded.column(c) {
        Some(Values::Num(v)) => v.iter().map(|v| v.unwrap()).collect::<Vec<f64>>(),
        other => panic!("{c}: {other:?}"),
    };
    // Sorted by x; err 0 and series empty without specs.
    assert_eq!(num("x"), vec![10.0, 20.0, 40.0, 80.0]);
    let want: Vec<f64> = [10.0f64, 20.0, 40.0, 80.0]
        .iter()
        .map(|n| 0.3 / n.sqrt())
        .collect();
    assert_eq!(num("y"), want);
    assert_eq!(num("err"), vec![0.0; 4]);
    assert_eq!(strings(&loaded, "series"), vec![""; 4]);
    assert_eq!(
        strings(&loaded, "input"),
        [
            "fluct-n010.parquet",
            "fluct-n020.parquet",
            "fluct-n040.parquet",
            "fluct-n080.parquet"
        ]
    );

    // The power law through the points: exactly b = −1/2, a = 0.3.
    let o = run(&dir, &["powerlaw", "k.parquet", "--x", "x", "--y", "y"]).ok();
    let r: Value = serde_json::from_str(&o.stdout()).unwrap();
    let b = r["parameters"]["b"]["value"].as_f64().unwrap();
    let a = r["derived"]["a"]["value"].as_f64().unwrap();
    assert!((b + 0.5).abs() < 1e-12, "b = {b}");
    assert!((a / 0.3 - 1.0).abs() < 1e-12, "a = {a}");
    // Provenance: no single run; the collect stage, then this fit; the
    // inputs of the points.
    assert!(r["provenance"]["run"].is_null());
    let st = r["provenance"]["stages"].as_array().unwrap();
    assert_eq!(st.len(), 2);
    assert_eq!(
        (st[0]["stage"].as_str(), st[1]["stage"].as_str()),
        (Some("collect"), Some("powerlaw"))
    );
    assert_eq!(
        r["provenance"]["metadata"]["chain.fit.inputs"]
            .as_array()
            .unwrap()
            .len(),
        4
    );
}

#[test]
fn fit_results_to_points_with_errors_series_and_tokens() {
    let dir = WorkDir::new();
    // Two real line fits, of chains of 3 and of 5 grains, slopes 2 and 4.
    for (n, slope) in [(3usize, 2.0), (5, 4.0)] {
        let record = RunRecord::synthetic(&vec![1.0; n], &vec![1.0; n + 1], 1.0);
        let x: Vec<f64> = (0..20).map(f64::from).collect();
        let y: Vec<f64> = x
            .iter()
            .map(|x| slope * x + 0.01 * (x * 5.0).sin())
            .collect();
        let table = format!("imp-n{n}.parquet");
        write_f64_table(
            &dir.path(&table),
            &[("t_us", x), ("impulse_left_mg_mm_per_us", y)],
            vec![record.to_metadata()],
        );
        run(&dir, &["line", &table, "-o", &format!("line-n{n}.json")]).ok();
    }
    let fit = |n: usize| -> Value {
        serde_json::from_str(
            &std::fs::read_to_string(dir.path(&format!("line-n{n}.json"))).unwrap(),
        )
        .unwrap()
    };
    run(
        &dir,
        &[
            "collect",
            "--x",
            "n",
            "--y",
            "/parameters/slope/value",
            "--err",
            "/parameters/slope/stderr",
            "series:three",
            "line-n3.json",
            "series:five",
            "y:neg:/parameters/slope/value",
            "line-n5.json",
            "-o",
            "slopes.parquet",
        ],
    )
    .ok();
    let reader = TableReader::open(dir.str("slopes.parquet").as_str()).unwrap();
    let inputs: Vec<Value> = serde_json::from_str(&reader.metadata()["chain.fit.inputs"]).unwrap();
    // A fit result's run and stages are carried.
    assert_eq!(inputs[1]["run"]["grain_count"], 5);
    assert_eq!(inputs[1]["stages"][0]["stage"], "line");
    let loaded = reader.load(&chain_fit::collect::COLUMNS, &[]).unwrap();
    let c = TableReader::open(dir.str("slopes.parquet").as_str())
        .unwrap()
        .read_f64(&["x", "y", "err"], NullPolicy::Refuse)
        .unwrap();
    let value = |n: usize, what: &str| fit(n)["parameters"]["slope"][what].as_f64().unwrap();
    assert_eq!(c[0], vec![3.0, 5.0]);
    assert_eq!(c[1], vec![value(3, "value"), -value(5, "value")]);
    assert_eq!(c[2], vec![value(3, "stderr"), value(5, "stderr")]);
    assert_eq!(strings(&loaded, "series"), ["three", "five"]);
}

#[test]
fn bad_specs_and_inputs_give_one_error_line() {
    let dir = WorkDir::new();
    let f = fluct(&dir, 10, 0.1);
    let bare = "bare.parquet";
    write_f64_table(&dir.path(bare), &[("kappa", vec![1.0])], vec![]);
    for (args, needles) in [
        (
            vec!["collect", "--y", "/kappa_final", &f],
            &["rho-dw", "D_w of the right wall"][..],
        ),
        (vec!["collect", "--x", "n", &f], &["no y value"][..]),
        (
            vec!["collect", "--x", "bogus", "--y", "n", &f],
            &["value `bogus`"][..],
        ),
        (
            vec!["collect", "--x", "n", "--y", "/nope", &f],
            &[f.as_str(), "/nope is missing"][..],
        ),
        (
            vec!["collect", "--x", "n", "--y", "n", bare],
            &[bare, "chain.run"][..],
        ),
        (
            vec!["collect", "--x", "n", "--y", "n", "missing.json"],
            &["missing.json"][..],
        ),
        (
            vec!["collect", "--x", "n", "--y", "n", "series:a"],
            &["no input files"][..],
        ),
    ] {
        let o = run(&dir, &args);
        o.fails_with(1);
        o.one_line_error(Tool::Fit, needles);
    }
    // Nothing was written by the failures.
    assert_eq!(dir.files(), vec![bare.to_owned(), f]);
}

/// A fit result whose embedded run record is broken — grains `[]`, the
/// record of the wrong type, a right-wall D_w or a density that is not a
/// positive number — gives one line naming the file and the field, never a
/// panic (`--x rho-dw` on `grains: []` once indexed an empty list).
#[test]
fn broken_run_records_in_fit_results_give_one_error_line() {
    let dir = WorkDir::new();
    let mut record = RunRecord::synthetic(&[2.0, 2.0, 2.0], &[1.0, 1.0, 1.0, 1.0], 10.0);
    for c in &mut record.contacts {
        c.d_mm_us2_per_mg = Some(0.5);
    }
    for g in &mut record.grains {
        g.material.density_mg_per_mm3 = 8.0;
    }
    let doc = json!({
        "schema": "chain-fit/1",
        "parameters": {"sigma_us": {"value": 3.0, "stderr": 0.1}},
        "provenance": {"run": serde_json::to_value(&record).unwrap()},
    });
    let good = "good.json";
    std::fs::write(dir.path(good), doc.to_string()).unwrap();
    let y = "/parameters/sigma_us/value";
    run(
        &dir,
        &[
            "collect",
            "--x",
            "rho-dw",
            "--y",
            y,
            good,
            "-o",
            "ok.parquet",
        ],
    )
    .ok();
    let edits: [(&str, Value, &[&str]); 8] = [
        (
            "/provenance/run/grains",
            json!([]),
            &["provenance.run", "grains"],
        ),
        (
            "/provenance/run/contacts",
            json!([]),
            &["provenance.run", "contacts"],
        ),
        (
            "/provenance/run",
            json!([1, 2]),
            &["provenance.run", "object"],
        ),
        (
            "/provenance/run/grain_count",
            json!("3"),
            &["provenance.run", "grain_count"],
        ),
        (
            "/provenance/run/grains/0/mass_mg",
            json!("NaN"),
            &["provenance.run", "mass_mg"],
        ),
        (
            "/provenance/run/contacts/3/d_mm_us2_per_mg",
            json!(-0.5),
            &["D_w", "> 0"],
        ),
        (
            "/provenance/run/contacts/3/d_mm_us2_per_mg",
            json!(1e308),
            &["rho-dw", "finite"],
        ),
        (
            "/provenance/run/grains/2/material/density_mg_per_mm3",
            json!(0.0),
            &["density_mg_per_mm3", "> 0"],
        ),
    ];
    for (k, (pointer, value, needles)) in edits.into_iter().enumerate() {
        let mut bad = doc.clone();
        *bad.pointer_mut(pointer).unwrap() = value;
        let name = format!("bad{k}.json");
        std::fs::write(dir.path(&name), bad.to_string()).unwrap();
        let out = format!("out{k}.parquet");
        let ran = run(
            &dir,
            &["collect", "--x", "rho-dw", "--y", y, &name, "-o", &out],
        );
        ran.fails_with(1);
        let mut want = vec![name.as_str()];
        want.extend_from_slice(needles);
        ran.one_line_error(Tool::Fit, &want);
        assert!(!dir.path(&out).exists());
    }
}
