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
