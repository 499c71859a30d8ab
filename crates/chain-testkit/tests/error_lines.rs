//! Every tool's error line is one line of at most 200 characters, however
//! strange the file name it names: control characters are escaped
//! (`chain_io::cli::line`), never printed.

use chain_testkit::{Tool, WorkDir};

/// A file name with a newline (and an escape character) that does not
/// exist, as every tool's input: one line naming it, escaped.
#[test]
fn a_newline_in_a_path_stays_one_escaped_line() {
    let dir = WorkDir::new();
    let name = "bad\nname\u{1b}[2J.parquet";
    let json = "bad\nname\u{1b}[2J.json";
    let cases: [(Tool, Vec<&str>); 4] = [
        (Tool::Sim, vec!["run", json, "-o", "t.parquet"]),
        (Tool::Analyze, vec!["vmax", name, "-o", "v.parquet"]),
        (Tool::Fit, vec!["erfc", name, "-o", "f.json"]),
        (Tool::Report, vec!["series", name, "-o", "fig"]),
    ];
    for (tool, args) in cases {
        let ran = tool.run_in(dir.root(), &args);
        let line = ran.one_line_error(tool, &["bad\\nname\\u{1b}[2J."]);
        assert!(!line.contains('\u{1b}'), "{line}");
    }
    assert_eq!(dir.files(), Vec::<String>::new());
}

/// A path of thousands of characters: still one line of at most 200
/// characters (`one_line_error` checks the length), its start kept.
#[test]
fn a_long_path_is_cut_to_the_limit() {
    let dir = WorkDir::new();
    let name = format!("{}/x.parquet", "deep".repeat(1000));
    let ran = Tool::Analyze.run_in(dir.root(), &["vmax", &name, "-o", "v.parquet"]);
    ran.one_line_error(Tool::Analyze, &["chain-analyze: error: deepdeep"]);
}
