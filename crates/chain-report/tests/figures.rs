//! Every plot kind of the `chain-report` binary on small synthetic tables
//! written with chain-io's table contracts, with fit results made by the
//! real chain-fit binary (bad input: tests/errors.rs).

mod common;

use chain_testkit::{Tool, WorkDir};
use common::*;

#[test]
fn heatmap_four_panels_with_colour_bar() {
    let dir = WorkDir::new();
    let stem = dir.path("fig1");
    let mut args: Vec<String> = vec!["heatmap".into(), "-o".into(), s(&stem).into()];
    for (i, dw) in [0.0071, 5.0, 19.0, 75.0].iter().enumerate() {
        let p = dir.path(&format!("ke{i}.parquet"));
        ke_density(&p, 12, 400, &format!("steel-dw{dw}"), *dw);
        args.push(s(&p).into());
    }
    args.extend(["--title", "Fig. 1 test", "--label-from", "dw"].map(String::from));
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    Tool::Report.run(&a).ok();
    let svg = check_figure(
        &stem,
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
    let (w, h, _) = png_info(&dir.path("fig1.png"));
    assert_eq!((w, h), (2 * 640 + 150, 2 * 460 + 40));
    assert_eq!(sidecar(&stem)["kind"], "heatmap");
    assert_eq!(sidecar(&stem)["inputs"][3]["run_name"], "steel-dw75");
}

#[test]
fn heatmap_options_and_time_window() {
    let dir = WorkDir::new();
    let p = dir.path("toy.parquet");
    ke_density(&p, 9, 300, "toy-n39", 19.0);
    let stem = dir.path("fig9");
    Tool::Report
        .run(&[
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
        ])
        .ok();
    // One panel, one input: no letter; the label token names the next file.
    check_figure(
        &stem,
        &["three soft grains", "t (µs)", "KE / E_kick", "10⁻⁴"],
        20,
    );
    // An empty colour range is a command-line mistake: exit 2, nothing written.
    let bad = dir.path("bad");
    let ran = Tool::Report.run(&[
        "heatmap",
        s(&p),
        "-o",
        s(&bad),
        "--vmin",
        "1",
        "--vmax",
        "0.1",
    ]);
    ran.one_line_error(Tool::Report, &["--vmin must be below --vmax", "--help"]);
    assert_eq!(ran.code(), Some(2));
    assert!(!dir.path("bad.png").exists());
    // Per-panel windows must match the panels.
    Tool::Report
        .run(&["heatmap", s(&p), "-o", s(&bad), "--t-max-us", "1,2"])
        .one_line_error(Tool::Report, &["--t-max-us: 2 values for 1 panels"]);
}

#[test]
fn series_with_erfc_fit_and_panels() {
    let dir = WorkDir::new();
    let a = dir.path("dw19.parquet");
    let b = dir.path("dw5.parquet");
    vmax_table(&a, "steel-dw19", 19.0, 50_000.0, 10_000.0, 2000);
    vmax_table(&b, "steel-dw5", 5.0, 30_000.0, 5_000.0, 2000);
    let fit_path = dir.path("dw19-erfc.json");
    let erfc = fit("erfc", &a, &[], &fit_path);
    let legend = erfc.legend();
    assert!(legend.starts_with("erfc fit: σ = "), "{legend}");
    let stem = dir.path("fig3");
    let fit_item = format!("fit:{}", s(&fit_path));
    Tool::Report
        .run(&[
            "series",
            "-o",
            s(&stem),
            "panel:soft walls",
            s(&a),
            &fit_item,
            "panel:harder walls",
            "label:D_w = 5",
            s(&b),
            "--max-points",
            "500",
        ])
        .ok();
    let svg = check_figure(
        &stem,
        &[
            "(a) soft walls",
            "(b) harder walls",
            "steel-dw19",
            "D_w = 5",
            "|v_max| (mm/µs)",
            "t (ms)",
            &legend,
        ],
        10,
    );
    // The long series was thinned: about 500 points per curve, not 2000.
    assert!(svg.len() < 200_000, "{} bytes", svg.len());
    let inputs = &sidecar(&stem)["inputs"];
    assert_eq!(inputs[1]["path"], s(&fit_path), "the fit is an input");
    assert_eq!(
        inputs[1]["run_name"], "steel-dw19",
        "from the fit's provenance"
    );
}

#[test]
fn kappa_curves_log_log_with_custom_columns() {
    let dir = WorkDir::new();
    let mut items = vec![];
    for (i, dw) in [0.0071, 5.0, 19.0].iter().enumerate() {
        let p = dir.path(&format!("fl{i}.parquet"));
        fluctuation_table(&p, &format!("steel-dw{dw}"), *dw, (i as f64 + 1.0) * 300.0);
        items.push(p);
    }
    let tail_path = dir.path("tail.json");
    let tail = fit("powerlaw", &items[1], &["--range", "10000:"], &tail_path);
    let stem = dir.path("fig5a");
    let fit_item = format!("fit:{}", s(&tail_path));
    let mut args = vec!["kappa", "-o", s(&stem), "--label-from", "dw"];
    args.extend(items.iter().map(|p| s(p)));
    args.push(&fit_item);
    Tool::Report.run(&args).ok();
    let svg = check_figure(
        &stem,
        &["κ(t)", "D_w = 19", "D_w = 0.0071", "t (ms)", &tail.legend()],
        10,
    );
    // Both end decades of the log axes carry tick labels.
    for tick in ["0.1", "1", "10", "100"] {
        assert!(svg.contains(&format!(">\n{tick}\n</text>")), "tick {tick}");
    }
    // Another column through --y-col; a missing one is one clear error line.
    Tool::Report
        .run(&["kappa", "-o", s(&stem), "--y-col", "sigma_k", s(&items[0])])
        .ok();
    let bad = dir.path("bad");
    let ran = Tool::Report.run(&["kappa", "-o", s(&bad), "--y-col", "kappa_x", s(&items[0])]);
    ran.one_line_error(
        Tool::Report,
        &[
            "kappa_x",
            "fl0.parquet",
            "the file has: window, t_start_us, t_end_us, member, samples, sigma_k, kappa",
        ],
    );
    assert_eq!(ran.code(), Some(1));
    assert!(!dir.path("bad.png").exists() && !dir.path("bad.svg").exists());
}

#[test]
fn hist_with_maxwell_fit() {
    let dir = WorkDir::new();
    let p = dir.path("vel.parquet");
    velocities_table(&p, "steel-dw19", 2e-5);
    let fit_path = dir.path("mb.json");
    let mb = fit("maxwell", &p, &["--zero-mean"], &fit_path);
    let legend = mb.legend();
    assert!(legend.starts_with("Maxwell–Boltzmann, k_BT = "), "{legend}");
    let stem = dir.path("fig6a");
    let fit_item = format!("fit:{}", s(&fit_path));
    Tool::Report
        .run(&["hist", "-o", s(&stem), s(&p), &fit_item])
        .ok();
    check_figure(
        &stem,
        &[
            "v (mm/µs)",
            "probability density (µs/mm)",
            &legend,
            "steel-dw19",
        ],
        8,
    );
}

#[test]
fn spectrum_in_hz() {
    let dir = WorkDir::new();
    let p = dir.path("spec.parquet");
    let mut rows = chain_io::tables::spectrum::Rows::default();
    for k in 20..2000u32 {
        let f = f64::from(k) * 5.0;
        let d = 1e-9 * (-((f - 4500.0) / 300.0).powi(2)).exp();
        rows.push(chain_io::tables::spectrum::Row {
            member: 0,
            k,
            frequency_hz: f,
            dct_mm2_per_us2: d,
            power: d * d,
        });
    }
    write_batch(
        &p,
        rows.take_batch().unwrap(),
        metadata(
            &run_record("toy-n39", 39, 19.0),
            Some(serde_json::json!({"peak_frequency_hz": 4500.0})),
        ),
    );
    let stem = dir.path("fig10");
    Tool::Report
        .run(&[
            "spectrum",
            "-o",
            s(&stem),
            "label:grain 19, N = 39",
            s(&p),
            "--x-range",
            "0:8000",
        ])
        .ok();
    check_figure(
        &stem,
        &["f (Hz)", "DCT of v² (mm²/µs²)", "grain 19, N = 39", "4000"],
        5,
    );
    // A range that is not LO < HI is clap's usage error: exit 2, one line.
    let ran = Tool::Report.run(&["spectrum", "-o", s(&stem), s(&p), "--x-range", "8000:0"]);
    ran.one_line_error(
        Tool::Report,
        &["--x-range", "LO:HI", "(see chain-report --help)"],
    );
    assert_eq!(ran.code(), Some(2));
}

#[test]
fn scatter_log_log_points_fit_and_guide() {
    let dir = WorkDir::new();
    let files = sweep(&dir);
    // The power law through the points, fitted by chain-fit.
    let xs: Vec<f64> = [0.05, 0.5, 5.0, 10.0, 19.0, 30.0, 75.0]
        .iter()
        .map(|dw| RHO * dw)
        .collect();
    let ys: Vec<f64> = xs
        .iter()
        .enumerate()
        .map(|(i, x)| 1e-6 * x.powf(0.6) * (1.0 + 0.01 * (i as f64).sin()))
        .collect();
    let points = dir.path("points.parquet");
    chain_testkit::synthetic::write_f64_table(&points, &[("x", xs), ("y", ys)], vec![]);
    let fit_path = dir.path("pl.json");
    let pl = fit("powerlaw", &points, &["--x", "x", "--y", "y"], &fit_path);
    assert!((pl.value("b").unwrap() - 0.6).abs() < 0.01);
    let stem = dir.path("fig8");
    let fit_item = format!("fit:{}", s(&fit_path));
    let mut args = vec![
        "scatter",
        "-o",
        s(&stem),
        "--y",
        "/delta32_right_mm3_2",
        "series:soft walls",
    ];
    args.extend(files.iter().map(|p| s(p)));
    args.extend([fit_item.as_str(), "slope:0.6"]);
    Tool::Report.run(&args).ok();
    check_figure(
        &stem,
        &[
            "ρD_w ((mm/µs)⁻²)",
            "⟨δ^3/2⟩ (mm^3/2)",
            "soft walls",
            &pl.legend(),
            "slope 0.6",
        ],
        6,
    );
    // A spec that does not resolve names the file and the pointer.
    Tool::Report
        .run(&[
            "scatter",
            "-o",
            s(&dir.path("bad")),
            "--y",
            "/no_such_value",
            s(&files[0]),
        ])
        .one_line_error(Tool::Report, &["contacts-dw0.05.parquet", "/no_such_value"]);
    // A spec that does not parse is a usage error.
    let ran = Tool::Report.run(&[
        "scatter",
        "-o",
        s(&dir.path("bad")),
        "--y",
        "bogus",
        s(&files[0]),
    ]);
    ran.one_line_error(Tool::Report, &["value `bogus`"]);
    assert_eq!(ran.code(), Some(2));
}

#[test]
fn means_two_series_with_error_bars() {
    let dir = WorkDir::new();
    let files = sweep(&dir);
    let stem = dir.path("fig7");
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
    ]);
    args.extend(files.iter().map(|p| s(p)));
    Tool::Report.run(&args).ok();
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
    assert_eq!(
        sidecar(&stem)["inputs"].as_array().unwrap().len(),
        7,
        "each file once"
    );
}

#[test]
fn scatter_points_from_fit_results() {
    // Fig. 4: σ of each run's erfc fit against ρD_w of the run the fit read.
    let dir = WorkDir::new();
    let mut fits = Vec::new();
    for (i, dw) in [0.05, 0.5, 5.0, 19.0, 75.0].iter().enumerate() {
        let table = dir.path(&format!("vmax-dw{dw}.parquet"));
        let sigma = 2_000.0 * (1.0 + i as f64);
        vmax_table(
            &table,
            &format!("steel-dw{dw}"),
            *dw,
            3.0 * sigma,
            sigma,
            1000,
        );
        let json = dir.path(&format!("erfc-dw{dw}.json"));
        let r = fit("erfc", &table, &[], &json);
        fits.push((json, r));
    }
    let mut items: Vec<String> = vec![
        "panel:relaxation time".into(),
        "y:/parameters/sigma_us/value".into(),
        "err:/parameters/sigma_us/stderr".into(),
    ];
    items.extend(fits.iter().map(|(p, _)| s(p).to_owned()));
    items.push("panel:midpoint".into());
    items.push("y:/parameters/tau_star_us/value".into());
    items.push("ylabel:τ* (µs)".into());
    items.extend(fits.iter().map(|(p, _)| s(p).to_owned()));
    let stem = dir.path("fig4");
    let mut args = vec!["scatter", "-o", s(&stem)];
    args.extend(items.iter().map(String::as_str));
    Tool::Report.run(&args).ok();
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
    assert_eq!(svg.matches("<circle").count(), 10, "5 + 5 markers");
    let side = sidecar(&stem);
    assert_eq!(
        side["inputs"].as_array().unwrap().len(),
        5,
        "each fit listed once"
    );
    assert_eq!(side["inputs"][0]["run_name"], "steel-dw0.05");
    assert!(side["inputs"][0]["stages"].is_array(), "the fit's stages");
}

#[test]
fn scatter_from_a_sweep_table_skips_failed_fits() {
    // A chain-fit sweep: one row per fit, null where a fit failed (a flat
    // series has no erfc step).
    let dir = WorkDir::new();
    let mut inputs = Vec::new();
    for (i, dw) in [0.05, 0.5, 5.0, 19.0, 75.0].iter().enumerate() {
        let table = dir.path(&format!("vmax-dw{dw}.parquet"));
        if i == 2 {
            let mut rows = chain_io::tables::vmax::Rows::default();
            for k in 0..100 {
                rows.push(chain_io::tables::vmax::Row {
                    member: 0,
                    t_us: f64::from(k),
                    vmax_mm_per_us: 1e-4,
                    grain: 1,
                });
            }
            write_batch(
                &table,
                rows.take_batch().unwrap(),
                metadata(&run_record("flat", 38, *dw), None),
            );
        } else {
            let sigma = 2_000.0 * (1.0 + i as f64);
            vmax_table(
                &table,
                &format!("steel-dw{dw}"),
                *dw,
                3.0 * sigma,
                sigma,
                1000,
            );
        }
        inputs.push(table);
    }
    let sweep_path = dir.path("erfc-sweep.parquet");
    let mut args = vec!["erfc"];
    args.extend(inputs.iter().map(|p| s(p)));
    args.extend(["-o", s(&sweep_path)]);
    let ran = Tool::Fit.run(&args);
    assert!(
        sweep_path.is_file(),
        "the sweep is written: {}",
        ran.stderr()
    );
    let stem = dir.path("fig4cd");
    let t = format!("table:{}", s(&sweep_path));
    Tool::Report
        .run(&[
            "scatter",
            "-o",
            s(&stem),
            "--x-col",
            "rho_d_w_us2_per_mm2",
            "--x-label",
            "ρD_w from the sweep",
            "panel:σ",
            "ycol:sigma_us",
            "errcol:sigma_us_se",
            &t,
            "slope:0.4",
            "panel:τ*",
            "ycol:tau_star_us",
            &t,
        ])
        .ok();
    let svg = check_figure(
        &stem,
        &[
            "(a) σ",
            "(b) τ*",
            "σ (µs)",
            "τ* (µs)",
            "ρD_w from the sweep",
            "slope 0.4",
        ],
        6,
    );
    // Four finite points per panel: the failed fit's null row is skipped.
    assert_eq!(svg.matches("<circle").count(), 8, "4 + 4 markers");
}

/// Timing on a Fig. 1-sized table (38 grains × 100 000 samples); run with
/// `cargo test --release -p chain-report --test figures -- --ignored big`.
#[test]
#[ignore]
fn big_heatmap_timing() {
    let dir = WorkDir::new();
    let p = dir.path("big.parquet");
    ke_density(&p, 38, 100_000, "big", 19.0);
    let t = std::time::Instant::now();
    Tool::Report
        .run(&["heatmap", s(&p), "-o", s(&dir.path("big"))])
        .ok();
    eprintln!("heatmap of 3.8 M rows: {:.2} s", t.elapsed().as_secs_f64());
}

/// `--x-over-clock --y-over-kick` (Fig. 11): two homogeneous chains, one
/// the other's exact time-rescaling by f = 2.5 at another kick, fall on one
/// curve; the band (an ensemble's std) follows y; a run without a clock
/// factor is refused, naming the file.
#[test]
fn scaled_axes_collapse_a_clock_rescaled_run() {
    use chain_io::{ClockRecord, KickRecord};
    use chain_report::figure::Provenance;
    use chain_report::plot::lines::{LineOptions, Lines};
    use chain_report::plot::{FigureOptions, Plot};

    let dir = WorkDir::new();
    let table = |name: &str, f: Option<f64>, v0: f64| {
        let mut run = run_record(name, 38, 0.0071);
        run.clock = f.map(|factor| ClockRecord {
            reference: "stainless-steel".into(),
            rho_d_reference_us2_per_mm2: 0.0551,
            rho_d_us2_per_mm2: 0.0551 * factor.powf(2.5),
            factor,
        });
        run.kicks = vec![KickRecord {
            grain: 1,
            v_mm_per_us: v0,
        }];
        let f = f.unwrap_or(1.0);
        let steel_t: Vec<f64> = (0..300).map(|i| f64::from(i) * 10.0).collect();
        let g = |t: f64| 0.6 + 0.3 * (-t / 800.0).exp() * (t / 40.0).cos();
        let p = dir.path(&format!("{name}.parquet"));
        chain_testkit::synthetic::write_f64_table(
            &p,
            &[
                ("t_us", steel_t.iter().map(|t| t * f).collect()),
                (
                    "vmax_mm_per_us_mean",
                    steel_t.iter().map(|&t| v0 * g(t)).collect(),
                ),
                (
                    "vmax_mm_per_us_std",
                    steel_t.iter().map(|_| 0.05 * v0).collect(),
                ),
            ],
            metadata(&run, None),
        );
        p
    };
    let steel = table("steel", Some(1.0), 1e-4);
    let soft = table("soft", Some(2.5), 3e-4);
    let plot = Lines {
        kind: chain_report::plot::series::Series,
        options: LineOptions {
            y_col: Some("vmax_mm_per_us_mean".into()),
            band_col: Some("vmax_mm_per_us_std".into()),
            x_over_clock: true,
            y_over_kick: true,
            ..LineOptions::default()
        },
    };
    let fig = FigureOptions::new(dir.path("collapse"));
    let mut prov = Provenance::new("series", None, None);
    let items = [s(&steel).to_owned(), s(&soft).to_owned()];
    let panels = plot.load(&items, &fig, &mut prov).unwrap();
    let (a, b) = (&panels[0].curves[0], &panels[0].curves[1]);
    assert_eq!(a.x.len(), 300);
    for k in 0..300 {
        assert!((a.x[k] - b.x[k]).abs() <= 1e-12 * a.x[k].abs(), "x at {k}");
        assert!((a.y[k] - b.y[k]).abs() <= 1e-12, "y at {k}");
    }
    assert!((a.y[0] - 0.9).abs() < 1e-12, "|v_max|/v0 at t = 0");
    let band = b.band.as_ref().unwrap();
    assert!(
        band.iter().all(|e| (e - 0.05).abs() < 1e-12),
        "the band over v0"
    );
    // Without the scaling the curves differ: the test can fail.
    let plain = Lines {
        kind: chain_report::plot::series::Series,
        options: LineOptions {
            y_col: Some("vmax_mm_per_us_mean".into()),
            ..LineOptions::default()
        },
    };
    let panels = plain.load(&items, &fig, &mut prov).unwrap();
    assert!(panels[0].curves[1].x[1] > 2.0 * panels[0].curves[0].x[1]);
    // The band is drawn (one polygon per curve), on a log time axis too.
    let stem = dir.path("band");
    Tool::Report
        .run(&[
            "series",
            s(&steel),
            "--y-col",
            "vmax_mm_per_us_mean",
            "--band-col",
            "vmax_mm_per_us_std",
            "--x-scale",
            "log",
            "-o",
            s(&stem),
        ])
        .ok();
    let svg = std::fs::read_to_string(dir.path("band.svg")).unwrap();
    assert_eq!(svg.matches("<polygon").count(), 1, "one band");
    assert!(
        svg.contains("mean over members"),
        "the axis says it is a mean"
    );
    // A run of mixed grains has no clock factor.
    let toy = table("toy", None, 1e-4);
    let e = plot
        .load(&[s(&toy).to_owned()], &fig, &mut prov)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("--x-over-clock") && e.contains("toy.parquet"),
        "{e}"
    );
}
