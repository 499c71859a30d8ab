//! End-to-end tests of the `chain-report` binary on small synthetic tables:
//! every plot kind, the page, `collect`, and bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Arc;

use arrow_array::{ArrayRef, Float64Array, RecordBatch, UInt32Array, UInt64Array};
use arrow_schema::{DataType, Field, Schema};
use chain_io::{OutputTarget, RunRecord, TableWriter, writer_properties};
use serde_json::json;

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_chain-report")
}

fn run(args: &[&str]) -> Output {
    Command::new(bin()).args(args).output().expect("runs")
}

fn ok(args: &[&str]) -> Output {
    let out = run(args);
    assert!(
        out.status.success(),
        "chain-report {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// A run record for `n` grains of 7.82 mg/mm³ with grain–grain D = 0.0071
/// and wall D_w = `dw`.
fn run_record(name: &str, n: usize, dw: f64) -> RunRecord {
    let mut r = RunRecord::synthetic(&vec![1.0; n], &vec![1.0; n + 1], 1.0);
    r.name = Some(name.to_owned());
    for g in &mut r.grains {
        g.material.name = Some("stainless-steel".into());
        g.material.density_mg_per_mm3 = 7.82;
    }
    let last = r.contacts.len() - 1;
    for (k, c) in r.contacts.iter_mut().enumerate() {
        c.d_mm_us2_per_mg = Some(if k == 0 || k == last { dw } else { 0.0071 });
    }
    r
}

/// Writes a table of f64/u32/u64 columns with `chain.run` and optional
/// `chain.analyze.result` metadata.
fn write_table(
    path: &Path,
    cols: Vec<(&str, ArrayRef)>,
    run: &RunRecord,
    result: Option<serde_json::Value>,
) {
    let schema = Arc::new(Schema::new(
        cols.iter()
            .map(|(n, a)| Field::new(*n, a.data_type().clone(), a.null_count() > 0))
            .collect::<Vec<_>>(),
    ));
    let batch =
        RecordBatch::try_new(schema.clone(), cols.into_iter().map(|(_, a)| a).collect()).unwrap();
    let mut w = TableWriter::create(
        &OutputTarget::File(path.into()),
        schema,
        writer_properties(1 << 16),
    )
    .unwrap();
    w.write(&batch).unwrap();
    let mut meta = vec![run.to_metadata()];
    if let Some(r) = result {
        meta.push(("chain.analyze.result".into(), r.to_string()));
    }
    w.finish(meta).unwrap();
}

fn f64s(v: Vec<f64>) -> ArrayRef {
    Arc::new(Float64Array::from(v))
}

/// A ke-density table: a pulse bouncing between the walls of `n` grains.
fn ke_density(path: &Path, n: usize, samples: usize, name: &str, dw: f64) {
    let (mut t, mut g, mut v) = (Vec::new(), Vec::new(), Vec::new());
    for s in 0..samples {
        let phase = (s as f64 / 50.0) % (2.0 * (n as f64 - 1.0));
        let pos = if phase < n as f64 - 1.0 {
            phase
        } else {
            2.0 * (n as f64 - 1.0) - phase
        } + 1.0;
        for i in 1..=n {
            t.push(s as f64 * 2.0);
            g.push(i as u32);
            let d = i as f64 - pos;
            v.push((-(d * d)).exp() * 0.5 + 1e-7);
        }
    }
    write_table(
        path,
        vec![
            ("t_us", f64s(t)),
            ("grain", Arc::new(UInt32Array::from(g)) as ArrayRef),
            ("ke_norm", f64s(v)),
        ],
        &run_record(name, n, dw),
        Some(json!({"normalize": "total"})),
    );
}

/// Decodes a PNG: (width, height, number of distinct colours).
fn png_info(path: &Path) -> (u32, u32, usize) {
    let dec = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let bytes = &buf[..info.buffer_size()];
    let step = info.color_type.samples();
    let mut colours: Vec<&[u8]> = bytes.chunks(step).collect();
    colours.sort();
    colours.dedup();
    (info.width, info.height, colours.len())
}

fn check_figure(stem: &Path, labels: &[&str], min_colours: usize) -> String {
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    let json = stem.with_extension("json");
    assert!(
        png.is_file() && svg.is_file() && json.is_file(),
        "{}",
        stem.display()
    );
    let (w, h, colours) = png_info(&png);
    assert!(w >= 400 && h >= 300, "{w}×{h}");
    assert!(
        colours >= min_colours,
        "{}: only {colours} colours",
        png.display()
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("<svg") && text.trim_end().ends_with("</svg>"));
    assert!(text.contains("<!-- chain-report"), "provenance comment");
    for l in labels {
        let esc = l
            .replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;");
        assert!(text.contains(&esc), "{} lacks label {l:?}", svg.display());
    }
    let side: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(side["tool"], "chain-report");
    assert!(!side["inputs"].as_array().unwrap().is_empty());
    // No temporary files left behind.
    for e in std::fs::read_dir(stem.parent().unwrap()).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains(".tmp-"), "left {name}");
    }
    text
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

struct Fixture {
    _dir: Option<tempfile::TempDir>,
    root: PathBuf,
}

/// A scratch folder; with `CHAIN_REPORT_TEST_KEEP=DIR` the outputs are
/// kept under DIR/<test name> for a look.
fn fixture() -> Fixture {
    if let Some(keep) = std::env::var_os("CHAIN_REPORT_TEST_KEEP") {
        let name = std::thread::current()
            .name()
            .unwrap_or("test")
            .replace("::", "-");
        let root = PathBuf::from(keep).join(name);
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(&root).unwrap();
        return Fixture { _dir: None, root };
    }
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().to_path_buf();
    Fixture {
        _dir: Some(dir),
        root,
    }
}

#[test]
fn heatmap_four_panels_with_colour_bar() {
    let f = fixture();
    let mut args: Vec<String> = vec![
        "heatmap".into(),
        "-o".into(),
        s(&f.root.join("fig1")).into(),
    ];
    for (i, dw) in [0.0071, 5.0, 19.0, 75.0].iter().enumerate() {
        let p = f.root.join(format!("ke{i}.parquet"));
        ke_density(&p, 12, 400, &format!("steel-dw{dw}"), *dw);
        args.push(s(&p).into());
    }
    args.extend([
        "--title".into(),
        "Fig. 1 test".into(),
        "--label-from".into(),
        "dw".into(),
    ]);
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    ok(&a);
    let svg = check_figure(
        &f.root.join("fig1"),
        &[
            "(a) D_w = 0.0071",
            "(d) D_w = 75",
            "grain",
            "t (ms)",
            "kinetic energy / E",
            "10⁻⁶",
            "Fig. 1 test",
        ],
        50,
    );
    assert_eq!(svg.matches("<image").count(), 4, "one raster per panel");
    assert!(!svg.contains("chain-report-raster-"), "markers replaced");
    let (w, h, _) = png_info(&f.root.join("fig1.png"));
    assert_eq!((w, h), (2 * 640 + 150, 2 * 460 + 40));
}

#[test]
fn heatmap_options_and_time_window() {
    let f = fixture();
    let p = f.root.join("toy.parquet");
    ke_density(&p, 9, 300, "toy-n39", 19.0);
    let stem = f.root.join("fig9");
    ok(&[
        "heatmap",
        "label:three soft grains",
        s(&p),
        "-o",
        s(&stem),
        "--letters",
        "b",
        "--t-max-us",
        "300",
        "--vmin",
        "1e-4",
        "--vmax",
        "1",
        "--colormap",
        "jet",
        "--time-unit",
        "us",
        "--agg",
        "mean",
        "--colorbar-label",
        "KE / E_kick",
    ]);
    // One panel, one input: no letter; the label token names the next file.
    check_figure(
        &stem,
        &["three soft grains", "t (µs)", "KE / E_kick", "10⁻⁴"],
        20,
    );
    let out = run(&[
        "heatmap",
        s(&p),
        "-o",
        s(&stem),
        "--vmin",
        "1",
        "--vmax",
        "0.1",
    ]);
    assert!(!out.status.success());
}

fn vmax_table(path: &Path, name: &str, dw: f64) {
    let t: Vec<f64> = (0..20_000).map(|i| i as f64 * 5.0).collect();
    let v: Vec<f64> = t
        .iter()
        .map(|t| {
            1e-4 * (0.5 * fits_erfc((t - 50_000.0) / 10_000.0) + 0.1)
                * (1.0 + 0.2 * (t / 300.0).sin())
        })
        .collect();
    let g: Vec<u32> = t.iter().map(|t| (*t as u32 / 5) % 38 + 1).collect();
    write_table(
        path,
        vec![
            ("t_us", f64s(t)),
            ("vmax_mm_per_us", f64s(v)),
            ("grain", Arc::new(UInt32Array::from(g)) as ArrayRef),
        ],
        &run_record(name, 38, dw),
        None,
    );
}

fn fits_erfc(x: f64) -> f64 {
    chain_report::fits::erfc(x)
}

fn fit_json(
    path: &Path,
    model: &str,
    params: serde_json::Value,
    run: &RunRecord,
    range: (f64, f64),
    r2: f64,
) {
    let doc = json!({
        "schema": "chain-fit/1",
        "model": model,
        "fit_space": if model == "powerlaw" || model == "quadratic" { "log10-log10" } else { "linear" },
        "parameters": params,
        "derived": {},
        "statistics": {"n_points": 10, "r_squared": r2},
        "range": {"x_first": range.0, "x_last": range.1},
        "provenance": {"input": "x.parquet", "run": serde_json::to_value(run).unwrap(), "stages": []},
    });
    std::fs::write(path, serde_json::to_string_pretty(&doc).unwrap()).unwrap();
}

fn pv(v: f64, e: f64) -> serde_json::Value {
    json!({"value": v, "stderr": e, "unit": "1", "description": ""})
}

#[test]
fn series_with_erfc_fit_and_panels() {
    let f = fixture();
    let a = f.root.join("dw19.parquet");
    let b = f.root.join("dw5.parquet");
    vmax_table(&a, "steel-dw19", 19.0);
    vmax_table(&b, "steel-dw5", 5.0);
    let fit = f.root.join("dw19-erfc.json");
    fit_json(
        &fit,
        "erfc",
        json!({"v_a": pv(5e-5, 1e-6), "tau_star_us": pv(50_000.0, 100.0), "sigma_us": pv(10_000.0, 50.0), "v_b": pv(1e-5, 1e-7)}),
        &run_record("steel-dw19", 38, 19.0),
        (0.0, 99_995.0),
        0.55,
    );
    let stem = f.root.join("fig3");
    ok(&[
        "series",
        "-o",
        s(&stem),
        "panel:soft walls",
        s(&a),
        &format!("fit:{}", s(&fit)),
        "panel:harder walls",
        "label:D_w = 5",
        s(&b),
    ]);
    check_figure(
        &stem,
        &[
            "(a) soft walls",
            "(b) harder walls",
            "steel-dw19",
            "D_w = 5",
            "|v_max| (mm/µs)",
            "t (ms)",
            "erfc fit: σ = 10000 ± 50 µs, R² = 0.55",
        ],
        10,
    );
    // The long series was decimated: the SVG stays small.
    assert!(std::fs::metadata(stem.with_extension("svg")).unwrap().len() < 1_500_000);
}

#[test]
fn kappa_curves_log_log_with_custom_columns() {
    let f = fixture();
    let mut items = vec![];
    for (i, dw) in [0.0071, 5.0, 19.0].iter().enumerate() {
        let p = f.root.join(format!("fl{i}.parquet"));
        let t: Vec<f64> = (1..=500).map(|m| m as f64 * 100.0).collect();
        let k: Vec<f64> = t
            .iter()
            .map(|t| 0.15 + (i as f64 + 1.0) * 300.0 / t)
            .collect();
        write_table(
            &p,
            vec![
                ("t_end_us", f64s(t)),
                ("kappa", f64s(k.clone())),
                ("sigma_k", f64s(k)),
            ],
            &run_record(&format!("steel-dw{dw}"), 38, *dw),
            Some(json!({"kappa_final": 0.15})),
        );
        items.push(p);
    }
    let stem = f.root.join("fig5a");
    let mut args = vec!["kappa", "-o", s(&stem), "--label-from", "dw"];
    args.extend(items.iter().map(|p| s(p)));
    ok(&args);
    let svg = check_figure(&stem, &["κ(t)", "D_w = 19", "D_w = 0.0071", "t (ms)"], 10);
    // Both end decades of the log axes carry tick labels.
    for tick in ["0.1", "1", "10", "100"] {
        assert!(svg.contains(&format!(">\n{tick}\n</text>")), "tick {tick}");
    }
    // Another column through --y-col; a missing one is one clear error line.
    ok(&["kappa", "-o", s(&stem), "--y-col", "sigma_k", s(&items[0])]);
    let out = run(&[
        "kappa",
        "-o",
        s(&f.root.join("bad")),
        "--y-col",
        "kappa_x",
        s(&items[0]),
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains("kappa_x")
            && err.contains("fl0.parquet")
            && err.contains("the file has: t_end_us, kappa, sigma_k"),
        "{err}"
    );
    assert!(!f.root.join("bad.png").exists() && !f.root.join("bad.svg").exists());
}

#[test]
fn hist_with_maxwell_fit() {
    let f = fixture();
    let p = f.root.join("vel.parquet");
    let s_v = 2e-5;
    let mids: Vec<f64> = (0..61).map(|k| (k as f64 - 30.0) * 2e-6).collect();
    let dens: Vec<f64> = mids
        .iter()
        .map(|v| (-(v * v) / (2.0 * s_v * s_v)).exp() / ((2.0 * std::f64::consts::PI).sqrt() * s_v))
        .collect();
    write_table(
        &p,
        vec![
            (
                "bin",
                Arc::new(UInt32Array::from((0..61u32).collect::<Vec<_>>())) as ArrayRef,
            ),
            ("v_mid_mm_per_us", f64s(mids)),
            ("density_per_mm_per_us", f64s(dens)),
            (
                "count",
                Arc::new(UInt64Array::from(vec![5u64; 61])) as ArrayRef,
            ),
        ],
        &run_record("steel-dw19", 38, 19.0),
        Some(json!({"mean_u2_mm2_per_us2": s_v * s_v})),
    );
    let fit = f.root.join("mb.json");
    fit_json(
        &fit,
        "maxwell",
        json!({"norm": pv(1.0, 0.01), "sigma_v": pv(s_v, 1e-7), "kbt_mg_mm2_per_us2": pv(1.5e-9, 1e-11)}),
        &run_record("steel-dw19", 38, 19.0),
        (-6e-5, 6e-5),
        0.99,
    );
    let stem = f.root.join("fig6a");
    ok(&["hist", "-o", s(&stem), s(&p), &format!("fit:{}", s(&fit))]);
    check_figure(
        &stem,
        &[
            "v (mm/µs)",
            "probability density (µs/mm)",
            "Maxwell–Boltzmann, k_BT = 1.5e-9",
            "steel-dw19",
        ],
        8,
    );
}

#[test]
fn spectrum_in_hz() {
    let f = fixture();
    let p = f.root.join("spec.parquet");
    let fr: Vec<f64> = (20..2000).map(|k| k as f64 * 5.0).collect();
    let d: Vec<f64> = fr
        .iter()
        .map(|f| 1e-9 * (-((f - 4500.0) / 300.0).powi(2)).exp())
        .collect();
    write_table(
        &p,
        vec![("frequency_hz", f64s(fr)), ("dct_mm2_per_us2", f64s(d))],
        &run_record("toy-n39", 39, 19.0),
        Some(json!({"peak_frequency_hz": 4500.0})),
    );
    let stem = f.root.join("fig10");
    ok(&[
        "spectrum",
        "-o",
        s(&stem),
        "label:grain 19, N = 39",
        s(&p),
        "--x-range",
        "0:8000",
    ]);
    check_figure(
        &stem,
        &["f (Hz)", "DCT of v² (mm²/µs²)", "grain 19, N = 39", "4000"],
        5,
    );
}

/// Per-run tables whose metadata carry the point: D_w in `chain.run`, the
/// value in `chain.analyze.result`.
fn sweep(root: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for dw in [0.05, 0.5, 5.0, 10.0, 19.0, 30.0, 75.0] {
        let p = root.join(format!("contacts-dw{dw}.parquet"));
        let rec = run_record(&format!("steel-dw{dw}"), 38, dw);
        let rho_dw = 7.82 * dw;
        write_table(
            &p,
            vec![("t_us", f64s(vec![0.0, 1.0]))],
            &rec,
            Some(json!({
                "grain_grain_mean": 30.0 - dw.ln(), "grain_grain_std": 1.5,
                "grain_wall_mean": 2.0, "grain_wall_std": 0.1,
                "delta32_right_mm3_2": 1e-6 * rho_dw.powf(0.6),
                "impulse_slope_right_mg_mm_per_us2": -1e-3 / dw,
            })),
        );
        out.push(p);
    }
    out
}

#[test]
fn scatter_log_log_points_fit_and_guide() {
    let f = fixture();
    let files = sweep(&f.root);
    let fit = f.root.join("pl.json");
    fit_json(
        &fit,
        "powerlaw",
        json!({"log10_a": pv(-6.0, 0.01), "b": pv(0.6, 0.01)}),
        &run_record("sweep", 38, 1.0),
        (0.39, 586.5),
        0.999,
    );
    let stem = f.root.join("fig8");
    let mut args = vec![
        "scatter",
        "-o",
        s(&stem),
        "--y",
        "/delta32_right_mm3_2",
        "--y-label",
        "⟨δ^3/2⟩ (mm^3/2)",
        "series:soft walls",
    ];
    args.extend(files.iter().map(|p| s(p)));
    let fit_item = format!("fit:{}", s(&fit));
    args.extend([fit_item.as_str(), "slope:0.6"]);
    ok(&args);
    check_figure(
        &stem,
        &[
            "ρD_w ((mm/µs)⁻²)",
            "⟨δ^3/2⟩ (mm^3/2)",
            "soft walls",
            "fit ∝ x^b, b = 0.6 ± 0.01",
            "slope 0.6",
        ],
        6,
    );
    // A spec that does not resolve names the file and the pointer.
    let out = run(&[
        "scatter",
        "-o",
        s(&f.root.join("bad")),
        "--y",
        "/no_such_value",
        s(&files[0]),
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("contacts-dw0.05.parquet") && err.contains("/no_such_value"),
        "{err}"
    );
}

#[test]
fn means_two_series_with_error_bars() {
    let f = fixture();
    let files = sweep(&f.root);
    let stem = f.root.join("fig7");
    let mut args = vec![
        "means",
        "-o",
        s(&stem),
        "--x",
        "dw",
        "panel:contacts",
        "series:grain–grain",
        "y:/grain_grain_mean",
        "err:/grain_grain_std",
    ];
    args.extend(files.iter().map(|p| s(p)));
    args.extend([
        "series:grain–wall",
        "y:/grain_wall_mean",
        "err:/grain_wall_std",
    ]);
    args.extend(files.iter().map(|p| s(p)));
    args.extend([
        "panel:impulse slope",
        "y:abs:/impulse_slope_right_mg_mm_per_us2",
        "ylabel:|dI/dt| (mg mm/µs²)",
    ]);
    args.extend(files.iter().map(|p| s(p)));
    ok(&args);
    check_figure(
        &stem,
        &[
            "(a) contacts",
            "(b) impulse slope",
            "grain–grain",
            "grain–wall",
            "D_w (mm µs²/mg)",
            "|dI/dt| (mg mm/µs²)",
        ],
        8,
    );
}

#[test]
fn collect_writes_a_table_chain_fit_can_read() {
    let f = fixture();
    let files = sweep(&f.root);
    let out = f.root.join("points.parquet");
    let mut args = vec![
        "collect",
        "-o",
        s(&out),
        "--x",
        "rho-dw",
        "--y",
        "/delta32_right_mm3_2",
    ];
    args.extend(files.iter().map(|p| s(p)));
    ok(&args);
    let (src, cols) = chain_report::data::read_columns(&out, &["x", "y"]).unwrap();
    assert_eq!(cols[0].len(), 7);
    assert!((cols[0][0] - 7.82 * 0.05).abs() < 1e-12);
    assert!((cols[1][6] - 1e-6 * (7.82f64 * 75.0).powf(0.6)).abs() < 1e-15);
    assert!(cols[0].windows(2).all(|w| w[0] <= w[1]));
    drop(src);
    let reader = chain_io::TableReader::open(s(&out)).unwrap();
    assert!(reader.metadata().contains_key("chain.report.collect"));
    assert_eq!(
        reader
            .schema()
            .field_with_name("series")
            .unwrap()
            .data_type(),
        &DataType::Utf8
    );
}

#[test]
fn missing_file_is_one_line() {
    let f = fixture();
    for kind in ["heatmap", "series", "kappa", "spectrum", "hist"] {
        let out = run(&[
            kind,
            "-o",
            s(&f.root.join("x")),
            s(&f.root.join("nope.parquet")),
        ]);
        assert_eq!(out.status.code(), Some(1), "{kind}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{kind}: {err}");
        assert!(
            err.contains("nope.parquet") && !err.contains("panicked"),
            "{kind}: {err}"
        );
    }
    let out = run(&[
        "scatter",
        "-o",
        s(&f.root.join("x")),
        "--y",
        "/a",
        s(&f.root.join("nope.json")),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("nope.json"));
    // Not Parquet at all.
    let junk = f.root.join("junk.parquet");
    std::fs::write(&junk, b"not parquet").unwrap();
    let out = run(&["series", "-o", s(&f.root.join("x")), s(&junk)]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("junk.parquet"), "{err}");
    // Output folder missing: named, nothing written.
    let p = f.root.join("ke.parquet");
    ke_density(&p, 5, 50, "x", 1.0);
    let out = run(&["heatmap", "-o", s(&f.root.join("no/such/dir/fig")), s(&p)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no/such/dir"));
    assert!(
        std::fs::read_dir(&f.root).unwrap().all(|e| !e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .contains(".tmp-"))
    );
}

#[test]
fn page_shows_figures_values_and_fits() {
    let f = fixture();
    let figs = f.root.join("out");
    std::fs::create_dir_all(figs.join("fig1")).unwrap();
    std::fs::create_dir_all(figs.join("fig5")).unwrap();
    std::fs::create_dir_all(figs.join("report")).unwrap();
    let ke = figs.join("fig1/ke.parquet");
    ke_density(&ke, 8, 100, "steel-dw19", 19.0);
    ok(&[
        "heatmap",
        "-o",
        s(&figs.join("fig1/fig1")),
        s(&ke),
        "--title",
        "Kinetic energy density",
        "--caption",
        "Steel grains, rubber walls.",
    ]);
    let fl = figs.join("fig5/fluct.parquet");
    write_table(
        &fl,
        vec![
            ("t_end_us", f64s(vec![100.0, 200.0, 300.0])),
            ("kappa", f64s(vec![0.5, 0.3, 0.16])),
        ],
        &run_record("steel-dw19", 38, 19.0),
        Some(json!({"kappa_final": 0.16})),
    );
    ok(&["kappa", "-o", s(&figs.join("fig5/fig5a")), s(&fl)]);
    let fit = figs.join("fig5/kappa-n.json");
    fit_json(
        &fit,
        "powerlaw",
        json!({"log10_a": pv(0.1, 0.01), "b": pv(-0.52, 0.03)}),
        &run_record("n-sweep", 38, 19.0),
        (10.0, 200.0),
        0.98,
    );
    let values = f.root.join("paper-values.json");
    std::fs::write(&values, serde_json::to_string(&json!({
        "paper": "Test paper",
        "values": [
            {"id": "kappa-n38", "quantity": "κ(∞) at N = 38", "figure": "Fig. 5", "paper": "≈ 15 %",
             "source": "it is ≈15% of the kinetic energy value", "check": {"value": 0.15, "rel_tol": 0.2},
             "measured": {"file": "fig5/fluct.parquet", "value": "/kappa_final", "label": "D_w = 19"}},
            {"id": "kappa-exp", "quantity": "exponent of κ(∞) ~ N^b", "figure": "Fig. 5b", "paper": "−0.5",
             "source": "κ ~ N^-0.5", "prediction": {"text": "−0.5", "basis": "central limit"}, "check": {"value": -0.5, "abs_tol": 0.1},
             "measured": [{"file": "fig5/kappa-n.json", "value": "/parameters/b/value", "stderr": "/parameters/b/stderr"},
                          {"file": "fig5/not-built.json", "value": "/parameters/b/value"}]},
            {"id": "delay", "quantity": "rebound delay", "figure": "Fig. 1", "paper": "≈ 1600 µs", "source": "≈1600 µs for D_w = 19"}
        ]
    })).unwrap()).unwrap();
    let page = figs.join("report/index.html");
    ok(&[
        "page",
        "--figures",
        s(&figs),
        "--values",
        s(&values),
        "--fits",
        s(&figs),
        "-o",
        s(&page),
        "--expect",
        "fig1,fig5a",
    ]);
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(
        html.contains("<img src=\"fig1.png\"") && html.contains("<img src=\"fig5a.png\""),
        "{html}"
    );
    assert!(html.find("fig1.png").unwrap() < html.find("fig5a.png").unwrap());
    assert!(figs.join("report/fig1.png").is_file() && figs.join("report/fig5a.svg").is_file());
    assert!(html.contains("Steel grains, rubber walls."));
    assert!(html.contains("D_w = 19: 0.16"), "κ measured");
    assert!(html.contains("-0.52 ± 0.03"), "exponent measured");
    assert_eq!(html.matches("class=\"agrees\"").count(), 2, "{html}");
    assert!(html.contains("not built (fig5/not-built.json)"));
    assert!(html.contains("≈1600 µs for D_w = 19"));
    assert!(html.contains("<td>powerlaw</td>"), "fit table");
    assert!(
        !html.contains("http://") && !html.contains("https://"),
        "self-contained"
    );
    // Expecting a figure that is not there fails with one line.
    let out = run(&[
        "page",
        "--figures",
        s(&figs),
        "--values",
        s(&values),
        "--fits",
        s(&figs),
        "-o",
        s(&page),
        "--expect",
        "fig2",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("fig2"));
}

#[test]
fn shipped_paper_values_are_well_formed() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/paper-values.json");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let entries = doc["values"].as_array().unwrap();
    assert!(entries.len() >= 12);
    let mut ids = std::collections::BTreeSet::new();
    for e in entries {
        let id = e["id"].as_str().unwrap();
        assert!(ids.insert(id.to_owned()), "duplicate id {id}");
        for k in ["quantity", "figure", "paper", "source"] {
            assert!(!e[k].as_str().unwrap_or("").is_empty(), "{id}: {k}");
        }
        let measured: Vec<&serde_json::Value> = match &e["measured"] {
            serde_json::Value::Array(a) => a.iter().collect(),
            serde_json::Value::Null => vec![],
            m => vec![m],
        };
        for m in measured {
            assert!(m["file"].is_string(), "{id}");
            chain_report::data::ValueSpec::parse(m["value"].as_str().unwrap()).unwrap();
            if let Some(s) = m["stderr"].as_str() {
                chain_report::data::ValueSpec::parse(s).unwrap();
            }
        }
    }
    for want in [
        "kappa-inf-n38",
        "rebound-delay-dw19",
        "erfc-r2-soft",
        "toy3-band",
        "toy4-bands",
        "kinetic-from-t",
        "sigma-exponent-homogeneous",
        "delta32-exponent-homogeneous",
    ] {
        assert!(ids.contains(want), "{want}");
    }
    // The page renders it with nothing built yet: every measurement reads "not built".
    let f = fixture();
    std::fs::create_dir_all(f.root.join("out/report")).unwrap();
    let page = f.root.join("out/report/index.html");
    let out = f.root.join("out");
    ok(&[
        "page",
        "--figures",
        s(&out),
        "--values",
        s(&path),
        "--fits",
        s(&out),
        "-o",
        s(&page),
    ]);
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.contains("≈1600 µs for D_w = 19"));
    assert!(html.contains("not built (fig10/spectrum-n39.parquet)"));
    assert!(!html.contains("class=\"agrees\"") && !html.contains("class=\"differs\""));
}

/// Timing on a Fig. 1-sized table (38 grains × 100 000 samples); run with
/// `cargo test --release -p chain-report --test cli -- --ignored big`.
#[test]
#[ignore]
fn big_heatmap_timing() {
    let f = fixture();
    let p = f.root.join("big.parquet");
    ke_density(&p, 38, 100_000, "big", 19.0);
    let t = std::time::Instant::now();
    ok(&["heatmap", s(&p), "-o", s(&f.root.join("big"))]);
    eprintln!("heatmap of 3.8 M rows: {:.2} s", t.elapsed().as_secs_f64());
}

#[test]
fn scatter_points_from_fit_results() {
    // Fig. 4: σ of each run's erfc fit against ρD_w of the run the fit read.
    let f = fixture();
    let mut items: Vec<String> = vec![
        "panel:relaxation time".into(),
        "y:/parameters/sigma_us/value".into(),
        "err:/parameters/sigma_us/stderr".into(),
    ];
    for dw in [0.05, 0.5, 5.0, 19.0, 75.0] {
        let p = f.root.join(format!("erfc-dw{dw}.json"));
        let sigma = 1e4 * (7.82f64 * dw).powf(0.3);
        fit_json(
            &p,
            "erfc",
            json!({"v_a": pv(5e-5, 1e-6), "tau_star_us": pv(3.0 * sigma, 10.0), "sigma_us": pv(sigma, 0.1 * sigma), "v_b": pv(1e-5, 1e-7)}),
            &run_record(&format!("steel-dw{dw}"), 38, dw),
            (0.0, 1e5),
            0.55,
        );
        items.push(s(&p).into());
    }
    items.push("panel:midpoint".into());
    items.push("y:/parameters/tau_star_us/value".into());
    items.push("ylabel:τ* (µs)".into());
    for dw in [0.05, 0.5, 5.0, 19.0, 75.0] {
        items.push(s(&f.root.join(format!("erfc-dw{dw}.json"))).into());
    }
    let stem = f.root.join("fig4");
    let mut args = vec!["scatter", "-o", s(&stem)];
    args.extend(items.iter().map(String::as_str));
    ok(&args);
    let svg = check_figure(
        &stem,
        &[
            "(a) relaxation time",
            "(b) midpoint",
            "σ (µs)",
            "τ* (µs)",
            "ρD_w ((mm/µs)⁻²)",
        ],
        6,
    );
    assert!(svg.contains("<circle"), "markers drawn");
    let side: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(stem.with_extension("json")).unwrap())
            .unwrap();
    assert_eq!(
        side["inputs"].as_array().unwrap().len(),
        5,
        "each fit listed once"
    );
    assert_eq!(side["inputs"][0]["run_name"], "steel-dw0.05");
}

#[test]
fn scatter_from_a_sweep_table_skips_failed_fits() {
    // A chain-fit sweep: one row per fit, null where a fit failed.
    let f = fixture();
    let p = f.root.join("erfc-sweep.parquet");
    let rho = vec![0.03, 0.06, 0.4, 4.0, 40.0];
    let sigma: Vec<Option<f64>> = vec![Some(1e3), Some(1.3e3), None, Some(5e3), Some(1.2e4)];
    let tau: Vec<Option<f64>> = vec![Some(3e3), Some(4e3), None, Some(1.5e4), Some(3.6e4)];
    write_table(
        &p,
        vec![
            ("rho_d_g_us2_per_mm2", f64s(rho)),
            ("sigma_us", Arc::new(Float64Array::from(sigma)) as ArrayRef),
            ("sigma_us_se", f64s(vec![50.0; 5])),
            ("tau_star_us", Arc::new(Float64Array::from(tau)) as ArrayRef),
        ],
        &run_record("sweep", 38, 1.0),
        None,
    );
    let stem = f.root.join("fig4cd");
    let t = format!("table:{}", s(&p));
    ok(&[
        "scatter",
        "-o",
        s(&stem),
        "--x-col",
        "rho_d_g_us2_per_mm2",
        "--x-label",
        "ρD ((mm/µs)⁻²)",
        "panel:σ",
        "ycol:sigma_us",
        "errcol:sigma_us_se",
        &t,
        "slope:0.4",
        "panel:τ*",
        "ycol:tau_star_us",
        &t,
    ]);
    let svg = check_figure(
        &stem,
        &[
            "(a) σ",
            "(b) τ*",
            "σ (µs)",
            "τ* (µs)",
            "ρD ((mm/µs)⁻²)",
            "slope 0.4",
        ],
        6,
    );
    // Four finite points per panel (the null row is skipped), three markers each… as circles.
    assert_eq!(svg.matches("<circle").count(), 8, "4 + 4 markers");
    // Without the null allowance a plain column read names the problem.
    let err = chain_report::data::read_columns(&p, &["sigma_us"])
        .unwrap_err()
        .to_string();
    assert!(err.contains("sigma_us") && err.contains("null"), "{err}");
}
