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

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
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
    pub format: String,
    pub tool_version: String,
    /// The folder's id: its marker ([`MARKER`]) must hold the same.
    pub id: String,
    /// The final output, absolute; the folder is [`folder_of`] it.
    pub output: PathBuf,
    /// Where the config came from, and the config as given (overrides
    /// applied): the resumed run rebuilds its chain from this.
    pub source: String,
    pub config: serde_json::Value,
    pub exact: bool,
    /// The kernel asked for (`--kernel`: `fastest`, `exact`, `avx512`),
    /// which the resumed run asks for again; absent in headers written
    /// before it was kept (then `exact` decides).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kernel: Option<String>,
    pub only_members: Option<(u32, u32)>,
    pub allow_large: bool,
    pub every: EveryRecord,
    /// The plan the resumed run must reproduce exactly.
    pub plan: PlanRecord,
    /// `None` until the first checkpoint: nothing kept yet.
    pub at: Option<At>,
}

impl Header {
    /// The kernel the run asked for.
    pub fn kernel_request(&self) -> crate::engine::kernel::KernelRequest {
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
    Seconds(f64),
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
    pub dt_us: f64,
    pub steps_per_sample: u64,
    pub samples: u64,
    pub grains: usize,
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
    pub state: SimulationState,
    /// The state file (`state-NNNNNN.f64`).
    pub state_file: String,
    /// Rows of each part, part 1 first.
    pub part_rows: Vec<u64>,
    /// True once every sample is in the parts (only the assembly is left).
    pub complete: bool,
}

/// The name of part `i` (1-based).
pub fn part_name(i: usize) -> String {
    format!("part-{i:06}.parquet")
}

fn io_err(path: &Path, e: std::io::Error) -> SimError {
    SimError::Io(chain_io::Error::Io {
        path: path.to_path_buf(),
        source: e,
    })
}

/// Writes `bytes` to `path` atomically (temporary, fsync, rename).
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), SimError> {
    let tmp = path.with_file_name(format!(
        ".{}.tmp-{}",
        path.file_name().unwrap_or_default().to_string_lossy(),
        std::process::id()
    ));
    let mut f = std::fs::File::create(&tmp).map_err(|e| io_err(&tmp, e))?;
    f.write_all(bytes)
        .and_then(|_| f.sync_all())
        .map_err(|e| io_err(&tmp, e))?;
    drop(f);
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io_err(path, e)
    })
}

/// Saves a checkpoint: the state file, then the header naming it.
pub fn save(dir: &Path, header: &Header, state: &SimulationState) -> Result<(), SimError> {
    let at = header.at.as_ref().expect("a checkpoint has a state");
    let mut raw = Vec::with_capacity(state.xv.len() * 16 * header.plan.grains);
    for (x, v) in &state.xv {
        for value in x.iter().chain(v) {
            raw.extend_from_slice(&value.to_le_bytes());
        }
    }
    write_atomic(&dir.join(&at.state_file), &raw)?;
    write_header(dir, header)?;
    // Older state files are no longer named by the header.
    remove_unnamed(dir, header);
    Ok(())
}

/// Writes the header alone (the commit point).
pub fn write_header(dir: &Path, header: &Header) -> Result<(), SimError> {
    let text = serde_json::to_vec_pretty(header).expect("headers serialise");
    write_atomic(&dir.join(HEADER), &text)
}

/// A fresh id for a checkpoint folder: 128 bits from the standard
/// library's randomly keyed hasher, the process id and the time.
pub fn new_id() -> String {
    use std::hash::{BuildHasher, Hasher};
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let mut id = String::with_capacity(32);
    for salt in 0..2u8 {
        let mut h = std::collections::hash_map::RandomState::new().build_hasher();
        h.write_u32(std::process::id());
        h.write_u128(nanos);
        h.write_u8(salt);
        id.push_str(&format!("{:016x}", h.finish()));
    }
    id
}

/// `output` as an absolute path: its folder resolved (links and `..`
/// taken out), then its name.
pub fn absolute_output(output: &Path) -> Result<PathBuf, SimError> {
    let name = output.file_name().ok_or_else(|| {
        SimError::Usage(format!(
            "{}: an output file needs a name",
            chain_io::clip(&output.display().to_string())
        ))
    })?;
    let parent = match output.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let parent = parent.canonicalize().map_err(|e| io_err(parent, e))?;
    Ok(parent.join(name))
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

/// The hold of this process on a checkpoint folder ([`LOCK`]): released
/// when dropped (or when the process ends, however it ends).
#[derive(Debug)]
pub struct Lock {
    file: File,
}

impl Lock {
    /// Takes the lock of the lock file just opened or made (`None`: another
    /// process holds it).
    fn take(file: File, lock_path: &Path) -> Result<Option<Lock>, SimError> {
        match file.try_lock() {
            Ok(()) => Ok(Some(Lock { file })),
            Err(std::fs::TryLockError::WouldBlock) => Ok(None),
            Err(std::fs::TryLockError::Error(e)) => Err(io_err(lock_path, e)),
        }
    }

    /// Writes this process's id into the lock file (once the folder is
    /// proven its own), for the message of any other that tries: in place,
    /// at a fixed width and in one write, so that a reader sees the last
    /// holder's id or this one, never an empty or cut one.
    fn claim(&self, lock_path: &Path) -> Result<(), SimError> {
        let text = format!("{:>10}\n", std::process::id());
        let mut f = &self.file;
        f.rewind()
            .and_then(|_| f.write_all(text.as_bytes()))
            .and_then(|_| f.set_len(text.len() as u64))
            .map_err(|e| io_err(lock_path, e))
    }
}

/// What [`lock`] found.
#[derive(Debug)]
pub enum Locked {
    /// This process holds the folder.
    Held(Lock),
    /// The folder has no lock file: chain-sim did not make it, or it is
    /// gone (removed by the run that finished it).
    NoLock,
}

/// Takes the lock of a checkpoint folder, or fails with one line naming
/// the process that holds it; changes nothing either way ([`open`] writes
/// this process's id into the lock file once the folder is proven its
/// own).
pub fn lock(dir: &Path) -> Result<Locked, SimError> {
    let path = dir.join(LOCK);
    // Opened, never made: only the run that makes the folder makes it.
    let file = match OpenOptions::new().read(true).write(true).open(&path) {
        Ok(f) => f,
        Err(e)
            if matches!(
                e.kind(),
                std::io::ErrorKind::NotFound | std::io::ErrorKind::NotADirectory
            ) =>
        {
            return Ok(Locked::NoLock);
        }
        Err(e) => return Err(io_err(&path, e)),
    };
    let opened = file.metadata().map_err(|e| io_err(&path, e))?;
    let mut holder = String::new();
    let _ = (&file).read_to_string(&mut holder);
    match Lock::take(file, &path)? {
        Some(lock) => {
            // A run that finished removes the folder, lock file included,
            // while it holds the lock: the file locked here must still be
            // the folder's.
            match std::fs::metadata(&path) {
                Ok(now) if same_file(&opened, &now) => Ok(Locked::Held(lock)),
                _ => Ok(Locked::NoLock),
            }
        }
        None => {
            let who = match holder.trim().parse::<u32>() {
                Ok(pid) => format!("process {pid}"),
                Err(_) => "another process".to_owned(),
            };
            Err(SimError::Run {
                path: dir.display().to_string(),
                problem: format!(
                    "is being run by {who} (chain-sim run or resume); nothing was changed: wait for it to end, or stop it and resume again"
                ),
            })
        }
    }
}

/// Makes the checkpoint folder of `output` for a new run, with its marker,
/// its lock (held by this process) and `header` as the first checkpoint:
/// under a temporary name, renamed into place complete. Sets the header's
/// id and its output (absolute); returns the folder and the lock.
pub fn create(output: &Path, header: &mut Header) -> Result<(PathBuf, Lock), SimError> {
    header.output = absolute_output(output)?;
    header.id = new_id();
    let dir = folder_of(&header.output);
    if std::fs::symlink_metadata(&dir).is_ok() {
        return Err(SimError::Run {
            path: dir.display().to_string(),
            problem: "a checkpoint of this output exists: `chain-sim resume` finishes it (or remove the folder to start again)".into(),
        });
    }
    let tmp = dir.with_file_name(format!(
        ".{}.tmp-{}",
        dir.file_name().unwrap_or_default().to_string_lossy(),
        std::process::id()
    ));
    std::fs::create_dir(&tmp).map_err(|e| io_err(&tmp, e))?;
    let made = (|| {
        let lock_path = tmp.join(LOCK);
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .create_new(true)
            .open(&lock_path)
            .map_err(|e| io_err(&lock_path, e))?;
        let lock = Lock::take(file, &lock_path)?.ok_or_else(|| SimError::Run {
            path: tmp.display().to_string(),
            problem: "the lock of a folder just made is held by another process".into(),
        })?;
        lock.claim(&lock_path)?;
        write_atomic(&tmp.join(MARKER), format!("{}\n", header.id).as_bytes())?;
        write_header(&tmp, header)?;
        std::fs::rename(&tmp, &dir).map_err(|e| io_err(&dir, e))?;
        Ok(lock)
    })();
    match made {
        Ok(lock) => Ok((dir, lock)),
        Err(e) => {
            remove(&tmp);
            Err(e)
        }
    }
}

/// Whether `name` is one that a checkpoint folder's writer makes: the
/// header, the marker, the lock, `part-NNNNNN.parquet`, `state-NNNNNN.f64`,
/// and the temporary `.NAME.tmp-PID` of any of them.
pub fn is_ours(name: &str) -> bool {
    fn numbered(name: &str, prefix: &str, suffix: &str) -> bool {
        name.strip_prefix(prefix)
            .and_then(|n| n.strip_suffix(suffix))
            .is_some_and(|d| d.len() >= 6 && d.bytes().all(|b| b.is_ascii_digit()))
    }
    let plain = |n: &str| {
        [HEADER, MARKER, LOCK].contains(&n)
            || numbered(n, "part-", ".parquet")
            || numbered(n, "state-", ".f64")
    };
    if plain(name) {
        return true;
    }
    // `.NAME.tmp-PID`
    name.strip_prefix('.')
        .and_then(|n| n.rsplit_once(".tmp-"))
        .is_some_and(|(n, pid)| {
            !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()) && plain(n)
        })
}

/// Removes the files of the folder that are the writer's ([`is_ours`]) and
/// that the header does not name (parts past the checkpoint, temporaries,
/// old state files): leftovers of a kill. Any other file stays.
pub fn remove_unnamed(dir: &Path, header: &Header) {
    let mut keep = vec![HEADER.to_owned(), MARKER.to_owned(), LOCK.to_owned()];
    if let Some(at) = &header.at {
        keep.push(at.state_file.clone());
        keep.extend((1..=at.part_rows.len()).map(part_name));
    }
    remove_ours(dir, |name| !keep.iter().any(|k| k == name));
}

/// Removes the regular files of `dir` that are ours and that `which`
/// picks; never a folder, a link's target or another file.
fn remove_ours(dir: &Path, which: impl Fn(&str) -> bool) {
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let Some(name) = e.file_name().to_str().map(str::to_owned) else {
                continue;
            };
            let is_file = e.file_type().is_ok_and(|t| t.is_file());
            if is_file && is_ours(&name) && which(&name) {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

/// Reads a checkpoint folder's header (then [`load_state`] for the state).
pub fn load(dir: &Path) -> Result<Header, SimError> {
    let bad = |problem: String| SimError::Run {
        path: dir.display().to_string(),
        problem,
    };
    let path = dir.join(HEADER);
    let text = std::fs::read(&path).map_err(|e| {
        bad(format!(
            "no readable {HEADER} ({e}): not a checkpoint folder of chain-sim run --checkpoint-every"
        ))
    })?;
    // The format first: a header of another format need not parse.
    let format = serde_json::from_slice::<serde_json::Value>(&text)
        .ok()
        .and_then(|v| v.get("format")?.as_str().map(str::to_owned));
    match format.as_deref() {
        Some(FORMAT) | None => {}
        Some("chain-sim-checkpoint/1") => {
            return Err(bad(format!(
                "{HEADER} has format `chain-sim-checkpoint/1`, from a chain-sim that kept no id to prove the folder is its own: finish it with that version, or remove the folder and run again"
            )));
        }
        Some(other) => {
            return Err(bad(format!(
                "{HEADER} has format `{}`, expected `{FORMAT}`",
                chain_io::clip(other)
            )));
        }
    }
    let header: Header = serde_json::from_slice(&text).map_err(|e| {
        bad(format!(
            "{HEADER} is not a checkpoint header ({})",
            chain_io::clip(&e.to_string())
        ))
    })?;
    Ok(header)
}

/// What [`open`] found.
#[derive(Debug)]
pub enum Opened {
    /// The run had finished: its output, and what was done.
    Finished { output: PathBuf, what: String },
    /// A checkpoint to resume, held by this process.
    Held {
        dir: PathBuf,
        header: Box<Header>,
        lock: Lock,
    },
}

/// Opens a checkpoint folder for a resume: locks it, proves it is a
/// checkpoint folder made by `chain-sim run` (its marker holds the header's
/// id), and checks the header's output (absolute, beside the folder,
/// through `chain_io::guard`). A folder whose run had finished is cleaned
/// of what is left of it (only its own files). Anything else is refused
/// with one line, and nothing is touched.
pub fn open(dir: &Path) -> Result<Opened, SimError> {
    let dir = std::path::absolute(dir).map_err(|e| io_err(dir, e))?;
    let bad = |problem: String| SimError::Run {
        path: dir.display().to_string(),
        problem,
    };
    // The output a folder named OUT.checkpoint belongs to.
    let output_by_name = dir
        .file_name()
        .and_then(|n| n.to_str())
        .and_then(|n| n.strip_suffix(".checkpoint"))
        .filter(|n| !n.is_empty())
        .map(|n| dir.with_file_name(n));
    let lock = match lock(&dir)? {
        Locked::Held(lock) => lock,
        Locked::NoLock => {
            if dir.join(HEADER).is_file() {
                // A header without a lock: not a folder chain-sim made (or
                // of an older format, which `load` names).
                load(&dir)?;
                return Err(bad(format!(
                    "has no {LOCK}: not a checkpoint folder made by chain-sim run --checkpoint-every (a copied {HEADER}?); nothing was changed"
                )));
            }
            // Emptied by a kill at the very end of its removal: an empty
            // folder holds nothing to lose (`remove_dir` takes no other).
            let emptied = std::fs::remove_dir(&dir).is_ok();
            // A finished run has no folder; resuming it is no error.
            if let Some(out) = output_by_name.as_ref().filter(|o| o.is_file()) {
                return Ok(Opened::Finished {
                    output: out.clone(),
                    what: "nothing to resume".into(),
                });
            }
            if emptied {
                return Err(bad(
                    "was an empty folder (its run ended while removing it): removed it; run it again".into(),
                ));
            }
            return Err(bad(format!(
                "no {HEADER}: not a checkpoint folder of chain-sim run --checkpoint-every"
            )));
        }
    };
    // Held: is it ours? The marker holds the id of the folder.
    let marker = std::fs::read_to_string(dir.join(MARKER)).ok();
    let marker = marker.as_deref().map(str::trim).filter(|m| !m.is_empty());
    let only_the_lock = || {
        std::fs::read_dir(&dir).is_ok_and(|entries| {
            entries
                .map(|e| e.map(|e| e.file_name()))
                .collect::<Result<Vec<_>, _>>()
                .is_ok_and(|names| names.len() == 1 && names[0] == LOCK)
        })
    };
    // What is left of a folder whose run ended and was killed while
    // removing it: removed, and the output named when it is there.
    let finish_removal = || {
        remove(&dir);
        match output_by_name.as_ref().filter(|o| o.is_file()) {
            Some(output) => Ok(Opened::Finished {
                output: output.clone(),
                what: "removed its checkpoint folder".into(),
            }),
            None => Err(bad(
                "no checkpoint left (its run ended and was removing the folder); removed what was left of it: run it again".into(),
            )),
        }
    };
    let Some(marker) = marker else {
        if only_the_lock() {
            // The last step of a removal: everything but the lock was
            // gone when the run was killed.
            return finish_removal();
        }
        return Err(bad(format!(
            "has no {MARKER}: not a checkpoint folder made by chain-sim run --checkpoint-every; nothing was changed"
        )));
    };
    if !dir.join(HEADER).is_file() {
        // Ours, and its header is gone: the run ended (finished, or failed
        // for good) and was killed while removing the folder.
        return finish_removal();
    }
    let header = load(&dir)?;
    if header.id != marker {
        return Err(bad(format!(
            "{HEADER} is not this folder's ({MARKER} holds another id: copied from another checkpoint?); nothing was changed"
        )));
    }
    if !header.output.is_absolute() {
        return Err(bad(format!(
            "{HEADER} names the output `{}`, not an absolute path; nothing was changed",
            chain_io::clip(&header.output.display().to_string())
        )));
    }
    // The folder must be the one beside the output: the resume writes the
    // same file whatever the current folder, and a moved folder is not
    // taken for another's.
    let beside = folder_of(&header.output);
    let same = match (std::fs::metadata(&beside), std::fs::metadata(&dir)) {
        (Ok(a), Ok(b)) => same_file(&a, &b),
        _ => false,
    };
    if !same {
        return Err(bad(format!(
            "is the checkpoint of {}, whose folder is {}: moved or copied here? Move it back beside its output to resume it; nothing was changed",
            chain_io::clip(&header.output.display().to_string()),
            chain_io::clip(&beside.display().to_string())
        )));
    }
    // Killed after the output was committed and before the folder went:
    // the run is finished; only the folder is left to remove.
    if header.at.as_ref().is_some_and(|a| a.complete) && header.output.is_file() {
        remove(&dir);
        return Ok(Opened::Finished {
            output: header.output,
            what: "removed its checkpoint folder".into(),
        });
    }
    // The output is an output like any other: never one of the files it
    // is made from.
    let mut inputs = vec![dir.join(HEADER), dir.join(MARKER), dir.join(LOCK)];
    if let Some(at) = &header.at {
        inputs.push(dir.join(&at.state_file));
        inputs.extend((1..=at.part_rows.len()).map(|i| dir.join(part_name(i))));
    }
    chain_io::guard::check(&inputs, [&header.output])?;
    lock.claim(&dir.join(LOCK))?;
    Ok(Opened::Held {
        dir,
        header: Box::new(header),
        lock,
    })
}

/// Reads the state file and checks the parts a header names.
pub fn load_state(dir: &Path, header: &mut Header) -> Result<(), SimError> {
    let bad = |problem: String| SimError::Run {
        path: dir.display().to_string(),
        problem,
    };
    if let Some(at) = &mut header.at {
        let state_path = dir.join(&at.state_file);
        let n = header.plan.grains;
        let k = header.plan.members.len();
        let expected = (k as u64)
            .saturating_mul(2)
            .saturating_mul(n as u64)
            .saturating_mul(8);
        let size = std::fs::metadata(&state_path)
            .map_err(|e| io_err(&state_path, e))?
            .len();
        // The size first: nothing is read (or allocated) for a wrong file.
        if size != expected || n == 0 {
            return Err(bad(format!(
                "{} holds {size} bytes, expected {expected} ({k} members × 2 × {n} grains × 8)",
                at.state_file,
            )));
        }
        let raw = std::fs::read(&state_path).map_err(|e| io_err(&state_path, e))?;
        if raw.len() as u64 != expected {
            return Err(bad(format!("{} changed while it was read", at.state_file)));
        }
        let values = |bytes: &[u8]| -> Vec<f64> {
            bytes
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
                .collect()
        };
        at.state.xv = raw
            .chunks_exact(2 * n * 8)
            .map(|c| (values(&c[..n * 8]), values(&c[n * 8..])))
            .collect();
        for (i, rows) in at.part_rows.iter().enumerate() {
            let part = dir.join(part_name(i + 1));
            if !part.is_file() {
                return Err(bad(format!(
                    "{} ({rows} rows) named by the checkpoint is missing",
                    part_name(i + 1)
                )));
            }
        }
    }
    Ok(())
}

/// Removes a finished run's folder: the header first, so that a kill in
/// the middle leaves a folder that is no longer a checkpoint; then the
/// other files the writer made, the marker and the lock last; then the
/// folder, only if that left it empty (a file or folder put there by
/// anyone else stays, and so does the folder). Only for the process that
/// holds the folder's lock, or made it.
pub fn remove(dir: &Path) {
    let _ = std::fs::remove_file(dir.join(HEADER));
    remove_ours(dir, |name| name != MARKER && name != LOCK);
    let _ = std::fs::remove_file(dir.join(MARKER));
    let _ = std::fs::remove_file(dir.join(LOCK));
    let _ = std::fs::remove_dir(dir);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A resume asks for the kernel the run asked for: `avx512` stays
    /// `avx512` (not `fastest`), and a header without the field falls back
    /// on `exact`.
    #[test]
    fn the_kernel_asked_for_survives_a_checkpoint() {
        use crate::engine::kernel::KernelRequest;
        let header = |kernel: Option<&str>, exact: bool| Header {
            format: FORMAT.into(),
            tool_version: "0".into(),
            id: String::new(),
            output: PathBuf::new(),
            source: String::new(),
            config: serde_json::Value::Null,
            exact,
            kernel: kernel.map(Into::into),
            only_members: None,
            allow_large: false,
            every: EveryRecord::Samples(1),
            plan: PlanRecord {
                dt_us: 1.0,
                steps_per_sample: 1,
                samples: 2,
                grains: 1,
                members: vec![0],
            },
            at: None,
        };
        for request in [
            KernelRequest::Fastest,
            KernelRequest::Exact,
            KernelRequest::Avx512,
        ] {
            let h = header(Some(request.name()), request == KernelRequest::Exact);
            let back: Header = serde_json::from_str(&serde_json::to_string(&h).unwrap()).unwrap();
            assert_eq!(back.kernel_request(), request);
        }
        assert_eq!(header(None, true).kernel_request(), KernelRequest::Exact);
        assert_eq!(header(None, false).kernel_request(), KernelRequest::Fastest);
    }

    #[test]
    fn plan_differences_are_short_for_any_ensemble() {
        let plan = |members: Vec<u32>, samples| PlanRecord {
            dt_us: 0.01,
            steps_per_sample: 100,
            samples,
            grains: 38,
            members,
        };
        let a = plan((0..4096).collect(), 10);
        let mut members: Vec<u32> = (0..4096).collect();
        members[7] = 9999;
        let b = plan(members, 11);
        let why = a.differences(&b);
        assert_eq!(
            why,
            "10 vs 11 samples, 4096 vs 4096 members (first difference at position 7)"
        );
        assert_eq!(a.differences(&a), "");
    }

    #[test]
    fn intervals_parse() {
        assert_eq!(Every::parse("60s"), Ok(Every::Seconds(60.0)));
        assert_eq!(Every::parse("5m"), Ok(Every::Seconds(300.0)));
        assert_eq!(Every::parse("0.5h"), Ok(Every::Seconds(1800.0)));
        assert_eq!(Every::parse("1000"), Ok(Every::Samples(1000)));
        for bad in ["", "0", "-1s", "xs", "1.5", "infs"] {
            assert!(Every::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn only_the_writers_names_are_its_own() {
        for ours in [
            HEADER,
            MARKER,
            LOCK,
            "part-000001.parquet",
            "part-1234567.parquet",
            "state-000012.f64",
            ".part-000003.parquet.tmp-4242",
            ".checkpoint.json.tmp-7",
            ".state-000001.f64.tmp-99",
            "..chain-sim-checkpoint.tmp-1",
        ] {
            assert!(is_ours(ours), "{ours}");
        }
        for theirs in [
            "thesis.tex",
            "part-1.parquet",
            "part-00001a.parquet",
            "part-000001.parquet.bak",
            "PART-000001.parquet",
            "state-000001.f64x",
            "state-.f64",
            ".checkpoint.json.tmp-",
            ".checkpoint.json.tmp-12x",
            ".thesis.tex.tmp-12",
            "checkpoint.json~",
            ".chain-sim-checkpoint.tmp-1",
            "sub",
            "",
        ] {
            assert!(!is_ours(theirs), "{theirs}");
        }
    }

    #[test]
    fn ids_differ() {
        let (a, b) = (new_id(), new_id());
        assert_eq!(a.len(), 32);
        assert_ne!(a, b);
    }

    #[test]
    fn folder_beside_the_output() {
        assert_eq!(
            folder_of(Path::new("out/t/x.parquet")),
            PathBuf::from("out/t/x.parquet.checkpoint")
        );
    }
}
