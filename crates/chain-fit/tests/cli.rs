//! The `chain-fit` binary: results, provenance, sweeps, degenerate inputs
//! (one clear error line, non-zero exit, never a panic), non-convergence
//! (exit 3), and the end-to-end fit of a real |v_max| series from
//! `chain-sim` and `chain-analyze`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::Arc;

use arrow_array::{ArrayRef, Float64Array, RecordBatch};
use arrow_schema::{DataType, Field, Schema};
use chain_io::{OutputTarget, RunRecord, TableReader, TableWriter, writer_properties};
use serde_json::Value;

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_chain-fit")
}

/// Writes a Parquet table of f64 columns with the given metadata.
fn write_table(path: &Path, cols: &[(&str, Vec<f64>)], metadata: Vec<(String, String)>) {
    let schema = Arc::new(Schema::new(
        cols.iter()
            .map(|(n, _)| Field::new(*n, DataType::Float64, false))
            .collect::<Vec<_>>(),
    ));
    let arrays: Vec<ArrayRef> = cols
        .iter()
        .map(|(_, v)| Arc::new(Float64Array::from(v.clone())) as ArrayRef)
        .collect();
    let batch = RecordBatch::try_new(schema.clone(), arrays).unwrap();
    let mut w = TableWriter::create(
        &OutputTarget::File(path.to_path_buf()),
        schema,
        writer_properties(1 << 16),
    )
    .unwrap();
    w.write(&batch).unwrap();
    w.finish(metadata).unwrap();
}

fn provenance() -> Vec<(String, String)> {
    let run = RunRecord::synthetic(&[7.0, 7.0, 7.0], &[1.0, 2.0, 2.0, 1.0], 10.0);
    let stage = serde_json::json!([{
        "tool": {"name": "chain-analyze", "version": "0"},
        "stage": "vmax", "input": "traj.parquet", "parameters": {}
    }]);
    vec![
        run.to_metadata(),
        ("chain.stages".into(), stage.to_string()),
        ("chain.analyze.result".into(), r#"{"samples": 600}"#.into()),
    ]
}

/// A noisy erfc series in `vmax` columns: τ* = 25 ms, σ = 6 ms.
fn erfc_series(sigma: f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let t: Vec<f64> = (0..600).map(|i| i as f64 * 100.0).collect();
    let mut state = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let y = t
        .iter()
        .map(|&x| {
            // A small LCG is enough for a test fixture's jitter.
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            3e-5 * libm_erfc((x - 25_000.0) / sigma) + 2.8e-5 + 2e-6 * u
        })
        .collect();
    (t, y)
}

fn libm_erfc(z: f64) -> f64 {
    chain_fit::models::erfc::erfc(z)
}

fn run(args: &[&str]) -> Output {
    Command::new(bin())
        .args(args)
        .output()
        .expect("runs chain-fit")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit status 1 with exactly one line on stderr that contains `needle`.
fn assert_one_line_error(o: &Output, needle: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "stderr: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "one line expected: {err}"
    );
    assert!(err.contains(needle), "`{needle}` not in: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn erfc_result_json_has_parameters_statistics_and_provenance() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("vmax.parquet");
    let (t, y) = erfc_series(6_000.0, 1);
    write_table(&input, &[("t_us", t), ("vmax_mm_per_us", y)], provenance());
    let out = dir.path().join("fit.json");
    let o = run(&["erfc", input.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r = read_json(&out);
    assert_eq!(r["schema"], "chain-fit/1");
    assert_eq!(r["model"], "erfc");
    assert_eq!(r["x_column"], "t_us");
    assert_eq!(r["y_column"], "vmax_mm_per_us");
    let p = &r["parameters"];
    for (name, want) in [
        ("tau_star_us", 25_000.0),
        ("sigma_us", 6_000.0),
        ("v_a", 3e-5),
        ("v_b", 2.8e-5),
    ] {
        let v = p[name]["value"].as_f64().unwrap();
        let se = p[name]["stderr"].as_f64().unwrap();
        assert!(se > 0.0, "{name}");
        // Uniform jitter, not Gaussian: 4 SE is generous but still tight.
        assert!(
            (v - want).abs() < 4.0 * se,
            "{name}: {v} ± {se}, want {want}"
        );
    }
    assert_eq!(p["sigma_us"]["unit"], "us");
    assert_eq!(p["v_a"]["unit"], "mm_per_us");
    assert_eq!(r["statistics"]["n_points"], 600);
    assert_eq!(r["statistics"]["dof"], 596);
    assert!(r["statistics"]["r_squared"].as_f64().unwrap() > 0.95);
    assert!(r["statistics"]["residual_std"].as_f64().unwrap() > 0.0);
    assert_eq!(r["covariance"].as_array().unwrap().len(), 4);
    assert_eq!(r["solver"]["status"], "converged");
    assert_eq!(r["solver"]["converged"], true);
    assert!(r["solver"]["iterations"].as_u64().unwrap() >= 1);
    assert_eq!(r["range"]["x_first"], 0.0);
    assert_eq!(r["range"]["x_last"], 59_900.0);
    // Provenance: the run record, the upstream stage, then this fit.
    assert_eq!(r["provenance"]["run"]["grain_count"], 3);
    let stages = r["provenance"]["stages"].as_array().unwrap();
    assert_eq!(stages.len(), 2);
    assert_eq!(stages[0]["tool"]["name"], "chain-analyze");
    assert_eq!(stages[1]["tool"]["name"], "chain-fit");
    assert_eq!(stages[1]["stage"], "erfc");
    assert_eq!(stages[1]["parameters"]["y"], "vmax_mm_per_us");
    assert_eq!(
        r["provenance"]["metadata"]["chain.analyze.result"]["samples"],
        600
    );
}

#[test]
fn stdin_to_stdout_and_range_and_envelope() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("vmax.parquet");
    let (t, y) = erfc_series(6_000.0, 2);
    write_table(&input, &[("t_us", t), ("vmax_mm_per_us", y)], provenance());
    let child = Command::new(bin())
        .args([
            "erfc",
            "-",
            "-o",
            "-",
            "--range",
            "5000:55000",
            "--envelope",
            "1000",
        ])
        .stdin(std::fs::File::open(&input).unwrap())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let r: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["input"], "-");
    assert_eq!(r["range"]["requested_lo"], 5000.0);
    assert_eq!(r["range"]["n_selected"], 501);
    assert_eq!(r["range"]["envelope_width"], 1000.0);
    // 501 points from 5000 to 55000 in 1000-µs windows: 51 windows.
    assert_eq!(r["statistics"]["n_points"], 51);
    let tau = r["parameters"]["tau_star_us"]["value"].as_f64().unwrap();
    assert!((tau - 25_000.0).abs() < 1_000.0, "{tau}");
}

#[test]
fn sweep_then_powerlaw_fit_of_fits() {
    // σ_k = 2000·k^0.5 for k = 1..6, in one long table with a column `k`.
    let dir = tempfile::tempdir().unwrap();
    let (mut tt, mut yy, mut kk) = (Vec::new(), Vec::new(), Vec::new());
    for k in 1..=6 {
        let (t, y) = erfc_series(2_000.0 * (k as f64).sqrt(), 10 + k);
        kk.extend(std::iter::repeat_n(k as f64, t.len()));
        tt.extend(t);
        yy.extend(y);
    }
    let input = dir.path().join("all.parquet");
    write_table(
        &input,
        &[("k", kk), ("t_us", tt), ("vmax_mm_per_us", yy)],
        provenance(),
    );
    let sweep = dir.path().join("sweep.parquet");
    let o = run(&[
        "erfc",
        input.to_str().unwrap(),
        "--group-by",
        "k",
        "-o",
        sweep.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let reader = TableReader::open(sweep.to_str().unwrap()).unwrap();
    assert_eq!(reader.num_rows(), 6);
    let stages = reader.stages().unwrap();
    assert_eq!(stages.last().unwrap().tool.name, "chain-fit");
    assert!(reader.metadata().contains_key("chain.run"));
    for col in [
        "k",
        "sigma_us",
        "sigma_us_se",
        "tau_star_us",
        "r_squared",
        "converged",
        "status",
    ] {
        assert!(reader.schema().field_with_name(col).is_ok(), "{col}");
    }
    let out = dir.path().join("pl.json");
    let o = run(&[
        "powerlaw",
        sweep.to_str().unwrap(),
        "--x",
        "k",
        "--y",
        "sigma_us",
        "--where",
        "converged=true",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r = read_json(&out);
    assert_eq!(r["statistics"]["n_points"], 6);
    let b = &r["parameters"]["b"];
    let (bv, bse) = (b["value"].as_f64().unwrap(), b["stderr"].as_f64().unwrap());
    assert!((bv - 0.5).abs() < 3.0 * bse + 0.02, "b = {bv} ± {bse}");
    let a = r["derived"]["a"]["value"].as_f64().unwrap();
    assert!((a / 2000.0 - 1.0).abs() < 0.1, "a = {a}");
    // Three stages: the analysis, the erfc sweep, this power law.
    assert_eq!(r["provenance"]["stages"].as_array().unwrap().len(), 3);
}

#[test]
fn several_inputs_make_a_sweep_table() {
    let dir = tempfile::tempdir().unwrap();
    let mut paths = Vec::new();
    for k in 0..3 {
        let p = dir.path().join(format!("v{k}.parquet"));
        let (t, y) = erfc_series(4_000.0 + 1_000.0 * k as f64, 20 + k);
        write_table(&p, &[("t_us", t), ("vmax_mm_per_us", y)], provenance());
        paths.push(p.to_str().unwrap().to_owned());
    }
    // The third input is broken: a constant series. Its row says so, the
    // others are fitted, and the exit status is 3.
    let bad = dir.path().join("flat.parquet");
    write_table(
        &bad,
        &[
            ("t_us", vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0]),
            ("vmax_mm_per_us", vec![1.0; 6]),
        ],
        provenance(),
    );
    paths.push(bad.to_str().unwrap().to_owned());
    let out = dir.path().join("sweep.parquet");
    let mut args = vec!["erfc"];
    args.extend(paths.iter().map(String::as_str));
    args.extend(["-o", out.to_str().unwrap()]);
    let o = run(&args);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("constant series"), "{}", stderr(&o));
    let reader = TableReader::open(out.to_str().unwrap()).unwrap();
    assert_eq!(reader.num_rows(), 4);
    assert!(reader.metadata().contains_key("chain.fit.inputs"));
    let loaded =
        chain_fit::table::Loaded::read(out.to_str().unwrap(), &["sigma_us", "status"], &[])
            .unwrap();
    let sig = match &loaded.columns["sigma_us"] {
        chain_fit::table::Values::Num(v) => v.clone(),
        _ => panic!("sigma_us is numeric"),
    };
    for (k, s) in sig.iter().take(3).enumerate() {
        let want = 4_000.0 + 1_000.0 * k as f64;
        assert!((s.unwrap() / want - 1.0).abs() < 0.1, "{s:?}");
    }
    assert_eq!(sig[3], None);
    assert_eq!(loaded.columns["status"].text(3).as_deref(), Some("error"));
}

#[test]
fn maxwell_gives_temperature_and_kinetic_comparison() {
    let dir = tempfile::tempdir().unwrap();
    let s = 0.01f64;
    let v: Vec<f64> = (0..61).map(|i| -0.045 + 0.0015 * i as f64).collect();
    let dens: Vec<f64> = v
        .iter()
        .map(|&v| chain_fit::models::maxwell::gaussian(v, 1.0, 0.0, s))
        .collect();
    let n = v.len();
    let input = dir.path().join("vel.parquet");
    write_table(
        &input,
        &[
            ("v_mid_mm_per_us", v),
            ("density_per_mm_per_us", dens),
            ("mass_ref_mg", vec![7.0; n]),
            // 3 grains (the run record): N k_BT/2 = 3·7·1e-4/2.
            ("mean_kinetic_mg_mm2_per_us2", vec![1.05e-3; n]),
        ],
        provenance(),
    );
    let out = dir.path().join("mb.json");
    let o = run(&[
        "maxwell",
        input.to_str().unwrap(),
        "--zero-mean",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r = read_json(&out);
    let kbt = r["derived"]["kbt_mg_mm2_per_us2"]["value"]
        .as_f64()
        .unwrap();
    assert!((kbt / 7e-4 - 1.0).abs() < 1e-8, "{kbt}");
    let ratio = r["derived"]["kinetic_ratio"]["value"].as_f64().unwrap();
    assert!((ratio - 1.0).abs() < 1e-8, "{ratio}");
    assert!(r["parameters"].get("mean").is_none());
}

#[test]
fn line_and_quadratic_through_the_binary() {
    let dir = tempfile::tempdir().unwrap();
    let x: Vec<f64> = (1..=20).map(|i| i as f64).collect();
    let y: Vec<f64> = x
        .iter()
        .map(|x| 5.0 - 0.25 * x + 0.01 * (x * 7.0).sin())
        .collect();
    let input = dir.path().join("xy.parquet");
    write_table(&input, &[("x", x.clone()), ("y", y)], vec![]);
    let o = run(&["line", input.to_str().unwrap(), "--x", "x", "--y", "y"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!((r["parameters"]["slope"]["value"].as_f64().unwrap() + 0.25).abs() < 0.01);
    // No chain.run in the input: provenance.run is null, the stage is there.
    assert!(r["provenance"]["run"].is_null());
    assert_eq!(r["provenance"]["stages"].as_array().unwrap().len(), 1);

    let q: Vec<f64> = x
        .iter()
        .map(|x| {
            let u = x.log10();
            10f64.powf(0.2 - 0.5 * u + 0.8 * u * u)
        })
        .collect();
    let input = dir.path().join("q.parquet");
    write_table(&input, &[("rho_d", x), ("delta", q)], vec![]);
    let o = run(&[
        "quadratic",
        input.to_str().unwrap(),
        "--x",
        "rho_d",
        "--y",
        "delta",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["fit_space"], "log10-log10");
    for (n, want) in [("c0", 0.2), ("c1", -0.5), ("c2", 0.8)] {
        let v = r["parameters"][n]["value"].as_f64().unwrap();
        assert!((v - want).abs() < 1e-8, "{n} = {v}");
    }
    // --curve: the fitted points back in the input's units.
    let curve = dir.path().join("curve.parquet");
    let o = run(&[
        "quadratic",
        input.to_str().unwrap(),
        "--x",
        "rho_d",
        "--y",
        "delta",
        "--curve",
        curve.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let c = chain_fit::table::Loaded::read(
        curve.to_str().unwrap(),
        &["rho_d", "delta", "fitted", "residual"],
        &[],
    )
    .unwrap();
    assert_eq!(c.rows, 20);
    let num = |name: &str| match &c.columns[name] {
        chain_fit::table::Values::Num(v) => v.iter().map(|v| v.unwrap()).collect::<Vec<f64>>(),
        _ => panic!("{name} is numeric"),
    };
    let (cx, cy, cf, cr) = (num("rho_d"), num("delta"), num("fitted"), num("residual"));
    assert_eq!(cx[0], 1.0);
    assert_eq!(cx[19], 20.0);
    for i in 0..20 {
        assert!(
            (cf[i] / cy[i] - 1.0).abs() < 1e-9,
            "{i}: {} vs {}",
            cf[i],
            cy[i]
        );
        assert!(cr[i].abs() < 1e-9);
    }
    assert_eq!(
        c.stages_json().unwrap().last().unwrap()["tool"]["name"],
        "chain-fit"
    );
    // quadratic has no default columns.
    let o = run(&["quadratic", input.to_str().unwrap()]);
    assert_one_line_error(&o, "give --x COL and --y COL");
}

#[test]
fn degenerate_inputs_give_one_error_line() {
    let dir = tempfile::tempdir().unwrap();
    let p = |name: &str| dir.path().join(name);

    // Fewer points than parameters (+1).
    write_table(
        &p("few.parquet"),
        &[
            ("t_us", vec![0.0, 1.0, 2.0]),
            ("vmax_mm_per_us", vec![3.0, 2.0, 1.0]),
        ],
        vec![],
    );
    assert_one_line_error(
        &run(&["erfc", p("few.parquet").to_str().unwrap()]),
        "need at least 5",
    );
    assert_one_line_error(
        &run(&[
            "line",
            p("few.parquet").to_str().unwrap(),
            "--x",
            "t_us",
            "--y",
            "vmax_mm_per_us",
            "--range",
            "1.5:",
        ]),
        "need at least 3",
    );

    // NaN and infinity.
    let t: Vec<f64> = (0..10).map(|i| i as f64).collect();
    let mut y: Vec<f64> = t.iter().map(|t| 10.0 - t).collect();
    y[4] = f64::NAN;
    write_table(
        &p("nan.parquet"),
        &[("t_us", t.clone()), ("vmax_mm_per_us", y.clone())],
        vec![],
    );
    let o = run(&["erfc", p("nan.parquet").to_str().unwrap()]);
    assert_one_line_error(&o, "row 4");
    assert!(stderr(&o).contains("not a finite number"));
    let mut ti = t.clone();
    ti[7] = f64::INFINITY;
    y[4] = 6.0;
    write_table(
        &p("inf.parquet"),
        &[("t_us", ti), ("vmax_mm_per_us", y.clone())],
        vec![],
    );
    let o = run(&[
        "line",
        p("inf.parquet").to_str().unwrap(),
        "--y",
        "vmax_mm_per_us",
    ]);
    assert_one_line_error(&o, "column `t_us`: row 7");
    // A range does not hide a non-finite x.
    let o = run(&[
        "line",
        p("inf.parquet").to_str().unwrap(),
        "--y",
        "vmax_mm_per_us",
        "--range",
        "0:5",
    ]);
    assert_one_line_error(&o, "column `t_us`: row 7");

    // Non-positive values for log-space fits.
    let mut yz = y.clone();
    yz[9] = 0.0;
    write_table(
        &p("zero.parquet"),
        &[("n", t.clone()), ("kappa", yz)],
        vec![],
    );
    let o = run(&[
        "powerlaw",
        p("zero.parquet").to_str().unwrap(),
        "--x",
        "n",
        "--y",
        "kappa",
    ]);
    // x = 0 on row 0 comes first.
    assert_one_line_error(&o, "row 0: value 0 is not positive");
    let x1: Vec<f64> = (1..=10).map(|i| i as f64).collect();
    let mut yneg = y.clone();
    yneg[3] = -1.0;
    write_table(
        &p("neg.parquet"),
        &[("n", x1.clone()), ("kappa", yneg)],
        vec![],
    );
    let o = run(&[
        "quadratic",
        p("neg.parquet").to_str().unwrap(),
        "--x",
        "n",
        "--y",
        "kappa",
    ]);
    assert_one_line_error(&o, "column `kappa`: row 3: value -1 is not positive");

    // A constant series.
    write_table(
        &p("flat.parquet"),
        &[("t_us", t.clone()), ("vmax_mm_per_us", vec![2.5; 10])],
        vec![],
    );
    for model in ["erfc", "line", "powerlaw", "maxwell"] {
        let o = run(&[
            model,
            p("flat.parquet").to_str().unwrap(),
            "--x",
            "t_us",
            "--y",
            "vmax_mm_per_us",
        ]);
        assert!(
            stderr(&o).contains("constant series") || stderr(&o).contains("not positive"),
            "{model}: {}",
            stderr(&o)
        );
        assert_eq!(o.status.code(), Some(1), "{model}");
    }
    // A constant x for a line.
    write_table(
        &p("flatx.parquet"),
        &[("t_us", vec![1.0; 10]), ("vmax_mm_per_us", t.clone())],
        vec![],
    );
    assert_one_line_error(
        &run(&[
            "line",
            p("flatx.parquet").to_str().unwrap(),
            "--y",
            "vmax_mm_per_us",
        ]),
        "only 1 distinct value",
    );

    // A missing column, a range with no points, a bad --range, not Parquet.
    assert_one_line_error(
        &run(&["erfc", p("flat.parquet").to_str().unwrap(), "--y", "nope"]),
        "column `nope`: missing; the file has: t_us, vmax_mm_per_us",
    );
    assert_one_line_error(
        &run(&[
            "erfc",
            p("nan.parquet").to_str().unwrap(),
            "--range",
            "100:200",
        ]),
        "no points with t_us in the range [100:200]",
    );
    assert_one_line_error(
        &run(&["erfc", p("nan.parquet").to_str().unwrap(), "--range", "9:1"]),
        "--range",
    );
    std::fs::write(p("text.parquet"), "not parquet").unwrap();
    assert_one_line_error(
        &run(&["erfc", p("text.parquet").to_str().unwrap()]),
        "not a readable Parquet file",
    );
    assert_one_line_error(
        &run(&["erfc", p("missing.parquet").to_str().unwrap()]),
        "missing.parquet",
    );
    // No output file is left behind by a failed fit.
    let out = p("never.json");
    let o = run(&[
        "erfc",
        p("few.parquet").to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(!out.exists());
}

#[test]
fn non_convergence_is_reported_in_status_and_exit_code() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("vmax.parquet");
    let (t, y) = erfc_series(6_000.0, 3);
    write_table(&input, &[("t_us", t), ("vmax_mm_per_us", y)], vec![]);
    let out = dir.path().join("fit.json");
    let o = run(&[
        "erfc",
        input.to_str().unwrap(),
        "--max-iters",
        "1",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let err = stderr(&o);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("did not converge"), "{err}");
    let r = read_json(&out);
    assert_eq!(r["solver"]["converged"], false);
    assert_eq!(r["solver"]["status"], "not-converged");
    assert_eq!(
        r["solver"]["termination"],
        "Maximum number of iterations reached"
    );
    assert!(!r["warnings"].as_array().unwrap().is_empty());
}

#[test]
fn help_has_worked_examples() {
    let o = run(&["--help"]);
    assert!(o.status.success());
    let h = String::from_utf8_lossy(&o.stdout);
    for s in [
        "Examples:",
        "chain-analyze vmax - -o - | chain-fit erfc -",
        "--envelope",
        "--group-by",
        "Exit status",
    ] {
        assert!(h.contains(s), "help lacks `{s}`");
    }
    let o = run(&["nosuchmodel", "x"]);
    assert_eq!(o.status.code(), Some(2));
}

// ---------------------------------------------------------------------
// End to end: chain-sim → chain-analyze vmax → chain-fit erfc.

/// `target/<profile>/NAME`, built with cargo (same profile) if missing.
fn sibling_binary(name: &str, package: &str) -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    // target/<profile>/deps/cli-HASH → target/<profile>
    let dir = exe.parent().and_then(Path::parent).unwrap().to_path_buf();
    let path = dir.join(name);
    if !path.exists() {
        let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
        cmd.args(["build", "-p", package, "--bin", name]);
        if dir.file_name().is_some_and(|p| p == "release") {
            cmd.arg("--release");
        }
        let status = cmd.status().expect("runs cargo build");
        assert!(status.success(), "cargo build -p {package} failed");
    }
    assert!(path.exists(), "{} missing after the build", path.display());
    path
}

fn config(walls: &str) -> String {
    format!(
        r#"{{"grains":[{{"count":38,"radius_mm":6.0,"material":"stainless-steel"}}],"walls":{walls},"kicks":[{{"grain":1,"v_mm_per_us":9.899e-5}}],"dt_us":"auto","t_end_us":60000.0,"sample_every_us":10.0}}"#
    )
}

/// Pipes the three stages through a shell, as a user would.
fn pipeline(dir: &Path, name: &str, walls: &str, extra: &str) -> Value {
    let sim = sibling_binary("chain-sim", "chain-sim");
    let analyze = sibling_binary("chain-analyze", "chain-analyze");
    let cfg = dir.join(format!("{name}.json"));
    std::fs::write(&cfg, config(walls)).unwrap();
    let out = dir.join(format!("{name}-fit.json"));
    let script = format!(
        "set -o pipefail; '{}' run '{}' -o - 2>/dev/null | '{}' vmax - -o - | '{}' erfc - {extra} -o '{}'",
        sim.display(),
        cfg.display(),
        analyze.display(),
        bin(),
        out.display()
    );
    let o = Command::new("bash").args(["-c", &script]).output().unwrap();
    assert!(o.status.success(), "pipeline failed: {}", stderr(&o));
    read_json(&out)
}

fn param(r: &Value, name: &str) -> (f64, f64) {
    (
        r["parameters"][name]["value"].as_f64().unwrap(),
        r["parameters"][name]["stderr"].as_f64().unwrap(),
    )
}

#[test]
fn end_to_end_steel_chain_with_steel_and_soft_walls() {
    let dir = tempfile::tempdir().unwrap();
    let steel = pipeline(
        dir.path(),
        "steel",
        r#"{"left":{"material":"stainless-steel"},"right":{"material":"stainless-steel"}}"#,
        "",
    );
    let soft = pipeline(
        dir.path(),
        "dw19",
        r#"{"left":{"d_w":19.0},"right":{"d_w":19.0}}"#,
        "",
    );
    let soft_env = pipeline(
        dir.path(),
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
    let sim = sibling_binary("chain-sim", "chain-sim");
    let analyze = sibling_binary("chain-analyze", "chain-analyze");
    let traj = dir.path().join("steel.parquet");
    let o = Command::new(&sim)
        .args(["run", dir.path().join("steel.json").to_str().unwrap(), "-o"])
        .arg(&traj)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    for analysis in ["impulse", "velocities"] {
        let o = Command::new(&analyze)
            .arg(analysis)
            .arg(&traj)
            .arg("-o")
            .arg(dir.path().join(format!("{analysis}.parquet")))
            .output()
            .unwrap();
        assert!(o.status.success(), "{analysis}: {}", stderr(&o));
    }
    let imp = dir.path().join("impulse.parquet");
    let reader = TableReader::open(imp.to_str().unwrap()).unwrap();
    let result: Value = serde_json::from_str(&reader.metadata()["chain.analyze.result"]).unwrap();
    let want = result["impulse_slope_left_mg_mm_per_us2"].as_f64().unwrap();
    let from = result["from_us"].as_f64().unwrap();
    let o = run(&[
        "line",
        imp.to_str().unwrap(),
        "--range",
        &format!("{from}:"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let line: Value = serde_json::from_slice(&o.stdout).unwrap();
    let slope = line["parameters"]["slope"]["value"].as_f64().unwrap();
    println!("impulse slope {slope:.9e} (chain-analyze {want:.9e})");
    assert!((slope / want - 1.0).abs() < 1e-8, "{slope} vs {want}");
    let vel = dir.path().join("velocities.parquet");
    let o = run(&["maxwell", vel.to_str().unwrap(), "--zero-mean"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mb: Value = serde_json::from_slice(&o.stdout).unwrap();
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
