//! The temporaries of open outputs, removed on every exit.
//!
//! Every `.NAME.tmp-PID` that an [`Output`](crate::Output) creates is
//! registered here until it is renamed into place or removed:
//!
//! * **An error, a panic, a return.** Dropping an uncommitted output
//!   removes its temporary ([`crate::sink`]); so does a failed commit.
//! * **SIGINT, SIGTERM, SIGHUP.** The first registration starts a watcher
//!   thread. The signal handler itself is signal-hook's: it only writes a
//!   byte to a self-pipe, which is async-signal-safe. The watcher wakes on
//!   that pipe, takes the registry's lock (so no rename can start or be half
//!   done), removes every registered temporary, and ends the process the way
//!   the signal would have (its default action, re-raised): a shell sees
//!   status 130 for Ctrl-C, 143 for SIGTERM, 129 for SIGHUP.
//!   A signal the process was started ignoring (`nohup`, a background job
//!   of a script) stays ignored.
//! * **kill -9** cannot be caught: the temporary stays. The next output to
//!   the same target removes every `.NAME.tmp-PID` whose process is gone
//!   ([`remove_stale`]); one whose process still runs is left alone.
//!
//! Temporaries without a name (the stdin spool, the stdout spool of a
//! table) are `O_TMPFILE` files or unlinked at once, so no exit leaves them.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard, Once};

static REGISTRY: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
static WATCHER: Once = Once::new();

/// The signals after which the registered temporaries are removed.
#[cfg(unix)]
pub const SIGNALS: [i32; 3] = [
    signal_hook::consts::SIGINT,
    signal_hook::consts::SIGTERM,
    signal_hook::consts::SIGHUP,
];

/// The registry, locked (a panic elsewhere does not disable the cleanup).
pub(crate) fn lock() -> MutexGuard<'static, Vec<PathBuf>> {
    REGISTRY.lock().unwrap_or_else(|e| e.into_inner())
}

/// Starts the signal watcher (once per process).
pub(crate) fn watch_signals() {
    WATCHER.call_once(|| {
        #[cfg(unix)]
        {
            // A signal the process was started ignoring (`nohup`, `cmd &` in
            // a script) stays ignored.
            let caught: Vec<i32> = SIGNALS.into_iter().filter(|&s| !ignored(s)).collect();
            let Ok(mut signals) = signal_hook::iterator::Signals::new(caught) else {
                // No handler: the default action still ends the process,
                // and the next run removes the stale temporary.
                return;
            };
            let _ = std::thread::Builder::new()
                .name("chain-io-signals".into())
                .spawn(move || {
                    if let Some(signal) = signals.forever().next() {
                        let registry = lock();
                        for temp in registry.iter() {
                            let _ = std::fs::remove_file(temp);
                        }
                        // The lock stays held: nothing is renamed or
                        // created after the cleanup.
                        let _ = signal_hook::low_level::emulate_default_handler(signal);
                        std::process::exit(128 + signal);
                    }
                });
        }
    });
}

/// Whether `signal`'s disposition is "ignore".
#[cfg(unix)]
fn ignored(signal: i32) -> bool {
    // SAFETY: a null new action only reads the current one into `old`.
    unsafe {
        let mut old: libc::sigaction = std::mem::zeroed();
        libc::sigaction(signal, std::ptr::null(), &mut old) == 0
            && old.sa_sigaction == libc::SIG_IGN
    }
}

/// Removes `temp` from the registry (after its rename or removal).
pub(crate) fn unregister(registry: &mut MutexGuard<'static, Vec<PathBuf>>, temp: &Path) {
    registry.retain(|p| p != temp);
}

/// The temporary name of `file_name` for process `pid`: `.NAME.tmp-PID`.
pub fn temp_name(file_name: &OsStr, pid: u32) -> String {
    format!(".{}.tmp-{pid}", file_name.to_string_lossy())
}

/// The process id in a temporary's name, if it is `.NAME.tmp-PID` for
/// `file_name`.
fn temp_pid(entry: &OsStr, file_name: &OsStr) -> Option<u32> {
    let entry = entry.to_str()?;
    let prefix = format!(".{}.tmp-", file_name.to_str()?);
    let digits = entry.strip_prefix(&prefix)?;
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok().filter(|&pid| pid > 0)
}

/// Whether a process with this id runs (or may run: when in doubt, yes).
fn process_alive(pid: u32) -> bool {
    #[cfg(unix)]
    {
        let Ok(pid) = libc::pid_t::try_from(pid) else {
            return false;
        };
        // SAFETY: signal 0 sends nothing; kill only checks that the process
        // exists (and that we may signal it). pid > 0 names one process.
        let r = unsafe { libc::kill(pid, 0) };
        r == 0 || std::io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH)
    }
    #[cfg(not(unix))]
    {
        let _ = pid;
        true
    }
}

/// Removes the temporaries of `file_name` in `dir` left by processes that
/// are gone (a `kill -9`, a power cut); returns how many it removed. Those
/// of this process and of live processes stay.
pub fn remove_stale(dir: &Path, file_name: &OsStr) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let me = std::process::id();
    let mut removed = 0;
    for entry in entries.flatten() {
        let Some(pid) = temp_pid(&entry.file_name(), file_name) else {
            continue;
        };
        if pid == me || process_alive(pid) {
            continue;
        }
        let is_file = entry.file_type().map(|t| t.is_file()).unwrap_or(false);
        if is_file && std::fs::remove_file(entry.path()).is_ok() {
            removed += 1;
        }
    }
    removed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temp_names_parse() {
        let name = OsStr::new("t.parquet");
        assert_eq!(temp_name(name, 42), ".t.parquet.tmp-42");
        assert_eq!(temp_pid(OsStr::new(".t.parquet.tmp-42"), name), Some(42));
        assert_eq!(temp_pid(OsStr::new(".t.parquet.tmp-"), name), None);
        assert_eq!(temp_pid(OsStr::new(".t.parquet.tmp-0"), name), None);
        assert_eq!(temp_pid(OsStr::new(".t.parquet.tmp-4x"), name), None);
        assert_eq!(temp_pid(OsStr::new(".u.parquet.tmp-42"), name), None);
        assert_eq!(temp_pid(OsStr::new("t.parquet"), name), None);
    }

    #[test]
    fn only_temporaries_of_dead_processes_go() {
        let dir = tempfile::tempdir().unwrap();
        let name = OsStr::new("t.parquet");
        // A process that has ended: a child we waited for.
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        let mine = std::process::id();
        for pid in [dead, mine] {
            std::fs::write(dir.path().join(temp_name(name, pid)), b"x").unwrap();
        }
        std::fs::write(dir.path().join(temp_name(OsStr::new("other"), dead)), b"x").unwrap();
        std::fs::write(dir.path().join("t.parquet"), b"whole").unwrap();
        assert_eq!(remove_stale(dir.path(), name), 1);
        let mut left: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(
            left,
            vec![
                format!(".other.tmp-{dead}"),
                format!(".t.parquet.tmp-{mine}"),
                "t.parquet".to_owned()
            ]
        );
    }
}
