//! The four binaries end the same way (`chain_io::cli::main`): a mistake
//! on the command line is one line `TOOL: error: … (see TOOL --help)` and
//! exit status 2; a file that is not there is one line `TOOL: error: …`
//! naming it and exit status 1; a write into a pipe whose reader is gone
//! is a quiet exit 0.

use std::process::Stdio;

use chain_testkit::{Ran, Tool, WorkDir, synthetic};

/// A mistake on the command line: exit 2, one line pointing at `--help`.
#[test]
fn a_usage_mistake_is_one_line_and_exit_2() {
    for tool in Tool::ALL {
        for args in [&["--no-such-option"][..], &[][..]] {
            let ran = tool.run(args);
            assert_eq!(ran.code(), Some(2), "{}: {}", ran.what, ran.stderr());
            let help = format!("(see {} --help)", tool.name());
            ran.one_line_error(tool, &[&help]);
        }
    }
}

/// An input file that is not there: exit 1, one line naming it.
#[test]
fn a_missing_file_is_one_line_and_exit_1() {
    let dir = WorkDir::new();
    let cases: [(Tool, &[&str]); 4] = [
        (Tool::Sim, &["run", "absent.json", "-o", "t.parquet"]),
        (
            Tool::Analyze,
            &["vmax", "absent.parquet", "-o", "v.parquet"],
        ),
        (Tool::Fit, &["erfc", "absent.parquet", "-o", "f.json"]),
        (Tool::Report, &["series", "absent.parquet", "-o", "fig"]),
    ];
    for (tool, args) in cases {
        let ran = tool.run_in(dir.root(), args);
        assert_eq!(ran.code(), Some(1), "{}: {}", ran.what, ran.stderr());
        let line = ran.one_line_error(tool, &["absent."]);
        assert!(!line.contains("--help"), "{line}");
    }
    assert_eq!(dir.files(), Vec::<String>::new());
}

/// Runs `tool args` in `dir` with stdout a pipe whose reader is closed
/// before the tool starts: its first write fails with EPIPE.
fn into_a_closed_pipe(tool: Tool, dir: &WorkDir, args: &[&str]) -> Ran {
    let mut child = tool
        .command()
        .current_dir(dir.root())
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the tool starts");
    drop(child.stdout.take());
    Ran {
        what: format!("{} {} | (closed)", tool.name(), args.join(" ")),
        output: child.wait_with_output().expect("output"),
    }
}

/// Help, and every command that writes stdout (chain-report writes none),
/// into a pipe whose reader is gone: exit 0, nothing on stderr.
#[test]
fn a_closed_pipe_is_a_quiet_exit_0() {
    let dir = WorkDir::new();
    let run = synthetic::run(&[1.0, 2.0], &[1.0, 1.0, 1.0], 1.0, 99.0, Some(1.0));
    let samples: Vec<synthetic::Sample> = (0..100)
        .map(|i| (i as f64, vec![0.0, 0.0], vec![0.1, -0.1]))
        .collect();
    synthetic::write_trajectory(&dir.path("t.parquet"), &run, &samples);
    let x: Vec<f64> = (0..20).map(f64::from).collect();
    let y: Vec<f64> = x.iter().map(|x| 2.0 * x + 1.0).collect();
    synthetic::write_f64_table(&dir.path("xy.parquet"), &[("x", x), ("y", y)], vec![]);
    let mut cases: Vec<(Tool, Vec<&str>)> =
        Tool::ALL.iter().map(|t| (*t, vec!["--help"])).collect();
    cases.extend([
        (Tool::Sim, vec!["presets"]),
        (Tool::Analyze, vec!["vmax", "t.parquet", "-o", "-"]),
        (Tool::Analyze, vec!["summary", "t.parquet"]),
        (
            Tool::Fit,
            vec!["line", "xy.parquet", "--x", "x", "--y", "y", "-o", "-"],
        ),
    ]);
    for (tool, args) in cases {
        let ran = into_a_closed_pipe(tool, &dir, &args);
        assert_eq!(ran.code(), Some(0), "{}: {}", ran.what, ran.stderr());
        assert_eq!(ran.stderr(), "", "{}", ran.what);
    }
}
