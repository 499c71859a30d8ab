//! Every worked example shown by every `--help` of every tool runs.
//!
//! For each tool and each of its help pages (`TOOL --help` and
//! `TOOL SUB --help` for every subcommand), the example lines of its
//! `Examples:` section run in order with bash in a fresh folder holding the
//! fixtures below. An example line starts with two or more spaces and then
//! a chain tool's name; a line ending in ` \` continues on the next line;
//! comments (`#`) and prose are skipped. Examples may use files written by
//! earlier examples of the same page.
//!
//! Fixtures: `my-chain.json` (N = 38 steel grains between D_w = 19 walls,
//! 20 000 µs, a sample every 10 µs), `traj.parquet` (its trajectory),
//! `toy39.parquet` (preset toy-n39-3-rubber, 20 000 µs, a sample every 5 µs).

use std::path::Path;

use chain_testkit::{Tool, WorkDir, shell};

const MY_CHAIN: &str = r#"{
  "name": "steel chain, rubber walls (test fixture)",
  "grains": [{"count": 38, "radius_mm": 6.0, "material": "stainless-steel"}],
  "walls": {"left": {"d_w": 19.0}, "right": {"d_w": 19.0}},
  "kicks": [{"grain": 1, "v_mm_per_us": 9.899e-5}],
  "dt_us": "auto",
  "t_end_us": 20000.0,
  "sample_every_us": 10.0
}
"#;

const TOOLS: [&str; 4] = ["chain-sim", "chain-analyze", "chain-fit", "chain-report"];

fn fixtures(dir: &WorkDir) {
    dir.write("my-chain.json", MY_CHAIN);
    shell(
        dir.root(),
        "chain-sim run my-chain.json -q -o traj.parquet && \
         chain-sim run preset:toy-n39-3-rubber --t-end-us 20000 --sample-every-us 5 -q -o toy39.parquet",
    )
    .ok();
}

/// The example command lines of one help text.
fn examples(help: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_examples = false;
    let mut pending = String::new();
    for line in help.lines() {
        let trimmed = line.trim_start();
        if !line.starts_with(' ') && !line.is_empty() {
            in_examples = trimmed.starts_with("Example");
            continue;
        }
        if trimmed.starts_with("Example") {
            in_examples = true;
            continue;
        }
        if !in_examples {
            continue;
        }
        if !pending.is_empty() {
            pending.push(' ');
            pending.push_str(trimmed.trim_end_matches('\\').trim());
            if !trimmed.ends_with('\\') {
                out.push(std::mem::take(&mut pending));
            }
            continue;
        }
        let indent = line.len() - trimmed.len();
        if indent < 2 || !TOOLS.iter().any(|t| trimmed.starts_with(&format!("{t} "))) {
            continue;
        }
        if trimmed.ends_with('\\') {
            pending = trimmed.trim_end_matches('\\').trim().to_owned();
        } else {
            out.push(trimmed.to_owned());
        }
    }
    out
}

/// The subcommands listed under `Commands:` of a top-level help.
fn subcommands(help: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_commands = false;
    for line in help.lines() {
        if line.starts_with("Commands:") {
            in_commands = true;
            continue;
        }
        if in_commands {
            if !line.starts_with("  ") {
                if !line.trim().is_empty() {
                    in_commands = false;
                }
                continue;
            }
            let name = line.split_whitespace().next().unwrap_or("");
            if !name.is_empty() && name != "help" && !line.starts_with("    ") {
                out.push(name.to_owned());
            }
        }
    }
    out
}

fn run_page(fixture: &Path, page: &str, lines: &[String], failures: &mut Vec<String>) {
    let dir = WorkDir::new();
    for f in ["my-chain.json", "traj.parquet", "toy39.parquet"] {
        std::fs::copy(fixture.join(f), dir.path(f)).unwrap();
    }
    for line in lines {
        let ran = shell(dir.root(), line);
        if !ran.output.status.success() {
            failures.push(format!(
                "{page}: `{line}` failed ({:?}): {}",
                ran.code(),
                ran.stderr().lines().last().unwrap_or("")
            ));
        }
    }
}

#[test]
fn every_help_example_runs() {
    let fixture = WorkDir::new();
    fixtures(&fixture);
    let mut failures = Vec::new();
    let mut total = 0;
    for tool in Tool::ALL {
        let top = tool.run(&["--help"]).ok().stdout();
        let mut pages = vec![(format!("{} --help", tool.name()), top.clone())];
        for sub in subcommands(&top) {
            let help = tool.run(&[&sub, "--help"]).ok().stdout();
            pages.push((format!("{} {sub} --help", tool.name()), help));
        }
        let mut tool_examples = 0;
        for (page, help) in &pages {
            // clap wraps help text to the terminal: an example line wider
            // than 80 columns breaks on a standard terminal, and a broken
            // example does not paste.
            for line in help.lines().filter(|l| {
                let t = l.trim_start();
                TOOLS.iter().any(|tool| t.starts_with(&format!("{tool} ")))
            }) {
                if line.chars().count() > 80 {
                    failures.push(format!(
                        "{page}: example wider than 80 columns (continue it with ` \\`): {line}"
                    ));
                }
            }
            let lines = examples(help);
            tool_examples += lines.len();
            total += lines.len();
            run_page(fixture.root(), page, &lines, &mut failures);
        }
        assert!(
            tool_examples >= pages.len(),
            "{}: {tool_examples} examples on {} help pages: every page should show at least one",
            tool.name(),
            pages.len()
        );
    }
    assert!(
        failures.is_empty(),
        "{} of {total} help examples failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn example_extraction() {
    let help = "Usage: x\n\nExamples:\n  # a comment\n  chain-sim run a.json \\\n      -o b.parquet\n  chain-fit erfc b.parquet | jq .\nprose here\n    chain-report page --figures out\n";
    assert_eq!(
        examples(help),
        vec![
            "chain-sim run a.json -o b.parquet",
            "chain-fit erfc b.parquet | jq .",
        ]
    );
}
