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
