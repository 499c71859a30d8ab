//! What a checkpoint folder's writer may delete: only the names it makes
//! ([`is_ours`]), and the folder only when that leaves it empty.

use std::path::Path;

use super::{HEADER, Header, LOCK, MARKER, part_name};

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
pub(crate) fn remove_unnamed(dir: &Path, header: &Header) {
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
