//! The command line: help with examples, one-line errors with status 2
//! for mistakes and 1 for values that make no sense, and standard output
//! that fails (an I/O error naming `-`) or is closed (a quiet exit 0).

mod common;

use std::path::Path;

use chain_testkit::{Tool, WorkDir};
use common::{erfc_series, fails, run, write_table};

#[test]
fn help_has_worked_examples() {
    let top = run(&["--help"]).ok().stdout();
    for s in [
        "Examples:",
        "| chain-fit erfc - -o fit.json",
        "erfc",
        "powerlaw",
        "line",
        "quadratic",
        "maxwell",
        "collect",
        "Exit status",
    ] {
        assert!(top.contains(s), "chain-fit --help lacks `{s}`");
    }
    // `-h` and `--help` show the same examples.
    assert_eq!(run(&["-h"]).ok().stdout(), top);
    for (sub, needles) in [
        (
            "erfc",
            &["--envelope", "--group-by", "[default: t_us]", "--curve"][..],
        ),
        (
            "powerlaw",
            &["--space", "[default: kappa]", "chain-fit collect"][..],
        ),
        ("line", &["[default: impulse_left_mg_mm_per_us]"][..]),
        ("quadratic", &["--x <COL>", "--space"][..]),
        (
            "maxwell",
            &[
                "--zero-mean",
                "--mass-mg",
                "[default: density_per_mm_per_us]",
            ][..],
        ),
        ("collect", &["rho-dw", "series:", "[default: rho-dw]"][..]),
    ] {
        let h = run(&[sub, "--help"]).ok().stdout();
        assert!(h.contains("Examples:\n"), "{sub}: no examples");
        assert!(h.contains("Exit status"), "{sub}: no exit status");
        for n in needles {
            assert!(h.contains(n), "chain-fit {sub} --help lacks `{n}`");
        }
    }
    assert!(run(&["--version"]).ok().stdout().starts_with("chain-fit "));
}

/// Command-line mistakes: one line, `chain-fit: error: …`, exit 2.
#[test]
fn command_line_errors_are_one_line_with_status_2() {
    for (args, needle) in [
        (&["nosuchmodel", "x"][..], "nosuchmodel"),
        (&[][..], "a subcommand is required"),
        (&["erfc"][..], "<IN>"),
        (&["erfc", "x.parquet", "--bogus"][..], "--bogus"),
        (&["erfc", "x.parquet", "--max-iters", "many"][..], "many"),
        // A model's own option belongs to that model only.
        (&["erfc", "x.parquet", "--zero-mean"][..], "--zero-mean"),
        (&["powerlaw", "x.parquet", "--space", "cubic"][..], "cubic"),
        (&["collect", "--x", "n"][..], "<ITEMS>"),
    ] {
        let o = run(args);
        assert_eq!(o.code(), Some(2), "{args:?}: {}", o.stderr());
        let line = o.one_line_error(Tool::Fit, &[needle, "(see chain-fit --help)"]);
        assert!(!line.contains("error: error"), "{line}");
    }
}

/// Options that parse but make no sense are bad input (status 1).
#[test]
fn bad_option_values_give_one_error_line() {
    let dir = WorkDir::new();
    let input = dir.path("vmax.parquet");
    let (t, y) = erfc_series(6_000.0, 4);
    write_table(&input, &[("t_us", t), ("vmax_mm_per_us", y)], vec![]);
    let i = input.to_str().unwrap();
    fails(&run(&["erfc", i, "--envelope", "-5"]), &["--envelope -5"]);
    fails(&run(&["erfc", i, "--max-iters", "0"]), &["--max-iters"]);
    fails(&run(&["erfc", i, "--where", "=1"]), &["--where `=1`"]);
    fails(&run(&["erfc", "-", "-"]), &["only once"]);
    fails(&run(&["erfc", i, i, "--curve", "c.parquet"]), &["--curve"]);
    fails(
        &run(&["erfc", i, "--curve", "-"]),
        &["--curve needs a file"],
    );
    fails(
        &run(&["erfc", i, "--where", "grain=1"]),
        &[i, "column `grain`: missing"],
    );
}

/// Standard output that fails is an I/O error naming `-`; one that the
/// reader closed (`| head`) is a quiet success.
#[test]
fn stdout_failures_are_io_errors_and_a_closed_pipe_is_quiet() {
    let dir = WorkDir::new();
    let input = dir.path("vmax.parquet");
    let (t, y) = erfc_series(6_000.0, 5);
    write_table(&input, &[("t_us", t), ("vmax_mm_per_us", y)], vec![]);
    let i = input.to_str().unwrap();
    if Path::new("/dev/full").exists() {
        for args in [&["erfc", i][..], &["erfc", i, "--sweep"][..]] {
            let o = Tool::Fit
                .command()
                .args(args)
                .stdout(std::fs::File::create("/dev/full").unwrap())
                .output()
                .unwrap();
            let err = String::from_utf8_lossy(&o.stderr).into_owned();
            assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
            assert_eq!(err.lines().count(), 1, "{err}");
            assert!(err.starts_with("chain-fit: error: -: "), "{err}");
            assert!(err.contains("No space left"), "{err}");
        }
    }
    // The JSON and the sweep table into a pipe whose reader is gone before
    // the fit ends (`true` reads nothing): EPIPE, a quiet exit 0.
    for extra in ["", "--sweep"] {
        let script = format!("chain-fit erfc '{i}' {extra} | true");
        let o = chain_testkit::shell(dir.root(), &script);
        assert_eq!(o.code(), Some(0), "{script}: {}", o.stderr());
        assert_eq!(o.stderr(), "", "{script}");
    }
}
