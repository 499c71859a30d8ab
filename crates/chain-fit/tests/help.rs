//! Every worked example of `chain-fit --help` and `chain-fit SUB --help`
//! runs, in order, in a fresh folder holding only the fixtures the
//! examples may use (`my-chain.json`, `traj.parquet`, `toy39.parquet`),
//! and fits in 80 columns (clap wraps wider lines, which would break them).
//! The rules are the team's (an example is a line of the `Examples:`
//! section starting with a chain tool; ` \` continues it; `#` is a comment).
//! The docs' table of the sweep columns matches the code.

use std::time::Instant;

use chain_testkit::{Tool, WorkDir, repo_root, shell};

const TOOLS: [&str; 4] = ["chain-sim", "chain-analyze", "chain-fit", "chain-report"];

/// N = 38 steel grains between D_w = 19 walls, 20 000 µs, every 10 µs.
const MY_CHAIN: &str = r#"{"grains": [{"count": 38, "radius_mm": 6.0, "material": "stainless-steel"}],
 "walls": {"left": {"d_w": 19.0}, "right": {"d_w": 19.0}},
 "kicks": [{"grain": 1, "v_mm_per_us": 9.899e-5}],
 "dt_us": "auto", "t_end_us": 20000.0, "sample_every_us": 10.0}"#;

fn fixtures(dir: &WorkDir) {
    dir.write("my-chain.json", MY_CHAIN);
    Tool::Sim
        .run_in(
            dir.root(),
            &["run", "my-chain.json", "-q", "-o", "traj.parquet"],
        )
        .ok();
    Tool::Sim
        .run_in(
            dir.root(),
            &[
                "run",
                "preset:toy-n39-3-rubber",
                "--t-end-us",
                "20000",
                "--sample-every-us",
                "5",
                "-q",
                "-o",
                "toy39.parquet",
            ],
        )
        .ok();
}

/// The example command lines of a help page, continuations joined.
fn examples(help: &str) -> Vec<String> {
    let mut lines = help.lines().skip_while(|l| l.trim_end() != "Examples:");
    lines.next();
    let section: Vec<&str> = lines
        .take_while(|l| l.is_empty() || l.starts_with(' '))
        .collect();
    let mut out = Vec::new();
    let mut current: Option<String> = None;
    for line in section {
        let text = line.trim();
        if let Some(mut c) = current.take() {
            c.push(' ');
            c.push_str(text.trim_end_matches('\\').trim_end());
            if text.ends_with(" \\") {
                current = Some(c);
            } else {
                out.push(c);
            }
            continue;
        }
        let indented = line.starts_with("  ");
        if !indented || !TOOLS.iter().any(|t| text.starts_with(t)) {
            continue;
        }
        if text.ends_with(" \\") {
            current = Some(text.trim_end_matches('\\').trim_end().to_owned());
        } else {
            out.push(text.to_owned());
        }
    }
    assert!(current.is_none(), "an example ends with a continuation");
    out
}

fn help(args: &[&str]) -> String {
    Tool::Fit.run(args).ok().stdout()
}

/// The subcommands listed by `chain-fit --help`.
fn subcommands() -> Vec<String> {
    help(&["--help"])
        .lines()
        .skip_while(|l| l.trim() != "Commands:")
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next().map(str::to_owned))
        .filter(|s| s != "help")
        .collect()
}

#[test]
fn every_help_example_runs() {
    let template = WorkDir::new();
    fixtures(&template);
    let subs = subcommands();
    assert_eq!(
        subs,
        [
            "erfc",
            "powerlaw",
            "line",
            "quadratic",
            "maxwell",
            "collect"
        ]
    );
    let mut pages = vec![vec!["--help".to_owned()]];
    pages.extend(subs.iter().map(|s| vec![s.clone(), "--help".to_owned()]));
    for page in pages {
        let args: Vec<&str> = page.iter().map(String::as_str).collect();
        let text = help(&args);
        for line in text.lines().skip_while(|l| l.trim_end() != "Examples:") {
            assert!(
                line.chars().count() <= 80,
                "chain-fit {}: wider than 80 columns: {line}",
                page.join(" ")
            );
        }
        let lines = examples(&text);
        assert!(
            !lines.is_empty(),
            "chain-fit {}: no examples",
            page.join(" ")
        );
        let dir = WorkDir::new();
        for f in ["my-chain.json", "traj.parquet", "toy39.parquet"] {
            std::fs::copy(template.path(f), dir.path(f)).unwrap();
        }
        for example in lines {
            let start = Instant::now();
            shell(dir.root(), &example).ok();
            let took = start.elapsed().as_secs_f64();
            println!("{took:6.2} s  {example}");
            assert!(
                took < 5.0,
                "`{example}` took {took:.1} s (keep examples under 5 s)"
            );
        }
    }
}

/// docs/fit.md lists the sweep table's fixed columns in the order the code
/// writes them, and the collect table's columns.
#[test]
fn docs_name_the_sweep_and_collect_columns() {
    let doc = std::fs::read_to_string(repo_root().join("docs/fit.md")).unwrap();
    let section = |title: &str| -> String {
        let start = doc
            .find(title)
            .unwrap_or_else(|| panic!("docs/fit.md has no `{title}`"));
        let rest = &doc[start + title.len()..];
        rest[..rest.find("\n## ").unwrap_or(rest.len())].to_owned()
    };
    let sweep = section("## Sweep table");
    let mut at = 0;
    for name in chain_fit::sweep::LEADING
        .iter()
        .chain(chain_fit::sweep::RUN_COLUMNS.iter())
    {
        let pos = sweep[at..].find(&format!("`{name}`")).unwrap_or_else(|| {
            panic!("docs/fit.md, Sweep table: `{name}` missing or out of order")
        });
        at += pos;
    }
    let collect = section("## collect");
    let mut at = 0;
    for name in chain_fit::collect::COLUMNS {
        let pos = collect[at..]
            .find(&format!("`{name}`"))
            .unwrap_or_else(|| panic!("docs/fit.md, collect: `{name}` missing or out of order"));
        at += pos;
    }
}
