//! Killed at any moment (SIGKILL, no chance to clean up), a checkpointed
//! run is finished by `chain-sim resume` into a file byte-identical to the
//! uninterrupted run's.

use std::process::Stdio;
use std::time::{Duration, Instant};

use chain_testkit::{Tool, WorkDir};

/// A run of a few tenths of a second on the exact kernel (120 ms of the
/// N = 38 chain), unless `extra` sets its own length.
fn args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec!["run", "preset:steel-n38-dw-19", "--exact", "-q", "-o", out];
    if !extra.contains(&"--t-end-us") {
        a.extend_from_slice(&["--t-end-us", "120000"]);
    }
    a.extend_from_slice(extra);
    a
}

/// Starts `chain-sim ARGS`, kills it with SIGKILL after `after` (or lets it
/// finish first); true when it finished by itself.
fn kill_after(args: &[&str], after: Duration) -> bool {
    let mut child = Tool::Sim
        .command()
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("chain-sim starts");
    let deadline = Instant::now() + after;
    while Instant::now() < deadline {
        if let Some(status) = child.try_wait().unwrap() {
            if !status.success() {
                let mut err = String::new();
                std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
                panic!("{args:?} failed: {status:?}: {err}");
            }
            return true;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let _ = child.kill();
    let _ = child.wait();
    false
}

/// A small deterministic generator of "random" moments.
struct Moments(u64);

impl Moments {
    fn next(&mut self, max_ms: u64) -> Duration {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        Duration::from_millis(5 + (self.0 >> 33) % max_ms)
    }
}

fn kill_and_resume(extra: &[&str], trials: usize, seed: u64) {
    let dir = WorkDir::new();
    let reference = dir.str("reference.parquet");
    Tool::Sim.run(&args(&reference, extra)).ok();
    let expected = std::fs::read(&reference).unwrap();
    let mut moments = Moments(seed);
    let mut kills = 0;
    for trial in 0..trials {
        let out = dir.str(&format!("t{trial}.parquet"));
        let mut run_args = args(&out, extra);
        run_args.extend_from_slice(&["--checkpoint-every", "150"]);
        let mut finished = kill_after(&run_args, moments.next(350));
        kills += usize::from(!finished);
        // As a make recipe does: resume while there is a checkpoint folder
        // (the resume itself killed now and then), run again when a kill
        // came before the folder appeared, until the file is there and the
        // folder gone (a resume after a kill between the two removes it).
        let folder = dir.path(&format!("t{trial}.parquet.checkpoint"));
        let mut attempts = 0;
        while !finished || folder.exists() {
            attempts += 1;
            assert!(
                attempts < 50,
                "trial {trial}: no progress after {attempts} resumes"
            );
            finished = if folder.exists() {
                kill_after(&["resume", &out, "-q"], moments.next(500))
            } else {
                kill_after(&run_args, moments.next(500))
            };
            finished |= std::path::Path::new(&out).exists();
        }
        let got = std::fs::read(&out).unwrap();
        assert!(
            got == expected,
            "trial {trial}: the resumed file differs from the uninterrupted run's"
        );
        assert!(
            !dir.path(&format!("t{trial}.parquet.checkpoint")).exists(),
            "trial {trial}: the checkpoint folder was not removed"
        );
    }
    assert!(
        kills >= trials / 2,
        "only {kills} of {trials} runs were killed: the moments are too late"
    );
}

#[test]
fn twenty_kills_at_random_moments_resume_to_the_same_file() {
    kill_and_resume(&[], 20, 7);
}

#[test]
fn an_ensemble_resumes_every_member() {
    kill_and_resume(
        &["--members", "9", "--seed", "3", "--t-end-us", "30000"],
        4,
        11,
    );
}

#[test]
fn checkpoints_need_a_file_and_refuse_a_stale_folder() {
    let dir = WorkDir::new();
    let out = dir.str("x.parquet");
    std::fs::create_dir(dir.path("x.parquet.checkpoint")).unwrap();
    Tool::Sim
        .run(&args(&out, &["--checkpoint-every", "10"]))
        .one_line_error(Tool::Sim, &["x.parquet.checkpoint", "chain-sim resume"]);
    Tool::Sim
        .run(&[
            "run",
            "preset:steel-n38-dw-19",
            "--checkpoint-every",
            "10",
            "-o",
            "-",
        ])
        .one_line_error(Tool::Sim, &["--checkpoint-every needs an output file"]);
    Tool::Sim
        .run(&["resume", &dir.str("nothing.parquet")])
        .one_line_error(Tool::Sim, &["not a checkpoint folder"]);
    Tool::Sim
        .run(&args(&out, &["--checkpoint-every", "0"]))
        .fails_with(2);
}

/// A run that takes about a minute on the exact kernel (a checkpoint an
/// hour), started in `cwd` writing `out` (relative to `cwd`): killed by
/// the tests long before it ends.
fn long_run(cwd: &std::path::Path, out: &str) -> std::process::Child {
    Tool::Sim
        .command()
        .current_dir(cwd)
        .args([
            "run",
            "preset:steel-n38-dw-19",
            "--exact",
            "-q",
            "--t-end-us",
            "1e8",
            "--sample-every-us",
            "1000",
            "--checkpoint-every",
            "1h",
            "-o",
            out,
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("chain-sim starts")
}

/// Waits (at most 30 s) until `path` holds `text` (or, with `None`,
/// exists).
fn wait_for(path: &std::path::Path, text: Option<&str>) {
    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        let found = match text {
            None => path.exists(),
            Some(t) => std::fs::read_to_string(path).is_ok_and(|s| s.trim() == t),
        };
        if found {
            return;
        }
        assert!(
            Instant::now() < deadline,
            "{} did not appear (with {text:?})",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn kill(mut child: std::process::Child) {
    let _ = child.kill();
    let _ = child.wait();
}

/// Every file under `dir` (relative names, folders with a trailing `/`)
/// with its contents: what "nothing was changed" compares.
fn snapshot(dir: &std::path::Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
            if p.is_dir() {
                out.push((format!("{rel}/"), Vec::new()));
                stack.push(p);
            } else {
                out.push((rel, std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

/// Issue 19, 1: `chain-sim resume DIR` deleted DIR (its files, then its
/// subfolders) when it held a copied checkpoint.json. A folder is resumed
/// only when its marker holds its header's id, and even a resume of its own
/// folder removes only the files the run wrote.
#[test]
fn a_copied_header_makes_no_folder_a_checkpoint_and_nothing_is_deleted() {
    let dir = WorkDir::new();
    let run = long_run(dir.root(), "o.parquet");
    let folder = dir.path("o.parquet.checkpoint");
    wait_for(&folder.join("checkpoint.json"), None);
    kill(run);
    // The reproduction: a folder of the user's with the header copied in.
    let d = dir.path("d");
    std::fs::create_dir_all(d.join("sub")).unwrap();
    std::fs::write(d.join("sub/notes.txt"), "mine").unwrap();
    std::fs::write(d.join("thesis.tex"), "\\documentclass{article}").unwrap();
    std::fs::copy(folder.join("checkpoint.json"), d.join("checkpoint.json")).unwrap();
    let before = snapshot(&d);
    Tool::Sim
        .run(&["resume", d.to_str().unwrap(), "-q"])
        .one_line_error(
            Tool::Sim,
            &["not a checkpoint folder", "nothing was changed"],
        );
    assert_eq!(
        snapshot(&d),
        before,
        "resume changed a folder that is not its own"
    );
    // The whole folder copied (marker and lock too): still not the folder
    // beside its output, so not resumed, and nothing touched.
    for e in std::fs::read_dir(&folder).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), d.join(e.file_name())).unwrap();
    }
    let before = snapshot(&d);
    Tool::Sim
        .run(&["resume", d.to_str().unwrap(), "-q"])
        .one_line_error(Tool::Sim, &["is the checkpoint of", "nothing was changed"]);
    assert_eq!(snapshot(&d), before);
    // A header whose id is not the marker's: refused in its own folder.
    let real = std::fs::read_to_string(folder.join("checkpoint.json")).unwrap();
    let marker = std::fs::read_to_string(folder.join(".chain-sim-checkpoint")).unwrap();
    std::fs::write(folder.join(".chain-sim-checkpoint"), "0123456789abcdef\n").unwrap();
    let before = snapshot(&folder);
    Tool::Sim
        .run(&["resume", &dir.str("o.parquet"), "-q"])
        .one_line_error(Tool::Sim, &["is not this folder's", "nothing was changed"]);
    assert_eq!(snapshot(&folder), before);
    std::fs::write(folder.join(".chain-sim-checkpoint"), marker).unwrap();
    assert!(real.contains("\"id\""));
}

/// A folder named like a checkpoint, made by hand beside a finished output,
/// is not removed as a leftover: without chain-sim's marker it is not
/// chain-sim's to remove, with everything in it.
#[test]
fn a_finished_output_does_not_make_a_folder_of_that_name_a_leftover() {
    let dir = WorkDir::new();
    std::fs::write(dir.path("x.parquet"), b"finished").unwrap();
    let folder = dir.path("x.parquet.checkpoint");
    std::fs::create_dir_all(folder.join("figures")).unwrap();
    std::fs::write(folder.join("part-000001.parquet"), b"not a part").unwrap();
    std::fs::write(folder.join("notes.md"), b"mine").unwrap();
    let before = snapshot(&folder);
    Tool::Sim.run(&["resume", &dir.str("x.parquet"), "-q"]);
    assert_eq!(snapshot(&folder), before);
}

/// The checkpoint folder's own files go when the resume finishes; a file
/// or folder put in it by anyone else stays, and so does the folder.
#[test]
fn a_resume_removes_only_the_files_its_run_wrote() {
    let dir = WorkDir::new();
    let out = dir.str("t.parquet");
    let run_args = args(&out, &["--checkpoint-every", "100", "--t-end-us", "400000"]);
    let folder = dir.path("t.parquet.checkpoint");
    let mut child = Tool::Sim
        .command()
        .args(&run_args)
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // A checkpoint every 100 samples comes every fraction of a
    // millisecond here: one state file may come and go between two looks
    // (any will do), and the run may finish first; either ends the wait.
    let saved = || {
        std::fs::read_dir(&folder).is_ok_and(|entries| {
            entries.flatten().any(|e| {
                let name = e.file_name().to_string_lossy().into_owned();
                name.starts_with("state-") && name.ends_with(".f64")
            })
        })
    };
    let deadline = Instant::now() + Duration::from_secs(30);
    while !(saved() || dir.path("t.parquet").exists()) {
        assert!(
            Instant::now() < deadline,
            "no checkpoint and no output after 30 s"
        );
        std::thread::sleep(Duration::from_millis(1));
    }
    let _ = child.kill();
    let _ = child.wait();
    if dir.path("t.parquet").exists() {
        // Finished before the kill: nothing left to show.
        return;
    }
    std::fs::create_dir(folder.join("sub")).unwrap();
    std::fs::write(folder.join("sub/keep.txt"), b"k").unwrap();
    std::fs::write(folder.join("thesis.tex"), b"t").unwrap();
    std::fs::write(folder.join("part-1.parquet"), b"not one of its names").unwrap();
    let ran = Tool::Sim.run(&["resume", &out, "-q"]).ok();
    assert!(ran.stderr().contains("kept"), "{}", ran.stderr());
    assert!(dir.path("t.parquet").is_file());
    let left: Vec<String> = snapshot(&folder).into_iter().map(|(n, _)| n).collect();
    assert_eq!(
        left,
        ["part-1.parquet", "sub/", "sub/keep.txt", "thesis.tex"],
        "only the run's own files go"
    );
}

/// Issue 19, 3: a resume while the run runs, or two resumes at once, made
/// one fail at random and once left the checkpoint unresumable. The process
/// that runs a checkpoint holds its lock; any other gets one line naming
/// it, and changes nothing.
#[test]
fn one_process_at_a_time_runs_a_checkpoint() {
    let dir = WorkDir::new();
    let folder = dir.path("o.parquet.checkpoint");
    let lock = folder.join(".chain-sim-lock");
    let run = long_run(dir.root(), "o.parquet");
    wait_for(&folder.join("checkpoint.json"), None);
    let pid = run.id().to_string();
    wait_for(&lock, Some(&pid));
    let header = std::fs::read(folder.join("checkpoint.json")).unwrap();
    for _ in 0..3 {
        Tool::Sim
            .run(&["resume", &dir.str("o.parquet"), "-q"])
            .one_line_error(
                Tool::Sim,
                &[
                    &format!("is being run by process {pid}"),
                    "nothing was changed",
                ],
            );
    }
    assert_eq!(
        std::fs::read(folder.join("checkpoint.json")).unwrap(),
        header
    );
    kill(run);
    // Two resumes: the first holds it, the second is refused.
    let first = Tool::Sim
        .command()
        .args(["resume", &dir.str("o.parquet"), "-q"])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let first_pid = first.id().to_string();
    wait_for(&lock, Some(&first_pid));
    Tool::Sim
        .run(&["resume", &dir.str("o.parquet.checkpoint"), "-q"])
        .one_line_error(
            Tool::Sim,
            &[&format!("is being run by process {first_pid}")],
        );
    kill(first);
    // Killed, the holder leaves a checkpoint the next resume takes.
    let second = Tool::Sim
        .command()
        .args(["resume", &dir.str("o.parquet"), "-q"])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_for(&lock, Some(&second.id().to_string()));
    kill(second);
    let h = chain_sim::checkpoint::load(&folder).expect("still a checkpoint");
    assert_eq!(
        std::fs::read_to_string(folder.join(".chain-sim-checkpoint"))
            .unwrap()
            .trim(),
        h.id
    );
}

/// Issue 19, 4: `cd B; chain-sim resume ../A/out.parquet` wrote
/// B/out.parquet and removed A's checkpoint. The header holds the output's
/// absolute path, the folder must be the one beside it, and it passes the
/// output guard.
#[test]
fn a_resume_writes_the_runs_output_from_any_folder() {
    let dir = WorkDir::new();
    let (a, b) = (dir.path("A"), dir.path("B"));
    std::fs::create_dir_all(&a).unwrap();
    std::fs::create_dir_all(&b).unwrap();
    let run = long_run(&a, "out.parquet");
    let header = a.join("out.parquet.checkpoint/checkpoint.json");
    wait_for(&header, None);
    kill(run);
    let h: serde_json::Value = serde_json::from_slice(&std::fs::read(&header).unwrap()).unwrap();
    let output = std::path::PathBuf::from(h["output"].as_str().unwrap());
    assert!(output.is_absolute(), "{output:?}");
    assert_eq!(output, a.canonicalize().unwrap().join("out.parquet"));
    // Shorten it (the header's config is the run's): it finishes now, in A.
    let mut h = h;
    h["config"]["t_end_us"] = serde_json::json!(2000.0);
    h["plan"]["samples"] = serde_json::json!(3);
    std::fs::write(&header, serde_json::to_vec(&h).unwrap()).unwrap();
    Tool::Sim
        .run_in(&b, &["resume", "../A/out.parquet", "-q"])
        .ok();
    assert!(a.join("out.parquet").is_file(), "the output is A's");
    assert!(!a.join("out.parquet.checkpoint").exists());
    assert!(
        std::fs::read_dir(&b).unwrap().next().is_none(),
        "B stays empty"
    );
}

/// The output of a resume goes through the guard like any output: one that
/// is (a link to) a file of the checkpoint is refused.
#[cfg(unix)]
#[test]
fn a_resume_never_writes_over_the_checkpoint_it_reads() {
    let dir = WorkDir::new();
    let run = long_run(dir.root(), "o.parquet");
    let folder = dir.path("o.parquet.checkpoint");
    wait_for(&folder.join("checkpoint.json"), None);
    kill(run);
    std::os::unix::fs::symlink(folder.join("checkpoint.json"), dir.path("o.parquet")).unwrap();
    let before = snapshot(&folder);
    Tool::Sim
        .run(&["resume", &dir.str("o.parquet.checkpoint"), "-q"])
        .one_line_error(Tool::Sim, &["would destroy that input"]);
    assert_eq!(snapshot(&folder), before);
}

/// A run killed at the last step of removing its folder leaves the folder
/// with its lock alone: a resume finishes the removal (the lock is its
/// own file, nothing else is there) and reports the finished output; a
/// folder holding the lock and anything else is refused untouched.
#[test]
fn a_folder_left_with_its_lock_alone_is_finished_off() {
    let dir = WorkDir::new();
    let out = dir.str("x.parquet");
    Tool::Sim.run(&args(&out, &["--t-end-us", "100"])).ok();
    let written = std::fs::read(&out).unwrap();
    let folder = dir.path("x.parquet.checkpoint");
    std::fs::create_dir(&folder).unwrap();
    std::fs::write(folder.join(".chain-sim-lock"), b"").unwrap();
    Tool::Sim.run(&["resume", &out, "-q"]).ok();
    assert!(!folder.exists(), "the folder was not removed");
    assert_eq!(std::fs::read(&out).unwrap(), written);
    std::fs::create_dir(&folder).unwrap();
    std::fs::write(folder.join(".chain-sim-lock"), b"").unwrap();
    std::fs::write(folder.join("notes.txt"), b"mine").unwrap();
    Tool::Sim.run(&["resume", &out, "-q"]).one_line_error(
        Tool::Sim,
        &["has no .chain-sim-checkpoint", "nothing was changed"],
    );
    assert_eq!(std::fs::read(folder.join("notes.txt")).unwrap(), b"mine");
}
