//! The one test harness of the workspace (a dev-dependency of every crate).
//!
//! * [`WorkDir`]: a temporary folder that names its files.
//! * [`Tool`]: a sibling binary (`chain-sim`, `chain-analyze`, `chain-fit`,
//!   `chain-report`) as cargo built it next to the running test: tests never
//!   run `cargo build` themselves. `cargo test --workspace` (what `make test`
//!   runs) builds every binary before any test starts.
//! * [`Ran`]: a finished command with assertions that print what went
//!   wrong (`ok()`, `fails_with()`, `one_line_error()`).
//! * [`synthetic`]: hand-built trajectories and tables with exact answers
//!   by construction.
//!
//! ```no_run
//! use chain_testkit::{Tool, WorkDir};
//!
//! let dir = WorkDir::new();
//! let traj = dir.path("t.parquet");
//! Tool::Sim
//!     .run(&["run", "preset:steel-n38-dw-19", "--t-end-us", "2000", "-o", traj.to_str().unwrap()])
//!     .ok();
//! Tool::Analyze
//!     .run(&["vmax", traj.to_str().unwrap(), "-o", &dir.str("vmax.parquet")])
//!     .ok();
//! ```

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

pub mod fuzz;
pub mod synthetic;

/// A temporary folder, removed when dropped.
pub struct WorkDir {
    dir: tempfile::TempDir,
}

impl Default for WorkDir {
    fn default() -> Self {
        Self::new()
    }
}

impl WorkDir {
    pub fn new() -> WorkDir {
        WorkDir {
            dir: tempfile::tempdir().expect("a temporary folder"),
        }
    }

    /// The folder itself.
    pub fn root(&self) -> &Path {
        self.dir.path()
    }

    /// A file inside.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    /// A file inside, as a string for command lines.
    pub fn str(&self, name: &str) -> String {
        self.path(name)
            .to_str()
            .expect("UTF-8 temp path")
            .to_owned()
    }

    /// The names of the files inside, sorted (temporaries included).
    pub fn files(&self) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(self.root())
            .expect("readable")
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    /// Writes a text file inside and returns its path.
    pub fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.path(name);
        std::fs::write(&p, text).expect("writable temp folder");
        p
    }
}

/// The binaries of the workspace.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tool {
    Sim,
    Analyze,
    Fit,
    Report,
}

impl Tool {
    pub fn name(self) -> &'static str {
        match self {
            Tool::Sim => "chain-sim",
            Tool::Analyze => "chain-analyze",
            Tool::Fit => "chain-fit",
            Tool::Report => "chain-report",
        }
    }

    pub const ALL: [Tool; 4] = [Tool::Sim, Tool::Analyze, Tool::Fit, Tool::Report];

    /// The binary cargo built beside this test (`target/PROFILE/NAME`).
    ///
    /// # Panics
    /// When it is not there: run the tests with `cargo test --workspace`
    /// (as `make test` does), which builds every binary first.
    pub fn path(self) -> PathBuf {
        let exe = std::env::current_exe().expect("the test executable");
        // target/PROFILE/deps/TEST-HASH → target/PROFILE/NAME
        let profile_dir = exe
            .parent()
            .and_then(|d| d.parent())
            .expect("a test binary lives in target/PROFILE/deps");
        let bin = profile_dir.join(format!("{}{}", self.name(), std::env::consts::EXE_SUFFIX));
        assert!(
            bin.is_file(),
            "{} is not built; run the tests with `cargo test --workspace` (make test), \
             which builds every binary before any test runs",
            bin.display()
        );
        bin
    }

    /// A command for this tool, with stdin from /dev/null.
    pub fn command(self) -> Command {
        let mut c = Command::new(self.path());
        c.stdin(Stdio::null());
        c
    }

    /// Runs the tool with `args` and waits.
    pub fn run(self, args: &[&str]) -> Ran {
        let output = self.command().args(args).output().expect("the tool starts");
        Ran {
            what: format!("{} {}", self.name(), args.join(" ")),
            output,
        }
    }

    /// Runs the tool with `args`; kills it and fails the test if it has not
    /// finished within `seconds` (a hang).
    #[track_caller]
    pub fn run_within(self, seconds: f64, args: &[&str]) -> Ran {
        let mut child = self
            .command()
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the tool starts");
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs_f64(seconds);
        loop {
            if child.try_wait().expect("waitable").is_some() {
                break;
            }
            if std::time::Instant::now() > deadline {
                let _ = child.kill();
                let _ = child.wait();
                panic!(
                    "`{} {}` did not finish within {seconds} s: a hang",
                    self.name(),
                    args.join(" ")
                );
            }
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        let output = child.wait_with_output().expect("output");
        Ran {
            what: format!("{} {}", self.name(), args.join(" ")),
            output,
        }
    }

    /// Runs the tool with `args` in folder `dir`.
    pub fn run_in(self, dir: &Path, args: &[&str]) -> Ran {
        let output = self
            .command()
            .current_dir(dir)
            .args(args)
            .output()
            .expect("the tool starts");
        Ran {
            what: format!("{} {}", self.name(), args.join(" ")),
            output,
        }
    }
}

/// Runs a bash command line (for pipes) in `dir`, with the workspace's
/// binaries first on PATH.
pub fn shell(dir: &Path, script: &str) -> Ran {
    let bin_dir = Tool::Sim.path().parent().expect("a folder").to_path_buf();
    let path = format!(
        "{}:{}",
        bin_dir.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let output = Command::new("bash")
        .args(["-eu", "-o", "pipefail", "-c", script])
        .current_dir(dir)
        .env("PATH", path)
        .stdin(Stdio::null())
        .output()
        .expect("bash starts");
    Ran {
        what: script.to_owned(),
        output,
    }
}

/// A finished command.
pub struct Ran {
    pub what: String,
    pub output: Output,
}

impl Ran {
    pub fn stdout(&self) -> String {
        String::from_utf8_lossy(&self.output.stdout).into_owned()
    }

    pub fn stderr(&self) -> String {
        String::from_utf8_lossy(&self.output.stderr).into_owned()
    }

    pub fn code(&self) -> Option<i32> {
        self.output.status.code()
    }

    /// Asserts exit status 0; returns self for more checks.
    #[track_caller]
    pub fn ok(self) -> Ran {
        assert!(
            self.output.status.success(),
            "`{}` failed ({:?}):\n{}",
            self.what,
            self.output.status,
            self.stderr()
        );
        self
    }

    /// Asserts a failure with exit status `code` and returns stderr.
    #[track_caller]
    pub fn fails_with(&self, code: i32) -> String {
        assert_eq!(
            self.code(),
            Some(code),
            "`{}`: expected exit status {code}, stderr:\n{}",
            self.what,
            self.stderr()
        );
        self.stderr()
    }

    /// Asserts a failure (non-zero, not a panic's 101) whose stderr is one
    /// line starting `TOOL: error:` and containing every one of `needles`;
    /// returns the line.
    #[track_caller]
    pub fn one_line_error(&self, tool: Tool, needles: &[&str]) -> String {
        let err = self.stderr();
        let code = self.code();
        assert!(
            code.is_some_and(|c| c != 0 && c != 101),
            "`{}`: expected a clean failure, got {code:?}:\n{err}",
            self.what
        );
        let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
        assert_eq!(lines.len(), 1, "`{}`: expected one line:\n{err}", self.what);
        assert!(
            lines[0].chars().count() <= 200,
            "`{}`: an error line of {} characters (at most 200): {}",
            self.what,
            lines[0].chars().count(),
            lines[0]
        );
        let prefix = format!("{}: error: ", tool.name());
        assert!(
            lines[0].starts_with(&prefix),
            "`{}`: expected `{prefix}…`, got: {}",
            self.what,
            lines[0]
        );
        for n in needles {
            assert!(
                lines[0].contains(n),
                "`{}`: the error should mention `{n}`: {}",
                self.what,
                lines[0]
            );
        }
        lines[0].to_owned()
    }
}

/// The repository's root (for presets, docs and data files).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .expect("the repository")
}
