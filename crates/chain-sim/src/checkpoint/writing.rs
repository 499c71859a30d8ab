//! Writing a checkpoint folder: made complete under a temporary name
//! ([`create`]), then each checkpoint's state and header written
//! atomically ([`save`]).

use std::fs::OpenOptions;
use std::io::Write;
use std::path::{Path, PathBuf};

use super::{HEADER, Header, LOCK, Lock, MARKER, folder_of, io_err, remove, remove_unnamed};
use crate::error::SimError;
use crate::simulation::SimulationState;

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
pub(crate) fn write_header(dir: &Path, header: &Header) -> Result<(), SimError> {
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
