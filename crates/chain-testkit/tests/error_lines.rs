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

/// A table of the wrong kind is named as what it is, from its own stage
/// records: `summary` (which reads a trajectory) given a fluctuation
/// table, `chain-fit erfc` given one, and `chain-report heatmap` given a
/// vmax table each say "the file is a … table (chain-analyze …)", with
/// the column they needed.
#[test]
fn a_table_of_the_wrong_kind_is_named_by_its_kind() {
    use chain_io::{STAGES_KEY, StageRecord, ToolInfo};
    let dir = WorkDir::new();
    let stages = |stage: &str| {
        let records = vec![
            StageRecord {
                tool: ToolInfo::new("chain-sim", "0.1.0"),
                stage: "run".into(),
                input: "steel38.json".into(),
                parameters: serde_json::json!({}),
            },
            StageRecord {
                tool: ToolInfo::new("chain-analyze", "0.1.0"),
                stage: stage.into(),
                input: "t.parquet".into(),
                parameters: serde_json::json!({}),
            },
        ];
        vec![(
            STAGES_KEY.to_owned(),
            serde_json::to_string(&records).unwrap(),
        )]
    };
    let fluct: Vec<(&str, Vec<f64>)> = [
        "window",
        "t_start_us",
        "t_end_us",
        "member",
        "samples",
        "sigma_k",
        "kappa",
    ]
    .iter()
    .map(|c| (*c, vec![1.0, 2.0]))
    .collect();
    chain_testkit::synthetic::write_f64_table(
        &dir.path("fl.parquet"),
        &fluct,
        stages("fluctuation"),
    );
    let kind = "the file is a fluctuation table (chain-analyze fluctuation): window, t_start_us";
    // A long path too: the kind survives the cut to 200 characters.
    let deep = format!("{}/fl.parquet", "deep".repeat(20));
    std::fs::create_dir_all(dir.path(&"deep".repeat(20))).unwrap();
    Tool::Analyze
        .run_in(dir.root(), &["summary", "fl.parquet"])
        .one_line_error(Tool::Analyze, &["fl.parquet: column `t_us`: missing", kind]);
    std::fs::copy(dir.path("fl.parquet"), dir.path(&deep)).unwrap();
    Tool::Analyze
        .run_in(dir.root(), &["summary", &deep])
        .one_line_error(Tool::Analyze, &["column `t_us`: missing", kind]);
    Tool::Fit
        .run_in(dir.root(), &["erfc", "fl.parquet", "-o", "f.json"])
        .one_line_error(Tool::Fit, &["fl.parquet: column `t_us`: missing", kind]);
    let vmax: Vec<(&str, Vec<f64>)> = ["t_us", "member", "vmax_mm_per_us", "grain"]
        .iter()
        .map(|c| (*c, vec![1.0, 2.0]))
        .collect();
    chain_testkit::synthetic::write_f64_table(&dir.path("v.parquet"), &vmax, stages("vmax"));
    Tool::Report
        .run_in(dir.root(), &["heatmap", "v.parquet", "-o", "fig"])
        .one_line_error(
            Tool::Report,
            &["v.parquet", "the file is a vmax table (chain-analyze vmax)"],
        );
    // A file without stage records is described by its columns only.
    chain_testkit::synthetic::write_f64_table(&dir.path("bare.parquet"), &fluct, vec![]);
    Tool::Analyze
        .run_in(dir.root(), &["summary", "bare.parquet"])
        .one_line_error(
            Tool::Analyze,
            &["column `t_us`: missing", "the file has: window"],
        );
}
