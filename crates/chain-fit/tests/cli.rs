//! The `chain-fit` binary: results, provenance, sweeps, degenerate inputs
//! (one clear error line, non-zero exit, never a panic), non-convergence
//! (exit 3).

mod common;

use std::process::Stdio;

use chain_io::{NullPolicy, RunRecord, TableReader, Values};
use chain_testkit::{Tool, WorkDir};
use common::{columns, erfc_series, fails, provenance, read_json, run, write_table};
use serde_json::Value;

#[test]
fn erfc_result_json_has_parameters_statistics_and_provenance() {
    let dir = WorkDir::new();
    let input = dir.path("vmax.parquet");
    let (t, y) = erfc_series(6_000.0, 1);
    write_table(&input, &[("t_us", t), ("vmax_mm_per_us", y)], provenance());
    let out = dir.path("fit.json");
    run(&["erfc", input.to_str().unwrap(), "-o", out.to_str().unwrap()]).ok();
    let r = read_json(&out);
    assert_eq!(r["schema"], "chain-fit/2");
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
        // One series: the honest error is the classical one, and says so.
        assert_eq!(p[name]["stderr_kind"], "classical", "{name}");
        assert_eq!(p[name]["stderr_classical"].as_f64(), Some(se), "{name}");
        assert!(p[name].get("stderr_members").is_none(), "{name}");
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
    assert_eq!(r["solver"]["converged"], true);
    // chain-fit/2 keeps one of each repeated pair.
    for gone in ["status", "total_iterations", "total_evaluations"] {
        assert!(r["solver"].get(gone).is_none(), "{gone}");
    }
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
    let dir = WorkDir::new();
    let input = dir.path("vmax.parquet");
    let (t, y) = erfc_series(6_000.0, 2);
    write_table(&input, &[("t_us", t), ("vmax_mm_per_us", y)], provenance());
    let child = Tool::Fit
        .command()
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
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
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
    let dir = WorkDir::new();
    let (mut tt, mut yy, mut kk) = (Vec::new(), Vec::new(), Vec::new());
    for k in 1..=6 {
        let (t, y) = erfc_series(2_000.0 * (k as f64).sqrt(), 10 + k);
        kk.extend(std::iter::repeat_n(k as f64, t.len()));
        tt.extend(t);
        yy.extend(y);
    }
    let input = dir.path("all.parquet");
    write_table(
        &input,
        &[("k", kk), ("t_us", tt), ("vmax_mm_per_us", yy)],
        provenance(),
    );
    let sweep = dir.path("sweep.parquet");
    run(&[
        "erfc",
        input.to_str().unwrap(),
        "--group-by",
        "k",
        "-o",
        sweep.to_str().unwrap(),
    ])
    .ok();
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
    let out = dir.path("pl.json");
    run(&[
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
    ])
    .ok();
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
    let dir = WorkDir::new();
    let mut paths = Vec::new();
    for k in 0..3 {
        let p = dir.path(&format!("v{k}.parquet"));
        let (t, y) = erfc_series(4_000.0 + 1_000.0 * k as f64, 20 + k);
        write_table(&p, &[("t_us", t), ("vmax_mm_per_us", y)], provenance());
        paths.push(p.to_str().unwrap().to_owned());
    }
    // The third input is broken: a constant series. Its row says so, the
    // others are fitted, and the exit status is 3.
    let bad = dir.path("flat.parquet");
    write_table(
        &bad,
        &[
            ("t_us", vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0]),
            ("vmax_mm_per_us", vec![1.0; 6]),
        ],
        provenance(),
    );
    paths.push(bad.to_str().unwrap().to_owned());
    let out = dir.path("sweep.parquet");
    let mut args = vec!["erfc"];
    args.extend(paths.iter().map(String::as_str));
    args.extend(["-o", out.to_str().unwrap()]);
    let o = run(&args);
    assert_eq!(o.code(), Some(3), "{}", o.stderr());
    assert!(o.stderr().contains("constant series"), "{}", o.stderr());
    let reader = TableReader::open(out.to_str().unwrap()).unwrap();
    assert_eq!(reader.num_rows(), 4);
    assert!(reader.metadata().contains_key("chain.fit.inputs"));
    let loaded = reader.load(&["sigma_us", "status"], &[]).unwrap();
    let sig = match loaded.column("sigma_us") {
        Some(Values::Num(v)) => v.clone(),
        other => panic!("sigma_us is numeric: {other:?}"),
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
    let dir = WorkDir::new();
    let s = 0.01f64;
    let v: Vec<f64> = (0..61).map(|i| -0.045 + 0.0015 * i as f64).collect();
    let dens: Vec<f64> = v
        .iter()
        .map(|&v| chain_fit::models::maxwell::gaussian(v, 1.0, 0.0, s))
        .collect();
    let n = v.len();
    let input = dir.path("vel.parquet");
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
    let out = dir.path("mb.json");
    run(&[
        "maxwell",
        input.to_str().unwrap(),
        "--zero-mean",
        "-o",
        out.to_str().unwrap(),
    ])
    .ok();
    let r = read_json(&out);
    let kbt = r["derived"]["kbt_mg_mm2_per_us2"]["value"]
        .as_f64()
        .unwrap();
    assert!((kbt / 7e-4 - 1.0).abs() < 1e-8, "{kbt}");
    let ratio = r["derived"]["kinetic_ratio"]["value"].as_f64().unwrap();
    assert!((ratio - 1.0).abs() < 1e-8, "{ratio}");
    assert!(r["parameters"].get("mean").is_none());
}

/// A mass, mean kinetic energy or grain count that is not a positive
/// number (from the command line or the input's columns) is refused with
/// one line; nothing is written, and no result carries k_BT = null.
#[test]
fn maxwell_refuses_non_finite_and_non_positive_parameters() {
    let dir = WorkDir::new();
    let s = 0.01f64;
    let v: Vec<f64> = (0..61).map(|i| -0.045 + 0.0015 * i as f64).collect();
    let dens: Vec<f64> = v
        .iter()
        .map(|&v| chain_fit::models::maxwell::gaussian(v, 1.0, 0.0, s))
        .collect();
    let n = v.len();
    let input = dir.path("vel.parquet");
    write_table(
        &input,
        &[
            ("v_mid_mm_per_us", v.clone()),
            ("density_per_mm_per_us", dens.clone()),
        ],
        provenance(),
    );
    let out = dir.path("mb.json");
    let (i, o) = (input.to_str().unwrap(), out.to_str().unwrap());
    for (flag, value) in [
        ("--mass-mg", "nan"),
        ("--mass-mg", "inf"),
        ("--mass-mg", "0"),
        ("--mass-mg", "-7"),
        ("--mean-kinetic", "NaN"),
        ("--mean-kinetic", "-1e-3"),
        ("--grains", "0"),
    ] {
        let ran = run(&["maxwell", i, flag, value, "-o", o]);
        ran.fails_with(2);
        ran.one_line_error(Tool::Fit, &[flag]);
        assert!(!out.exists(), "{flag} {value}: a result was written");
    }
    // A derived value that overflows: k_BT = m s² = 1e308 × 10² is inf,
    // a failed fit (once written with k_BT null and exit 0).
    let wide = dir.path("wide.parquet");
    let vw: Vec<f64> = v.iter().map(|v| v * 1000.0).collect();
    let dw: Vec<f64> = vw
        .iter()
        .map(|&v| chain_fit::models::maxwell::gaussian(v, 1.0, 0.0, 10.0))
        .collect();
    write_table(
        &wide,
        &[("v_mid_mm_per_us", vw), ("density_per_mm_per_us", dw)],
        provenance(),
    );
    let ran = run(&[
        "maxwell",
        wide.to_str().unwrap(),
        "--zero-mean",
        "--mass-mg",
        "1e308",
        "-o",
        o,
    ]);
    ran.fails_with(1);
    ran.one_line_error(Tool::Fit, &["wide.parquet", "kbt_mg_mm2_per_us2 is inf"]);
    assert!(!out.exists());
    // The library refuses the options as the command line does.
    for options in [
        chain_fit::models::MaxwellOptions {
            mass_mg: Some(f64::NAN),
            ..Default::default()
        },
        chain_fit::models::MaxwellOptions {
            mean_kinetic: Some(-1.0),
            ..Default::default()
        },
        chain_fit::models::MaxwellOptions {
            grains: Some(0),
            ..Default::default()
        },
    ] {
        let job = chain_fit::FitJob::new(
            chain_fit::models::ModelChoice::Maxwell(options),
            vec![i.to_owned()],
            o,
        );
        let err = job.run().unwrap_err();
        assert!(matches!(err, chain_fit::Error::Usage(_)), "{err}");
        assert!(!out.exists());
    }
    // The same from the input's columns: bad input, exit 1.
    for (column, value, why) in [
        ("mass_ref_mg", f64::NAN, "not a finite number"),
        ("mass_ref_mg", -7.0, "expected a positive number"),
        (
            "mean_kinetic_mg_mm2_per_us2",
            0.0,
            "expected a positive number",
        ),
    ] {
        let bad = dir.path("bad-vel.parquet");
        write_table(
            &bad,
            &[
                ("v_mid_mm_per_us", v.clone()),
                ("density_per_mm_per_us", dens.clone()),
                (column, vec![value; n]),
            ],
            provenance(),
        );
        let ran = run(&["maxwell", bad.to_str().unwrap(), "-o", o]);
        ran.fails_with(1);
        ran.one_line_error(Tool::Fit, &["bad-vel.parquet", why]);
        assert!(!out.exists(), "{column} = {value}: a result was written");
    }
}

#[test]
fn line_and_quadratic_through_the_binary() {
    let dir = WorkDir::new();
    let x: Vec<f64> = (1..=20).map(|i| i as f64).collect();
    let y: Vec<f64> = x
        .iter()
        .map(|x| 5.0 - 0.25 * x + 0.01 * (x * 7.0).sin())
        .collect();
    let input = dir.path("xy.parquet");
    write_table(&input, &[("x", x.clone()), ("y", y)], vec![]);
    let o = run(&["line", input.to_str().unwrap(), "--x", "x", "--y", "y"]).ok();
    let r: Value = serde_json::from_str(&o.stdout()).unwrap();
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
    let input = dir.path("q.parquet");
    write_table(&input, &[("rho_d", x), ("delta", q)], vec![]);
    let o = run(&[
        "quadratic",
        input.to_str().unwrap(),
        "--x",
        "rho_d",
        "--y",
        "delta",
    ])
    .ok();
    let r: Value = serde_json::from_str(&o.stdout()).unwrap();
    assert_eq!(r["fit_space"], "log10-log10");
    for (n, want) in [("c0", 0.2), ("c1", -0.5), ("c2", 0.8)] {
        let v = r["parameters"][n]["value"].as_f64().unwrap();
        assert!((v - want).abs() < 1e-8, "{n} = {v}");
    }
    // --curve: the fitted points back in the input's units.
    let curve = dir.path("curve.parquet");
    run(&[
        "quadratic",
        input.to_str().unwrap(),
        "--x",
        "rho_d",
        "--y",
        "delta",
        "--curve",
        curve.to_str().unwrap(),
    ])
    .ok();
    let reader = TableReader::open(curve.to_str().unwrap()).unwrap();
    let stages = reader.stages().unwrap();
    let c = reader
        .read_f64(
            &["rho_d", "delta", "fitted", "residual"],
            NullPolicy::Refuse,
        )
        .unwrap();
    assert_eq!(c[0].len(), 20);
    let (cx, cy, cf, cr) = (&c[0], &c[1], &c[2], &c[3]);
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
    assert_eq!(stages.last().unwrap().tool.name, "chain-fit");
    // quadratic has no default columns: --x and --y are required (a
    // command-line mistake, exit 2, one line naming both).
    let o = run(&["quadratic", input.to_str().unwrap()]);
    assert_eq!(o.code(), Some(2), "{}", o.stderr());
    o.one_line_error(Tool::Fit, &["required", "--x <COL>", "--y <COL>"]);
}

#[test]
fn degenerate_inputs_give_one_error_line() {
    let dir = WorkDir::new();
    let p = |name: &str| dir.path(name);

    // Fewer points than parameters (+1).
    write_table(
        &p("few.parquet"),
        &[
            ("t_us", vec![0.0, 1.0, 2.0]),
            ("vmax_mm_per_us", vec![3.0, 2.0, 1.0]),
        ],
        vec![],
    );
    fails(
        &run(&["erfc", p("few.parquet").to_str().unwrap()]),
        &["need at least 5"],
    );
    fails(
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
        &["need at least 3"],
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
    fails(&o, &["row 4"]);
    assert!(o.stderr().contains("not a finite number"));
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
    fails(&o, &["column `t_us`: row 7"]);
    // A range does not hide a non-finite x.
    let o = run(&[
        "line",
        p("inf.parquet").to_str().unwrap(),
        "--y",
        "vmax_mm_per_us",
        "--range",
        "0:5",
    ]);
    fails(&o, &["column `t_us`: row 7"]);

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
    fails(&o, &["row 0: value 0 is not positive"]);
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
    fails(&o, &["column `kappa`: row 3: value -1 is not positive"]);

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
            o.stderr().contains("constant series") || o.stderr().contains("not positive"),
            "{model}: {}",
            o.stderr()
        );
        assert_eq!(o.code(), Some(1), "{model}");
    }
    // A constant x for a line.
    write_table(
        &p("flatx.parquet"),
        &[("t_us", vec![1.0; 10]), ("vmax_mm_per_us", t.clone())],
        vec![],
    );
    fails(
        &run(&[
            "line",
            p("flatx.parquet").to_str().unwrap(),
            "--y",
            "vmax_mm_per_us",
        ]),
        &["only 1 distinct value"],
    );

    // A missing column, a range with no points, a bad --range, not Parquet.
    fails(
        &run(&["erfc", p("flat.parquet").to_str().unwrap(), "--y", "nope"]),
        &[
            "flat.parquet: column `nope`: missing",
            "the file has: t_us, vmax_mm_per_us",
        ],
    );
    fails(
        &run(&[
            "erfc",
            p("flat.parquet").to_str().unwrap(),
            "--range",
            "100:200",
        ]),
        &["no points with t_us in the range [100:200]"],
    );
    fails(
        &run(&[
            "erfc",
            p("flat.parquet").to_str().unwrap(),
            "--range",
            "9:1",
        ]),
        &["--range"],
    );
    std::fs::write(p("text.parquet"), "not parquet").unwrap();
    fails(
        &run(&["erfc", p("text.parquet").to_str().unwrap()]),
        &["not a readable Parquet file"],
    );
    fails(
        &run(&["erfc", p("missing.parquet").to_str().unwrap()]),
        &["missing.parquet"],
    );
    // No output file is left behind by a failed fit.
    let out = p("never.json");
    let o = run(&[
        "erfc",
        p("few.parquet").to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.code(), Some(1));
    assert!(!out.exists());
}

#[test]
fn non_convergence_is_reported_in_status_and_exit_code() {
    let dir = WorkDir::new();
    let input = dir.path("vmax.parquet");
    let (t, y) = erfc_series(6_000.0, 3);
    write_table(&input, &[("t_us", t), ("vmax_mm_per_us", y)], vec![]);
    let out = dir.path("fit.json");
    let o = run(&[
        "erfc",
        input.to_str().unwrap(),
        "--max-iters",
        "1",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.code(), Some(3), "{}", o.stderr());
    let err = o.stderr();
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("did not converge"), "{err}");
    let r = read_json(&out);
    assert_eq!(r["solver"]["converged"], false);
    assert_eq!(
        r["solver"]["termination"],
        "Maximum number of iterations reached"
    );
    assert!(!r["warnings"].as_array().unwrap().is_empty());
}

/// The sweep's run columns come from the typed run record: ρD_w is that of
/// the right wall (grain N's density), as the value spec `rho-dw`.
#[test]
fn sweep_run_columns_come_from_the_run_record() {
    let dir = WorkDir::new();
    let mut record = RunRecord::synthetic(&[7.0, 7.0, 7.0], &[1.0, 2.0, 2.0, 1.0], 10.0);
    for (k, d) in [0.5, 0.25, 0.25, 2.0].into_iter().enumerate() {
        record.contacts[k].d_mm_us2_per_mg = Some(d);
    }
    for (g, rho) in [3.0, 5.0, 11.0].into_iter().enumerate() {
        record.grains[g].material.density_mg_per_mm3 = rho;
    }
    let input = dir.path("vmax.parquet");
    let (t, y) = erfc_series(6_000.0, 6);
    write_table(
        &input,
        &[("t_us", t), ("vmax_mm_per_us", y)],
        vec![record.to_metadata()],
    );
    let out = dir.path("sweep.parquet");
    run(&[
        "erfc",
        input.to_str().unwrap(),
        "--sweep",
        "-o",
        out.to_str().unwrap(),
    ])
    .ok();
    use chain_fit::sweep::col;
    let c = columns(
        &out,
        &[
            col::density_mg_per_mm3,
            col::d_g_mm_us2_per_mg,
            col::d_w_left_mm_us2_per_mg,
            col::d_w_right_mm_us2_per_mg,
            col::rho_d_g_us2_per_mm2,
            col::rho_d_w_us2_per_mm2,
            col::grain_count,
        ],
    );
    let got: Vec<f64> = c.iter().map(|v| v[0]).collect();
    // grain 1's density; D_g; D_w left and right; ρ_1·D_g; ρ_N·D_w,right; N.
    assert_eq!(got, vec![3.0, 0.25, 0.5, 2.0, 0.75, 22.0, 3.0]);
    // The same ρD_w as `chain-fit collect --x rho-dw` (chain_io::pick).
    let table = dir.path("points.parquet");
    Tool::Fit
        .run(&[
            "collect",
            "--y",
            "n",
            input.to_str().unwrap(),
            "-o",
            table.to_str().unwrap(),
        ])
        .ok();
    assert_eq!(columns(&table, &["x"])[0], vec![22.0]);
    // A synthetic record has no material: the ρ columns are null.
    let bare = dir.path("bare.parquet");
    let (t, y) = erfc_series(6_000.0, 7);
    write_table(&bare, &[("t_us", t), ("vmax_mm_per_us", y)], provenance());
    run(&[
        "erfc",
        bare.to_str().unwrap(),
        "--sweep",
        "-o",
        out.to_str().unwrap(),
    ])
    .ok();
    let c = columns(&out, &[col::density_mg_per_mm3, col::rho_d_w_us2_per_mm2]);
    assert!(c[0][0].is_nan() && c[1][0].is_nan(), "{c:?}");
}
