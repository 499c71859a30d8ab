//! The binary: every analysis on a hand-built trajectory writes its table's
//! contract and a result object that reads as its typed contract; pipes on
//! both sides; bad input (one line `chain-analyze: error: …` on stderr,
//! non-zero exit, no output file); stdout failures reported as I/O. Runs
//! beyond the plain Hertz chain are in `beyond_hertz.rs`.

mod common;

use std::path::{Path, PathBuf};

use chain_io::{TableSpec, tables};
use chain_testkit::synthetic::{Sample, kick, run};
use chain_testkit::{Tool, WorkDir, shell};
use common::*;

/// Two steel-like grains between walls, 201 samples: something happens in
/// every analysis.
fn sample_trajectory() -> (WorkDir, PathBuf) {
    let mut r = run(&[2.0, 3.0], &[40.0, 20.0, 60.0], 1.0, 200.0, None);
    kick(&mut r, 1, 0.1);
    let samples: Vec<Sample> = (0..=200)
        .map(|i| {
            let t = i as f64;
            let w = 2.0 * std::f64::consts::PI * t / 50.0;
            (
                t,
                vec![-0.001 * w.cos(), 0.001 * w.sin()],
                vec![0.1 * w.sin(), 0.1 * w.cos()],
            )
        })
        .collect();
    traj(&r, &samples)
}

fn args_for(analysis: &str) -> Vec<&'static str> {
    match analysis {
        "velocities" => vec!["--bins", "11"],
        "spectrum" => vec!["--grain", "2", "--cut-hz", "0"],
        "fluctuation" => vec!["--tau-us", "20"],
        "waves" => vec!["--margin", "0"],
        // Member 1 is 1 % off member 0 from the start.
        "lyapunov" => vec!["--max-distance", "1"],
        _ => vec![],
    }
}

/// Runs `analysis` on `traj` into `out` and checks it succeeded.
fn analyze(analysis: &str, traj: &Path, out: &Path) -> Table {
    let mut args = vec![
        analysis,
        traj.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ];
    args.extend(args_for(analysis));
    Tool::Analyze.run(&args).ok();
    read_table(out)
}

/// Reads the result object of `t` as the typed contract `T` and checks
/// that it says exactly what was written (no field lost or renamed).
fn typed_results<T: serde::Serialize + serde::de::DeserializeOwned>(t: &Table) {
    let typed: T = t.results();
    assert_eq!(serde_json::to_value(&typed).unwrap(), t.result());
}

/// [`sample_trajectory`] as an ensemble of two members (member 1 1 %
/// faster), for the analyses that need one.
fn sample_ensemble(dir: &WorkDir) -> PathBuf {
    let mut r = run(&[2.0, 3.0], &[40.0, 20.0, 60.0], 1.0, 200.0, None);
    kick(&mut r, 1, 0.1);
    make_ensemble(&mut r, &[0, 1], 2, 1e-8);
    let samples: Vec<EnsembleSample> = (0..=200)
        .map(|i| {
            let t = i as f64;
            let w = 2.0 * std::f64::consts::PI * t / 50.0;
            let x = vec![-0.001 * w.cos(), 0.001 * w.sin()];
            let v = vec![0.1 * w.sin(), 0.1 * w.cos()];
            let v1 = v.iter().map(|v| v * 1.01).collect();
            (t, vec![(x.clone(), v), (x, v1)])
        })
        .collect();
    let path = dir.path("ensemble.parquet");
    write_ensemble(&path, &r, &samples);
    path
}

#[test]
fn every_analysis_writes_its_contract() {
    let (dir, traj) = sample_trajectory();
    let ensemble = sample_ensemble(&dir);
    for spec in tables::ALL {
        let out = dir.path(&format!("{}.parquet", spec.name));
        let input = if spec.name == "lyapunov" {
            &ensemble
        } else {
            &traj
        };
        let t = analyze(spec.name, input, &out);
        t.assert_contract(spec);
        assert!(t.rows() > 0, "{}: no rows", spec.name);
        assert!(t.metadata.contains_key(chain_io::RUN_KEY));
        assert!(t.metadata.contains_key(chain_io::STAGES_KEY));
        match spec.name {
            "energy" => typed_results::<tables::energy::Results>(&t),
            "ke-density" => typed_results::<tables::ke_density::Results>(&t),
            "vmax" => typed_results::<tables::vmax::Results>(&t),
            "fluctuation" => typed_results::<tables::fluctuation::Results>(&t),
            "velocities" => typed_results::<tables::velocities::Results>(&t),
            "contacts" => typed_results::<tables::contacts::Results>(&t),
            "forces" => typed_results::<tables::forces::Results>(&t),
            "impulse" => typed_results::<tables::impulse::Results>(&t),
            "spectrum" => typed_results::<tables::spectrum::Results>(&t),
            "walls" => typed_results::<tables::walls::Results>(&t),
            "ergodicity" => typed_results::<tables::ergodicity::Results>(&t),
            "waves" => typed_results::<tables::waves::Results>(&t),
            "lyapunov" => typed_results::<tables::lyapunov::Results>(&t),
            "transmission" => typed_results::<tables::transmission::Results>(&t),
            other => panic!("a table without a test: {other}"),
        }
    }
}

#[test]
fn pipes_on_both_sides() {
    let (dir, _traj) = sample_trajectory();
    shell(
        dir.root(),
        "cat traj.parquet | chain-analyze vmax - -o - > vmax.parquet",
    )
    .ok();
    let t = read_table(&dir.path("vmax.parquet"));
    t.assert_contract(&tables::vmax::SPEC);
    assert_eq!(t.u32("grain").len(), 201);
    let stages: Vec<chain_io::StageRecord> =
        serde_json::from_str(&t.metadata[chain_io::STAGES_KEY]).unwrap();
    assert_eq!(stages[0].input, "-");
}

/// Standard input that is a regular file is read where it is, not spooled:
/// the table is byte for byte what the same file through a pipe gives; and
/// the two ends handed over as descriptors of one unlinked file
/// (pipelines/lib/through-file.sh, as the figure stages run) give it too,
/// leaving nothing in TMPDIR.
#[test]
fn stdin_as_a_file_gives_what_a_pipe_gives() {
    let (dir, _traj) = sample_trajectory();
    shell(
        dir.root(),
        "cat traj.parquet | chain-analyze vmax - -o piped.parquet",
    )
    .ok();
    shell(
        dir.root(),
        "chain-analyze vmax - -o file.parquet < traj.parquet",
    )
    .ok();
    let piped = std::fs::read(dir.path("piped.parquet")).unwrap();
    assert_eq!(piped, std::fs::read(dir.path("file.parquet")).unwrap());
    let through = chain_testkit::repo_root().join("pipelines/lib/through-file.sh");
    std::fs::create_dir(dir.path("tmp")).unwrap();
    shell(
        dir.root(),
        &format!(
            "TMPDIR=tmp '{}' 'cat traj.parquet' chain-analyze vmax - -o through.parquet",
            through.display()
        ),
    )
    .ok();
    assert_eq!(piped, std::fs::read(dir.path("through.parquet")).unwrap());
    assert!(std::fs::read_dir(dir.path("tmp")).unwrap().next().is_none());
    // A failing producer fails the stage with its status, before the
    // consumer runs.
    let ran = shell(
        dir.root(),
        &format!(
            "TMPDIR=tmp '{}' 'exit 3' chain-analyze vmax - -o never.parquet",
            through.display()
        ),
    );
    assert_eq!(ran.code(), Some(3));
    assert!(!dir.path("never.parquet").exists());
    assert!(std::fs::read_dir(dir.path("tmp")).unwrap().next().is_none());
}

#[test]
fn summary_prints_json() {
    let (_dir, traj) = sample_trajectory();
    let ran = Tool::Analyze
        .run(&["summary", traj.to_str().unwrap(), "--tau-us", "20"])
        .ok();
    let v: serde_json::Value = serde_json::from_str(&ran.stdout()).unwrap();
    for key in [
        "input",
        "grains",
        "samples",
        "t_first_us",
        "t_last_us",
        "energy",
        "fluctuation",
        "contacts",
        "impulse",
        "chain.run",
        "chain.stages",
    ] {
        assert!(v.get(key).is_some(), "summary lacks {key}");
    }
    assert_eq!(v["samples"], 201);
    let f: tables::fluctuation::Results = serde_json::from_value(v["fluctuation"].clone()).unwrap();
    assert_eq!((f.windows, f.tau_us), (10, 20.0));
}

/// The top-level help and every analysis' own page show worked examples
/// (the lead's chain-testkit test runs them all) and, for the tables, the
/// contract's columns.
#[test]
fn help_pages_have_worked_examples_and_the_columns() {
    let top = Tool::Analyze.run(&["--help"]).ok().stdout();
    assert!(top.contains("Examples:\n  # "), "{top}");
    assert!(top.contains("chain-sim run my-chain.json -o - | chain-analyze vmax -"));
    let pages: Vec<(&str, Option<&TableSpec>)> = tables::ALL
        .iter()
        .map(|s| (s.name, Some(s)))
        .chain([("summary", None)])
        .collect();
    for (name, spec) in pages {
        let help = Tool::Analyze.run(&[name, "--help"]).ok().stdout();
        let examples = help
            .split("\nExamples:\n")
            .nth(1)
            .unwrap_or_else(|| panic!("{name} --help has no Examples section:\n{help}"));
        assert!(
            examples.contains(&format!("  chain-analyze {name} ")),
            "{name} --help shows no example of itself:\n{help}"
        );
        if let Some(spec) = spec {
            let columns = spec.names().join(", ");
            assert!(
                help.replace('\n', " ").contains(&columns),
                "{name} --help does not list its columns {columns}:\n{help}"
            );
        }
    }
}

/// Runs a failing command: a clean failure with one line
/// `chain-analyze: error: …` containing each of `needles`, and no output
/// file (nor temporary) left behind.
#[track_caller]
fn fails(args: &[&str], out: &Path, needles: &[&str]) {
    Tool::Analyze
        .run(args)
        .one_line_error(Tool::Analyze, needles);
    assert!(!out.exists(), "{} left behind", out.display());
    let dir = out.parent().unwrap();
    for e in std::fs::read_dir(dir).into_iter().flatten() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains(".tmp-"), "temporary {name} left behind");
    }
}

#[test]
fn bad_input_is_one_line_and_leaves_nothing() {
    let (dir, traj) = sample_trajectory();
    let out = dir.path("out.parquet");
    let o = out.to_str().unwrap();

    // Options out of range, and runs an analysis cannot read (lyapunov of
    // one member, waves of a chain too short for its margin).
    let t = traj.to_str().unwrap();
    for (args, needle) in [
        (vec!["lyapunov", t, "-o", o], "lyapunov needs an ensemble"),
        (
            vec!["waves", t, "-o", o],
            "--margin 10: the chain has 2 grains",
        ),
        (
            vec!["ergodicity", t, "-o", o, "--from-us", "-5"],
            "--from-us -5",
        ),
        (
            vec!["ergodicity", t, "-o", o, "--late-fraction", "0"],
            "--late-fraction",
        ),
        (vec!["ergodicity", t, "-o", o, "--max-z", "0"], "--max-z"),
        (
            vec!["ergodicity", t, "-o", o, "--snapshots", "0"],
            "--snapshots",
        ),
        (
            vec!["fluctuation", t, "-o", o, "--late-fraction", "1.5"],
            "--late-fraction",
        ),
        (
            vec![
                "spectrum",
                t,
                "-o",
                o,
                "--grain",
                "1",
                "--band-fraction",
                "1",
            ],
            "--band-fraction",
        ),
        (
            vec!["spectrum", t, "-o", o, "--grain", "1", "--smooth-hz", "-1"],
            "--smooth-hz",
        ),
    ] {
        fails(&args, &out, &[needle]);
    }

    // Not Parquet.
    let junk = dir.write("junk.parquet", "t_us,grain\n0,1\n");
    fails(
        &["vmax", junk.to_str().unwrap(), "-o", o],
        &out,
        &["junk.parquet", "Parquet"],
    );

    // Truncated Parquet.
    let bytes = std::fs::read(&traj).unwrap();
    let cut = dir.path("cut.parquet");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    fails(
        &["energy", cut.to_str().unwrap(), "-o", o],
        &out,
        &["cut.parquet"],
    );

    // Missing file.
    fails(
        &["energy", "/no/such/file.parquet", "-o", o],
        &out,
        &["/no/such/file.parquet"],
    );

    // Without the required columns: a table with other columns.
    let other = dir.path("other.parquet");
    let r = run(&[1.0], &[0.0, 0.0], 1.0, 0.0, None);
    chain_testkit::synthetic::write_f64_table(
        &other,
        &[("t_us", vec![0.0])],
        vec![r.to_metadata()],
    );
    fails(
        &["vmax", other.to_str().unwrap(), "-o", o],
        &out,
        &["other.parquet", "grain"],
    );

    // Without chain.run metadata.
    let bare = dir.path("bare.parquet");
    {
        let mut w =
            chain_io::TrajectoryWriter::create(&chain_io::OutputTarget::File(bare.clone()), 1)
                .unwrap();
        w.push(0.0, &[0.0], &[1.0]).unwrap();
        w.finish(vec![]).unwrap();
    }
    fails(
        &["vmax", bare.to_str().unwrap(), "-o", o],
        &out,
        &["bare.parquet", "chain.run"],
    );

    let t = traj.to_str().unwrap();
    // Time range outside the run (0 to 200 µs): the error names the input.
    fails(
        &["contacts", t, "-o", o, "--from-us", "100", "--to-us", "500"],
        &out,
        &["traj.parquet", "outside the run", "200"],
    );
    fails(
        &["velocities", t, "-o", o, "--from-us", "-5"],
        &out,
        &["outside the run"],
    );
    fails(
        &[
            "spectrum",
            t,
            "-o",
            o,
            "--grain",
            "1",
            "--from-us",
            "150",
            "--to-us",
            "100",
        ],
        &out,
        &["reversed"],
    );
    // A huge time is echoed in its shortest form, not as 301 digits.
    fails(
        &["contacts", t, "-o", o, "--from-us", "1e300"],
        &out,
        &["time range 1e300 to", "reversed"],
    );
    // Grain out of range.
    fails(
        &["spectrum", t, "-o", o, "--grain", "3"],
        &out,
        &["--grain 3", "1 to 2"],
    );
    fails(
        &["spectrum", t, "-o", o, "--grain", "0"],
        &out,
        &["--grain 0"],
    );
    // Bad options.
    fails(
        &["fluctuation", t, "-o", o, "--tau-us", "-1"],
        &out,
        &["--tau-us"],
    );
    fails(
        &["velocities", t, "-o", o, "--bins", "0"],
        &out,
        &["--bins"],
    );
    fails(
        &["ke-density", t, "-o", o, "--stride", "0"],
        &out,
        &["--stride"],
    );
    // Output folder missing.
    let nowhere = dir.path("no/such/dir/out.parquet");
    fails(
        &["vmax", t, "-o", nowhere.to_str().unwrap()],
        &nowhere,
        &["does not exist"],
    );
}

/// A command-line mistake: clap's first line in the tool's error form,
/// exit 2; help and version exit 0.
#[test]
fn usage_errors_exit_2_in_the_same_form() {
    let (_dir, traj) = sample_trajectory();
    let t = traj.to_str().unwrap();
    for args in [
        vec!["vmax", t],
        vec!["vmax", t, "-o", "x.parquet", "--bogus"],
        vec!["spectrum", t, "-o", "x.parquet"],
        vec!["velocities", t, "-o", "x.parquet", "--scale", "weird"],
        vec!["nonsense"],
    ] {
        let ran = Tool::Analyze.run(&args);
        ran.fails_with(2);
        ran.one_line_error(Tool::Analyze, &["(see chain-analyze --help)"]);
    }
    Tool::Analyze.run(&["--help"]).ok();
    Tool::Analyze.run(&["vmax", "--help"]).ok();
    let v = Tool::Analyze.run(&["--version"]).ok().stdout();
    assert!(v.starts_with("chain-analyze "), "{v}");
}

#[test]
fn bad_input_on_a_pipe_writes_nothing_to_stdout() {
    let (_dir, traj) = sample_trajectory();
    let ran = Tool::Analyze.run(&[
        "spectrum",
        traj.to_str().unwrap(),
        "-o",
        "-",
        "--grain",
        "9",
    ]);
    ran.one_line_error(Tool::Analyze, &["--grain 9"]);
    assert!(ran.output.stdout.is_empty(), "partial output on stdout");
}

/// A full disk behind stdout is an I/O error naming `-`; a reader that
/// closes the pipe early (`| head`) is no failure at all.
#[test]
fn stdout_failures_are_io_and_a_closed_pipe_is_quiet() {
    // Enough rows that the table overflows any pipe buffer.
    let r = run(&[1.0, 2.0], &[1.0, 1.0, 1.0], 1.0, 19_999.0, Some(1.0));
    let samples: Vec<Sample> = (0..20_000)
        .map(|i| {
            let t = i as f64;
            (t, vec![0.0, 0.0], vec![(0.01 * t).sin(), (0.013 * t).cos()])
        })
        .collect();
    let (dir, _traj) = traj(&r, &samples);
    if Path::new("/dev/full").exists() {
        for script in [
            "chain-analyze vmax traj.parquet -o - > /dev/full",
            "chain-analyze summary traj.parquet > /dev/full",
        ] {
            shell(dir.root(), script).one_line_error(Tool::Analyze, &["error: -: ", "space"]);
        }
    }
    let ran = shell(
        dir.root(),
        "chain-analyze ke-density traj.parquet -o - | head -c 100 > /dev/null",
    );
    assert_eq!(ran.code(), Some(0), "{}", ran.stderr());
    assert_eq!(ran.stderr(), "", "a closed pipe is no error");
}
