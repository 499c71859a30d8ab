//! The report page of the `chain-report` binary: figures, the paper's
//! values beside measured ones (from real chain-fit results), the fit
//! table, and the shipped `data/paper-values.json`.

mod common;

use chain_testkit::{Tool, WorkDir, repo_root};
use common::*;
use serde_json::json;

#[test]
fn page_shows_figures_values_and_fits() {
    let dir = WorkDir::new();
    let figs = dir.path("out");
    for sub in ["fig1", "fig5", "report"] {
        std::fs::create_dir_all(figs.join(sub)).unwrap();
    }
    let ke = figs.join("fig1/ke.parquet");
    ke_density(&ke, 8, 100, "steel-dw19", 19.0);
    Tool::Report
        .run(&[
            "heatmap",
            "-o",
            s(&figs.join("fig1/fig1")),
            s(&ke),
            "--title",
            "Kinetic energy density",
            "--caption",
            "Steel grains, rubber walls.",
        ])
        .ok();
    let fl = figs.join("fig5/fluct.parquet");
    fluctuation_table(&fl, "steel-dw19", 19.0, 500.0);
    Tool::Report
        .run(&["kappa", "-o", s(&figs.join("fig5/fig5a")), s(&fl)])
        .ok();
    let kappa_final = 0.15 + 500.0 / 50_000.0;
    // κ(∞) against N, κ ∝ N^-0.52, fitted by chain-fit.
    let ns: Vec<f64> = [10.0, 20.0, 38.0, 80.0, 160.0].to_vec();
    let ks: Vec<f64> = ns
        .iter()
        .enumerate()
        .map(|(i, n)| 1.2 * n.powf(-0.52) * (1.0 + 0.02 * (i as f64 * 2.0).sin()))
        .collect();
    let points = figs.join("fig5/kappa-n.parquet");
    chain_testkit::synthetic::write_f64_table(&points, &[("x", ns), ("y", ks)], vec![]);
    let fit_path = figs.join("fig5/kappa-n.json");
    let pl = fit("powerlaw", &points, &["--x", "x", "--y", "y"], &fit_path);
    let b = pl.value_with_error("b");
    assert!(b.starts_with("-0.5"), "{b}");
    let values = dir.write(
        "paper-values.json",
        &serde_json::to_string(&json!({
            "paper": "Test paper",
            "values": [
                {"id": "kappa-n38", "quantity": "κ(∞) at N = 38", "figure": "Fig. 5", "paper": "≈ 15 %",
                 "source": "it is ≈15% of the kinetic energy value", "check": {"range": [0.1, 0.2]},
                 "measured": {"file": "fig5/fluct.parquet", "value": "/kappa_final", "label": "D_w = 19"}},
                {"id": "kappa-exp", "quantity": "exponent of κ(∞) ~ N^b", "figure": "Fig. 5b", "paper": "−0.5",
                 "source": "κ ~ N^-0.5", "prediction": {"text": "−0.5", "basis": "central limit"}, "check": {"value": -0.5},
                 "measured": [{"file": "fig5/kappa-n.json", "value": "/parameters/b/value", "stderr": "/parameters/b/stderr"},
                              {"file": "fig5/not-built.json", "value": "/parameters/b/value"}]},
                {"id": "kappa-shown", "quantity": "κ(∞), no number stated", "figure": "Fig. 5", "paper": "levels off",
                 "source": "levels off at a constant value",
                 "measured": {"file": "fig5/fluct.parquet", "value": "/kappa_final", "label": "D_w = 19"}},
                {"id": "delay", "quantity": "rebound delay", "figure": "Fig. 1", "paper": "≈ 1600 µs", "source": "≈1600 µs for D_w = 19"}
            ]
        }))
        .unwrap(),
    );
    let page = figs.join("report/index.html");
    let page_args = |expect: &'static str| {
        vec![
            "page".to_owned(),
            "--figures".into(),
            s(&figs).into(),
            "--values".into(),
            s(&values).into(),
            "--fits".into(),
            s(&figs).into(),
            "-o".into(),
            s(&page).into(),
            "--expect".into(),
            expect.into(),
        ]
    };
    let args = page_args("fig1,fig5a");
    Tool::Report
        .run(&args.iter().map(String::as_str).collect::<Vec<_>>())
        .ok();
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(
        html.contains("<img src=\"fig1.png\"") && html.contains("<img src=\"fig5a.png\""),
        "{html}"
    );
    assert!(html.find("fig1.png").unwrap() < html.find("fig5a.png").unwrap());
    assert!(figs.join("report/fig1.png").is_file() && figs.join("report/fig5a.svg").is_file());
    assert!(html.contains("Reproducing: Test paper."));
    assert!(html.contains("Steel grains, rubber walls."));
    let kappa = chain_io::numfmt::short_number(kappa_final);
    assert!(html.contains(&format!("D_w = 19: {kappa}")), "κ measured");
    assert!(
        html.contains(&format!("fig5/kappa-n.json: {b}")),
        "exponent measured"
    );
    assert!(html.contains("−0.5 (central limit)"), "prediction");
    // κ(∞) inside the stated range agrees; the exponent, fitted to data made
    // with N^-0.52, is 2.2 classical s.e. from −0.5 and differs; a value
    // with no stated number is shown.
    assert_eq!(html.matches("class=\"agrees\"").count(), 1, "{html}");
    assert_eq!(html.matches("class=\"shown\"").count(), 1, "{html}");
    assert_eq!(html.matches("class=\"differs\"").count(), 1, "{html}");
    assert!(html.contains(">differs (2.2 s.e.)</span>"), "{html}");
    assert_eq!(
        html.matches("<b>The check.</b>").count(),
        1,
        "the criterion, once"
    );
    assert!(
        html.contains("classical s.e., assumes independent residuals"),
        "{html}"
    );
    assert!(html.contains("not built (fig5/not-built.json)"));
    assert!(html.contains("≈1600 µs for D_w = 19"));
    // The fit table: every chain-fit result, its parameters with units.
    assert!(
        html.contains("<td>fig5/kappa-n.json</td><td></td><td>powerlaw</td>"),
        "{html}"
    );
    assert!(html.contains(&format!("b = {b} <br>")), "{html}");
    assert!(html.contains("1 fit results"));
    assert!(
        !html.contains("http://") && !html.contains("https://"),
        "self-contained"
    );
    // Expecting a figure that is not there fails with one line.
    let args = page_args("fig2");
    Tool::Report
        .run(&args.iter().map(String::as_str).collect::<Vec<_>>())
        .one_line_error(
            Tool::Report,
            &["expected figure `fig2` not found", "fig1, fig5a"],
        );
    // A chain-fit result that no longer reads as one fails the page.
    std::fs::write(
        figs.join("fig5/drifted.json"),
        r#"{"schema": "chain-fit/1", "model": "powerlaw"}"#,
    )
    .unwrap();
    let args = page_args("fig1");
    Tool::Report
        .run(&args.iter().map(String::as_str).collect::<Vec<_>>())
        .one_line_error(Tool::Report, &["drifted.json", "not a chain-fit result"]);
}

#[test]
fn shipped_paper_values_are_well_formed() {
    let path = repo_root().join("data/paper-values.json");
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
            chain_io::pick::ValueSpec::parse(m["value"].as_str().unwrap()).unwrap();
            if let Some(s) = m["stderr"].as_str() {
                chain_io::pick::ValueSpec::parse(s).unwrap();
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
    let dir = WorkDir::new();
    std::fs::create_dir_all(dir.path("out/report")).unwrap();
    let page = dir.path("out/report/index.html");
    let out = dir.path("out");
    Tool::Report
        .run(&[
            "page",
            "--figures",
            s(&out),
            "--values",
            s(&path),
            "--fits",
            s(&out),
            "-o",
            s(&page),
        ])
        .ok();
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.contains("≈1600 µs for D_w = 19"));
    assert!(html.contains("not built (fig10/spectrum-n39.parquet)"));
    assert!(!html.contains("class=\"agrees\"") && !html.contains("class=\"differs\""));
    assert!(
        html.contains("No chain-fit results were found.")
            && html.contains("No figures were found.")
    );
}

#[test]
fn page_beside_its_figures_without_values() {
    // As the --help example does: figures, fits and the page in one folder.
    let dir = WorkDir::new();
    let v = dir.path("vmax.parquet");
    vmax_table(&v, "steel-dw19", 19.0, 20_000.0, 5_000.0, 1000);
    Tool::Report
        .run_in(
            dir.root(),
            &["series", "vmax.parquet", "--title", "Fig. 3", "-o", "fig3"],
        )
        .ok();
    fit("erfc", &v, &[], &dir.path("erfc.json"));
    Tool::Report
        .run_in(
            dir.root(),
            &[
                "page",
                "--figures",
                ".",
                "--fits",
                ".",
                "-o",
                "index.html",
                "--expect",
                "fig3",
            ],
        )
        .ok();
    let html = std::fs::read_to_string(dir.path("index.html")).unwrap();
    assert!(html.contains("<img src=\"fig3.png\""), "{html}");
    assert!(html.contains("1 figures, 1 fit results"), "{html}");
    assert!(
        !html.contains("id=\"values\""),
        "no values table without --values"
    );
    assert!(html.contains("no values file"));
    // The figures were "copied" onto themselves, whole.
    assert_eq!(png_info(&dir.path("fig3.png")).0, 640);
}

/// A folder with one figure (`stem`) and the page's folder `report/`.
fn one_figure(dir: &WorkDir, stem: &str) -> std::path::PathBuf {
    let figs = dir.path("out");
    std::fs::create_dir_all(figs.join("report")).unwrap();
    let v = figs.join("vmax.parquet");
    vmax_table(&v, "steel-dw19", 19.0, 20_000.0, 5_000.0, 300);
    Tool::Report
        .run(&["series", s(&v), "-o", s(&figs.join(stem))])
        .ok();
    figs
}

fn page_of(figs: &std::path::Path) -> chain_testkit::Ran {
    run_timeout(
        Tool::Report,
        &[
            "page",
            "--figures",
            s(figs),
            "--fits",
            s(figs),
            "-o",
            s(&figs.join("report/index.html")),
        ],
        60,
    )
}

/// Every `href` and `src` of a page.
fn links(html: &str) -> Vec<String> {
    let mut out = Vec::new();
    for attr in ["href=\"", "src=\""] {
        for (i, _) in html.match_indices(attr) {
            let rest = &html[i + attr.len()..];
            out.push(rest[..rest.find('"').unwrap()].to_owned());
        }
    }
    out
}

#[test]
fn figure_names_never_become_schemes_or_paths() {
    let dir = WorkDir::new();
    let stem = "javascript:alert(document.domain)%2F%2F";
    let figs = one_figure(&dir, stem);
    page_of(&figs).ok();
    let html = std::fs::read_to_string(figs.join("report/index.html")).unwrap();
    let links = links(&html);
    assert!(links.iter().any(|l| l.ends_with(".svg")), "{links:?}");
    for l in &links {
        // A fragment, or a relative file name: no scheme, no folder.
        assert!(
            l.starts_with('#') || !(l.contains(':') || l.contains('/') || l.starts_with('.')),
            "{l}"
        );
    }
    assert!(!html.contains("javascript:alert(document.domain)%2F%2F.svg\""));
    let encoded = "javascript%3Aalert%28document.domain%29%252F%252F";
    assert!(html.contains(&format!("src=\"{encoded}.png\"")), "{html}");
    assert!(html.contains(&format!("href=\"{encoded}.svg\"")), "{html}");
    // The links name the copies beside the page.
    assert!(figs.join(format!("report/{stem}.svg")).is_file());
    assert!(figs.join(format!("report/{stem}.png")).is_file());
}

#[test]
fn names_the_page_cannot_link_are_refused() {
    let dir = WorkDir::new();
    let figs = one_figure(&dir, "fig3");
    // A sidecar in a folder whose name holds a newline: the duplicate stem
    // would get that folder's name as a prefix.
    let odd = figs.join("a\nb");
    std::fs::create_dir_all(&odd).unwrap();
    for ext in ["png", "svg", "json"] {
        std::fs::copy(
            figs.join(format!("fig3.{ext}")),
            odd.join(format!("fig3.{ext}")),
        )
        .unwrap();
    }
    page_of(&figs).one_line_error(Tool::Report, &["fig3.json", "not a plain file name"]);
    assert!(!figs.join("report/index.html").exists());
    assert!(
        std::fs::read_dir(figs.join("report"))
            .unwrap()
            .next()
            .is_none(),
        "nothing copied"
    );
}

#[test]
fn only_the_images_chain_report_wrote_are_published() {
    let dir = WorkDir::new();
    let figs = one_figure(&dir, "fig3");
    let svg_path = figs.join("fig3.svg");
    let svg = std::fs::read_to_string(&svg_path).unwrap();
    let evil = svg.replacen("</svg>", "<script>alert(document.domain)</script></svg>", 1);
    let side_path = figs.join("fig3.json");
    let side = std::fs::read_to_string(&side_path).unwrap();
    let report = figs.join("report");
    let nothing_published = || {
        assert!(!report.join("index.html").exists());
        assert!(
            std::fs::read_dir(&report).unwrap().next().is_none(),
            "nothing copied"
        );
    };
    // An SVG changed after chain-report wrote it: its hash differs.
    std::fs::write(&svg_path, &evil).unwrap();
    page_of(&figs).one_line_error(Tool::Report, &["fig3.svg", "sha256"]);
    nothing_published();
    // A sidecar forged to match: the SVG holds what chain-report never writes.
    let forged = side.replace(
        &chain_report::sha256_hex(svg.as_bytes()),
        &chain_report::sha256_hex(evil.as_bytes()),
    );
    assert_ne!(forged, side);
    std::fs::write(&side_path, &forged).unwrap();
    page_of(&figs).one_line_error(Tool::Report, &["fig3.svg", "<script>", "not published"]);
    nothing_published();
    // An event handler on an element chain-report does write.
    let evil = svg.replacen("<rect ", "<rect onload=\"alert(1)\" ", 1);
    std::fs::write(&svg_path, &evil).unwrap();
    std::fs::write(
        &side_path,
        side.replace(
            &chain_report::sha256_hex(svg.as_bytes()),
            &chain_report::sha256_hex(evil.as_bytes()),
        ),
    )
    .unwrap();
    page_of(&figs).one_line_error(Tool::Report, &["fig3.svg", "onload"]);
    nothing_published();
    // A "PNG" that is a web page.
    std::fs::write(&svg_path, &svg).unwrap();
    std::fs::write(&side_path, &side).unwrap();
    std::fs::write(
        figs.join("fig3.png"),
        "<html><script>alert(1)</script></html>",
    )
    .unwrap();
    page_of(&figs).one_line_error(Tool::Report, &["fig3.png", "sha256"]);
    nothing_published();
    // A sidecar that names chain-report but lists no images.
    let v = figs.join("vmax.parquet");
    Tool::Report
        .run(&["series", s(&v), "-o", s(&figs.join("fig3"))])
        .ok();
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&side_path).unwrap()).unwrap();
    doc.as_object_mut().unwrap().remove("images");
    std::fs::write(&side_path, doc.to_string()).unwrap();
    page_of(&figs).one_line_error(Tool::Report, &["fig3.json", "images"]);
    nothing_published();
    // Drawn again, it is published.
    Tool::Report
        .run(&["series", s(&v), "-o", s(&figs.join("fig3"))])
        .ok();
    page_of(&figs).ok();
    assert_eq!(
        std::fs::read(report.join("fig3.svg")).unwrap(),
        std::fs::read(&svg_path).unwrap()
    );
}

/// Symbolic links that make the folders a loop (`l1 -> .`, `l2 -> .`):
/// the page walks each folder once and finishes, with the figure once;
/// a chain of folders deeper than any the pipelines write is an error.
#[cfg(unix)]
#[test]
fn folder_loops_are_walked_once_and_depth_is_bounded() {
    let dir = WorkDir::new();
    let figs = one_figure(&dir, "fig3");
    std::os::unix::fs::symlink(".", figs.join("l1")).unwrap();
    std::os::unix::fs::symlink(".", figs.join("l2")).unwrap();
    std::os::unix::fs::symlink("..", figs.join("report/up")).unwrap();
    page_of(&figs).ok();
    let html = std::fs::read_to_string(figs.join("report/index.html")).unwrap();
    assert_eq!(html.matches("src=\"fig3.png\"").count(), 1, "{html}");
    let mut deep = dir.path("deep");
    for _ in 0..=chain_report::page::discover::MAX_DEPTH {
        deep.push("d");
    }
    std::fs::create_dir_all(&deep).unwrap();
    let root = dir.path("deep");
    run_timeout(
        Tool::Report,
        &[
            "page",
            "--figures",
            s(&root),
            "--fits",
            s(&root),
            "-o",
            s(&dir.path("deep.html")),
        ],
        60,
    )
    .one_line_error(Tool::Report, &["folders deep"]);
    assert!(!dir.path("deep.html").exists());
}

/// Control characters in a title, a caption, an axis label, a legend or
/// an input's file name never reach the SVG or the page: the SVG is
/// well-formed XML, and an SVG holding one is not published.
#[test]
fn control_characters_never_reach_svg_or_html() {
    let dir = WorkDir::new();
    let figs = dir.path("out");
    std::fs::create_dir_all(figs.join("report")).unwrap();
    let v = figs.join("vmax\u{7}\u{1b}.parquet");
    vmax_table(&v, "steel-dw19", 19.0, 20_000.0, 5_000.0, 300);
    Tool::Report
        .run(&[
            "series",
            "--title",
            "a\u{1b}b",
            "--caption",
            "c\u{1f}d\u{85}e",
            "--y-label",
            "y\u{8}z",
            "label:l\u{1}m",
            s(&v),
            "-o",
            s(&figs.join("fig1")),
        ])
        .ok();
    let svg = std::fs::read_to_string(figs.join("fig1.svg")).unwrap();
    let bad = |t: &str| t.chars().find(|&c| c.is_control() && c != '\n');
    assert_eq!(bad(&svg), None, "{svg}");
    for text in ["ab", "yz", "lm"] {
        assert!(svg.contains(text), "{text}");
    }
    chain_report::page::publish::check_svg(&svg).unwrap();
    page_of(&figs).ok();
    let html = std::fs::read_to_string(figs.join("report/index.html")).unwrap();
    assert_eq!(bad(&html), None);
    assert!(html.contains("ab") && html.contains("cde"), "{html}");
    let copy = std::fs::read_to_string(figs.join("report/fig1.svg")).unwrap();
    assert_eq!(bad(&copy), None);
}
