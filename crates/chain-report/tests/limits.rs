//! Values at the edge of what a figure can show: ±inf, NaN, 1e308 in a
//! table, a fit result or an axis range. Each hangs plotters' key points
//! unless refused first; each is one error line naming the
//! file, the column and the row (or the option), exit 1 (2 for the command
//! line), and nothing is written. Every run has a deadline.

mod common;

use chain_testkit::{Tool, WorkDir};
use common::*;
use serde_json::Value;

/// Seconds a figure of these small inputs may take (they take < 1 s).
const DEADLINE: u64 = 60;

/// A fluctuation-like table (t_end_us, kappa) with `kappa[bad] = v`.
fn kappa_table(dir: &WorkDir, name: &str, bad: usize, column: &str, v: f64) -> std::path::PathBuf {
    let p = dir.path(name);
    let mut t: Vec<f64> = (1..=20).map(|m| f64::from(m) * 100.0).collect();
    let mut k: Vec<f64> = t.iter().map(|t| 0.15 + 300.0 / t).collect();
    match column {
        "t_end_us" => t[bad] = v,
        _ => k[bad] = v,
    }
    chain_testkit::synthetic::write_f64_table(
        &p,
        &[("t_end_us", t), ("kappa", k)],
        metadata(&run_record("steel-dw19", 38, 19.0), None),
    );
    p
}

/// A ke-density-like table (t_us, grain, ke_norm) of 4 grains × 30 samples
/// with one cell of `column` set to `v`.
fn ke_table(dir: &WorkDir, name: &str, column: &str, v: f64) -> std::path::PathBuf {
    let p = dir.path(name);
    let (mut t, mut g, mut ke) = (Vec::new(), Vec::new(), Vec::new());
    for s in 0..30 {
        for i in 1..=4 {
            t.push(f64::from(s) * 2.0);
            g.push(f64::from(i));
            ke.push(0.5 * (-(f64::from(i) - f64::from(s % 4) - 1.0).powi(2)).exp() + 1e-7);
        }
    }
    let row = 57;
    match column {
        "t_us" => t[row] = v,
        "grain" => g[row] = v,
        _ => ke[row] = v,
    }
    chain_testkit::synthetic::write_f64_table(
        &p,
        &[("t_us", t), ("grain", g), ("ke_norm", ke)],
        metadata(&run_record("steel-dw19", 4, 19.0), None),
    );
    p
}

#[track_caller]
fn refused(dir: &WorkDir, args: &[&str], code: i32, needles: &[&str]) -> String {
    let ran = run_timeout(Tool::Report, args, DEADLINE);
    let line = ran.one_line_error(Tool::Report, needles);
    assert_eq!(ran.code(), Some(code), "{line}");
    assert!(line.len() < 400, "a short line: {line}");
    assert!(!line.contains("Some("), "{line}");
    assert!(litter(dir.root(), "fig").is_empty(), "{:?}", dir.files());
    line
}

#[test]
fn non_finite_table_values_are_errors_naming_column_and_row() {
    let dir = WorkDir::new();
    let out = dir.str("fig");
    for (column, v, shown) in [
        ("kappa", f64::INFINITY, "inf"),
        ("kappa", f64::NEG_INFINITY, "-inf"),
        ("kappa", f64::NAN, "NaN"),
        ("t_end_us", f64::INFINITY, "inf"),
        ("kappa", 1e308, "1e308"),
    ] {
        let p = kappa_table(&dir, "fl.parquet", 7, column, v);
        refused(
            &dir,
            &["kappa", "-o", &out, s(&p)],
            1,
            &["fl.parquet", &format!("column `{column}`"), "row 7", shown],
        );
        // series (linear axes) the same.
        refused(
            &dir,
            &[
                "series",
                "--x-col",
                "t_end_us",
                "--y-col",
                "kappa",
                "-o",
                &out,
                s(&p),
            ],
            1,
            &["fl.parquet", "row 7"],
        );
    }
    for (column, v) in [
        ("t_us", f64::INFINITY),
        ("t_us", f64::NAN),
        ("t_us", -1e308),
        ("grain", f64::INFINITY),
        ("grain", 2.5),
        ("ke_norm", f64::INFINITY),
        ("ke_norm", f64::NAN),
    ] {
        let p = ke_table(&dir, "ke.parquet", column, v);
        refused(
            &dir,
            &["heatmap", "-o", &out, s(&p)],
            1,
            &["ke.parquet", &format!("column `{column}`"), "row 57"],
        );
    }
}

#[test]
fn axis_ranges_and_colour_ranges_are_checked() {
    let dir = WorkDir::new();
    let out = dir.str("fig");
    let fl = kappa_table(&dir, "fl.parquet", 0, "kappa", 1.0);
    let v = dir.path("vmax.parquet");
    vmax_table(&v, "steel-dw19", 19.0, 20_000.0, 5_000.0, 200);
    for (opt, range) in [
        ("--y-range", "0:inf"),
        ("--y-range", "-inf:1"),
        ("--x-range", "0:1e308"),
        ("--y-range", "1:1.0000000000000002"),
    ] {
        refused(
            &dir,
            &["series", "-o", &out, s(&v), opt, range],
            2,
            &[opt, "(see chain-report --help)"],
        );
    }
    // A log axis needs LO > 0 and at most 300 decades.
    refused(
        &dir,
        &["kappa", "-o", &out, s(&fl), "--x-range", "0:10"],
        2,
        &["--x-range", "log"],
    );
    refused(
        &dir,
        &["kappa", "-o", &out, s(&fl), "--y-range", "1e-200:1e200"],
        2,
        &["--y-range", "decades"],
    );
    let ke = ke_table(&dir, "ke.parquet", "ke_norm", 0.25);
    for args in [
        &["--t-max-us", "inf"][..],
        &["--t-min-us", "-1e308"],
        &["--t-min-us", "50", "--t-max-us", "10"],
        &["--vmax", "inf"],
        &["--vmin", "0"],
        &["--decades", "inf"],
        &["--decades", "NaN"],
        &["--panel-width", "100000", "--panel-height", "100000"],
    ] {
        let mut a = vec!["heatmap", "-o", &out, s(&ke)];
        a.extend_from_slice(args);
        refused(&dir, &a, 2, &[args[args.len() - 2]]);
    }
    // The same table draws with sane options.
    run_timeout(
        Tool::Report,
        &[
            "heatmap",
            "-o",
            &dir.str("drawn"),
            s(&ke),
            "--t-max-us",
            "40",
        ],
        DEADLINE,
    )
    .ok();
}

#[test]
fn fit_results_beyond_what_a_figure_shows_are_errors() {
    let dir = WorkDir::new();
    let out = dir.str("fig");
    let v = dir.path("vmax.parquet");
    vmax_table(&v, "steel-dw19", 19.0, 20_000.0, 5_000.0, 400);
    let good = dir.path("erfc.json");
    fit("erfc", &v, &[], &good);
    let edit = |name: &str, pointer: &str, value: f64| {
        let mut doc: Value =
            serde_json::from_str(&std::fs::read_to_string(&good).unwrap()).unwrap();
        *doc.pointer_mut(pointer).unwrap() = serde_json::json!(value);
        dir.write(name, &serde_json::to_string_pretty(&doc).unwrap())
    };
    // σ = 1e308 as a point of a scatter: its spec names it.
    let huge = edit("huge.json", "/parameters/sigma_us/value", 1e308);
    refused(
        &dir,
        &[
            "scatter",
            "y:/parameters/sigma_us/value",
            s(&huge),
            "-o",
            &out,
        ],
        1,
        &["huge.json", "/parameters/sigma_us/value", "1e308", "1e300"],
    );
    // … and as a fit drawn over a panel (a curve beyond 1e300 is left out,
    // the panel still draws from the data).
    run_timeout(
        Tool::Report,
        &[
            "series",
            s(&v),
            &format!("fit:{}", s(&huge)),
            "-o",
            &dir.str("drawn"),
        ],
        DEADLINE,
    )
    .ok();
    // A fitted x range beyond what an axis shows names the fit file.
    let wide = edit("wide.json", "/range/x_last", 1e308);
    refused(
        &dir,
        &["series", s(&v), &format!("fit:{}", s(&wide)), "-o", &out],
        1,
        &["wide.json", "x_last", "1e308"],
    );
    // Two points 500 decades apart: a log axis shows at most 300.
    let tiny = edit("tiny.json", "/parameters/sigma_us/value", 1e-250);
    let big = edit("big.json", "/parameters/sigma_us/value", 1e250);
    refused(
        &dir,
        &[
            "scatter",
            "y:/parameters/sigma_us/value",
            s(&tiny),
            s(&big),
            "-o",
            &out,
        ],
        1,
        &["y axis", "decades", "--y-range"],
    );
    // Slopes must be numbers.
    for bad in ["slope:inf", "slope:NaN"] {
        refused(
            &dir,
            &[
                "scatter",
                "y:/parameters/sigma_us/value",
                s(&good),
                bad,
                "-o",
                &out,
            ],
            2,
            &["slope:NUMBER"],
        );
    }
}

#[test]
fn negative_option_values_are_values() {
    let dir = WorkDir::new();
    let v = dir.path("vmax.parquet");
    vmax_table(&v, "steel-dw19", 19.0, 20_000.0, 5_000.0, 200);
    run_timeout(
        Tool::Report,
        &[
            "series",
            s(&v),
            "--y-range",
            "-1e-4:2e-4",
            "-o",
            &dir.str("drawn"),
        ],
        DEADLINE,
    )
    .ok();
    let ke = ke_table(&dir, "ke.parquet", "ke_norm", 0.25);
    let out = dir.str("fig");
    refused(
        &dir,
        &["heatmap", s(&ke), "--vmin", "-1", "-o", &out],
        2,
        &["--vmin -1", "> 0"],
    );
    refused(
        &dir,
        &["heatmap", s(&ke), "--t-max-us", "-5", "-o", &out],
        1,
        &["no rows"],
    );
}

/// docs/report.md states the limits the code applies.
#[test]
fn the_documented_limits_are_the_code_s() {
    use chain_report::draw::limits::*;
    let doc = std::fs::read_to_string(chain_testkit::repo_root().join("docs/report.md")).unwrap();
    let section = doc
        .split("## What a figure can show")
        .nth(1)
        .and_then(|s| s.split("\n## ").next())
        .expect("docs/report.md: `## What a figure can show`");
    let show = |v: f64| format!("{v:e}");
    for (what, v) in [
        ("MAX_VALUE", MAX_VALUE),
        ("MIN_LOG_VALUE", MIN_LOG_VALUE),
        ("MIN_REL_SPAN", MIN_REL_SPAN),
        ("MAX_AXIS", MAX_AXIS),
        ("MIN_LOG_AXIS", MIN_LOG_AXIS),
    ] {
        assert!(
            section.contains(&show(v)),
            "{what} = {} is not in the section",
            show(v)
        );
    }
    assert!(section.contains(&format!("at most {MAX_DECADES} decades")));
    assert_eq!(chain_report::figure::MAX_PIXELS, 64 << 20);
    assert!(section.contains("64 M pixels"));
    assert_eq!(chain_report::MAX_JSON_BYTES, 64 << 20);
    assert!(section.contains("64 MiB"));
}
