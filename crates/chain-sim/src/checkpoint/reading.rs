//! Reading a checkpoint folder back for a resume: proving it is one
//! ([`open`]), its header ([`load`]) and its state ([`load_state`]).

use std::path::{Path, PathBuf};

use super::{
    FORMAT, HEADER, Header, LOCK, Lock, Locked, MARKER, folder_of, io_err, lock, part_name, remove,
    same_file,
};
use crate::error::SimError;

/// Reads a checkpoint folder's header (then `load_state` for the state).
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
    Finished {
        /// The run's output, complete.
        output: PathBuf,
        /// What was done with the folder, for the message.
        what: String,
    },
    /// A checkpoint to resume, held by this process.
    Held {
        /// The checkpoint folder.
        dir: PathBuf,
        /// Its header, checked.
        header: Box<Header>,
        /// The folder's lock, held by this process.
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
        Locked::NoLock => return not_locked(&dir, output_by_name.as_deref(), &bad),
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
    check_own_header(&dir, &header, marker, &bad)?;
    // Killed after the output was committed and before the folder went:
    // the run is finished; only the folder is left to remove.
    if header.at.as_ref().is_some_and(|a| a.complete) && header.output.is_file() {
        remove(&dir);
        return Ok(Opened::Finished {
            output: header.output,
            what: "removed its checkpoint folder".into(),
        });
    }
    hold(dir, header, lock)
}

/// [`open`] of a folder this process could not lock because it has no
/// lock file: a finished run's output, the removal of an emptied folder,
/// or a refusal naming what is missing.
fn not_locked(
    dir: &Path,
    output_by_name: Option<&Path>,
    bad: &dyn Fn(String) -> SimError,
) -> Result<Opened, SimError> {
    if dir.join(HEADER).is_file() {
        // A header without a lock: not a folder chain-sim made (or
        // of an older format, which `load` names).
        load(dir)?;
        return Err(bad(format!(
            "has no {LOCK}: not a checkpoint folder made by chain-sim run --checkpoint-every (a copied {HEADER}?); nothing was changed"
        )));
    }
    // Emptied by a kill at the very end of its removal: an empty
    // folder holds nothing to lose (`remove_dir` takes no other).
    let emptied = std::fs::remove_dir(dir).is_ok();
    // A finished run has no folder; resuming it is no error.
    if let Some(out) = output_by_name.filter(|o| o.is_file()) {
        return Ok(Opened::Finished {
            output: out.to_path_buf(),
            what: "nothing to resume".into(),
        });
    }
    if emptied {
        return Err(bad(
            "was an empty folder (its run ended while removing it): removed it; run it again"
                .into(),
        ));
    }
    Err(bad(format!(
        "no {HEADER}: not a checkpoint folder of chain-sim run --checkpoint-every"
    )))
}

/// The header is this folder's own (its id the marker's), and names an
/// absolute output whose checkpoint folder is `dir`.
fn check_own_header(
    dir: &Path,
    header: &Header,
    marker: &str,
    bad: &dyn Fn(String) -> SimError,
) -> Result<(), SimError> {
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
    let same = match (std::fs::metadata(&beside), std::fs::metadata(dir)) {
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
    Ok(())
}

/// The checkpoint held for the resume: the lock claimed, once the output
/// is checked to be none of the files it is made from.
fn hold(dir: PathBuf, header: Header, lock: Lock) -> Result<Opened, SimError> {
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
pub(crate) fn load_state(dir: &Path, header: &mut Header) -> Result<(), SimError> {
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
