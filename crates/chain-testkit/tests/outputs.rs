//! Outputs that cannot hurt, in every tool, with real processes:
//!
//! * no tool writes over one of its inputs, however the output names it
//!   (the same name, `./x`, a hard link, a symlink, stdin/stdout redirected);
//! * an output that cannot be created is refused before any work;
//! * SIGINT and SIGTERM at random moments of a run leave no temporary and
//!   no output, and end with the signal's status; so does every other
//!   signal whose default ends the process (SIGUSR1 of Slurm, SIGXCPU and
//!   SIGXFSZ of the limits, …), and a write past `ulimit -f` with SIGXFSZ
//!   ignored is one line; after kill -9 the next
//!   run to the same target removes the stale temporary (a live writer's
//!   temporary is left alone);
//! * an output through a symbolic link (`/proc/self/fd/1`, `/dev/stdout`)
//!   writes the file or pipe it leads to and leaves the link; a 253-byte
//!   name is written;
//! * the stdin spool is never a file anyone can see.

use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use chain_testkit::{Tool, WorkDir, shell};

/// A folder with a config, a short trajectory, its vmax table, an erfc
/// fit of it and a figure.
fn fixtures() -> WorkDir {
    let dir = WorkDir::new();
    shell(
        dir.root(),
        "chain-sim preset steel-n38-dw-19 > c.json && \
         chain-sim run c.json --t-end-us 3000 --sample-every-us 10 -q -o t.parquet && \
         chain-analyze vmax t.parquet -o vmax.parquet && \
         cp vmax.parquet vmax2.parquet && \
         chain-fit erfc vmax.parquet -o fit.json; \
         test -s fit.json && \
         chain-report series vmax.parquet -o fig && \
         echo '{}' > values.json",
    )
    .ok();
    dir
}

fn bytes(dir: &WorkDir, name: &str) -> Vec<u8> {
    std::fs::read(dir.path(name)).unwrap_or_default()
}

/// `script` (bash, in `dir`) fails with one line from `tool` saying the
/// output would destroy an input, and `input` is unchanged.
#[track_caller]
fn refused(dir: &WorkDir, tool: Tool, script: &str, input: &str) {
    let before = bytes(dir, input);
    assert!(!before.is_empty(), "fixture {input} missing");
    let ran = shell(
        dir.root(),
        &format!("set +e; {script} 2> err.txt; echo $? > code.txt"),
    );
    let read = |name: &str| {
        std::fs::read_to_string(dir.path(name)).unwrap_or_else(|e| {
            panic!(
                "`{script}`: {name}: {e}; {:?} {} {:?}",
                ran.output.status,
                ran.stderr(),
                dir.files()
            )
        })
    };
    let err = read("err.txt");
    let code: i32 = read("code.txt").trim().parse().unwrap();
    assert!(code != 0 && code != 101, "`{script}`: exit {code}: {err}");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "`{script}`: one line expected:\n{err}");
    let prefix = format!("{}: error: ", tool.name());
    assert!(lines[0].starts_with(&prefix), "`{script}`: {err}");
    assert!(
        lines[0].contains("would destroy that input"),
        "`{script}`: {err}"
    );
    assert_eq!(bytes(dir, input), before, "`{script}` changed {input}");
    let litter: Vec<String> = dir
        .files()
        .into_iter()
        .filter(|f| f.contains(".tmp-"))
        .collect();
    assert!(litter.is_empty(), "`{script}` left {litter:?}");
}

#[test]
fn no_tool_writes_over_its_input() {
    let dir = fixtures();
    shell(
        dir.root(),
        "ln t.parquet hard.parquet && ln -s t.parquet soft.parquet && \
         ln -s c.json soft.json && ln fit.json hard-fit.json && mkdir sub",
    )
    .ok();
    let sim = "chain-sim run c.json --t-end-us 100 -q";
    for out in ["c.json", "./c.json", "sub/../c.json", "soft.json"] {
        refused(&dir, Tool::Sim, &format!("{sim} -o {out}"), "c.json");
    }
    refused(
        &dir,
        Tool::Sim,
        "chain-sim run soft.json --t-end-us 100 -q -o c.json",
        "c.json",
    );
    refused(&dir, Tool::Sim, &format!("{sim} -o - >> c.json"), "c.json");
    for out in ["t.parquet", "./t.parquet", "hard.parquet", "soft.parquet"] {
        for analysis in ["vmax", "energy", "summary"] {
            refused(
                &dir,
                Tool::Analyze,
                &format!("chain-analyze {analysis} t.parquet -o {out}"),
                "t.parquet",
            );
        }
    }
    refused(
        &dir,
        Tool::Analyze,
        "chain-analyze vmax - -o t.parquet < t.parquet",
        "t.parquet",
    );
    refused(
        &dir,
        Tool::Analyze,
        "chain-analyze vmax t.parquet -o - >> t.parquet",
        "t.parquet",
    );
    let fits = [
        "chain-fit erfc vmax.parquet -o vmax.parquet",
        "chain-fit erfc vmax.parquet -o ./vmax.parquet",
        "chain-fit erfc vmax.parquet --curve vmax.parquet -o f2.json",
        "chain-fit erfc vmax.parquet vmax2.parquet -o vmax2.parquet",
        "chain-fit erfc vmax.parquet --sweep -o vmax.parquet",
    ];
    for script in fits {
        refused(&dir, Tool::Fit, script, "vmax.parquet");
    }
    refused(
        &dir,
        Tool::Fit,
        "chain-fit collect --y /parameters/sigma_us/value fit.json -o hard-fit.json",
        "fit.json",
    );
    let reports = [
        "chain-report scatter --y /parameters/sigma_us/value fit.json -o fit",
        "chain-report scatter --y /parameters/sigma_us/value fit.json -o fit.png",
        "chain-report series vmax.parquet fit:fit.json -o ./fit",
        "chain-report page --figures . --fits . -o fit.json",
        "chain-report page --figures . --fits . -o hard-fit.json",
    ];
    for script in reports {
        refused(&dir, Tool::Report, script, "fit.json");
    }
    refused(
        &dir,
        Tool::Report,
        "chain-report page --figures . --fits . --values values.json -o values.json",
        "values.json",
    );
    refused(
        &dir,
        Tool::Report,
        "chain-report page --figures . --fits . -o fig.png",
        "fig.png",
    );
    // Two outputs of one run that are one file.
    let ran = shell(
        dir.root(),
        "chain-fit erfc vmax.parquet --curve ./c.parquet -o c.parquet 2>&1 || true",
    );
    assert!(ran.stdout().contains("error"), "{}", ran.stdout());
    // A new name beside the inputs is fine.
    shell(dir.root(), "chain-analyze vmax t.parquet -o v3.parquet").ok();
}

/// A target that cannot be created (a folder, a missing folder) is an
/// error before the run starts, not after it, and leaves nothing.
#[test]
fn an_impossible_output_fails_before_any_work() {
    let dir = WorkDir::new();
    std::fs::create_dir(dir.path("out")).unwrap();
    for (tool, args) in [
        (
            Tool::Sim,
            vec!["run", "preset:steel-n38-dw-19", "-q", "-o", "out"],
        ),
        (
            Tool::Sim,
            vec!["run", "preset:steel-n38-dw-19", "-q", "-o", "no/x.parquet"],
        ),
        (Tool::Analyze, vec!["vmax", "missing.parquet", "-o", "out"]),
        (Tool::Fit, vec!["erfc", "missing.parquet", "-o", "out"]),
        (
            Tool::Report,
            vec!["series", "missing.parquet", "-o", "out/"],
        ),
    ] {
        let start = Instant::now();
        let ran = tool.run_in(dir.root(), &args);
        // The 1 s preset takes seconds; refusing takes milliseconds.
        assert!(
            start.elapsed() < Duration::from_secs(2),
            "{args:?} ran first"
        );
        ran.one_line_error(tool, &[]);
        let err = ran.stderr();
        assert!(err.contains("folder"), "{args:?}: {err}");
    }
    assert_eq!(dir.files(), vec!["out"]);
    assert_eq!(std::fs::read_dir(dir.path("out")).unwrap().count(), 0);
}

/// A deterministic sequence of moments (no dependency for a few numbers).
struct Moments(u64);

impl Moments {
    fn next_ms(&mut self, below: u64) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 33) % below
    }
}

/// A run of many seconds, with SIGINT and SIGTERM at their default even
/// when this test runs as a background job (which ignores SIGINT, and a
/// chain tool keeps a signal ignored that it was started ignoring).
fn long_run(dir: &Path, target: &str) -> Child {
    Command::new("env")
        .arg("--default-signal=INT,TERM")
        .arg(Tool::Sim.path())
        .current_dir(dir)
        .args([
            "run",
            "preset:steel-n38-dw-19",
            "--t-end-us",
            "5000000",
            "-q",
            "-o",
            target,
        ])
        .stdin(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("chain-sim starts")
}

fn send(child: &Child, signal: &str) {
    let ok = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .expect("kill runs")
        .success();
    assert!(ok, "kill -{signal}");
}

fn temporaries(dir: &WorkDir) -> Vec<String> {
    dir.files()
        .into_iter()
        .filter(|f| f.contains(".tmp-"))
        .collect()
}

/// 20 random moments of a long `chain-sim run`, SIGINT, SIGTERM and
/// SIGKILL in turn: after INT and TERM nothing is left and the status is
/// the signal's; after KILL the next run to the target removes the stale
/// temporary.
#[test]
fn signals_at_random_moments_leave_nothing() {
    let dir = WorkDir::new();
    let mut moments = Moments(12);
    let signals = ["INT", "TERM", "KILL"];
    let mut report = Vec::new();
    let mut stale_removed = 0;
    for i in 0..20 {
        let signal = signals[i % 3];
        let ms = moments.next_ms(1500);
        let mut child = long_run(dir.root(), "out.parquet");
        std::thread::sleep(Duration::from_millis(ms));
        let had_temp = !temporaries(&dir).is_empty();
        send(&child, signal);
        let status = child.wait().unwrap();
        let left = temporaries(&dir);
        report.push(format!(
            "{signal}@{ms}ms temp-before={had_temp} left={left:?} {status:?}"
        ));
        assert!(!dir.path("out.parquet").exists(), "{report:?}");
        match signal {
            "KILL" => {
                assert_eq!(status.signal(), Some(9));
                if !left.is_empty() {
                    // The next run to the same target clears it.
                    Tool::Sim
                        .run_in(
                            dir.root(),
                            &[
                                "run",
                                "preset:steel-n38-dw-19",
                                "--t-end-us",
                                "100",
                                "-q",
                                "-o",
                                "out.parquet",
                            ],
                        )
                        .ok();
                    assert!(
                        temporaries(&dir).is_empty(),
                        "stale temporary kept: {report:?}"
                    );
                    assert!(dir.path("out.parquet").exists());
                    std::fs::remove_file(dir.path("out.parquet")).unwrap();
                    stale_removed += 1;
                }
            }
            _ => {
                assert!(left.is_empty(), "{report:?}");
                let expected = if signal == "INT" { 2 } else { 15 };
                let by_signal = status.signal() == Some(expected);
                let by_code = status.code() == Some(128 + expected);
                assert!(by_signal || by_code, "{report:?}");
            }
        }
    }
    assert!(
        stale_removed > 0,
        "no kill -9 hit an open output: {report:?}"
    );
    eprintln!("{}", report.join("\n"));
}

/// Every signal whose default action ends the process, sent to a real
/// `chain-sim run` while its temporary exists: nothing is left, and the
/// process ends with that signal (or its shell status 128 + N).
#[test]
fn every_terminating_signal_leaves_nothing() {
    let dir = WorkDir::new();
    let signals = [
        ("HUP", 1),
        ("INT", 2),
        ("QUIT", 3),
        ("ABRT", 6),
        ("USR1", 10),
        ("USR2", 12),
        ("ALRM", 14),
        ("TERM", 15),
        ("STKFLT", 16),
        ("XCPU", 24),
        ("XFSZ", 25),
        ("VTALRM", 26),
        ("PROF", 27),
        ("IO", 29),
        ("PWR", 30),
    ];
    for (name, number) in signals {
        // Every signal at its default (a background job ignores some), and
        // no core dump of the signals whose default dumps one.
        let mut child = Command::new("sh")
            .args(["-c", "ulimit -c 0; exec env --default-signal \"$@\"", "sh"])
            .arg(Tool::Sim.path())
            .args([
                "run",
                "preset:steel-n38-dw-19",
                "--t-end-us",
                "5000000",
                "-q",
                "-o",
                "out.parquet",
            ])
            .current_dir(dir.root())
            .stdin(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("chain-sim starts");
        let start = Instant::now();
        while temporaries(&dir).is_empty() {
            assert!(
                start.elapsed() < Duration::from_secs(20),
                "{name}: no temporary appeared"
            );
            std::thread::sleep(Duration::from_millis(5));
        }
        send(&child, name);
        let status = child.wait().unwrap();
        assert_eq!(temporaries(&dir), Vec::<String>::new(), "SIG{name} left it");
        assert!(!dir.path("out.parquet").exists(), "SIG{name}");
        let by_signal = status.signal() == Some(number);
        let by_code = status.code() == Some(128 + number);
        assert!(by_signal || by_code, "SIG{name}: {status:?}");
    }
    assert_eq!(dir.files(), Vec::<String>::new());
}

/// A write past `ulimit -f`: with SIGXFSZ at its default the process ends
/// by it and leaves nothing; with SIGXFSZ ignored the write fails with
/// EFBIG, said as one line (not "not a readable Parquet file").
#[test]
fn a_write_past_the_file_size_limit_leaves_nothing() {
    let dir = WorkDir::new();
    let run = "chain-sim run preset:steel-n38-dw-19 --t-end-us 20000 -q -o out.parquet";
    let ran = shell(
        dir.root(),
        &format!("ulimit -c 0; ulimit -f 64; trap - XFSZ; {run}"),
    );
    assert_ne!(ran.code(), Some(0));
    assert!(temporaries(&dir).is_empty() && !dir.path("out.parquet").exists());
    let ran = shell(dir.root(), &format!("ulimit -f 64; trap '' XFSZ; {run}"));
    let line = ran.one_line_error(Tool::Sim, &["out.parquet", "File too large"]);
    assert!(!line.contains("Parquet file"), "{line}");
    assert_eq!(dir.files(), Vec::<String>::new());
}

/// `-o` through a link to a redirected stdout (`/proc/self/fd/1`,
/// `/dev/stdout`) writes the file stdout goes to, atomically, and leaves
/// the link a link; to a pipe it streams; a 253-byte name is written.
#[test]
fn outputs_through_links_reach_their_file() {
    let dir = WorkDir::new();
    let long = "n".repeat(245) + ".parquet";
    shell(
        dir.root(),
        &format!(
            "chain-sim run preset:steel-n38-dw-19 --t-end-us 300 -q -o t.parquet && \
             ln -s /proc/self/fd/1 so && \
             chain-analyze vmax t.parquet -o so > got.parquet && \
             chain-analyze vmax t.parquet -o /dev/stdout > stdout.parquet && \
             chain-analyze vmax t.parquet -o so | cat > piped.parquet && \
             chain-analyze vmax t.parquet -o {long} && \
             test -L so"
        ),
    )
    .ok();
    for name in ["got.parquet", "stdout.parquet", "piped.parquet", &long] {
        let path = dir.path(name);
        let table = chain_io::TableReader::open(path.to_str().unwrap())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(table.is_checksummed() && table.num_rows() > 0, "{name}");
        for batch in table.batches(&["vmax_mm_per_us"], 1024).unwrap() {
            batch.unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    }
    let mut files = dir.files();
    files.sort();
    let mut want = vec![
        "got.parquet".to_owned(),
        long,
        "piped.parquet".into(),
        "so".into(),
        "stdout.parquet".into(),
        "t.parquet".into(),
    ];
    want.sort();
    assert_eq!(files, want);
}

/// A temporary whose process still runs is not stale: a second run to the
/// same target leaves it, and the first run's SIGTERM still removes it.
#[test]
fn a_live_writers_temporary_is_left_alone() {
    let dir = WorkDir::new();
    let mut first = long_run(dir.root(), "out.parquet");
    let start = Instant::now();
    while temporaries(&dir).is_empty() {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "no temporary appeared"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let mine = temporaries(&dir);
    Tool::Sim
        .run_in(
            dir.root(),
            &[
                "run",
                "preset:steel-n38-dw-19",
                "--t-end-us",
                "100",
                "-q",
                "-o",
                "out.parquet",
            ],
        )
        .ok();
    assert_eq!(
        temporaries(&dir),
        mine,
        "the live run's temporary was removed"
    );
    send(&first, "TERM");
    first.wait().unwrap();
    assert!(temporaries(&dir).is_empty());
    assert!(dir.path("out.parquet").exists(), "the second run's output");
}

/// The stdin spool (and the stdout spool of a table) is anonymous: no file
/// appears in TMPDIR while a piped stage runs, nor after it is killed.
#[test]
fn spools_are_never_visible() {
    let dir = WorkDir::new();
    std::fs::create_dir(dir.path("tmp")).unwrap();
    let bin = Tool::Sim.path().parent().unwrap().to_path_buf();
    let mut pipeline = Command::new("bash")
        .args([
            "-c",
            "chain-sim run preset:steel-n38-dw-19 --t-end-us 3000000 -q -o - \
             | chain-analyze vmax - -o - > v.parquet",
        ])
        .current_dir(dir.root())
        .env(
            "PATH",
            format!("{}:{}", bin.display(), std::env::var("PATH").unwrap()),
        )
        .env("TMPDIR", dir.path("tmp"))
        .stdin(Stdio::null())
        .spawn()
        .unwrap();
    for _ in 0..10 {
        std::thread::sleep(Duration::from_millis(100));
        let seen = std::fs::read_dir(dir.path("tmp")).unwrap().count();
        assert_eq!(seen, 0, "a spool is visible in TMPDIR");
    }
    // End the analysis, which holds the stdin spool; the simulator then
    // ends on the closed pipe.
    let analysis = children(pipeline.id())
        .into_iter()
        .find(|(_, name)| name == "chain-analyze")
        .expect("chain-analyze runs")
        .0;
    let ok = Command::new("kill")
        .args(["-TERM", &analysis.to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
    let status = pipeline.wait().unwrap();
    assert!(!status.success());
    assert_eq!(std::fs::read_dir(dir.path("tmp")).unwrap().count(), 0);
    assert!(temporaries(&dir).is_empty());
}

/// The (pid, command name) of the children of `parent`, from /proc.
fn children(parent: u32) -> Vec<(u32, String)> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(entry.path().join("stat")) else {
            continue;
        };
        // pid (comm) state ppid …
        let (Some(open), Some(close)) = (stat.find('('), stat.rfind(')')) else {
            continue;
        };
        let comm = stat[open + 1..close].to_owned();
        let ppid = stat[close + 1..]
            .split_whitespace()
            .nth(1)
            .and_then(|p| p.parse().ok());
        if ppid == Some(parent) {
            out.push((pid, comm));
        }
    }
    out
}
