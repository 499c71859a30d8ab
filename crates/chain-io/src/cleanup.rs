//! The temporaries of open outputs, removed on every exit.
//!
//! Every `.NAME.tmp-PID` that an [`Output`](crate::Output) creates is
//! registered here until it is renamed into place or removed:
//!
//! * **An error, a panic, a return.** Dropping an uncommitted output
//!   removes its temporary ([`crate::sink`]); so does a failed commit.
//! * **Every signal whose default ends the process** ([`SIGNALS`]:
//!   SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGUSR1 and SIGUSR2 (Slurm's
//!   `--signal`), SIGALRM, SIGVTALRM, SIGPROF, SIGXCPU and SIGXFSZ (limits
//!   of `ulimit` and the batch system), SIGABRT sent by another process,
//!   and on Linux SIGIO, SIGPWR and SIGSTKFLT). The first registration
//!   starts a watcher thread. The signal handler itself is signal-hook's: it only writes a
//!   byte to a self-pipe, which is async-signal-safe. The watcher wakes on
//!   that pipe, takes the registry's lock (so no rename can start or be half
//!   done), removes every registered temporary, and ends the process the way
//!   the signal would have (its default action, re-raised): a shell sees
//!   status 130 for Ctrl-C, 143 for SIGTERM, 129 for SIGHUP, 128 + N for
//!   signal N (a core dump where the default dumps one).
//!   A signal the process was started ignoring (`nohup`, a background job
//!   of a script) stays ignored. Left out: SIGKILL and SIGSTOP (they
//!   cannot be caught); SIGSEGV, SIGBUS, SIGILL, SIGFPE, SIGTRAP and
//!   SIGSYS (faults of the process itself, which a handler cannot resume
//!   from); SIGPIPE (Rust ignores it, a closed pipe is the write's
//!   `EPIPE`). SIGXFSZ caught also makes the write that passed the limit
//!   fail with `EFBIG`: whichever comes first, the temporary goes.
//!
//! The temporary's name is `.NAME.tmp-PID`; when that would pass the
//! 255-byte limit of a file name (a legal NAME of more than 240 bytes),
//! NAME is cut and a hash of the whole name keeps it apart from its
//! neighbours: `.CUT~HHHHHHHH.tmp-PID` ([`temp_name`]).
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

/// The signals after which the registered temporaries are removed: every
/// one whose default action ends the process and that can be caught and
/// returned from (see the module doc for those left out).
#[cfg(unix)]
pub const SIGNALS: &[i32] = &[
    libc::SIGINT,
    libc::SIGTERM,
    libc::SIGHUP,
    libc::SIGQUIT,
    libc::SIGUSR1,
    libc::SIGUSR2,
    libc::SIGALRM,
    libc::SIGVTALRM,
    libc::SIGPROF,
    libc::SIGXCPU,
    libc::SIGXFSZ,
    libc::SIGABRT,
    #[cfg(any(target_os = "linux", target_os = "android"))]
    libc::SIGIO,
    #[cfg(any(target_os = "linux", target_os = "android"))]
    libc::SIGPWR,
    #[cfg(any(target_os = "linux", target_os = "android"))]
    libc::SIGSTKFLT,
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
            let caught: Vec<i32> = SIGNALS.iter().copied().filter(|&s| !ignored(s)).collect();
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

/// The longest file name most file systems take (NAME_MAX).
const NAME_MAX: usize = 255;

/// The digits of the largest pid.
const PID_DIGITS: usize = 10;

/// The temporary name of `file_name` up to its pid: `.NAME.tmp-`, or
/// `.CUT~HHHHHHHH.tmp-` (NAME cut on a character boundary, HHHHHHHH the
/// CRC-32 of the whole name) when `.NAME.tmp-PID` could pass [`NAME_MAX`].
fn temp_prefix(file_name: &OsStr) -> Vec<u8> {
    let name = file_name.as_encoded_bytes();
    const SUFFIX: &[u8] = b".tmp-";
    if 1 + name.len() + SUFFIX.len() + PID_DIGITS <= NAME_MAX {
        return [b".", name, SUFFIX].concat();
    }
    let hash = format!("~{:08x}", crc32fast::hash(name));
    let mut keep = NAME_MAX - 1 - hash.len() - SUFFIX.len() - PID_DIGITS;
    // Cut where a character starts (a UTF-8 continuation byte is 10xxxxxx),
    // so that a UTF-8 name stays UTF-8.
    while keep > 0 && name[keep] & 0xc0 == 0x80 {
        keep -= 1;
    }
    [b".", &name[..keep], hash.as_bytes(), SUFFIX].concat()
}

/// The temporary name of `file_name` for process `pid`: `.NAME.tmp-PID`,
/// NAME cut and hashed when that would be too long for a file name.
pub fn temp_name(file_name: &OsStr, pid: u32) -> std::ffi::OsString {
    let mut bytes = temp_prefix(file_name);
    bytes.extend_from_slice(pid.to_string().as_bytes());
    // SAFETY: the bytes are the name's own (cut where a UTF-8 character
    // starts, or whole) followed by ASCII, as `from_encoded_bytes_unchecked`
    // requires.
    unsafe { std::ffi::OsString::from_encoded_bytes_unchecked(bytes) }
}

/// The process id in a temporary's name, if it is `file_name`'s
/// [`temp_name`] for some pid.
fn temp_pid(entry: &OsStr, file_name: &OsStr) -> Option<u32> {
    let prefix = temp_prefix(file_name);
    let digits = entry.as_encoded_bytes().strip_prefix(prefix.as_slice())?;
    if digits.is_empty() || !digits.iter().all(|b| b.is_ascii_digit()) {
        return None;
    }
    std::str::from_utf8(digits)
        .ok()?
        .parse()
        .ok()
        .filter(|&pid| pid > 0)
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
        assert_eq!(temp_pid(&temp_name(name, u32::MAX), name), Some(u32::MAX));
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

    /// A legal name of up to 255 bytes has a temporary name that fits too,
    /// that parses back to its pid, and that no other name shares.
    #[test]
    fn long_names_have_temporaries_that_fit() {
        let dir = tempfile::tempdir().unwrap();
        for (len, c) in [(240, "a"), (241, "a"), (253, "b"), (255, "c"), (126, "µ")] {
            let name = std::ffi::OsString::from(c.repeat(len / c.len()));
            let temp = temp_name(&name, u32::MAX);
            assert!(temp.len() <= NAME_MAX, "{len}: {}", temp.len());
            assert!(temp.to_str().is_some(), "{len}: not UTF-8");
            assert_eq!(temp_pid(&temp, &name), Some(u32::MAX));
            std::fs::write(dir.path().join(&temp), b"x").unwrap();
            std::fs::write(dir.path().join(&name), b"x").unwrap();
        }
        // Two long names that differ only past the cut: different temporaries.
        let a = OsStr::new(&"d".repeat(250)).to_owned();
        let mut b = a.clone();
        b.push("e");
        assert_ne!(temp_name(&a, 7), temp_name(&b, 7));
        assert_eq!(temp_pid(&temp_name(&a, 7), &b), None);
    }
}
