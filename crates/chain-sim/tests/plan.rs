//! `chain-sim plan` and the sweeps it expands: the shipped sweeps' plans,
//! the makefile fragment made by `make sweep` (runs, resumes, shards), a
//! 1000-run sweep as one command, calibration (of ensembles too), ensembles
//! split into member shards under a time limit (bit-identical to the whole
//! run), and the error conventions.

use std::path::Path;
use std::process::Command;

use chain_testkit::{Ran, Tool, WorkDir, repo_root};
use serde_json::Value;

fn plan_json(args: &[&str]) -> Value {
    let mut a = vec!["plan"];
    a.extend_from_slice(args);
    a.push("--json");
    let ran = Tool::Sim.run_in(&repo_root(), &a).ok();
    serde_json::from_str(&ran.stdout()).expect("plan --json prints JSON")
}

/// `make ARGS` in the repository with the binaries this test runs (never
/// rebuilt: `-o` takes them as old), output kept for messages.
fn make(args: &[&str]) -> Ran {
    let bin = Tool::Sim.path().parent().unwrap().to_path_buf();
    let mut cmd = Command::new("make");
    cmd.current_dir(repo_root())
        .arg(format!("BIN={}", bin.display()))
        .args(["-o", &format!("{}/chain-sim", bin.display())])
        .args(["-o", &format!("{}/chain-analyze", bin.display())])
        .args(args)
        .stdin(std::process::Stdio::null());
    Ran {
        what: format!("make {}", args.join(" ")),
        output: cmd.output().expect("make starts"),
    }
}

fn files_under(dir: &Path, ext: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.to_string_lossy().ends_with(ext) {
                out.push(p.strip_prefix(dir).unwrap().to_string_lossy().into_owned());
            }
        }
    }
    out.sort();
    out
}

#[test]
fn the_small_sweep_plans_six_runs_and_fourteen_files() {
    let j = plan_json(&["pipelines/sweeps/small.json", "--ns-per-grain-step", "2"]);
    let t = &j["totals"];
    assert_eq!(t["runs"], 6);
    assert_eq!(
        t["job_steps"], 14,
        "4 trajectories + 8 tables + 2 piped tables"
    );
    assert_eq!(t["jobs"], 1);
    assert_eq!(t["trajectory_files"], 4);
    let runs = j["runs"].as_array().unwrap();
    let ids: Vec<&str> = runs.iter().map(|r| r["id"].as_str().unwrap()).collect();
    assert_eq!(ids[0], "steel-n38-dw-19_t5000_dtauto");
    assert_eq!(ids[5], "sweep-steel-n020_t5000");
    // steps × grains, and the cost at the given 2 ns
    let r = &runs[1];
    assert_eq!(r["steps"], 500_000, "5000 µs at dt = 0.01");
    assert_eq!(r["grain_steps"], 500_000 * 38);
    let secs = r["seconds"].as_f64().unwrap();
    assert!((secs - 500_000.0 * 38.0 * 2e-9).abs() < 1e-12, "{secs}");
    assert_eq!(runs[4]["kept"], false, "one analysis: piped");
    assert_eq!(runs[4]["files"].as_array().unwrap().len(), 1);
}

#[test]
fn the_paper_study_plans_forty_ensembles_at_the_literal_step() {
    let j = plan_json(&[
        "pipelines/sweeps/paper-study.json",
        "--ns-per-grain-step",
        "1",
    ]);
    let t = &j["totals"];
    assert_eq!(t["runs"], 40, "28 N = 38 systems + 12 N sweeps");
    assert_eq!(t["members"], 40 * 32);
    // 1e11 steps each, 32 members, 28 × 38 + 2 × (10 + 20 + 38 + 80 + 160 + 320) grains
    assert_eq!(t["steps"], 40u64 * 100_000_000_000);
    let grains = 28 * 38 + 2 * (10 + 20 + 38 + 80 + 160 + 320);
    assert_eq!(t["grain_steps"], 100_000_000_000u64 * 32 * grains);
    assert_eq!(t["trajectory_files"], 28);
    assert_eq!(t["table_files"], 28 * 6 + 12);
    assert_eq!(t["job_steps"], 28 * 7 + 12);
    // every kept trajectory: 1e5 + 1 samples × 38 grains × 32 members × 32 B
    // (the ensemble schema: t_us, member, grain, x, v)
    let f = &j["runs"][0]["files"][0];
    assert_eq!(f["kind"], "trajectory");
    assert_eq!(f["rows"], 100_001u64 * 38 * 32);
    assert_eq!(f["bytes_per_row"], 32);
    assert_eq!(f["disk_bytes"], 100_001u64 * 38 * 32 * 17);
    // 1.2·10^14 grain-steps: past chain-sim run's limit, so asked for
    assert_eq!(
        j["runs"][0]["command"],
        "chain-sim run preset:steel-n38-dw-0.0041 --t-end-us 1e6 --sample-every-us 10 --dt-us 1e-5 --members 32 --seed 1 --allow-large"
    );
    assert_eq!(t["steps_allowed_large"], 28 + 2 * 4, "N ≥ 38");
    assert_eq!(t["shards"], 0, "no limit: no shards");
}

#[test]
fn the_paper_study_at_a_day_per_step_splits_into_member_shards() {
    let j = plan_json(&[
        "pipelines/sweeps/paper-study.json",
        "--documented",
        "--kernel",
        "exact",
        "--max-step-hours",
        "24",
    ]);
    let t = &j["totals"];
    assert_eq!(t["runs"], 40);
    assert_eq!(t["members"], 40 * 32);
    // exact kernel: 32 members of N = 38 in lanes take 64 h, 8 take 16 h;
    // N = 80 and more: one member each (single-chain, 1.3 ns)
    let runs = j["runs"].as_array().unwrap();
    let shards = |i: usize| runs[i]["shards"].as_array().map_or(0, |s| s.len());
    assert_eq!(shards(0), 4);
    let s = &runs[0]["shards"][1];
    assert_eq!(s["members"], serde_json::json!([8, 15]));
    assert!(
        s["command"]
            .as_str()
            .unwrap()
            .ends_with("--members 32 --seed 1 --only-members 8-15"),
        "{s}"
    );
    assert_eq!(t["steps_over_the_limit"], 0);
    assert!(t["longest_seconds"].as_f64().unwrap() <= 24.0 * 3600.0);
    assert_eq!(t["steps_allowed_large"], 0);
    assert!(t["shard_tables"].as_str().unwrap().contains("per shard"));
    // the grain-steps do not change by splitting
    let whole = plan_json(&[
        "pipelines/sweeps/paper-study.json",
        "--documented",
        "--kernel",
        "exact",
    ]);
    assert_eq!(t["grain_steps"], whole["totals"]["grain_steps"]);
    assert_eq!(whole["totals"]["shards"], 0);
}

#[test]
fn make_sweep_makes_every_file_resumes_and_shards() {
    let dir = WorkDir::new();
    let out = dir.str("small");
    let sweep = "SWEEP=pipelines/sweeps/small.json";
    let sweep_dir = format!("SWEEP_DIR={out}");
    make(&["-s", "-j2", "sweep", sweep, &sweep_dir, "KERNEL=exact"]).ok();
    let made = files_under(Path::new(&out), ".parquet");
    assert_eq!(made.len(), 14, "{made:?}");
    assert!(made.contains(&"fluct-tau50/sweep-steel-n010_t5000.parquet".to_owned()));
    assert!(made.contains(&"trajectories/steel-n38-dw-5_t5000_dt0.01.parquet".to_owned()));
    let log = std::fs::read_to_string(format!("{out}/log/stages.txt")).unwrap();
    assert_eq!(log.lines().count(), 14, "one stage per file:\n{log}");
    // the exact kernel ran (KERNEL passes through)
    let traj = chain_io::TrajectoryReader::open(&format!(
        "{out}/trajectories/steel-n38-dw-19_t5000_dtauto.parquet"
    ))
    .unwrap();
    assert!(traj.run().kernel.contains("exact"), "{}", traj.run().kernel);
    make(&["-q", "sweep", sweep, &sweep_dir]).ok();
    // a file lost: only it is made again
    std::fs::remove_file(format!("{out}/energy/steel-n38-dw-5_t5000_dtauto.parquet")).unwrap();
    let ran = make(&["sweep", sweep, &sweep_dir]).ok();
    let err = ran.stderr();
    let stages: Vec<&str> = err.lines().filter(|l| l.starts_with("+ ")).collect();
    assert_eq!(stages.len(), 1, "{stages:?}");
    assert!(stages[0].contains("chain-analyze energy"), "{stages:?}");
    // shards: runs 2, 4, 6 of 6
    let ran = make(&["-n", "-B", "sweep", sweep, &sweep_dir, "SHARD=2/2"]).ok();
    let sims = ran.stdout().matches("chain-sim run preset:").count();
    assert_eq!(sims, 3, "{}", ran.stdout());
    let bad = make(&["-n", "sweep", sweep, &sweep_dir, "SHARD=3/2"]);
    assert!(
        bad.stderr().contains("SHARD=3/2: expected K/N"),
        "{}",
        bad.stderr()
    );
    assert_ne!(bad.code(), Some(0));
}

/// A piped group of several analyses through `make sweep`: one stage per
/// run writes every table, no trajectory and no temporary file is left,
/// and each table is what `chain-sim run --analyze` writes for that run,
/// byte for byte.
#[test]
fn make_sweep_runs_several_piped_analyses_in_one_stage() {
    let dir = WorkDir::new();
    let sweep = dir.write(
        "several.json",
        r#"{"groups": [{"presets": ["sweep-steel-n010"], "overrides": {"t_end_us": 2000},
            "trajectory": "pipe", "analyses": ["vmax",
            {"analysis": "contacts", "args": ["--from-us", "500"], "name": "late"}]}]}"#,
    );
    let j = plan_json(&[
        sweep.to_str().unwrap(),
        "--ns-per-grain-step",
        "2",
        "--totals",
    ]);
    assert_eq!(j["totals"]["job_steps"], 1, "one step writes both tables");
    let out = dir.str("several");
    std::fs::create_dir(dir.path("tmp")).unwrap();
    let tmp = format!("TMPDIR={}", dir.str("tmp"));
    make(&[
        "-s",
        "sweep",
        &format!("SWEEP={}", sweep.display()),
        &format!("SWEEP_DIR={out}"),
        "KERNEL=exact",
        &tmp,
    ])
    .ok();
    let made = files_under(Path::new(&out), ".parquet");
    assert_eq!(
        made,
        [
            "late/sweep-steel-n010_t2000.parquet",
            "vmax/sweep-steel-n010_t2000.parquet"
        ],
        "{made:?}"
    );
    let log = std::fs::read_to_string(format!("{out}/log/stages.txt")).unwrap();
    assert_eq!(log.lines().count(), 1, "one stage:\n{log}");
    assert!(std::fs::read_dir(dir.path("tmp")).unwrap().next().is_none());
    Tool::Sim
        .run_in(
            dir.root(),
            &[
                "run",
                "preset:sweep-steel-n010",
                "--t-end-us",
                "2000",
                "--exact",
                "-q",
                "--analyze",
                "--vmax",
                "vmax.parquet",
                "--contacts",
                "late.parquet",
                "--contacts-from-us",
                "500",
            ],
        )
        .ok();
    for name in ["vmax", "late"] {
        let swept = std::fs::read(format!("{out}/{name}/sweep-steel-n010_t2000.parquet")).unwrap();
        let direct = std::fs::read(dir.path(&format!("{name}.parquet"))).unwrap();
        assert!(
            swept == direct,
            "{name}: the sweep's table differs from the run's"
        );
    }
}

#[test]
fn a_thousand_run_sweep_is_one_command() {
    let dir = WorkDir::new();
    let ends: Vec<String> = (1..=100).map(|i| (1000 + 10 * i).to_string()).collect();
    let sweep = dir.write(
        "big.json",
        &format!(
            r#"{{"groups": [{{"presets": ["steel-n38-dw-*"],
                "overrides": {{"t_end_us": [{}]}}, "analyses": ["vmax"]}}]}}"#,
            ends.join(", ")
        ),
    );
    let j = plan_json(&[
        sweep.to_str().unwrap(),
        "--ns-per-grain-step",
        "2",
        "--totals",
    ]);
    assert_eq!(j["totals"]["runs"], 1000);
    assert_eq!(j["totals"]["job_steps"], 1000);
    let sweep_arg = format!("SWEEP={}", sweep.display());
    let dir_arg = format!("SWEEP_DIR={}", dir.str("big"));
    let ran = make(&[
        "-n",
        "sweep",
        &sweep_arg,
        &dir_arg,
        "LAUNCH=srun -N1 -n1 --exclusive",
    ])
    .ok();
    let steps = ran
        .stdout()
        .lines()
        .filter(|l| l.contains("srun -N1 -n1 --exclusive") && l.contains("through-file.sh"))
        .count();
    assert_eq!(steps, 1000, "every run one srun step, with its analysis");
}

#[test]
fn calibration_runs_here_and_says_so() {
    let j = plan_json(&[
        "preset:toy-n39-3-rubber",
        "--calibrate",
        "1e6",
        "--kernel",
        "exact",
    ]);
    let s = &j["speeds"][0];
    let ns = s["ns_per_grain_step"].as_f64().unwrap();
    assert!(ns.is_finite() && ns > 0.0, "{ns}");
    let how = s["how"].as_str().unwrap();
    assert!(how.contains("the fastest of 3 runs of"), "{how}");
    assert!(how.contains(" s wall"), "{how}");
    assert!(how.contains("--exact"), "{how}");
    assert!(j["measured_on"].as_str().unwrap().contains("CPUs"));
    assert_eq!(j["runs"][0]["ns_per_grain_step"].as_f64().unwrap(), ns);
}

#[test]
fn calibration_runs_real_ensembles() {
    let dir = WorkDir::new();
    let sweep = dir.write(
        "ens.json",
        r#"{"groups": [{"presets": ["steel-n38-dw-19"], "overrides": {"t_end_us": 200},
            "members": [8, 3], "seeds": 5}]}"#,
    );
    let j = plan_json(&[sweep.to_str().unwrap(), "--calibrate", "3e6"]);
    let speeds = j["speeds"].as_array().unwrap();
    assert_eq!(speeds.len(), 2, "{speeds:?}");
    for (sp, k) in speeds.iter().zip(["8", "3"]) {
        let how = sp["how"].as_str().unwrap();
        assert!(how.contains(&format!("--members {k} --seed 5")), "{how}");
        assert!(
            sp["parts"]
                .as_str()
                .unwrap()
                .contains(&format!("{k} members"))
        );
    }
    // 3 members fill a group of 8 lanes: the speed is per lane, said so
    assert!(speeds[1]["how"].as_str().unwrap().contains("per lane"));
}

/// Every frame of a trajectory: (t, member, x, v), in file order.
fn frames(path: &Path) -> Vec<(f64, u32, Vec<f64>, Vec<f64>)> {
    let mut out = Vec::new();
    chain_io::TrajectoryReader::open(path.to_str().unwrap())
        .unwrap()
        .for_each_frame(true, true, |f| {
            out.push((f.t_us, f.member, f.x_mm.to_vec(), f.v_mm_per_us.to_vec()));
            Ok(())
        })
        .unwrap();
    out
}

/// An ensemble over the limit: `make sweep MAX_STEP_HOURS=…` makes one
/// trajectory per shard of members, each bit-identical to those members
/// of the whole run, and its analyses per shard.
#[test]
fn make_sweep_splits_members_into_shards_identical_to_the_whole_run() {
    let dir = WorkDir::new();
    let sweep = dir.write(
        "ens.json",
        r#"{"groups": [{"presets": ["steel-n38-dw-19"], "overrides": {"t_end_us": 200},
            "members": 10, "seeds": 5, "analyses": ["vmax", "energy"]}]}"#,
    );
    // 6780 steps of 38 grains at 1000 ns on the exact kernel, whose lanes
    // advance units of 4: one member 0.26 s, 8 (two units) 2.1 s, 10 (three)
    // 3.1 s: a 2.5 s limit makes shards of 8 and 2
    let sizing = ["MAX_STEP_HOURS=0.0007", "NS_PER_GRAIN_STEP=1000"];
    let sweep_arg = format!("SWEEP={}", sweep.display());
    let dir_arg = format!("SWEEP_DIR={}", dir.str("ens"));
    let mut args = vec!["-s", "-j2", "sweep", &sweep_arg, &dir_arg, "KERNEL=exact"];
    args.extend(sizing);
    make(&args).ok();
    let id = "steel-n38-dw-19_t200_m10_seed5";
    let made = files_under(&dir.path("ens"), ".parquet");
    let want: Vec<String> = ["energy", "trajectories", "vmax"]
        .iter()
        .flat_map(|d| ["0-7", "8-9"].map(|m| format!("{d}/{id}_members{m}.parquet")))
        .collect();
    assert_eq!(made, want);
    assert!(dir.path("ens/sweep.exact.0.0007h.1000ns.mk").exists());
    // the plan says the same, and its rows are the files'
    let j = plan_json(&[
        sweep.to_str().unwrap(),
        "--max-step-hours",
        "0.0007",
        "--ns-per-grain-step",
        "1000",
        "--kernel",
        "exact",
        "--dir",
        &dir.str("ens"),
    ]);
    assert_eq!(j["totals"]["shards"], 2);
    assert_eq!(j["runs"][0]["files"][0]["rows"], 21 * 38 * 8);
    // the whole run, once, against its shards
    let whole = dir.path("whole.parquet");
    Tool::Sim
        .run(&[
            "run",
            "preset:steel-n38-dw-19",
            "--t-end-us",
            "200",
            "--members",
            "10",
            "--seed",
            "5",
            "--exact",
            "-q",
            "-o",
            whole.to_str().unwrap(),
        ])
        .ok();
    let all = frames(&whole);
    let traj = |m: &str| dir.path(&format!("ens/trajectories/{id}_members{m}.parquet"));
    let (a, b) = (frames(&traj("0-7")), frames(&traj("8-9")));
    assert_eq!(a.len() + b.len(), all.len());
    let (mut ia, mut ib) = (a.iter(), b.iter());
    for f in &all {
        let shard = if f.1 < 8 { ia.next() } else { ib.next() };
        assert_eq!(shard, Some(f), "member {} at t = {}", f.1, f.0);
    }
    assert_eq!(a[0].1, 0, "member 0 in the first shard");
    // a rerun makes nothing: every part is there
    make(
        &[
            &["-q", "sweep", &sweep_arg, &dir_arg, "KERNEL=exact"][..],
            &sizing,
        ]
        .concat(),
    )
    .ok();
}

#[test]
fn mistakes_are_one_line_naming_the_file() {
    let dir = WorkDir::new();
    let bad = dir.write(
        "bad.json",
        r#"{"groups": [{"presets": ["steel-n38-dw-19"], "analyses": ["vmx"]}]}"#,
    );
    let b = bad.to_str().unwrap();
    let ran = Tool::Sim.run(&["plan", b, "--ns-per-grain-step", "1"]);
    assert_eq!(ran.code(), Some(1));
    ran.one_line_error(
        Tool::Sim,
        &[b, "groups[0].analyses[0]", "unknown analysis `vmx`"],
    );
    let ran = Tool::Sim.run(&["plan", &dir.str("absent.json")]);
    ran.one_line_error(Tool::Sim, &["absent.json: cannot read the sweep"]);
    let ran = Tool::Sim.run(&["plan", "preset:nope"]);
    ran.one_line_error(Tool::Sim, &["preset:nope", "no such preset"]);
    // a folder make cannot use
    let ok = dir.write(
        "ok.json",
        r#"{"groups": [{"presets": ["toy-n39-3-rubber"]}]}"#,
    );
    let ran = Tool::Sim.run(&[
        "plan",
        ok.to_str().unwrap(),
        "--dir",
        "a b",
        "--makefile",
        &dir.str("x.mk"),
    ]);
    ran.one_line_error(Tool::Sim, &["--dir `a b`"]);
    assert!(!dir.path("x.mk").exists());
    // the command line: exit 2
    let ran = Tool::Sim.run(&["plan", ok.to_str().unwrap(), "--ns-per-grain-step", "-1"]);
    assert_eq!(ran.code(), Some(2), "{}", ran.stderr());
    let ran = Tool::Sim.run(&["plan", ok.to_str().unwrap(), "--kernel", "avx"]);
    assert_eq!(ran.code(), Some(2), "{}", ran.stderr());
}

#[test]
fn the_makefile_is_written_whole_and_plans_nothing() {
    let dir = WorkDir::new();
    let mk = dir.str("s.mk");
    let ran = Tool::Sim
        .run_in(
            &repo_root(),
            &[
                "plan",
                "pipelines/sweeps/small.json",
                "--dir",
                "out/sweeps/t",
                "--makefile",
                &mk,
            ],
        )
        .ok();
    assert!(ran.stdout().is_empty());
    assert!(
        ran.stderr()
            .contains("6 runs, 14 files under out/sweeps/t/"),
        "{}",
        ran.stderr()
    );
    let text = std::fs::read_to_string(&mk).unwrap();
    assert!(text.contains("SWEEP_RUNS := 6\n"));
    assert_eq!(
        text.matches("\n\t$(STAGE_BEGIN) $(LAUNCH) ").count(),
        14,
        "one rule per file"
    );
    assert_eq!(dir.files(), vec!["s.mk".to_owned()], "no temporary left");
}

/// Issue 19, 2: a sweep's (or a config's) file name went into the makefile
/// as it was: `x$(shell touch PWNED).json` ran a command when make read the
/// rules, and a newline in the name added rules. Every name that goes into
/// make text is refused unless make and the shell take it as it is.
#[test]
fn names_that_make_would_run_are_refused() {
    let dir = WorkDir::new();
    let small = std::fs::read_to_string(repo_root().join("pipelines/sweeps/small.json")).unwrap();
    let config = r#"{"grains": [{"count": 3, "radius_mm": 6.0, "material": "stainless-steel"}],
        "walls": {"left": {"d_w": 19.0}, "right": {"d_w": 19.0}},
        "kicks": [{"grain": 1, "v_mm_per_us": 1e-4}],
        "dt_us": "auto", "t_end_us": 100.0, "sample_every_us": 10.0}"#;
    let names = [
        "x$(shell touch PWNED).json",
        "x\nall:\n\ttouch PWNED\n.json",
        "with space.json",
        "hash#.json",
        "back\\slash.json",
        "semi;colon.json",
        "quote'.json",
        "per%cent.json",
    ];
    for (what, text) in [("sweep", small.as_str()), ("config", config)] {
        for name in names {
            std::fs::write(dir.path(name), text).unwrap();
            let mk = dir.path("sw.mk");
            let line = Tool::Sim
                .run_in(
                    dir.root(),
                    &["plan", name, "--dir", "out/sw", "--makefile", "sw.mk"],
                )
                .one_line_error(Tool::Sim, &["cannot go into make rules", "rename it"]);
            assert!(!line.contains('\n'));
            assert!(!mk.exists(), "{what} {name:?}: a makefile was written");
            assert!(!dir.path("PWNED").exists(), "{what} {name:?}: make ran it");
            std::fs::remove_file(dir.path(name)).unwrap();
            // Only planned, not written for make: the name is fine.
            std::fs::write(dir.path(name), text).unwrap();
            Tool::Sim
                .run_in(dir.root(), &["plan", name, "--documented", "--totals"])
                .ok();
            std::fs::remove_file(dir.path(name)).unwrap();
        }
    }
    // A plain name still makes rules that make reads without running
    // anything.
    std::fs::write(dir.path("plain-1.json"), config).unwrap();
    Tool::Sim
        .run_in(
            dir.root(),
            &[
                "plan",
                "plain-1.json",
                "--dir",
                "out/sw",
                "--makefile",
                "sw.mk",
            ],
        )
        .ok();
    let text = std::fs::read_to_string(dir.path("sw.mk")).unwrap();
    assert!(text.contains("SWEEP_FROM := plain-1.json"), "{text}");
}

/// Issue 19, 11: `--max-step-hours 0.001` over a large sweep made shards
/// without bound (4096 per ensemble, for every run). The parts are counted
/// before any is made, and past as many as a sweep may have runs the plan
/// is refused.
#[test]
fn a_tiny_limit_per_step_cannot_make_unbounded_shards() {
    let dir = WorkDir::new();
    let sweep = dir.write(
        "big.json",
        r#"{"groups": [{"presets": ["*"],
            "overrides": {"t_end_us": [1000000, 2000000, 3000000, 4000000, 5000000, 6000000, 7000000]},
            "members": 4096}]}"#,
    );
    let sweep = sweep.to_str().unwrap();
    for extra in [&["--totals"][..], &["--makefile", "big.mk"][..]] {
        let mut a = vec!["plan", sweep, "--documented", "--max-step-hours", "0.001"];
        a.extend_from_slice(extra);
        Tool::Sim
            .run_within(30.0, &a)
            .one_line_error(Tool::Sim, &["more than 1000000 parts", "raise the limit"]);
    }
    // A day per step splits nothing here.
    Tool::Sim
        .run_within(
            30.0,
            &[
                "plan",
                sweep,
                "--documented",
                "--max-step-hours",
                "24",
                "--totals",
            ],
        )
        .ok();
}

/// Issue 20, 4: the shipped sweep over fields by their pointers plans a
/// 2 × 3 grid and three zipped pairs, each at its own size, and its rules
/// set the fields on the command line.
#[test]
fn the_fields_sweep_plans_a_grid_and_zipped_pairs() {
    let j = plan_json(&["pipelines/sweeps/fields.json", "--documented"]);
    let runs = j["runs"].as_array().unwrap();
    let got: Vec<(&str, u64)> = runs
        .iter()
        .map(|r| (r["id"].as_str().unwrap(), r["grains"].as_u64().unwrap()))
        .collect();
    assert_eq!(
        got,
        [
            ("steel-n38-dw-19_t5000_d_w1_count10", 10),
            ("steel-n38-dw-19_t5000_d_w1_count20", 20),
            ("steel-n38-dw-19_t5000_d_w1_count40", 40),
            ("steel-n38-dw-19_t5000_d_w5_count10", 10),
            ("steel-n38-dw-19_t5000_d_w5_count20", 20),
            ("steel-n38-dw-19_t5000_d_w5_count40", 40),
            ("steel-n38-dw-19_t5000_d_w2_count10", 10),
            ("steel-n38-dw-19_t5000_d_w8_count20", 20),
            ("steel-n38-dw-19_t5000_d_w15_count40", 40),
        ]
    );
    let gs = |i: usize| runs[i]["grain_steps"].as_u64().unwrap();
    assert_eq!(gs(2), 4 * gs(0), "priced at each point's N");
    let dir = WorkDir::new();
    let mk = dir.str("f.mk");
    Tool::Sim
        .run_in(
            &repo_root(),
            &["plan", "pipelines/sweeps/fields.json", "--makefile", &mk],
        )
        .ok();
    let text = std::fs::read_to_string(&mk).unwrap();
    assert!(
        text.contains(
            "$(CHAIN_SIM) run preset:steel-n38-dw-19 --t-end-us 5000 \
             --set /walls/right/d_w=15 --set /grains/0/count=40 $(CHAIN_SIM_FLAGS) -o -"
        ),
        "{text}"
    );
}

/// A pointer that names no field, or a value the field refuses, is one
/// line naming the pointer and the run, and nothing is written.
#[test]
fn a_bad_pointer_is_one_line_and_writes_nothing() {
    let dir = WorkDir::new();
    for (overrides, want) in [
        (
            r#"{"/walls/rigt/d_w": [1, 19]}"#,
            "/walls/rigt/d_w = 1 (run steel-n38-dw-19_d_w1): names no field",
        ),
        (
            r#"{"/grains/0/count": [10, "ten"]}"#,
            "/grains/0/count = ten (run steel-n38-dw-19_countten): grains[0].count: invalid type",
        ),
        (
            r#"{"/walls/right/d_w": 5, "zip": true}"#,
            "overrides.zip: unknown key",
        ),
    ] {
        let sweep = dir.write(
            "bad.json",
            &format!(
                r#"{{"groups": [{{"presets": ["steel-n38-dw-19"], "overrides": {overrides}}}]}}"#
            ),
        );
        let b = sweep.to_str().unwrap();
        let ran = Tool::Sim.run(&["plan", b, "--makefile", &dir.str("x.mk")]);
        assert_eq!(ran.code(), Some(1));
        ran.one_line_error(Tool::Sim, &[b, "groups[0].overrides", want]);
        assert!(!dir.path("x.mk").exists());
    }
}

/// `chain-sim run --set`: the run's description (`chain.run`) holds the
/// field as set; a field that is not there is refused before anything is
/// written.
#[test]
fn run_sets_a_field_by_its_pointer() {
    let dir = WorkDir::new();
    let out = dir.str("r.parquet");
    Tool::Sim
        .run(&[
            "run",
            "preset:steel-n38-dw-19",
            "--set",
            "/grains/0/count=12",
            "--set",
            "/walls/right/d_w=5",
            "--t-end-us",
            "100",
            "-q",
            "-o",
            &out,
        ])
        .ok();
    let r = chain_io::TableReader::open(&out).unwrap();
    let run: Value = serde_json::from_str(&r.metadata()["chain.run"]).unwrap();
    assert_eq!(run["config"]["grains"][0]["count"], 12);
    assert_eq!(run["config"]["walls"]["right"]["d_w"], 5);
    let bad = dir.str("b.parquet");
    let ran = Tool::Sim.run(&[
        "run",
        "preset:steel-n38-dw-19",
        "--set",
        "/walls/right/dw=5",
        "-o",
        &bad,
    ]);
    ran.one_line_error(
        Tool::Sim,
        &["--set /walls/right/dw=5", "walls.right.dw: unknown field"],
    );
    assert!(!dir.path("b.parquet").exists());
}

/// Sweeps written before pointer overrides expand to the same runs, names
/// and commands: `tests/sweeps/before-pointers.expanded` is what main
/// planned (id, command per run or shard) before they were added.
#[test]
fn sweeps_before_pointers_expand_as_they_did() {
    let root = repo_root();
    let want = std::fs::read_to_string(
        root.join("crates/chain-sim/tests/sweeps/before-pointers.expanded"),
    )
    .unwrap();
    let mut got = Vec::new();
    for line in want.lines().filter(|l| l.starts_with("# ")) {
        let args: Vec<&str> = line[2..].split(' ').collect();
        got.push(line.to_owned());
        let mut a = args.clone();
        a.push("--documented");
        for r in plan_json(&a)["runs"].as_array().unwrap() {
            let parts = match r["shards"].as_array() {
                Some(shards) => shards.clone(),
                None => vec![r.clone()],
            };
            for p in parts {
                got.push(format!(
                    "{}\t{}",
                    p["id"].as_str().unwrap(),
                    p["command"].as_str().unwrap()
                ));
            }
        }
    }
    let want: Vec<&str> = want.lines().collect();
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(&want) {
        assert_eq!(g, w);
    }
}
