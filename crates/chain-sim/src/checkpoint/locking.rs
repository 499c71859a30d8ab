//! The lock on a checkpoint folder ([`LOCK`]): one process at a time runs
//! it, and a second is refused with the holder's process id.

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::path::Path;

#[cfg(doc)]
use super::open;
use super::{LOCK, io_err, same_file};
use crate::error::SimError;

/// The hold of this process on a checkpoint folder ([`LOCK`]): released
/// when dropped (or when the process ends, however it ends).
#[derive(Debug)]
pub struct Lock {
    file: File,
}

impl Lock {
    /// Takes the lock of the lock file just opened or made (`None`: another
    /// process holds it).
    pub(super) fn take(file: File, lock_path: &Path) -> Result<Option<Lock>, SimError> {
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
    pub(super) fn claim(&self, lock_path: &Path) -> Result<(), SimError> {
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
