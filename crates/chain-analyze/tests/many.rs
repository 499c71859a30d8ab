//! `chain-analyze many`: several analyses over one read of a trajectory.
//! Every output is byte for byte what the analysis' own command writes for
//! the same input and options (from a file, from a pipe, to stdout); the
//! options are the analyses' own, prefixed; refusals are one line and leave
//! no output.

mod common;

use chain_testkit::{Tool, WorkDir, shell};
use common::read_table;

/// A small ensemble from the simulator (3 members of N = 38 between
/// D_w = 19 walls, 2000 µs sampled every 2 µs: the walls' episodes, the
/// precursor's contacts, a spectrum, Ω(t) all have something to show, and
/// ke-density's and forces' tables are longer than one batch of rows,
/// 65 536, so that the batches' boundaries are tested too).
fn ensemble() -> WorkDir {
    let dir = WorkDir::new();
    shell(
        dir.root(),
        "chain-sim run preset:steel-n38-dw-19 --members 3 --t-end-us 2000 \
         --sample-every-us 2 -q -o traj.parquet",
    )
    .ok();
    dir
}

/// Every analysis with a table, each with options other than its defaults
/// where it has any (as its own command takes them), so that passing them
/// on is tested too.
const ANALYSES: [(&str, &str); 14] = [
    ("energy", ""),
    ("ke-density", "--normalize kick"),
    ("vmax", ""),
    ("fluctuation", "--tau-us 50 --late-fraction 0.5"),
    ("velocities", "--bins 11 --per-member --from-us 1000"),
    ("contacts", "--last-fraction 0.25"),
    ("forces", "--to-us 1500"),
    ("impulse", "--from-us 500 --to-us 1800"),
    (
        "spectrum",
        "--grain 19 --cut-hz 0 --smooth-hz 300 --from-us 2",
    ),
    ("walls", ""),
    ("ergodicity", "--from-us 100 --energy kinetic --snapshots 4"),
    ("waves", "--threshold 0.4 --window-us 50 --margin 5"),
    ("lyapunov", "--from-us 100 --max-distance 1e-2"),
    (
        "transmission",
        "--interface 19 --near 3 --floor 2e-3 --at-us 1000",
    ),
];

/// `--opt value …` of analysis `name` as `many` takes them: `--name-opt value …`.
fn prefixed(name: &str, opts: &str) -> String {
    opts.split_whitespace()
        .map(|w| match w.strip_prefix("--") {
            Some(o) => format!("--{name}-{o}"),
            None => w.to_owned(),
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// The `many` arguments for every analysis of `ANALYSES`, output `STEM-NAME.parquet`.
fn many_args(stem: &str) -> String {
    ANALYSES
        .iter()
        .map(|(name, opts)| format!("--{name} {stem}-{name}.parquet {}", prefixed(name, opts)))
        .collect::<Vec<_>>()
        .join(" ")
}

#[track_caller]
fn assert_same_bytes(dir: &WorkDir, a: &str, b: &str) {
    let (x, y) = (
        std::fs::read(dir.path(a)).unwrap(),
        std::fs::read(dir.path(b)).unwrap(),
    );
    assert!(!x.is_empty(), "{a} is empty");
    assert!(
        x == y,
        "{a} ({} bytes) differs from {b} ({} bytes)",
        x.len(),
        y.len()
    );
}

#[test]
fn every_output_is_the_single_commands_byte_for_byte() {
    let dir = ensemble();
    // From the file, every analysis at once; then each alone.
    shell(
        dir.root(),
        &format!("chain-analyze many traj.parquet {}", many_args("many")),
    )
    .ok();
    // From a pipe (the stage records `-` as the input, both ways).
    shell(
        dir.root(),
        &format!(
            "cat traj.parquet | chain-analyze many - {}",
            many_args("pipe")
        ),
    )
    .ok();
    for (name, opts) in ANALYSES {
        shell(
            dir.root(),
            &format!(
                "chain-analyze {name} traj.parquet -o one-{name}.parquet {opts} && \
                 cat traj.parquet | chain-analyze {name} - -o - {opts} > onepipe-{name}.parquet"
            ),
        )
        .ok();
        assert_same_bytes(
            &dir,
            &format!("many-{name}.parquet"),
            &format!("one-{name}.parquet"),
        );
        assert_same_bytes(
            &dir,
            &format!("pipe-{name}.parquet"),
            &format!("onepipe-{name}.parquet"),
        );
    }
    // The file and the pipe differ only in the input's name: the test
    // would notice the pipe's outputs standing in for the file's.
    assert_ne!(
        std::fs::read(dir.path("many-vmax.parquet")).unwrap(),
        std::fs::read(dir.path("pipe-vmax.parquet")).unwrap()
    );
}

/// Straight from the simulator, one table to stdout, the default options:
/// each as its own command writes it from the same bytes.
#[test]
fn from_the_simulator_through_a_pipe_and_to_stdout() {
    let dir = ensemble();
    shell(
        dir.root(),
        "chain-sim run preset:steel-n38-dw-19 --members 2 --t-end-us 1000 -q -o - \
         | tee sim.parquet \
         | chain-analyze many - --vmax - --fluctuation f.parquet --contacts c.parquet \
           --energy e.parquet --impulse i.parquet > v.parquet",
    )
    .ok();
    for (name, file) in [
        ("vmax", "v"),
        ("fluctuation", "f"),
        ("contacts", "c"),
        ("energy", "e"),
        ("impulse", "i"),
    ] {
        shell(
            dir.root(),
            &format!("cat sim.parquet | chain-analyze {name} - -o {file}1.parquet"),
        )
        .ok();
        assert_same_bytes(
            &dir,
            &format!("{file}.parquet"),
            &format!("{file}1.parquet"),
        );
    }
}

/// In the simulator's process (`chain-sim run --analyze`, no trajectory
/// written): every table is the one `many` writes of the run's trajectory,
/// with the same options. The same columns, rows (batch by batch) and
/// results, and the same metadata but for the stage record's input, which
/// names the run's config instead of the file. The energy error and wall
/// impulses the run reports at its end are in the results as from the
/// file's record (energy, impulse).
#[test]
fn in_the_simulators_process_every_table_is_the_one_of_its_trajectory() {
    let dir = WorkDir::new();
    let run = "chain-sim run preset:steel-n38-dw-19 --members 3 --t-end-us 2000 \
               --sample-every-us 2 -q";
    shell(
        dir.root(),
        &format!(
            "{run} -o traj.parquet && chain-analyze many traj.parquet {} && {run} --analyze {}",
            many_args("file"),
            many_args("live")
        ),
    )
    .ok();
    assert_eq!(
        dir.files().len(),
        1 + 2 * ANALYSES.len(),
        "the trajectory and each analysis' two tables, nothing else: {:?}",
        dir.files()
    );
    for (name, _) in ANALYSES {
        let file = read_table(&dir.path(&format!("file-{name}.parquet")));
        let live = read_table(&dir.path(&format!("live-{name}.parquet")));
        assert_eq!(
            file.schema.fields(),
            live.schema.fields(),
            "{name}: columns"
        );
        assert!(file.rows() > 0, "{name}: no rows");
        assert_eq!(file.batches, live.batches, "{name}: rows");
        let stages = |t: &common::Table| -> Vec<chain_io::StageRecord> {
            serde_json::from_str(&t.metadata[chain_io::STAGES_KEY]).unwrap()
        };
        let (mut from_file, from_run) = (stages(&file), stages(&live));
        assert_eq!(from_file.len(), 1, "{name}: one stage");
        assert_eq!(from_file[0].input, "traj.parquet");
        assert_eq!(from_run[0].input, "preset:steel-n38-dw-19", "{name}");
        from_file[0].input = from_run[0].input.clone();
        assert_eq!(from_file, from_run, "{name}: the stage record");
        let others = |t: &common::Table| -> Vec<(String, String)> {
            t.metadata
                .iter()
                .filter(|(k, _)| *k != chain_io::STAGES_KEY && *k != "ARROW:schema")
                .map(|(k, v)| (k.clone(), v.clone()))
                .collect()
        };
        assert_eq!(
            others(&file),
            others(&live),
            "{name}: run record and results"
        );
    }
    let energy = read_table(&dir.path("live-energy.parquet")).result();
    assert!(energy["reported_max_rel_energy_error"].as_f64().unwrap() > 0.0);
}

/// The figures' stage for one ensemble (pipelines/lib/fanout.sh), both
/// ways: KEEP = 1 keeps the trajectory and `many` reads it; KEEP = 0 runs
/// the analyses in the simulator's process and leaves no trajectory and
/// nothing in TMPDIR, each table byte for byte what `chain-sim run
/// --analyze` writes, and the same as KEEP = 1's but for the stage's input.
/// A run that fails leaves no table either way.
#[test]
fn the_figures_stage_keeps_the_trajectory_or_writes_none() {
    let dir = WorkDir::new();
    std::fs::create_dir(dir.path("tmp")).unwrap();
    let fanout = chain_testkit::repo_root().join("pipelines/lib/fanout.sh");
    let bin = Tool::Sim.path().parent().unwrap().to_path_buf();
    let run = "chain-sim run preset:steel-n38-dw-19 --members 2 --t-end-us 1000 -q";
    let stage = |keep: u8, stem: &str, run: &str| {
        format!(
            "BIN='{}' TMPDIR=tmp '{}' {keep} ens-{stem}.parquet '{run} -o ens-{stem}.parquet' '{run}' \
             --vmax {stem}-vmax.parquet --energy {stem}-energy.parquet \
             --fluctuation {stem}-fl.parquet --fluctuation-tau-us 50",
            bin.display(),
            fanout.display()
        )
    };
    shell(dir.root(), &stage(1, "kept", run)).ok();
    shell(dir.root(), &stage(0, "live", run)).ok();
    shell(
        dir.root(),
        &format!(
            "{run} --analyze --vmax one-vmax.parquet --energy one-energy.parquet \
             --fluctuation one-fl.parquet --fluctuation-tau-us 50"
        ),
    )
    .ok();
    assert!(dir.path("ens-kept.parquet").exists());
    assert!(!dir.path("ens-live.parquet").exists());
    assert!(std::fs::read_dir(dir.path("tmp")).unwrap().next().is_none());
    for name in ["vmax", "energy", "fl"] {
        assert_same_bytes(
            &dir,
            &format!("live-{name}.parquet"),
            &format!("one-{name}.parquet"),
        );
        let kept = read_table(&dir.path(&format!("kept-{name}.parquet")));
        let live = read_table(&dir.path(&format!("live-{name}.parquet")));
        assert_eq!(kept.batches, live.batches, "{name}");
        assert_eq!(
            kept.metadata[chain_io::ANALYSIS_RESULT_KEY],
            live.metadata[chain_io::ANALYSIS_RESULT_KEY],
            "{name}"
        );
    }
    let failing = format!("{run} --dt-us 1 --strict");
    for keep in [0, 1] {
        let ran = shell(dir.root(), &stage(keep, "failed", &failing));
        assert_eq!(ran.code(), Some(1), "KEEP = {keep}");
        assert!(
            dir.files().iter().all(|f| !f.contains("failed")),
            "KEEP = {keep}: {:?}",
            dir.files()
        );
    }
}

#[test]
fn refusals_are_one_line_and_leave_no_output() {
    let dir = ensemble();
    let before = dir.files();
    let many = |args: &[&str]| {
        let mut a = vec!["many"];
        a.extend(args);
        Tool::Analyze.run_in(dir.root(), &a)
    };
    let cases: [(&[&str], i32, &[&str]); 10] = [
        // Two outputs that are one file.
        (
            &[
                "traj.parquet",
                "--vmax",
                "a.parquet",
                "--energy",
                "./a.parquet",
            ],
            1,
            &["a.parquet", "own name"],
        ),
        // An output that is the input.
        (
            &[
                "traj.parquet",
                "--vmax",
                "v.parquet",
                "--energy",
                "traj.parquet",
            ],
            1,
            &["traj.parquet", "destroy"],
        ),
        // Two tables to stdout.
        (
            &["traj.parquet", "--vmax", "-", "--energy", "-"],
            1,
            &["--energy", "standard output"],
        ),
        // Nothing to do.
        (&["traj.parquet"], 2, &["at least one analysis"]),
        // A bad value, named as many takes it.
        (
            &[
                "traj.parquet",
                "--fluctuation",
                "f.parquet",
                "--fluctuation-tau-us",
                "abc",
            ],
            2,
            &["--fluctuation-tau-us"],
        ),
        // A value the analysis refuses, named as many takes it.
        (
            &[
                "traj.parquet",
                "--fluctuation",
                "f.parquet",
                "--fluctuation-tau-us",
                "-5",
            ],
            1,
            &["--fluctuation-tau-us"],
        ),
        // An option without its analysis.
        (
            &[
                "traj.parquet",
                "--vmax",
                "v.parquet",
                "--spectrum-grain",
                "3",
            ],
            2,
            &["--spectrum <OUT>"],
        ),
        // An analysis without an option it needs.
        (
            &[
                "traj.parquet",
                "--vmax",
                "v.parquet",
                "--spectrum",
                "s.parquet",
            ],
            2,
            &["--spectrum-grain"],
        ),
        // Options of one analysis that exclude each other.
        (
            &[
                "traj.parquet",
                "--contacts",
                "c.parquet",
                "--contacts-from-us",
                "5",
                "--contacts-last-fraction",
                "0.5",
            ],
            2,
            &["--contacts-from-us", "--contacts-last-fraction"],
        ),
        // A range outside the run, from the analysis' own checks.
        (
            &[
                "traj.parquet",
                "--vmax",
                "v.parquet",
                "--impulse",
                "i.parquet",
                "--impulse-to-us",
                "1e9",
            ],
            1,
            &["traj.parquet: impulse: ", "outside the run"],
        ),
    ];
    for (args, code, needles) in cases {
        let ran = many(args);
        ran.fails_with(code);
        ran.one_line_error(Tool::Analyze, needles);
        assert_eq!(dir.files(), before, "{args:?} left files behind");
    }
}

/// An analysis that fails only at the end (a range between two samples
/// holds none) fails the whole run: not even the other analyses' outputs,
/// complete as they are, appear.
#[test]
fn an_error_at_the_end_leaves_no_output_at_all() {
    let dir = ensemble();
    let before = dir.files();
    let ran = Tool::Analyze.run_in(
        dir.root(),
        &[
            "many",
            "traj.parquet",
            "--vmax",
            "v.parquet",
            "--energy",
            "e.parquet",
            "--contacts",
            "c.parquet",
            "--contacts-from-us",
            "1000.5",
            "--contacts-to-us",
            "1001.5",
        ],
    );
    ran.one_line_error(Tool::Analyze, &["traj.parquet: contacts: no sample"]);
    assert_eq!(dir.files(), before);
    // The same range fails the single command the same way.
    Tool::Analyze
        .run_in(
            dir.root(),
            &[
                "contacts",
                "traj.parquet",
                "-o",
                "c.parquet",
                "--from-us",
                "1000.5",
                "--to-us",
                "1001.5",
            ],
        )
        .one_line_error(Tool::Analyze, &["traj.parquet"]);
}

/// The help lists every analysis with its options prefixed, with their
/// defaults and help, taken from the analyses' own commands.
#[test]
fn help_lists_each_analysis_and_its_prefixed_options() {
    let help = Tool::Analyze.run(&["many", "--help"]).ok().stdout();
    for spec in chain_io::tables::ALL {
        assert!(help.contains(&format!("--{} <OUT>", spec.name)), "{help}");
    }
    for needle in [
        "--fluctuation-tau-us <TAU>",
        "[default: 100]",
        "--velocities-per-member",
        "--spectrum-grain <GRAIN>",
        "--ke-density-normalize",
        "--forces-contacts <LIST>",
        "--contacts-last-fraction <F>",
        "Examples:",
    ] {
        assert!(help.contains(needle), "the help lacks {needle}:\n{help}");
    }
    // Options of the outputs only: no analysis' own -o or input.
    assert!(!help.contains("--vmax-output"), "{help}");
}
