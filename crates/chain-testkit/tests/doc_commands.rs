//! Every command of the README and of docs/guide.md runs, as written.
//!
//! Each document's ```` ```sh ```` blocks run line by line with bash, in
//! order, in one fresh folder per document (later lines read what earlier
//! ones wrote), the workspace's binaries first on PATH and the repository's
//! `pipelines/` linked in (for the sweep files the guide names). A line
//! ending in ` \` continues on the next; comments and blank lines are
//! skipped. The guide's first ```` ```json ```` block, the run description
//! it explains, is the folder's `my-chain.json`, so the example is run too.
//!
//! A `make` line is not run here (the main job takes half an hour): each
//! must be one that CI runs, listed in [`MAKE_IN_CI`] with the text of
//! `.ci/run` that runs it, and that text must be in `.ci/run`. The Python
//! blocks run in `python/tests/test_api.py`, after these same commands.

use chain_testkit::{WorkDir, repo_root, shell};

const DOCS: [&str; 2] = ["README.md", "docs/guide.md"];

/// The `make` commands the documents may name, each with the line of
/// `.ci/run` that runs it (the main job as its reduced QUICK=1 form).
const MAKE_IN_CI: [(&str, &str); 3] = [
    ("make -j2 all", "make -j2 all QUICK=1"),
    ("make test", "make test"),
    ("make install", "make install PREFIX="),
];

const TOOLS: [&str; 4] = ["chain-sim", "chain-analyze", "chain-fit", "chain-report"];

/// The fenced blocks of `lang` in `text`, in order.
fn blocks(text: &str, lang: &str) -> Vec<String> {
    let open = format!("```{lang}\n");
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(start) = rest.find(&open) {
        let body = &rest[start + open.len()..];
        let end = body.find("```").expect("a closed block");
        out.push(body[..end].to_owned());
        rest = &body[end + 3..];
    }
    out
}

/// The command lines of a shell block: continuations joined, comments,
/// blank lines and trailing comments dropped where the line is a `make`.
fn command_lines(block: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut pending = String::new();
    for line in block.lines() {
        let t = line.trim();
        if pending.is_empty() && (t.is_empty() || t.starts_with('#')) {
            continue;
        }
        if let Some(head) = t.strip_suffix('\\') {
            pending.push_str(head.trim());
            pending.push(' ');
            continue;
        }
        pending.push_str(t);
        out.push(std::mem::take(&mut pending));
    }
    out
}

/// A `make` line without its comment.
fn make_command(line: &str) -> &str {
    line.split(" #").next().unwrap_or(line).trim()
}

#[test]
fn every_documented_command_runs() {
    let root = repo_root();
    let ci = std::fs::read_to_string(root.join(".ci/run")).unwrap();
    let mut failures = Vec::new();
    let mut total = 0;
    for doc in DOCS {
        let text = std::fs::read_to_string(root.join(doc)).unwrap();
        let dir = WorkDir::new();
        std::os::unix::fs::symlink(root.join("pipelines"), dir.path("pipelines")).unwrap();
        if let Some(config) = blocks(&text, "json").first().filter(|_| doc != "README.md") {
            dir.write("my-chain.json", config);
        }
        let lines: Vec<String> = blocks(&text, "sh")
            .iter()
            .flat_map(|b| command_lines(b))
            .collect();
        for line in &lines {
            let first = line.split_whitespace().next().unwrap_or("");
            if first == "make" {
                let cmd = make_command(line);
                match MAKE_IN_CI.iter().find(|(m, _)| *m == cmd) {
                    Some((_, in_ci)) if ci.contains(in_ci) => {}
                    Some((_, in_ci)) => {
                        failures.push(format!("{doc}: `{cmd}`: .ci/run no longer runs `{in_ci}`"))
                    }
                    None => failures.push(format!(
                        "{doc}: `{cmd}` is not one of the make commands CI runs"
                    )),
                }
                continue;
            }
            if !TOOLS.contains(&first) {
                failures.push(format!(
                    "{doc}: `{line}`: not a chain tool or a make command CI runs"
                ));
                continue;
            }
            total += 1;
            let ran = shell(dir.root(), line);
            if !ran.output.status.success() {
                failures.push(format!(
                    "{doc}: `{line}` failed ({:?}): {}",
                    ran.code(),
                    ran.stderr().lines().last().unwrap_or("")
                ));
            }
        }
    }
    assert!(total >= 20, "only {total} documented commands found");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_readme_opens_with_the_two_commands() {
    // .ci/run runs `make test` as "the README's test command": the README's
    // first block must be the main job and that command.
    let text = std::fs::read_to_string(repo_root().join("README.md")).unwrap();
    let first = &blocks(&text, "sh")[0];
    let lines = command_lines(first);
    let cmds: Vec<&str> = lines.iter().map(|l| make_command(l)).collect();
    assert_eq!(cmds, ["make -j2 all", "make test"]);
    let ci = std::fs::read_to_string(repo_root().join(".ci/run")).unwrap();
    assert!(ci.contains("\nmake test\n"));
}

#[test]
fn extraction() {
    let text = "x\n```sh\n# c\nchain-sim run a \\\n    -o b  # note\n\nmake test   # all\n```\n```json\n{}\n```\n";
    let b = blocks(text, "sh");
    assert_eq!(
        command_lines(&b[0]),
        ["chain-sim run a -o b  # note", "make test   # all"]
    );
    assert_eq!(make_command("make test   # all"), "make test");
    assert_eq!(blocks(text, "json"), ["{}\n"]);
}
