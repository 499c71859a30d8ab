//! The `chain-sim` binary: the good/bad config corpus (each bad config with
//! the one-line error it must give), the trajectory contract as
//! `docs/data-contract.md` states it, stdout output, `--strict`, the error
//! and exit conventions.

use std::path::{Path, PathBuf};

use chain_io::TrajectoryReader;
use chain_testkit::{Ran, Tool, WorkDir, repo_root, shell};

fn configs(kind: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/configs")
        .join(kind)
}

fn corpus(kind: &str) -> Vec<PathBuf> {
    let mut files: Vec<_> = std::fs::read_dir(configs(kind))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    files
}

fn minimal() -> String {
    configs("good")
        .join("minimal.json")
        .to_string_lossy()
        .into_owned()
}

/// Runs a config to `out.parquet` in a fresh folder.
fn run_to_dir(config: &str, extra: &[&str]) -> (Ran, WorkDir) {
    let dir = WorkDir::new();
    let out = dir.str("out.parquet");
    let mut args = vec!["run", config, "-o", &out];
    args.extend_from_slice(extra);
    (Tool::Sim.run(&args), dir)
}

#[test]
fn every_bad_config_gives_its_one_line_error_and_no_output() {
    let bad = corpus("bad");
    assert!(bad.len() >= 25, "the bad corpus has {} configs", bad.len());
    for config in bad {
        let expected = std::fs::read_to_string(config.with_extension("expected"))
            .unwrap_or_else(|_| panic!("{} has no .expected file", config.display()));
        let name = config.to_string_lossy();
        let (ran, dir) = run_to_dir(&name, &[]);
        assert_eq!(ran.code(), Some(1), "{name}: {}", ran.stderr());
        // The file's name (a long folder may be cut to fit 200 characters).
        let file = config.file_name().unwrap().to_string_lossy();
        ran.one_line_error(Tool::Sim, &[&file, expected.trim()]);
        assert!(dir.files().is_empty(), "{name}: left {:?}", dir.files());
    }
}

#[test]
fn a_missing_config_file_is_named() {
    let (ran, dir) = run_to_dir("no/such/config.json", &[]);
    assert_eq!(ran.code(), Some(1));
    ran.one_line_error(
        Tool::Sim,
        &["no/such/config.json: cannot read the run description"],
    );
    assert!(dir.files().is_empty());
}

#[test]
fn every_good_config_runs_and_writes_the_contract() {
    for config in corpus("good") {
        let (ran, dir) = run_to_dir(&config.to_string_lossy(), &["--quiet"]);
        ran.ok();
        let reader = TrajectoryReader::open(&dir.str("out.parquet")).unwrap();
        let run = reader.run().clone();
        let n = run.grain_count as usize;
        assert_eq!(run.prefactors().len(), n + 1);
        assert_eq!(run.masses_mg().len(), n);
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
        assert_eq!(dir.files(), ["out.parquet"], "only the output remains");
    }
}

/// `dt_us: 1e-5` (the paper's literal step) is 100 000 steps per 1 µs
/// sample; a config whose t_end is not a multiple of the interval ends at
/// the last sample and says so.
#[test]
fn literal_dt_and_rounding_notes() {
    let good = configs("good");
    let (ran, dir) = run_to_dir(&good.join("paper-literal-dt.json").to_string_lossy(), &[]);
    let ran = ran.ok();
    let run = TrajectoryReader::open(&dir.str("out.parquet"))
        .unwrap()
        .run()
        .clone();
    assert_eq!(run.time_step.dt_us, 1e-5);
    assert_eq!(run.steps_per_sample, 100_000);
    assert_eq!(run.summary.steps, 200_000);
    assert!(run.summary.max_rel_energy_error < 1e-12);
    assert!(
        ran.stderr().contains("ns per grain-step"),
        "summary line: {}",
        ran.stderr()
    );

    let (ran, _dir) = run_to_dir(
        &good.join("t-end-not-a-multiple.json").to_string_lossy(),
        &[],
    );
    let err = ran.ok().stderr();
    assert!(
        err.contains("the run ends at the last sample, 10 µs"),
        "{err}"
    );
}

/// A time step far too large is a warning with the figure, or an error
/// under --strict that leaves no file.
#[test]
fn too_large_a_dt_warns_or_fails_under_strict() {
    let (ran, dir) = run_to_dir(&minimal(), &["--dt-us", "1"]);
    let err = ran.ok().stderr();
    assert!(
        err.contains("chain-sim: warning: largest relative energy error"),
        "{err}"
    );
    assert_eq!(dir.files(), ["out.parquet"]);

    let (ran, dir) = run_to_dir(&minimal(), &["--dt-us", "1", "--strict"]);
    assert_eq!(ran.code(), Some(1));
    ran.one_line_error(Tool::Sim, &["exceeds 1.0e-5", "(--strict)"]);
    assert!(dir.files().is_empty());
}

#[test]
fn output_to_stdout_is_a_whole_parquet_file() {
    let ran = Tool::Sim
        .run(&["run", &minimal(), "-o", "-", "--quiet"])
        .ok();
    let bytes = &ran.output.stdout;
    assert_eq!(&bytes[..4], b"PAR1");
    assert_eq!(&bytes[bytes.len() - 4..], b"PAR1");
    let dir = WorkDir::new();
    std::fs::write(dir.path("piped.parquet"), bytes).unwrap();
    let reader = TrajectoryReader::open(&dir.str("piped.parquet")).unwrap();
    assert_eq!(reader.samples(), 201);
}

/// Standard output that is an empty regular file is written in place, not
/// spooled: the same bytes as through a pipe. A run that fails leaves the
/// file empty, as a pipe gets nothing.
#[test]
fn stdout_as_a_file_holds_what_a_pipe_gets_and_nothing_on_failure() {
    let dir = WorkDir::new();
    let config = minimal();
    let run_into = |redirect: &str| {
        shell(
            dir.root(),
            &format!("chain-sim run '{config}' -o - --quiet {redirect}"),
        )
        .ok()
    };
    run_into("> file.parquet");
    run_into("| cat > piped.parquet");
    let file = std::fs::read(dir.path("file.parquet")).unwrap();
    assert_eq!(&file[..4], b"PAR1");
    assert_eq!(file, std::fs::read(dir.path("piped.parquet")).unwrap());
    // A file that already holds something is not written over in place:
    // the table is spooled and appended after it, as to a pipe.
    std::fs::write(dir.path("held.parquet"), b"held").unwrap();
    run_into(">> held.parquet");
    let held = std::fs::read(dir.path("held.parquet")).unwrap();
    assert_eq!(&held[..4], b"held");
    assert_eq!(&held[4..], &file[..]);
    // --strict fails the run after the writer has put Parquet's leading
    // magic into the file, which is emptied again.
    let ran = shell(
        dir.root(),
        &format!("chain-sim run '{config}' --dt-us 1 --strict -o - > failed.parquet"),
    );
    assert_eq!(ran.code(), Some(1));
    assert_eq!(
        std::fs::metadata(dir.path("failed.parquet")).unwrap().len(),
        0
    );
}

/// The names of a table's columns, in order.
fn column_names(reader: &chain_io::TableReader) -> Vec<String> {
    reader
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect()
}

/// The (name, type) rows of the columns table between `<!-- MARKER:begin -->`
/// and `<!-- MARKER:end -->` in docs/data-contract.md.
fn documented_columns(marker: &str) -> Vec<(String, String)> {
    let doc = std::fs::read_to_string(repo_root().join("docs/data-contract.md")).unwrap();
    let start = doc
        .find(&format!("<!-- {marker}:begin -->"))
        .expect("begin marker");
    let end = doc
        .find(&format!("<!-- {marker}:end -->"))
        .expect("end marker");
    doc[start..end]
        .lines()
        .filter(|l| l.starts_with("| `"))
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            (
                cells[1].trim_matches('`').to_owned(),
                cells[2].trim_matches('`').to_owned(),
            )
        })
        .collect()
}

/// The columns of an energy series are those the data contract documents,
/// in order and with those types (the table between its markers in
/// docs/data-contract.md), without `member` for one run and with it for an
/// ensemble.
#[test]
fn written_energy_series_matches_the_documented_columns() {
    let documented = documented_columns("energy-series-columns");
    let declared = |columns: &[(&str, arrow_schema::DataType)]| -> Vec<(String, String)> {
        columns
            .iter()
            .map(|(name, ty)| {
                let ty = match ty {
                    arrow_schema::DataType::Float64 => "f64",
                    arrow_schema::DataType::UInt32 => "u32",
                    other => panic!("undocumented type {other}"),
                };
                ((*name).to_owned(), ty.to_owned())
            })
            .collect()
    };
    assert_eq!(
        declared(&chain_io::trajectory::ENSEMBLE_SERIES_COLUMNS),
        documented
    );
    let one: Vec<_> = documented
        .iter()
        .filter(|(name, _)| name != "member")
        .cloned()
        .collect();
    assert_eq!(declared(&chain_io::trajectory::SERIES_COLUMNS), one);
    for (extra, columns) in [
        (&[][..], &chain_io::trajectory::SERIES_COLUMNS[..]),
        (
            &["--members", "3"][..],
            &chain_io::trajectory::ENSEMBLE_SERIES_COLUMNS[..],
        ),
    ] {
        let mut args = vec!["--quiet", "--energies-only"];
        args.extend(extra);
        let (ran, dir) = run_to_dir(&minimal(), &args);
        ran.ok();
        let reader = chain_io::TableReader::open(&dir.str("out.parquet")).unwrap();
        let names: Vec<&str> = columns.iter().map(|(n, _)| *n).collect();
        assert_eq!(column_names(&reader), names);
    }
}

/// The columns of the trajectory are those the data contract documents, in
/// order and with those types: the table between the markers in
/// docs/data-contract.md is parsed and checked against a written file.
#[test]
fn written_trajectory_matches_the_documented_columns() {
    let documented = documented_columns("trajectory-columns");
    assert_eq!(documented.len(), 9, "{documented:?}");
    const DISSIPATED: &str = "dissipated_mg_mm2_per_us2";
    let per_frame = chain_io::trajectory::FRAME_SCALARS;

    let (ran, dir) = run_to_dir(&minimal(), &["--quiet"]);
    ran.ok();
    let reader = chain_io::TableReader::open(&dir.str("out.parquet")).unwrap();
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
    // A one-member file has every documented column but `member`.
    let plain: Vec<(String, String)> = documented
        .iter()
        .filter(|(name, _)| name != "member" && !per_frame.contains(&name.as_str()))
        .cloned()
        .collect();
    assert_eq!(fields, plain);
    // A damped run's file has the dissipation column after the others.
    let damped = std::fs::read_to_string(minimal()).unwrap().replacen(
        r#""kicks""#,
        r#""damping": {"model": "viscous", "gamma": 1.0}, "kicks""#,
        1,
    );
    let config_dir = WorkDir::new();
    let damped = config_dir.write("damped.json", &damped);
    let (ran, damped_dir) = run_to_dir(damped.to_str().unwrap(), &["--quiet"]);
    ran.ok();
    let reader = chain_io::TableReader::open(&damped_dir.str("out.parquet")).unwrap();
    let names = column_names(&reader);
    let expected: Vec<&str> = documented
        .iter()
        .map(|(n, _)| n.as_str())
        .filter(|n| *n != "member" && (*n == DISSIPATED || !per_frame.contains(n)))
        .collect();
    assert_eq!(names, expected);
    // A damped run that drives both walls has every per-frame column, in
    // the documented order.
    let driven = std::fs::read_to_string(damped.as_path()).unwrap().replacen(
        r#""kicks""#,
        r#""drives": [{"target": "left-wall", "velocity": {"poly": [1e-6]}},
                      {"target": "right-wall", "frozen": false, "velocity": {"poly": [-1e-6]}}], "kicks""#,
        1,
    );
    let driven = config_dir.write("driven.json", &driven);
    let (ran, driven_dir) = run_to_dir(driven.to_str().unwrap(), &["--quiet"]);
    ran.ok();
    let reader = chain_io::TableReader::open(&driven_dir.str("out.parquet")).unwrap();
    let names = column_names(&reader);
    let expected: Vec<&str> = documented
        .iter()
        .map(|(n, _)| n.as_str())
        .filter(|n| *n != "member")
        .collect();
    assert_eq!(names, expected);
    let (ran, dir) = run_to_dir(&minimal(), &["--quiet", "--members", "3"]);
    ran.ok();
    let reader = chain_io::TableReader::open(&dir.str("out.parquet")).unwrap();
    let names = column_names(&reader);
    let documented_names: Vec<String> = documented
        .iter()
        .map(|(n, _)| n.clone())
        .filter(|n| !per_frame.contains(&n.as_str()))
        .collect();
    assert_eq!(names, documented_names);
    // The metadata keys the contract names, in the footer and in the
    // embedded Arrow schema (which pyarrow reads).
    assert!(reader.metadata().contains_key("chain.run"));
    assert!(reader.schema().metadata().contains_key("chain.run"));
    let run = reader.run_record().unwrap();
    assert_eq!(run.tool.name, "chain-sim");
    assert_eq!(run.masses_mg().len(), 3);
    // Three identical grains are one run of the record.
    assert_eq!((run.grains.len(), run.grains[0].count), (1, 3));
    assert!(run.initial_energy.total_mg_mm2_per_us2 > 0.0);
}

/// `-o /dev/null` (a common way to time a run) writes to the device; the
/// atomic rename must not replace it with a regular file.
#[cfg(unix)]
#[test]
fn output_to_dev_null_keeps_the_device() {
    use std::os::unix::fs::FileTypeExt;
    Tool::Sim
        .run(&["run", &minimal(), "-o", "/dev/null", "--quiet"])
        .ok();
    assert!(
        std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device()
    );
}

#[test]
fn presets_list_show_and_check() {
    let list = Tool::Sim.run(&["presets"]).ok().stdout();
    assert_eq!(list.lines().count(), chain_sim::presets::all().len());
    assert!(list.contains("steel-n38-dw-19") && list.contains("toy-n39-3-rubber"));
    let shown = Tool::Sim.run(&["preset", "toy-n40-4-rubber"]).ok().stdout();
    let json: serde_json::Value = serde_json::from_str(&shown).unwrap();
    assert_eq!(json["kicks"].as_array().unwrap().len(), 2);
    let ran = Tool::Sim.run(&["preset", "nope"]);
    assert_eq!(ran.code(), Some(1));
    let count = chain_sim::presets::all().len();
    ran.one_line_error(
        Tool::Sim,
        &[&format!(
            "no preset `nope`; `chain-sim presets` lists the {count}"
        )],
    );
    let ran = Tool::Sim.run(&["run", "preset:fig1-steel-dw19", "-o", "x.parquet"]);
    ran.one_line_error(
        Tool::Sim,
        &[&format!(
            "preset:fig1-steel-dw19: no such preset; `chain-sim presets` lists the {count}"
        )],
    );

    let check = Tool::Sim
        .run(&["check", "preset:steel-n38-dw-19"])
        .ok()
        .stdout();
    let check: serde_json::Value = serde_json::from_str(&check).unwrap();
    assert_eq!(check["grain_count"], 38);
    // Contacts as runs: the left wall, 37 grain–grain, the right wall.
    assert_eq!(check["contacts"][2]["contact"], 38);
    assert_eq!(check["contacts"][2]["d_mm_us2_per_mg"], 19.0);
    assert_eq!(check["contacts"][1]["count"], 37);
    // Steel grains run on the steel clock, whatever their walls.
    assert_eq!(check["clock"]["factor"], 1.0);
    assert_eq!(check["clock"]["reference"], "stainless-steel");
    let toy = Tool::Sim
        .run(&["check", "preset:toy-n39-3-rubber"])
        .ok()
        .stdout();
    let toy: serde_json::Value = serde_json::from_str(&toy).unwrap();
    assert!(toy["clock"].is_null(), "{}", toy["clock"]);
}

/// `chain-sim clock` prints the factor the run record holds, to 17
/// significant digits (so it reads back as the same double), and refuses a
/// chain of mixed grains.
#[test]
fn clock_prints_the_recorded_factor_or_refuses_a_mixed_chain() {
    for name in [
        "homogeneous-n38-teflon",
        "homogeneous-n38-diamond",
        "sweep-steel-n010",
    ] {
        let printed = Tool::Sim
            .run(&["clock", &format!("preset:{name}")])
            .ok()
            .stdout();
        assert_eq!(printed.lines().count(), 1, "{printed}");
        let factor: f64 = printed.trim().parse().unwrap();
        let check = Tool::Sim
            .run(&["check", &format!("preset:{name}")])
            .ok()
            .stdout();
        let check: serde_json::Value = serde_json::from_str(&check).unwrap();
        assert_eq!(factor, check["clock"]["factor"].as_f64().unwrap(), "{name}");
    }
    let steel = Tool::Sim.run(&["clock", "preset:steel-n38-dw-19"]).ok();
    assert_eq!(steel.stdout(), "1\n");
    // To 10 digits: the factor the preset's sample interval of 10 µs × factor holds.
    let teflon = Tool::Sim
        .run(&["clock", "--digits", "10", "preset:homogeneous-n38-teflon"])
        .ok();
    assert_eq!(teflon.stdout(), "3.994325872\n");
    let teflon = chain_sim::presets::get("homogeneous-n38-teflon").unwrap();
    assert_eq!(teflon.config.sample_every_us, 39.94325872);
    let ran = Tool::Sim.run(&["clock", "--digits", "18", "preset:homogeneous-n38-teflon"]);
    assert_eq!(ran.code(), Some(2));
    let toy = Tool::Sim.run(&["clock", "preset:toy-n39-3-rubber"]);
    assert_eq!(toy.code(), Some(1));
    toy.one_line_error(
        Tool::Sim,
        &["preset:toy-n39-3-rubber", "grains", "no clock factor"],
    );
}

#[test]
fn materials_prints_table_one() {
    let text = Tool::Sim.run(&["materials"]).ok().stdout();
    assert_eq!(text.lines().count(), 19);
    assert!(text.contains("silicone-rubber") && text.contains("52.43"));
}

/// Command-line mistakes: clap's first line in the tool's error form, exit
/// 2; `--help` and `--version` exit 0.
#[test]
fn usage_errors_are_one_line_with_exit_2() {
    for args in [
        vec!["run", "preset:steel-n38-dw-19"],
        vec![
            "run",
            "preset:steel-n38-dw-19",
            "-o",
            "x.parquet",
            "--bogus",
        ],
        vec!["frobnicate"],
        vec![
            "run",
            "x.json",
            "-o",
            "x.parquet",
            "--energy-tolerance",
            "-1",
        ],
        vec!["run", "x.json", "-o", "x.parquet", "--dt-us", "soon"],
        vec!["clock"],
    ] {
        let ran = Tool::Sim.run(&args);
        assert_eq!(ran.code(), Some(2), "{args:?}: {}", ran.stderr());
        ran.one_line_error(Tool::Sim, &["(see chain-sim --help)"]);
    }
    let dir = WorkDir::new();
    let ran = Tool::Sim.run_in(
        dir.root(),
        &["run", "x.json", "-o", "x.parquet", "--dt-us", "soon"],
    );
    ran.one_line_error(Tool::Sim, &["--dt-us", "`soon`", "auto"]);
    assert!(dir.files().is_empty());
    for flag in ["--help", "--version"] {
        Tool::Sim.run(&[flag]).ok();
    }
    Tool::Sim.run(&["run", "--help"]).ok();
}

/// `--analyze` (the analyses in this process, no trajectory): a bad
/// command line, an output that is the config or twice the same, a run
/// that cannot go without a trajectory, and a run that fails under
/// `--strict` are each one line and leave nothing behind; a good one
/// leaves its tables and nothing else.
#[test]
fn analyze_refusals_are_one_line_and_leave_nothing() {
    let dir = WorkDir::new();
    let config = dir.path("chain.json");
    std::fs::copy(minimal(), &config).unwrap();
    let config = config.to_str().unwrap().to_owned();
    let cases: [(&[&str], i32, &[&str]); 9] = [
        (
            &["-o", "x.parquet", "--analyze", "--vmax", "v.parquet"],
            2,
            &["--analyze", "--output"],
        ),
        (
            &["--analyze", "--vmax", "v.parquet", "--bogus"],
            2,
            &["--analyze:", "--bogus", "(see chain-analyze many --help)"],
        ),
        (
            &["--analyze", "--spectrum", "s.parquet"],
            2,
            &[
                "--analyze:",
                "--spectrum-grain",
                "(see chain-analyze many --help)",
            ],
        ),
        (
            &[
                "--analyze",
                "--fluctuation",
                "f.parquet",
                "--fluctuation-tau-us",
                "-1",
            ],
            2,
            &["--fluctuation-tau-us"],
        ),
        (
            &["--analyze", "--vmax", "-", "--energy", "-"],
            2,
            &["--energy", "standard output"],
        ),
        (
            &["--analyze", "--vmax", "v.parquet", "--energy", "v.parquet"],
            1,
            &["v.parquet"],
        ),
        (&["--analyze", "--vmax", "chain.json"], 1, &["chain.json"]),
        (
            &["--energies-only", "--analyze", "--vmax", "v.parquet"],
            2,
            &["--energies-only", "--analyze"],
        ),
        (
            &[
                "--dt-us",
                "1",
                "--strict",
                "--analyze",
                "--vmax",
                "v.parquet",
            ],
            1,
            &["exceeds 1.0e-5", "(--strict)"],
        ),
    ];
    for (extra, code, needles) in cases {
        let mut args = vec!["run", config.as_str(), "-q"];
        args.extend_from_slice(extra);
        let ran = Tool::Sim.run_in(dir.root(), &args);
        assert_eq!(ran.code(), Some(code), "{extra:?}: {}", ran.stderr());
        ran.one_line_error(Tool::Sim, needles);
        assert_eq!(dir.files(), ["chain.json"], "{extra:?}");
    }
    Tool::Sim
        .run_in(
            dir.root(),
            &[
                "run",
                &config,
                "-q",
                "--analyze",
                "--vmax",
                "v.parquet",
                "--energy",
                "e.parquet",
            ],
        )
        .ok();
    assert_eq!(dir.files(), ["chain.json", "e.parquet", "v.parquet"]);
    let help = Tool::Sim
        .run(&["run", "preset:steel-n38-dw-19", "--analyze", "--help"])
        .ok()
        .stdout();
    assert!(help.contains("--fluctuation-tau-us"), "{help}");
    assert!(!help.contains("<IN>"), "the input is the run's: {help}");
    // A failing stdout is an I/O error naming `-`, a pipe closed early is
    // quiet: never a panic.
    let help = "chain-sim run preset:steel-n38-dw-19 --analyze --help";
    let ran = shell(dir.root(), &format!("{help} > /dev/full"));
    assert_eq!(ran.code(), Some(1));
    ran.one_line_error(Tool::Sim, &["chain-sim: error: -: "]);
    let ran = shell(dir.root(), &format!("{help} | head -c 10 >/dev/null")).ok();
    assert_eq!(ran.stderr(), "", "a closed pipe is not an error");
}

/// A failure writing stdout is an I/O error naming `-`; a closed pipe is a
/// quiet success.
#[cfg(target_os = "linux")]
#[test]
fn stdout_failures_are_io_errors_and_a_closed_pipe_is_quiet() {
    let dir = WorkDir::new();
    let ran = shell(dir.root(), "chain-sim materials > /dev/full");
    assert_eq!(ran.code(), Some(1));
    ran.one_line_error(Tool::Sim, &["chain-sim: error: -: "]);
    let ran = shell(
        dir.root(),
        "chain-sim presets | head -n 1; chain-sim preset steel-n38-dw-19 | head -c 10 >/dev/null",
    );
    let ran = ran.ok();
    assert_eq!(ran.stderr(), "", "a closed pipe is not an error");
}

/// `presets --write-to` writes every preset atomically as NAME.json and
/// names a stray JSON file it finds without touching it.
#[test]
fn presets_write_to_a_folder() {
    let dir = WorkDir::new();
    dir.write("stray.json", "{}");
    let out = dir.str("presets");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(dir.path("presets/stray.json"), "{}").unwrap();
    let ran = Tool::Sim.run(&["presets", "--write-to", &out]).ok();
    assert!(
        ran.stderr().contains("presets/stray.json: not a preset"),
        "{}",
        ran.stderr()
    );
    let mut files: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    let mut expected: Vec<String> = chain_sim::presets::all()
        .iter()
        .map(|p| p.file_name())
        .chain(["stray.json".to_owned()])
        .collect();
    expected.sort();
    assert_eq!(files, expected);
    let teflon = std::fs::read_to_string(dir.path("presets/homogeneous-n38-teflon.json")).unwrap();
    assert_eq!(
        teflon,
        chain_sim::presets::get("homogeneous-n38-teflon")
            .unwrap()
            .json()
    );
}

/// `--kernel NAME` picks the kernel (`--exact` is `--kernel exact`), and
/// `chain.run.engine` records the engine, the kernel and why: one member
/// on the single-chain engine, several on the lanes; `--kernel avx512` on a
/// CPU without AVX-512F is one error line and no output.
#[test]
fn the_kernel_asked_for_runs_and_the_record_says_which_engine_and_why() {
    let short = ["--t-end-us", "20", "--sample-every-us", "10", "-q"];
    let engine_of = |extra: &[&str]| {
        let mut args = short.to_vec();
        args.extend_from_slice(extra);
        let (ran, dir) = run_to_dir("preset:steel-n38-dw-19", &args);
        ran.ok();
        let reader = TrajectoryReader::open(&dir.str("out.parquet")).unwrap();
        let run = reader.run().clone();
        (
            run.engine.expect("chain.run.engine is recorded"),
            run.kernel,
        )
    };
    for flags in [&["--kernel", "exact"][..], &["--exact"][..]] {
        let (engine, variant) = engine_of(flags);
        assert_eq!(
            (engine.name.as_str(), engine.kernel.as_str()),
            ("single", "exact")
        );
        assert!(variant.starts_with("exact"), "{variant}");
        assert!(
            engine.reason.contains("1 member: the single engine"),
            "{}",
            engine.reason
        );
        assert!(
            engine.reason.contains("--kernel exact"),
            "{}",
            engine.reason
        );
    }
    let (engine, _) = engine_of(&["--members", "3", "--kernel", "exact"]);
    assert_eq!(engine.name, "lanes");
    assert!(
        engine.reason.contains("single holds one member, not 3"),
        "{}",
        engine.reason
    );

    let avx512 = chain_sim::engine::cpu::Cpu::this().avx512f;
    let mut args = short.to_vec();
    args.extend_from_slice(&["--kernel", "avx512"]);
    let (ran, dir) = run_to_dir("preset:steel-n38-dw-19", &args);
    if avx512 {
        ran.ok();
        let run = TrajectoryReader::open(&dir.str("out.parquet"))
            .unwrap()
            .run()
            .clone();
        assert_eq!(run.engine.unwrap().kernel, "avx512");
        assert_eq!(run.kernel, "avx512");
    } else {
        ran.one_line_error(Tool::Sim, &["--kernel", "needs AVX-512F"]);
        assert!(dir.files().is_empty(), "left {:?}", dir.files());
    }
    let (fastest, _) = engine_of(&[]);
    // The fastest kernel this CPU has: avx512, else avx2 (with FMA), else
    // exact.
    let cpu = chain_sim::engine::cpu::Cpu::this();
    assert_eq!(
        fastest.kernel,
        chain_sim::engine::kernel::Kernel::fastest(&cpu).name()
    );
    if cpu.avx2 && cpu.fma {
        let (lanes, variant) = engine_of(&["--members", "3"]);
        let expected = if avx512 { "avx512" } else { "avx2" };
        assert_eq!(
            (lanes.kernel.as_str(), variant.as_str()),
            (expected, expected)
        );
        let (asked, variant) = engine_of(&["--kernel", "avx2"]);
        assert_eq!((asked.kernel.as_str(), variant.as_str()), ("avx2", "avx2"));
    } else {
        let ran = Tool::Sim.run(&[
            "run",
            "preset:steel-n38-dw-19",
            "-o",
            "x.parquet",
            "--kernel",
            "avx2",
        ]);
        ran.one_line_error(Tool::Sim, &["--kernel", "needs AVX2 and FMA"]);
    }
    assert!(
        fastest.reason.contains("the fastest kernel this CPU has"),
        "{}",
        fastest.reason
    );

    let ran = Tool::Sim.run(&[
        "run",
        "preset:steel-n38-dw-19",
        "-o",
        "x.parquet",
        "--exact",
        "--kernel",
        "avx512",
    ]);
    assert_eq!(ran.code(), Some(2), "{}", ran.stderr());
    let ran = Tool::Sim.run(&[
        "run",
        "preset:steel-n38-dw-19",
        "-o",
        "x.parquet",
        "--kernel",
        "fast",
    ]);
    assert_eq!(ran.code(), Some(2), "{}", ran.stderr());
}
