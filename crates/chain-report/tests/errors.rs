//! Bad input and command-line mistakes: one line on stderr,
//! `chain-report: error: …`, exit status 1 for a file, 2 for the command
//! line, nothing written.

mod common;

use chain_testkit::{Tool, WorkDir};
use common::*;

#[test]
fn bad_input_is_one_line() {
    let dir = WorkDir::new();
    let nope = dir.path("nope.parquet");
    for kind in ["heatmap", "series", "kappa", "spectrum", "hist"] {
        Tool::Report
            .run(&[kind, "-o", s(&dir.path("x")), s(&nope)])
            .one_line_error(Tool::Report, &["nope.parquet"]);
    }
    Tool::Report
        .run(&[
            "scatter",
            "-o",
            s(&dir.path("x")),
            "--y",
            "/a",
            s(&dir.path("nope.json")),
        ])
        .one_line_error(Tool::Report, &["nope.json"]);
    // Not Parquet at all.
    let junk = dir.write("junk.parquet", "not parquet");
    Tool::Report
        .run(&["series", "-o", s(&dir.path("x")), s(&junk)])
        .one_line_error(Tool::Report, &["junk.parquet"]);
    // A fit: item that is not a chain-fit result names the file.
    let p = dir.path("ke.parquet");
    ke_density(&p, 5, 50, "x", 1.0);
    let not_fit = dir.write("not-a-fit.json", r#"{"model": "erfc", "parameters": {}}"#);
    Tool::Report
        .run(&[
            "series",
            "-o",
            s(&dir.path("x")),
            "--x-col",
            "t_us",
            "--y-col",
            "ke_norm",
            // One grain's line: a ke-density table holds every grain at each t.
            "--grain",
            "1",
            s(&p),
            &format!("fit:{}", s(&not_fit)),
        ])
        .one_line_error(Tool::Report, &["not-a-fit.json", "not a chain-fit result"]);
    // table: items belong to the point kinds.
    Tool::Report
        .run(&[
            "series",
            "-o",
            s(&dir.path("x")),
            &format!("table:{}", s(&p)),
        ])
        .one_line_error(Tool::Report, &["only scatter and means take table: items"]);
    // Output folder missing: named, nothing written.
    Tool::Report
        .run(&["heatmap", "-o", s(&dir.path("no/such/dir/fig")), s(&p)])
        .one_line_error(Tool::Report, &["no/such/dir"]);
    assert!(
        dir.files().iter().all(|f| !f.contains(".tmp-")),
        "{:?}",
        dir.files()
    );
    assert!(!dir.path("x.png").exists());
}

#[test]
fn command_line_mistakes_exit_2_and_help_exits_0() {
    let ran = Tool::Report.run(&["series", "--no-such-option", "a.parquet", "-o", "x"]);
    let line = ran.one_line_error(
        Tool::Report,
        &["--no-such-option", "(see chain-report --help)"],
    );
    assert!(!line.contains("error: error"), "{line}");
    assert_eq!(ran.code(), Some(2));
    let ran = Tool::Report.run(&[]);
    ran.one_line_error(Tool::Report, &["subcommand"]);
    assert_eq!(ran.code(), Some(2));
    let ran = Tool::Report.run(&["collect", "a.json", "-o", "x.parquet"]);
    ran.one_line_error(Tool::Report, &["collect"]);
    assert_eq!(ran.code(), Some(2), "collect moved to chain-fit");
    let ran = Tool::Report.run(&["series", "slope:x", "a.parquet", "-o", "x"]);
    ran.one_line_error(Tool::Report, &["slope:NUMBER"]);
    assert_eq!(ran.code(), Some(2));
    for args in [
        &["--help"][..],
        &["--version"],
        &["heatmap", "--help"],
        &["page", "--help"],
    ] {
        let ran = Tool::Report.run(args).ok();
        assert!(
            !ran.stdout().is_empty() && ran.stderr().is_empty(),
            "{args:?}"
        );
    }
}

/// Every error line stays short, whatever it echoes: values cut
/// (`chain_io::clip`), paths shown whole up to 200 characters, and the
/// binary's backstop ([`chain_report::one_line`]).
#[test]
fn long_values_are_cut_and_never_printed_raw() {
    let dir = WorkDir::new();
    let v = dir.path("vmax.parquet");
    vmax_table(&v, "steel-dw19", 19.0, 20_000.0, 5_000.0, 200);
    let long = "x".repeat(20_000);
    let out = dir.str("fig");
    let check = |args: &[&str], needles: &[&str]| {
        let ran = run_timeout(Tool::Report, args, 60);
        let line = ran.one_line_error(Tool::Report, needles);
        let start: String = line.chars().take(300).collect();
        assert!(
            line.chars().count() <= 700,
            "{} chars: {start}…",
            line.len()
        );
        assert!(!line.contains("Some("), "{start}…");
        assert!(!line.contains(&"x".repeat(300)), "{start}…");
    };
    check(
        &["series", s(&v), &format!("slope:{long}"), "-o", &out],
        &["slope:NUMBER"],
    );
    check(
        &["series", &format!("table:{long}"), "-o", &out],
        &["only scatter and means"],
    );
    check(
        &["scatter", "--y", &format!("/{long}"), s(&v), "-o", &out],
        &["vmax.parquet"],
    );
    check(
        &["scatter", "--y", &format!("bogus{long}"), s(&v), "-o", &out],
        &["value `bogus"],
    );
    check(
        &[
            "series",
            s(&v),
            "--y-range",
            &format!("1:{long}"),
            "-o",
            &out,
        ],
        &["--y-range"],
    );
    check(
        &["series", "--y-col", &long, s(&v), "-o", &out],
        &["vmax.parquet"],
    );
    check(
        &["series", &format!("{long}.parquet"), "-o", &out],
        &["xxx.parquet"],
    );
    // The page: an expected stem, an entry of the values file.
    std::fs::create_dir_all(dir.path("report")).unwrap();
    let page = dir.str("report/index.html");
    let root = dir.str(".");
    check(
        &[
            "page",
            "--figures",
            &root,
            "--fits",
            &root,
            "-o",
            &page,
            "--expect",
            &long,
        ],
        &["expected figure `xxx"],
    );
    let values = dir.write(
        "values.json",
        &serde_json::json!({"values": [{"id": long, "measured": 3}]}).to_string(),
    );
    check(
        &[
            "page",
            "--figures",
            &root,
            "--fits",
            &root,
            "--values",
            s(&values),
            "-o",
            &page,
        ],
        &["values.json", "must be an object"],
    );
    let values = dir.write("values.json", &format!("{{\"values\": [\"{long}\" 1]}}"));
    check(
        &[
            "page",
            "--figures",
            &root,
            "--fits",
            &root,
            "--values",
            s(&values),
            "-o",
            &page,
        ],
        &["values.json", "not valid JSON"],
    );
    assert!(!dir.path("report/index.html").exists());
}

/// Inputs that are not regular files (a pipe would block, a device never
/// ends) are refused before they are opened.
#[test]
fn pipes_and_devices_are_not_read() {
    let dir = WorkDir::new();
    let v = dir.path("vmax.parquet");
    vmax_table(&v, "steel-dw19", 19.0, 20_000.0, 5_000.0, 200);
    let fifo = dir.path("pipe.json");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    let table_fifo = dir.path("pipe.parquet");
    std::process::Command::new("mkfifo")
        .arg(&table_fifo)
        .status()
        .unwrap();
    let out = dir.str("fig");
    for args in [
        vec!["series", s(&v), &format!("fit:{}", s(&fifo)), "-o", &out],
        vec!["series", s(&table_fifo), "-o", &out],
        vec!["scatter", "--y", "/a", s(&fifo), "-o", &out],
        vec!["series", s(&v), "fit:/dev/zero", "-o", &out],
    ] {
        run_timeout(Tool::Report, &args, 60).one_line_error(Tool::Report, &["not a regular file"]);
    }
    std::fs::create_dir_all(dir.path("report")).unwrap();
    let root = dir.str(".");
    run_timeout(
        Tool::Report,
        &[
            "page",
            "--figures",
            &root,
            "--fits",
            &root,
            "--values",
            "/dev/zero",
            "-o",
            &dir.str("report/index.html"),
        ],
        60,
    )
    .one_line_error(Tool::Report, &["/dev/zero", "not a regular file"]);
    // A pipe among the figures and fits is skipped, not read.
    run_timeout(
        Tool::Report,
        &[
            "page",
            "--figures",
            &root,
            "--fits",
            &root,
            "-o",
            &dir.str("report/index.html"),
        ],
        60,
    )
    .ok();
}

/// A fit result whose embedded run record is broken (grains `[]`, a
/// negative or absent D_w, the record of the wrong type): every reader of
/// it — a point's value spec, a `fit:` overlay, the page's fit table —
/// gives one line naming the file and the field, never a panic.
#[test]
fn broken_run_records_in_fit_results_are_one_line() {
    let dir = WorkDir::new();
    let v = dir.path("vmax.parquet");
    vmax_table(&v, "steel-dw19", 19.0, 20_000.0, 5_000.0, 300);
    let good = dir.path("erfc.json");
    fit("erfc", &v, &[], &good);
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&good).unwrap()).unwrap();
    let run = &doc["provenance"]["run"];
    let last = |list: &str| run[list].as_array().unwrap().len() - 1;
    let right_wall = format!(
        "/provenance/run/contacts/{}/d_mm_us2_per_mg",
        last("contacts")
    );
    let end_grain = format!(
        "/provenance/run/grains/{}/material/density_mg_per_mm3",
        last("grains")
    );
    let edits: [(&str, serde_json::Value, &[&str]); 6] = [
        (
            "/provenance/run/grains",
            serde_json::json!([]),
            &["provenance.run", "grains"],
        ),
        (
            "/provenance/run/contacts",
            serde_json::json!([]),
            &["provenance.run", "contacts"],
        ),
        (
            "/provenance/run/grain_count",
            serde_json::json!(0),
            &["provenance.run", "grain_count"],
        ),
        (
            "/provenance/run",
            serde_json::json!("x"),
            &["provenance.run", "object"],
        ),
        (&right_wall, serde_json::json!(-1.0), &["D_w", "> 0"]),
        (
            &end_grain,
            serde_json::json!(0.0),
            &["density_mg_per_mm3", "> 0"],
        ),
    ];
    for (k, (pointer, value, needles)) in edits.into_iter().enumerate() {
        let mut bad = doc.clone();
        *bad.pointer_mut(pointer)
            .unwrap_or_else(|| panic!("{pointer}")) = value;
        let file = dir.write(&format!("bad{k}.json"), &bad.to_string());
        let name = format!("bad{k}.json");
        let mut want = vec![name.as_str()];
        want.extend_from_slice(needles);
        for kind in ["scatter", "means"] {
            let out = dir.path(&format!("{kind}{k}"));
            Tool::Report
                .run(&[
                    kind,
                    "x:rho-dw",
                    "y:/parameters/sigma_us/value",
                    s(&file),
                    "-o",
                    s(&out),
                ])
                .one_line_error(Tool::Report, &want);
            assert!(litter(dir.root(), &format!("{kind}{k}")).is_empty());
        }
    }
    // The page's table of fits reads every result: a broken record fails it.
    let fits = dir.path("fits");
    std::fs::create_dir_all(&fits).unwrap();
    let mut bad = doc.clone();
    bad["provenance"]["run"]["grains"] = serde_json::json!([]);
    std::fs::write(fits.join("bad.json"), bad.to_string()).unwrap();
    let figs = dir.path("figs");
    std::fs::create_dir_all(&figs).unwrap();
    Tool::Report
        .run(&[
            "page",
            "--figures",
            s(&figs),
            "--fits",
            s(&fits),
            "-o",
            s(&dir.path("index.html")),
        ])
        .one_line_error(Tool::Report, &["bad.json", "provenance.run"]);
    assert!(!dir.path("index.html").exists());
}
