//! The `chain-sim` binary: the good/bad config corpus (each bad config with
//! the one-line error it must give), the trajectory contract as
//! `docs/data-contract.md` states it, stdout output, `--strict`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use chain_io::TrajectoryReader;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_chain-sim"))
}

fn corpus(kind: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/configs")
        .join(kind);
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    files
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Runs a config to a fresh folder; returns the output and the folder.
fn run_to_dir(config: &Path, extra: &[&str]) -> (Output, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let out = bin()
        .arg("run")
        .arg(config)
        .arg("-o")
        .arg(dir.path().join("out.parquet"))
        .args(extra)
        .output()
        .unwrap();
    (out, dir)
}

#[test]
fn every_bad_config_gives_its_one_line_error_and_no_output() {
    let bad = corpus("bad");
    assert!(bad.len() >= 25, "the bad corpus has {} configs", bad.len());
    for config in bad {
        let expected = std::fs::read_to_string(config.with_extension("expected"))
            .unwrap_or_else(|_| panic!("{} has no .expected file", config.display()));
        let expected = expected.trim();
        let (out, dir) = run_to_dir(&config, &[]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "{}: {err}", config.display());
        assert_eq!(
            err.lines().count(),
            1,
            "{}: not one line:\n{err}",
            config.display()
        );
        assert!(
            err.contains(&*config.to_string_lossy()),
            "{}: the file is not named: {err}",
            config.display()
        );
        assert!(
            err.contains(expected),
            "{}:\n  expected …{expected}…\n  got {err}",
            config.display()
        );
        assert!(!err.contains("panicked"), "{err}");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            0,
            "{}: left a file",
            config.display()
        );
    }
}

#[test]
fn a_missing_config_file_is_named() {
    let (out, dir) = run_to_dir(Path::new("no/such/config.json"), &[]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(err.lines().count(), 1);
    assert!(
        err.contains("no/such/config.json: cannot read the run description"),
        "{err}"
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn every_good_config_runs_and_writes_the_contract() {
    for config in corpus("good") {
        let (out, dir) = run_to_dir(&config, &["--quiet"]);
        assert!(
            out.status.success(),
            "{}: {}",
            config.display(),
            stderr(&out)
        );
        let path = dir.path().join("out.parquet");
        let reader = TrajectoryReader::open(path.to_str().unwrap()).unwrap();
        let run = reader.run().clone();
        let n = run.grain_count as usize;
        assert_eq!(run.contacts.len(), n + 1);
        let samples = reader.samples();
        assert_eq!(samples, run.summary.samples);
        let mut count = 0u64;
        reader
            .for_each_frame(true, true, |f| {
                assert_eq!(f.t_us, f.index as f64 * run.sample_every_us);
                count += 1;
                Ok(())
            })
            .unwrap();
        assert_eq!(count, samples);
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            1,
            "only the output remains"
        );
    }
}

/// `dt_us: 1e-5` (the paper's literal step) is 100 000 steps per 1 µs
/// sample; a config whose t_end is not a multiple of the interval ends at
/// the last sample and says so.
#[test]
fn literal_dt_and_rounding_notes() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/configs/good");
    let (out, tmp) = run_to_dir(&dir.join("paper-literal-dt.json"), &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    let run = TrajectoryReader::open(tmp.path().join("out.parquet").to_str().unwrap())
        .unwrap()
        .run()
        .clone();
    assert_eq!(run.time_step.dt_us, 1e-5);
    assert_eq!(run.steps_per_sample, 100_000);
    assert_eq!(run.summary.steps, 200_000);
    assert!(run.summary.max_rel_energy_error < 1e-12);
    assert!(
        stderr(&out).contains("ns per grain-step"),
        "summary line: {}",
        stderr(&out)
    );

    let (out, _tmp) = run_to_dir(&dir.join("t-end-not-a-multiple.json"), &[]);
    assert!(out.status.success());
    assert!(
        stderr(&out).contains("the run ends at the last sample, 10 µs"),
        "{}",
        stderr(&out)
    );
}

/// A time step far too large is a warning with the figure, or an error
/// under --strict that leaves no file.
#[test]
fn too_large_a_dt_warns_or_fails_under_strict() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/configs/good");
    let config = dir.join("minimal.json");
    let (out, tmp) = run_to_dir(&config, &["--dt-us", "1"]);
    assert!(out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("warning: largest relative energy error"),
        "{err}"
    );
    assert!(tmp.path().join("out.parquet").exists());

    let (out, tmp) = run_to_dir(&config, &["--dt-us", "1", "--strict"]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("exceeds 1.0e-5") && err.contains("(--strict)"),
        "{err}"
    );
    assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 0);
}

#[test]
fn output_to_stdout_is_a_whole_parquet_file() {
    let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/configs/good/minimal.json");
    let out = bin()
        .arg("run")
        .arg(&config)
        .args(["-o", "-", "--quiet"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(&out.stdout[..4], b"PAR1");
    assert_eq!(&out.stdout[out.stdout.len() - 4..], b"PAR1");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("piped.parquet");
    std::fs::write(&path, &out.stdout).unwrap();
    let reader = TrajectoryReader::open(path.to_str().unwrap()).unwrap();
    assert_eq!(reader.samples(), 201);
}

/// The columns of the trajectory are those the data contract documents, in
/// order and with those types: the table between the markers in
/// docs/data-contract.md is parsed and checked against a written file.
#[test]
fn written_trajectory_matches_the_documented_columns() {
    let doc = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/data-contract.md"),
    )
    .unwrap();
    let start = doc
        .find("<!-- trajectory-columns:begin -->")
        .expect("begin marker");
    let end = doc
        .find("<!-- trajectory-columns:end -->")
        .expect("end marker");
    let documented: Vec<(String, String)> = doc[start..end]
        .lines()
        .filter(|l| l.starts_with("| `"))
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            (
                cells[1].trim_matches('`').to_owned(),
                cells[2].trim_matches('`').to_owned(),
            )
        })
        .collect();
    assert_eq!(documented.len(), 4, "{documented:?}");

    let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/configs/good/minimal.json");
    let (out, dir) = run_to_dir(&config, &["--quiet"]);
    assert!(out.status.success());
    let reader =
        chain_io::TableReader::open(dir.path().join("out.parquet").to_str().unwrap()).unwrap();
    let fields: Vec<(String, String)> = reader
        .schema()
        .fields()
        .iter()
        .map(|f| {
            let ty = match f.data_type() {
                arrow_schema::DataType::Float64 => "f64",
                arrow_schema::DataType::UInt32 => "u32",
                other => panic!("undocumented type {other}"),
            };
            (f.name().clone(), ty.to_owned())
        })
        .collect();
    assert_eq!(fields, documented);
    // And the metadata keys the contract names.
    assert!(reader.metadata().contains_key("chain.run"));
    let run = reader.run_record().unwrap();
    assert_eq!(run.tool.name, "chain-sim");
    assert_eq!(run.grains.len(), 3);
    assert!(run.initial_energy.total_mg_mm2_per_us2 > 0.0);
}

/// `-o /dev/null` (a common way to time a run) writes to the device; the
/// atomic rename must not replace it with a regular file.
#[cfg(unix)]
#[test]
fn output_to_dev_null_keeps_the_device() {
    use std::os::unix::fs::FileTypeExt;
    let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/configs/good/minimal.json");
    let out = bin()
        .arg("run")
        .arg(&config)
        .args(["-o", "/dev/null", "--quiet"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device()
    );
}

#[test]
fn presets_list_show_and_run() {
    let out = bin().arg("presets").output().unwrap();
    let list = String::from_utf8(out.stdout).unwrap();
    assert!(list.lines().count() >= 40);
    assert!(list.contains("steel-n38-dw-19") && list.contains("toy-n39-3-rubber"));
    let out = bin().args(["preset", "toy-n40-4-rubber"]).output().unwrap();
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["kicks"].as_array().unwrap().len(), 2);
    let out = bin().args(["preset", "nope"]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("no preset `nope`; known:"));
    let out = bin()
        .args(["check", "preset:steel-n38-dw-19"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let check: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(check["grain_count"], 38);
    assert_eq!(check["contacts"][38]["d_mm_us2_per_mg"], 19.0);
}

#[test]
fn materials_prints_table_one() {
    let out = bin().arg("materials").output().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.lines().count(), 19);
    assert!(text.contains("silicone-rubber") && text.contains("52.43"));
}
