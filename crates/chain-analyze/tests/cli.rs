//! The binary: every analysis on a hand-built trajectory with the columns
//! that docs/analyses.md lists, stdin/stdout pipes, and bad input (one line
//! on stderr, non-zero exit, no output file).

mod common;

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use common::*;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_chain-analyze"))
}

fn run_args(args: &[&str]) -> Output {
    bin().args(args).output().unwrap()
}

/// The column lists of docs/analyses.md, per analysis.
fn documented_columns() -> BTreeMap<String, Vec<String>> {
    let doc = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/analyses.md");
    let text = std::fs::read_to_string(&doc).unwrap();
    let mut out: BTreeMap<String, Vec<String>> = BTreeMap::new();
    let mut current = None;
    for line in text.lines() {
        if let Some(h) = line.strip_prefix("## ") {
            current = h.split_whitespace().next().map(str::to_owned);
        } else if let (Some(name), Some(rest)) = (&current, line.strip_prefix("| `")) {
            let col = rest.split('`').next().unwrap().to_owned();
            out.entry(name.clone()).or_default().push(col);
        }
    }
    out
}

/// Two steel-like grains between walls, 201 samples: something happens in
/// every analysis.
fn sample_trajectory() -> (tempfile::TempDir, PathBuf) {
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
        _ => vec![],
    }
}

const TABLES: [&str; 8] = [
    "energy",
    "ke-density",
    "vmax",
    "fluctuation",
    "velocities",
    "contacts",
    "impulse",
    "spectrum",
];

#[test]
fn every_analysis_writes_the_documented_columns() {
    let docs = documented_columns();
    let (dir, traj) = sample_trajectory();
    for a in TABLES {
        let out = dir.path().join(format!("{a}.parquet"));
        let mut args = vec![a, traj.to_str().unwrap(), "-o", out.to_str().unwrap()];
        args.extend(args_for(a));
        let o = run_args(&args);
        assert!(
            o.status.success(),
            "{a}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let t = read_table(&out);
        assert_eq!(
            Some(&t.columns),
            docs.get(a),
            "{a}: columns differ from docs/analyses.md"
        );
        assert!(
            t.batches.iter().map(|b| b.num_rows()).sum::<usize>() > 0,
            "{a}: no rows"
        );
        assert!(t.metadata.contains_key(chain_io::RUN_KEY));
        assert!(t.metadata.contains_key(chain_io::STAGES_KEY));
        assert!(t.result().is_object());
    }
}

#[test]
fn pipes_on_both_sides() {
    let (_dir, traj) = sample_trajectory();
    let bytes = std::fs::read(&traj).unwrap();
    let mut child = bin()
        .args(["vmax", "-", "-o", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || stdin.write_all(&bytes));
    let o = child.wait_with_output().unwrap();
    writer.join().unwrap().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("vmax.parquet");
    std::fs::write(&p, &o.stdout).unwrap();
    let t = read_table(&p);
    assert_eq!(t.u32("grain").len(), 201);
    let stages: Vec<chain_io::StageRecord> =
        serde_json::from_str(&t.metadata[chain_io::STAGES_KEY]).unwrap();
    assert_eq!(stages[0].input, "-");
}

#[test]
fn summary_prints_json() {
    let (_dir, traj) = sample_trajectory();
    let o = run_args(&["summary", traj.to_str().unwrap(), "--tau-us", "20"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in [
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
    assert_eq!(v["fluctuation"]["windows"], 10);
}

#[test]
fn help_has_worked_examples() {
    let o = run_args(&["--help"]);
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(s.contains("chain-sim run") && s.contains("spectrum"), "{s}");
    let o = run_args(&["spectrum", "--help"]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("--grain 19"));
}

/// Runs a failing command: non-zero, one line on stderr containing each of
/// `needles`, and no output file (nor temporary) left behind.
#[track_caller]
fn fails(args: &[&str], out: &Path, needles: &[&str]) {
    let o = run_args(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{args:?} succeeded");
    assert_eq!(err.trim_end().lines().count(), 1, "one line, got: {err}");
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: expected {n:?} in: {err}");
    }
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
    let out = dir.path().join("out.parquet");
    let o = out.to_str().unwrap();

    // Not Parquet.
    let junk = dir.path().join("junk.parquet");
    std::fs::write(&junk, b"t_us,grain\n0,1\n").unwrap();
    fails(
        &["vmax", junk.to_str().unwrap(), "-o", o],
        &out,
        &["junk.parquet", "Parquet"],
    );

    // Truncated Parquet.
    let bytes = std::fs::read(&traj).unwrap();
    let cut = dir.path().join("cut.parquet");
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
    let other = dir.path().join("other.parquet");
    {
        use arrow_array::{Float64Array, RecordBatch};
        use arrow_schema::{DataType, Field, Schema};
        use std::sync::Arc;
        let schema = Arc::new(Schema::new(vec![Field::new(
            "t_us",
            DataType::Float64,
            false,
        )]));
        let mut w = chain_io::TableWriter::create(
            &chain_io::OutputTarget::File(other.clone()),
            schema.clone(),
            chain_io::writer_properties(1024),
        )
        .unwrap();
        let b =
            RecordBatch::try_new(schema, vec![Arc::new(Float64Array::from(vec![0.0]))]).unwrap();
        w.write(&b).unwrap();
        let r = run(&[1.0], &[0.0, 0.0], 1.0, 0.0, None);
        w.finish(vec![r.to_metadata()]).unwrap();
    }
    fails(
        &["vmax", other.to_str().unwrap(), "-o", o],
        &out,
        &["other.parquet", "grain"],
    );

    // Without chain.run metadata.
    let bare = dir.path().join("bare.parquet");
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
    // Time range outside the run (0 to 200 µs).
    fails(
        &["contacts", t, "-o", o, "--from-us", "100", "--to-us", "500"],
        &out,
        &["outside the run", "200"],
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
    let nowhere = dir.path().join("no/such/dir/out.parquet");
    fails(
        &["vmax", t, "-o", nowhere.to_str().unwrap()],
        &nowhere,
        &["does not exist"],
    );
}

#[test]
fn bad_input_on_a_pipe_writes_nothing_to_stdout() {
    let (dir, traj) = sample_trajectory();
    let o = run_args(&[
        "spectrum",
        traj.to_str().unwrap(),
        "-o",
        "-",
        "--grain",
        "9",
    ]);
    assert!(!o.status.success());
    assert!(o.stdout.is_empty(), "partial output on stdout");
    drop(dir);
}
