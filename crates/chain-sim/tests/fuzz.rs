//! Fuzzing chain-sim's input surface, the run description, in process
//! through the library: each case loads a mutated config (and command-line
//! overrides), plans it, and runs it when the plan is small. Bad input must
//! be an error of one short line, never a panic or a hang; a run that is
//! accepted writes its file and leaves no temporary.
//!
//! * `fuzz_run_description_json`: real configs (a 3-grain chain, an
//!   ensemble, a preset of each family) edited as JSON values: extremes,
//!   nulls, wrong types, removed keys, arrays cut or grown.
//! * `fuzz_run_description_bytes`: the same configs' text, byte-mutated.
//! * `fuzz_run_overrides`: the command-line overrides (`--t-end-us`,
//!   `--sample-every-us`, `--dt-us`, `--members`, `--seed`,
//!   `--perturbation`) with extreme values on a valid config.
//!
//! * `fuzz_concurrent_resumes`: the checkpoint folder's protocol (issue
//!   19): actors that open (lock and prove) a folder, let it go, remove it
//!   as a finished run does, while others plant files and folders in it or
//!   forge its marker; at most one holds it at a time, a refusal changes
//!   nothing, and no file it did not write is ever removed. It runs a
//!   eighth of `CHAIN_FUZZ_CASES` (at least 64: each case makes and removes
//!   a folder of files), and about 20 of them are real: 2 to 4
//!   `chain-sim resume` processes started at once on one checkpoint (held
//!   by this process first, now and then), of which one finishes it
//!   byte-identical to the run without checkpoints and the others say which
//!   process runs it.
//!
//! `make fuzz` runs 10 000 cases per surface (CHAIN_FUZZ_CASES).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Duration;

use chain_io::OutputTarget;
use chain_sim::checkpoint::{self, Header, Opened};
use chain_sim::{Overrides, RunOptions, Simulation, load_config};
use chain_testkit::fuzz::{self, proptest};
use chain_testkit::{Tool, WorkDir};
use proptest::prelude::*;

const DEADLINE: Duration = Duration::from_secs(20);
/// Plans past this many grains are only loaded and planned, not built.
const MOST_GRAINS_BUILT: i64 = 10_000;
/// Plans up to this many grain-steps are run to the end.
const MOST_GRAIN_STEPS_RUN: u64 = 2_000_000;
/// A one-line error stays readable (clipped echoes, no debug dumps).
const LONGEST_ERROR: usize = 600;

fn seeds() -> &'static [String] {
    static SEEDS: OnceLock<Vec<String>> = OnceLock::new();
    SEEDS.get_or_init(|| {
        let small = r#"{"grains": [{"count": 3, "radius_mm": 6.0, "material": "stainless-steel"}],
            "walls": {"left": {"d_w": 19.0}, "right": {"d_w": 19.0}},
            "kicks": [{"grain": 1, "v_mm_per_us": 0.01}],
            "dt_us": "auto", "t_end_us": 400.0, "sample_every_us": 4.0}"#;
        let ensemble = r#"{"grains": [{"count": 2, "radius_mm": 6.0, "material": "pvc"},
                       {"count": 2, "radius_mm": 3.0,
                        "material": {"young_gpa": 1.0, "poisson": 0.4, "density_g_per_cm3": 1.2}}],
            "walls": {"left": {"d_w": 0.5}, "right": {"d_w": 75.0}},
            "kicks": [{"grain": 4, "v_mm_per_us": -0.02}],
            "dt_us": 0.001, "t_end_us": 100.0, "sample_every_us": 10.0,
            "ensemble": {"members": 3, "seed": 7, "perturbation": 1e-8}}"#;
        let mut seeds = vec![small.to_owned(), ensemble.to_owned()];
        for name in ["steel-n38-dw-19", "toy-n39-3-rubber", "homogeneous-n38-pvc"] {
            let preset = chain_sim::presets::get(name).expect("a preset");
            seeds.push(preset.json());
        }
        seeds
    })
}

/// Loads, plans and (when small) runs one config; checks what came out.
fn exercise(text: Vec<u8>, overrides: Overrides) {
    let dir = WorkDir::new();
    let config = dir.path("c.json");
    std::fs::write(&config, &text).expect("write the config");
    let out = dir.path("o.parquet");
    let outcome = attempt(&config.display().to_string(), &overrides, &out);
    match outcome {
        Ok(ran) => {
            if ran {
                assert!(out.is_file(), "an accepted run wrote no file");
            }
        }
        Err(message) => {
            assert!(!message.contains('\n'), "a multi-line error: {message}");
            assert!(
                message.chars().count() <= LONGEST_ERROR,
                "an error of {} characters: {}…",
                message.chars().count(),
                message.chars().take(200).collect::<String>()
            );
            assert!(!message.contains("Some("), "a Rust debug value: {message}");
            assert!(!out.exists(), "a refused run left its output");
        }
    }
    // Nothing but the config and (maybe) the finished output: no temporaries.
    for name in dir.files() {
        assert!(
            name == "c.json" || name == "o.parquet",
            "left behind: {name}"
        );
    }
}

/// Ok(true) when it ran, Ok(false) when it was only planned.
fn attempt(config: &str, overrides: &Overrides, out: &std::path::Path) -> Result<bool, String> {
    let loaded = load_config(config, overrides).map_err(|e| e.to_string())?;
    // Repeats counted; a config whose counts do not add up is refused by
    // `Simulation::new` below.
    let grains = chain_sim::grain_total(&loaded.config.grains).unwrap_or(0);
    if grains > MOST_GRAINS_BUILT as u64 {
        return Ok(false);
    }
    let sim = Simulation::new(&loaded.config, &loaded.source).map_err(|e| e.to_string())?;
    let cost = sim.cost();
    if cost.grain_steps > MOST_GRAIN_STEPS_RUN {
        return Ok(false);
    }
    let options = RunOptions {
        progress: false,
        ..RunOptions::default()
    };
    let target = OutputTarget::parse(&out.display().to_string());
    chain_sim::run(
        &loaded.config,
        loaded.as_given,
        &loaded.source,
        &target,
        &options,
    )
    .map(|_| true)
    .map_err(|e| e.to_string())
}

fn nasty_number() -> impl Strategy<Value = Option<f64>> {
    prop_oneof![
        Just(None),
        Just(Some(0.0)),
        Just(Some(-1.0)),
        Just(Some(5e-324)),
        Just(Some(1e-300)),
        Just(Some(1e308)),
        Just(Some(f64::NAN)),
        Just(Some(f64::INFINITY)),
        (1e-3f64..1e3).prop_map(Some),
    ]
}

proptest! {
    #![proptest_config(fuzz::config())]

    #[test]
    fn fuzz_run_description_json(seed in 0usize..5, edits in fuzz::json_edits(4)) {
        let mut doc: serde_json::Value =
            serde_json::from_str(&seeds()[seed]).expect("seed configs are JSON");
        for edit in &edits {
            fuzz::apply_edit(&mut doc, edit);
        }
        let text = serde_json::to_vec(&doc).expect("JSON");
        fuzz::within(DEADLINE, move || exercise(text, Overrides::default()));
    }

    #[test]
    fn fuzz_run_description_bytes(seed in 0usize..5, edits in fuzz::mutations(2048, 4)) {
        let text = fuzz::mutate(seeds()[seed].as_bytes(), &edits);
        fuzz::within(DEADLINE, move || exercise(text, Overrides::default()));
    }

    #[test]
    fn fuzz_run_overrides(
        seed in 0usize..2,
        t_end_us in nasty_number(),
        sample_every_us in nasty_number(),
        dt in prop_oneof![Just(None), Just(Some("auto".to_owned())),
                          nasty_number().prop_map(|x| x.map(|x| x.to_string()))],
        members in prop_oneof![Just(None), Just(Some(0i64)), Just(Some(-3)),
                               Just(Some(1)), Just(Some(9)), Just(Some(1 << 40))],
        ensemble_seed in proptest::option::of(any::<u64>()),
        perturbation in nasty_number(),
    ) {
        let overrides = Overrides {
            t_end_us,
            sample_every_us,
            dt_us: dt,
            members,
            seed: ensemble_seed,
            perturbation,
            ..Overrides::default()
        };
        let text = seeds()[seed].clone().into_bytes();
        fuzz::within(DEADLINE, move || exercise(text, overrides));
    }
}

/// A case the fuzzer found (CI, stop 14): a step of 1e308 µs blows the state
/// up, and the message printed t and dt with `{}` — 309 digits each.
#[test]
fn a_huge_step_is_refused_in_one_short_line() {
    let overrides = Overrides {
        t_end_us: Some(1e308),
        sample_every_us: Some(1e308),
        dt_us: Some(1e308.to_string()),
        members: Some(1),
        ..Overrides::default()
    };
    let dir = WorkDir::new();
    let config = dir.path("c.json");
    std::fs::write(&config, &seeds()[0]).expect("write the config");
    let out = dir.path("o.parquet");
    let message = attempt(&config.display().to_string(), &overrides, &out)
        .expect_err("a step of 1e308 µs cannot run");
    assert!(message.contains("no longer finite"), "{message}");
    assert!(message.chars().count() <= LONGEST_ERROR, "{message}");
    exercise(seeds()[0].clone().into_bytes(), overrides);
}

// ---- concurrent resumes ----

/// The run every checkpoint of the surface is of: the steel chain's first
/// 200 µs (a preset, so that its record does not depend on a path).
const CK_PRESET: &str = "preset:steel-n38-dw-19";
const CK_T_END_US: f64 = 200.0;
/// Actors of the folder's protocol.
const ACTORS: usize = 3;
/// Names of files that are not the writer's (some of them close to its
/// own): never removed.
const FOREIGN: [&str; 12] = [
    "thesis.tex",
    "part-1.parquet",
    "part-000001.parquet.bak",
    "state-000001.f64x",
    "checkpoint.json~",
    ".checkpoint.json.tmp-",
    ".part-000001.parquet.tmp-12x",
    "PART-000001.parquet",
    ".chain-sim-lock.old",
    "part-00000a.parquet",
    "state-.f64",
    "notes",
];
/// The surface runs `CHAIN_FUZZ_CASES / CASES_DIVISOR` cases (at least
/// [`LEAST_CASES`]): each makes a folder and a dozen files and removes
/// them, metadata operations that take milliseconds on a journalled disk
/// (15 ms a case measured on ext4, 2 ms on tmpfs): 10 000 took 25 s on
/// ext4 and 6 s on tmpfs, 20 real cases included.
const CASES_DIVISOR: u32 = 8;
const LEAST_CASES: u32 = 64;
/// Real cases: about this many per run of the surface.
const REAL_CASES: u32 = 20;

fn folder_cases() -> u32 {
    (fuzz::cases() / CASES_DIVISOR).max(LEAST_CASES)
}
static CASE: AtomicU32 = AtomicU32::new(0);

/// The header of a fresh checkpoint of the surface's run (its id and
/// output are set by `checkpoint::create`, or by the case).
fn ck_header() -> &'static Header {
    static HEADER: OnceLock<Header> = OnceLock::new();
    HEADER.get_or_init(|| {
        let overrides = Overrides {
            t_end_us: Some(CK_T_END_US),
            ..Overrides::default()
        };
        let loaded = load_config(CK_PRESET, &overrides).expect("the preset loads");
        let sim = Simulation::new(&loaded.config, &loaded.source).expect("it builds");
        Header {
            format: checkpoint::FORMAT.into(),
            tool_version: env!("CARGO_PKG_VERSION").into(),
            id: String::new(),
            output: PathBuf::new(),
            source: loaded.source.clone(),
            config: loaded.as_given.clone(),
            exact: false,
            kernel: None,
            only_members: None,
            allow_large: false,
            every: checkpoint::EveryRecord::Samples(10),
            plan: checkpoint::PlanRecord {
                dt_us: sim.plan.dt_us,
                steps_per_sample: sim.plan.steps_per_sample,
                samples: sim.plan.samples,
                grains: sim.chain.len(),
                members: sim.members().to_vec(),
            },
            at: None,
        }
    })
}

/// The file the run writes without checkpoints.
fn ck_reference() -> &'static [u8] {
    static REFERENCE: OnceLock<Vec<u8>> = OnceLock::new();
    REFERENCE.get_or_init(|| {
        let dir = WorkDir::new();
        let out = dir.str("ref.parquet");
        let t = CK_T_END_US.to_string();
        Tool::Sim
            .run(&["run", CK_PRESET, "--t-end-us", &t, "-q", "-o", &out])
            .ok();
        std::fs::read(&out).expect("the reference")
    })
}

/// Every file under `dir` and its contents (folders with a trailing `/`),
/// leaving out `skip`.
fn tree(dir: &Path, skip: &str) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
            if rel == skip {
                continue;
            }
            if p.is_dir() {
                out.push((format!("{rel}/"), Vec::new()));
                stack.push(p);
            } else {
                out.push((rel, std::fs::read(&p).unwrap_or_default()));
            }
        }
    }
    out.sort();
    out
}

#[derive(Debug, Clone)]
enum FolderOp {
    /// Actor a resumes: `checkpoint::open`.
    Open(usize),
    /// Actor a lets go of the folder (ends).
    Release(usize),
    /// Actor a, holding it, removes it as a finished run does.
    Remove(usize),
    /// Someone puts a file of one of the FOREIGN names in it.
    Plant(usize),
    /// … or a folder with a file.
    PlantDir,
    /// … or writes another id into its marker.
    ForgeMarker,
}

fn folder_op() -> impl Strategy<Value = FolderOp> {
    prop_oneof![
        4 => (0..ACTORS).prop_map(FolderOp::Open),
        2 => (0..ACTORS).prop_map(FolderOp::Release),
        1 => (0..ACTORS).prop_map(FolderOp::Remove),
        2 => (0..FOREIGN.len()).prop_map(FolderOp::Plant),
        1 => Just(FolderOp::PlantDir),
        1 => Just(FolderOp::ForgeMarker),
    ]
}

/// The protocol in process: each actor opens the folder through its own
/// lock file description (flock locks conflict between them as between
/// processes).
fn folder_ops(ops: &[FolderOp]) {
    let dir = WorkDir::new();
    let out = dir.path("o.parquet");
    let folder = checkpoint::folder_of(&out);
    // A fresh folder, as `checkpoint::create` makes it (without its fsyncs).
    let mut header = ck_header().clone();
    header.output = checkpoint::absolute_output(&out).unwrap();
    header.id = checkpoint::new_id();
    std::fs::create_dir(&folder).unwrap();
    std::fs::write(folder.join(checkpoint::LOCK), b"").unwrap();
    std::fs::write(folder.join(checkpoint::MARKER), format!("{}\n", header.id)).unwrap();
    std::fs::write(
        folder.join(checkpoint::HEADER),
        serde_json::to_vec_pretty(&header).unwrap(),
    )
    .unwrap();
    let me = format!("is being run by process {}", std::process::id());
    let mut holders: Vec<Option<checkpoint::Lock>> = (0..ACTORS).map(|_| None).collect();
    let mut planted: Vec<String> = Vec::new();
    let (mut removed, mut forged) = (false, false);
    for op in ops {
        match op {
            FolderOp::Open(a) => {
                if holders[*a].is_some() {
                    continue;
                }
                let before = tree(&folder, checkpoint::LOCK);
                let held_by_other = holders.iter().any(Option::is_some);
                match checkpoint::open(&folder) {
                    Ok(Opened::Held {
                        header: h, lock, ..
                    }) => {
                        assert!(!held_by_other, "two actors hold the folder");
                        assert!(!removed && !forged, "{op:?}: held a folder not its own");
                        assert_eq!(h.id, header.id);
                        assert_eq!(
                            std::fs::read_to_string(folder.join(checkpoint::LOCK))
                                .unwrap()
                                .trim(),
                            std::process::id().to_string()
                        );
                        holders[*a] = Some(lock);
                    }
                    Ok(Opened::Finished { .. }) => {
                        panic!("{op:?}: no output was written, nothing is finished")
                    }
                    Err(e) => {
                        let e = e.to_string();
                        assert!(!e.contains('\n'), "{e}");
                        if held_by_other && !removed {
                            assert!(e.contains(&me), "{e}");
                        } else {
                            assert!(removed || forged, "{op:?} refused: {e}");
                        }
                    }
                }
                assert_eq!(
                    tree(&folder, checkpoint::LOCK),
                    before,
                    "{op:?} changed the folder"
                );
            }
            FolderOp::Release(a) => holders[*a] = None,
            FolderOp::Remove(a) => {
                if holders[*a].is_none() {
                    continue;
                }
                checkpoint::remove(&folder);
                removed = true;
                holders[*a] = None;
                let left = tree(&folder, "");
                assert!(
                    left.iter().all(|(n, _)| !checkpoint::is_ours(n)),
                    "left its own files: {left:?}"
                );
                assert_eq!(folder.exists(), !planted.is_empty());
            }
            FolderOp::Plant(i) => {
                if folder.is_dir() {
                    let name = FOREIGN[*i];
                    assert!(
                        !checkpoint::is_ours(name),
                        "{name} is taken for the writer's"
                    );
                    std::fs::write(folder.join(name), format!("{name} is mine")).unwrap();
                    planted.push(name.to_owned());
                }
            }
            FolderOp::PlantDir => {
                if folder.is_dir() {
                    std::fs::create_dir_all(folder.join("sub/deeper")).unwrap();
                    std::fs::write(folder.join("sub/deeper/part-000001.parquet"), b"mine").unwrap();
                    planted.push("sub/".to_owned());
                }
            }
            FolderOp::ForgeMarker => {
                if !removed {
                    std::fs::write(folder.join(checkpoint::MARKER), "0123456789abcdef\n").unwrap();
                    forged = true;
                }
            }
        }
        // Whatever happened, what others put there is there.
        for name in &planted {
            let p = folder.join(name.trim_end_matches('/'));
            assert!(p.exists(), "{name} was removed after {op:?}");
            if !name.ends_with('/') {
                assert_eq!(
                    std::fs::read_to_string(&p).unwrap(),
                    format!("{name} is mine")
                );
            } else {
                assert!(folder.join("sub/deeper/part-000001.parquet").is_file());
            }
        }
    }
}

/// 2 to 4 `chain-sim resume` at once on one checkpoint (after one while
/// this process holds it, when `held`), with a file of someone else's in
/// the folder when `plant`.
fn real_resumes(resumes: usize, plant: bool, held: bool) {
    let dir = WorkDir::new();
    let out = dir.path("o.parquet");
    let mut header = ck_header().clone();
    let (folder, lock) = checkpoint::create(&out, &mut header).expect("a checkpoint folder");
    if plant {
        std::fs::write(folder.join("thesis.tex"), b"mine").unwrap();
    }
    let resume = || {
        Tool::Sim
            .command()
            .args(["resume", out.to_str().unwrap(), "-q"])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("chain-sim starts")
    };
    if held {
        let r = resume().wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(!r.status.success(), "a resume ran a held checkpoint");
        assert!(
            err.trim().lines().count() == 1
                && err.contains(&format!("is being run by process {}", std::process::id())),
            "{err}"
        );
    }
    drop(lock);
    let children: Vec<_> = (0..resumes).map(|_| resume()).collect();
    let mut finished = 0;
    for c in children {
        let r = c.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&r.stderr).into_owned();
        if r.status.success() {
            finished += 1;
        } else {
            assert_eq!(r.status.code(), Some(1), "{err}");
            assert!(
                err.trim().lines().count() == 1 && err.contains("is being run by process"),
                "a resume failed otherwise: {err}"
            );
        }
    }
    assert!(finished >= 1, "no resume finished it");
    assert!(
        std::fs::read(&out).expect("the output") == ck_reference(),
        "the resumed file differs from the run's without checkpoints"
    );
    let left: Vec<String> = tree(&folder, "").into_iter().map(|(n, _)| n).collect();
    if plant {
        assert_eq!(left, ["thesis.tex"]);
    } else {
        assert!(!folder.exists(), "left: {left:?}");
    }
}

proptest! {
    #![proptest_config(proptest::test_runner::Config {
        cases: folder_cases(),
        ..fuzz::config()
    })]

    #[test]
    fn fuzz_concurrent_resumes(
        ops in proptest::collection::vec(folder_op(), 1..16),
        resumes in 2usize..5,
        plant in any::<bool>(),
        held in any::<bool>(),
    ) {
        let every = (folder_cases() / REAL_CASES).max(1);
        let real = CASE.fetch_add(1, Ordering::Relaxed).is_multiple_of(every);
        fuzz::within(DEADLINE, move || {
            if real {
                real_resumes(resumes, plant, held);
            }
            folder_ops(&ops);
        });
    }
}
