//! Checkpoints: a long run survives being killed at any moment, and
//! `chain-sim resume` finishes it bit for bit as if it had never stopped.
//!
//! With `--checkpoint-every 60s` (wall time) or `--checkpoint-every 1000`
//! (samples), `chain-sim run … -o NAME` keeps a folder `NAME.checkpoint/`:
//!
//! * `part-000001.parquet`, … — the trajectory so far, cut at each
//!   checkpoint into complete Parquet files (each written through a
//!   temporary name and renamed, like every output);
//! * `state-000003.f64` — every member's displacements and velocities at
//!   the checkpoint's sample, raw little-endian f64 (exact);
//! * `checkpoint.json` — the header: the folder's id, the output (an
//!   absolute path), the config as given and the options, the plan it must
//!   reproduce, the sample, the energy monitor and the wall impulses of
//!   every member, and the parts written so far. It is written last,
//!   through a temporary name and a rename: the rename is the commit
//!   point, so at any moment the folder holds one consistent checkpoint;
//! * `.chain-sim-checkpoint` — the marker: the folder's id, written once
//!   when the folder is made (under a temporary name, renamed into place
//!   with the marker, the lock and the first header already in it);
//! * `.chain-sim-lock` — locked (`flock`) by the one process that runs the
//!   checkpoint (the run, then one resume at a time), which writes its
//!   process id into it.
//!
//! What a tool may delete it must have made, and prove it:
//!
//! * A folder is a checkpoint only when its marker holds the header's id:
//!   a `checkpoint.json` copied into another folder, or a folder of that
//!   name made by hand, is refused with one line, and nothing in it is
//!   touched ([`open`]). The folder's name is never the proof.
//! * Even in its own folder a resume deletes only the names it writes
//!   (parts, state files, the header, the marker, the lock and their
//!   temporaries `.NAME.tmp-PID`), never a subfolder or another file; the
//!   folder itself goes only when that leaves it empty ([`remove`]).
//! * A second resume, or a resume while the run still runs, fails with
//!   `… is being run by process P` and changes nothing ([`lock`]).
//! * The header's output is absolute, the checkpoint folder must be the one
//!   beside it (so a resume writes the same file from any folder), and it
//!   passes `chain_io::guard` like any output before a resume writes.
//!
//! The state at a sample boundary is all a velocity-Verlet block needs
//! (every kernel recomputes the forces from the displacements at the start
//! of a block, and blocks never span a sample), so the resumed run takes
//! the same steps in the same blocks as the uninterrupted one. At the end
//! the parts are read back in order and written as `NAME` through the same
//! writer an uninterrupted run uses, with the same record: the file is
//! byte-identical to the one a run without checkpoints writes. The folder
//! is then removed.
//!
//! | file | job |
//! |---|---|
//! | `mod.rs` | the header and its records, names of the folder's files |
//! | `writing.rs` | making a folder, writing a checkpoint into it |
//! | `locking.rs` | the lock one process holds on a folder |
//! | `reading.rs` | opening a folder for a resume, reading it back |
//! | `cleaning.rs` | which files are the writer's, and removing them |

mod cleaning;
mod locking;
mod reading;
#[cfg(test)]
mod tests;
mod writing;

pub(crate) use cleaning::remove_unnamed;
pub use cleaning::{is_ours, remove};
pub use locking::{Lock, Locked, lock};
pub(crate) use reading::load_state;
pub use reading::{Opened, load, open};
pub use writing::{absolute_output, create, new_id, save};

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::SimError;
use crate::simulation::SimulationState;

/// The header's format tag (2: with the folder's id and an absolute
/// output; a folder of format 1 proves nothing and is refused).
pub const FORMAT: &str = "chain-sim-checkpoint/2";
/// The header's file name inside the folder.
pub const HEADER: &str = "checkpoint.json";
/// The marker: the folder's id, written once when the folder is made.
pub const MARKER: &str = ".chain-sim-checkpoint";
/// The lock file: `flock`ed by the process that runs the checkpoint, and
/// holding its process id.
pub const LOCK: &str = ".chain-sim-lock";

/// When to take a checkpoint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Every {
    /// After at least this much wall time since the last one.
    Seconds(f64),
    /// Every this many samples.
    Samples(u64),
}

impl Every {
    /// Parses `60s`, `5m`, `2h` (wall time) or `1000` (samples).
    pub fn parse(text: &str) -> Result<Every, String> {
        let t = text.trim();
        let bad = || {
            format!(
                "expected a wall time such as 60s, 5m or 1h, or a number of samples, got `{}`",
                chain_io::clip(text)
            )
        };
        let (num, scale) = if let Some(v) = t.strip_suffix('s') {
            (v, Some(1.0))
        } else if let Some(v) = t.strip_suffix('m') {
            (v, Some(60.0))
        } else if let Some(v) = t.strip_suffix('h') {
            (v, Some(3600.0))
        } else {
            (t, None)
        };
        match scale {
            Some(scale) => {
                let v: f64 = num.parse().map_err(|_| bad())?;
                if v.is_finite() && v > 0.0 {
                    Ok(Every::Seconds(v * scale))
                } else {
                    Err(bad())
                }
            }
            None => match num.parse::<u64>() {
                Ok(n) if n > 0 => Ok(Every::Samples(n)),
                _ => Err(bad()),
            },
        }
    }
}

/// The checkpoint folder of an output file.
pub fn folder_of(output: &Path) -> PathBuf {
    let mut name = output.file_name().unwrap_or_default().to_os_string();
    name.push(".checkpoint");
    output.with_file_name(name)
}

/// What a run needs to be rebuilt.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// The header's format, [`FORMAT`]; a resume refuses any other.
    pub format: String,
    /// The chain-sim version that wrote it.
    pub tool_version: String,
    /// The folder's id: its marker ([`MARKER`]) must hold the same.
    pub id: String,
    /// The final output, absolute; the folder is [`folder_of`] it.
    pub output: PathBuf,
    /// Where the config came from, and the config as given (overrides
    /// applied): the resumed run rebuilds its chain from this.
    pub source: String,
    /// The config as given, overrides applied.
    pub config: serde_json::Value,
    /// `--exact`: the kernel when `kernel` is absent.
    pub exact: bool,
    /// The kernel asked for (`--kernel`: `fastest`, `exact`, `avx512`),
    /// which the resumed run asks for again; absent in headers written
    /// before it was kept (then `exact` decides).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kernel: Option<String>,
    /// `--only-members`: the first and last member the run holds.
    pub only_members: Option<(u32, u32)>,
    /// `--allow-large`: start past the sizes of
    /// [`crate::cost::Cost::is_large`].
    pub allow_large: bool,
    /// `--checkpoint-every`: when the run takes a checkpoint.
    pub every: EveryRecord,
    /// The plan the resumed run must reproduce exactly.
    pub plan: PlanRecord,
    /// `None` until the first checkpoint: nothing kept yet.
    pub at: Option<At>,
}

impl Header {
    /// The kernel the run asked for.
    pub(crate) fn kernel_request(&self) -> crate::engine::kernel::KernelRequest {
        use crate::engine::kernel::KernelRequest;
        self.kernel
            .as_deref()
            .and_then(|name| <KernelRequest as clap::ValueEnum>::from_str(name, false).ok())
            .unwrap_or_else(|| KernelRequest::from_exact(self.exact))
    }
}

/// [`Every`] as stored.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EveryRecord {
    /// [`Every::Seconds`]: wall time since the last checkpoint.
    Seconds(f64),
    /// [`Every::Samples`]: samples between checkpoints.
    Samples(u64),
}

impl From<Every> for EveryRecord {
    fn from(e: Every) -> Self {
        match e {
            Every::Seconds(s) => EveryRecord::Seconds(s),
            Every::Samples(n) => EveryRecord::Samples(n),
        }
    }
}

impl From<EveryRecord> for Every {
    fn from(e: EveryRecord) -> Self {
        match e {
            EveryRecord::Seconds(s) => Every::Seconds(s),
            EveryRecord::Samples(n) => Every::Samples(n),
        }
    }
}

/// The plan's numbers that decide every step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanRecord {
    /// The time step, µs ([`crate::Plan::dt_us`]).
    pub dt_us: f64,
    /// Steps between two samples.
    pub steps_per_sample: u64,
    /// Samples of the whole run.
    pub samples: u64,
    /// N, grains per member.
    pub grains: usize,
    /// The members the run holds, by their number in the ensemble.
    pub members: Vec<u32>,
}

impl PlanRecord {
    /// What differs between two plans, one short clause per field (the
    /// member lists by count and first difference: they can be thousands).
    pub fn differences(&self, other: &PlanRecord) -> String {
        let mut out = Vec::new();
        if self.dt_us.to_bits() != other.dt_us.to_bits() {
            out.push(format!("dt {} µs vs {} µs", self.dt_us, other.dt_us));
        }
        if self.steps_per_sample != other.steps_per_sample {
            out.push(format!(
                "{} vs {} steps per sample",
                self.steps_per_sample, other.steps_per_sample
            ));
        }
        if self.samples != other.samples {
            out.push(format!("{} vs {} samples", self.samples, other.samples));
        }
        if self.grains != other.grains {
            out.push(format!("{} vs {} grains", self.grains, other.grains));
        }
        if self.members != other.members {
            let first = self
                .members
                .iter()
                .zip(&other.members)
                .position(|(a, b)| a != b)
                .unwrap_or(self.members.len().min(other.members.len()));
            out.push(format!(
                "{} vs {} members (first difference at position {first})",
                self.members.len(),
                other.members.len()
            ));
        }
        out.join(", ")
    }
}

/// One checkpoint: the state at a sample, and the parts holding every
/// sample up to it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct At {
    /// The simulation's state at that sample (besides x and v, which the
    /// state file holds).
    pub state: SimulationState,
    /// The state file (`state-NNNNNN.f64`).
    pub state_file: String,
    /// Rows of each part, part 1 first.
    pub part_rows: Vec<u64>,
    /// True once every sample is in the parts (only the assembly is left).
    pub complete: bool,
}

/// The name of part `i` (1-based).
pub(crate) fn part_name(i: usize) -> String {
    format!("part-{i:06}.parquet")
}

fn io_err(path: &Path, e: std::io::Error) -> SimError {
    SimError::Io(chain_io::Error::Io {
        path: path.to_path_buf(),
        source: e,
    })
}

/// Whether `a` and `b` are one file (device and inode where there are).
fn same_file(a: &std::fs::Metadata, b: &std::fs::Metadata) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        a.dev() == b.dev() && a.ino() == b.ino()
    }
    #[cfg(not(unix))]
    {
        let _ = (a, b);
        true
    }
}
