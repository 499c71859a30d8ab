//! Where a stage writes: a file that appears only when complete, or stdout.
//!
//! A file output is written to a hidden temporary name in the target's own
//! folder, `.NAME.tmp-PID` (so the final `rename` is atomic on one file
//! system), and renamed by [`Output::commit`]. Nothing that looks whole is
//! ever left, and no temporary either ([`crate::cleanup`]):
//!
//! * dropping an uncommitted [`Output`] (an error, a panic) removes the
//!   temporary, and so does a commit that fails (the final rename too);
//! * every signal that ends a process (SIGINT, SIGTERM, SIGHUP, SIGUSR1,
//!   SIGXCPU, …; [`crate::cleanup::SIGNALS`]) removes every open temporary
//!   before the process ends with the signal's status;
//! * after a `kill -9`, the next output to the same target removes the
//!   temporaries whose process is gone.
//!
//! A target that is a folder, or whose folder does not exist, is refused
//! when the output is opened (before any work, when the stage opens it
//! first or checks it with [`crate::guard::check`]).
//!
//! A target is first resolved through its symbolic links, so that neither
//! a link nor a device is ever replaced by the rename:
//!
//! * one that resolves to something other than a regular file (a FIFO, a
//!   terminal, `/dev/null`, `/dev/stdout` or `/proc/self/fd/N` when that is
//!   a pipe or a terminal) is written in place, streamed as it is written
//!   (no temporary, nothing to rename);
//! * a symbolic link to a regular file, or to a name that does not exist
//!   yet in an existing folder, is written through: the temporary goes in
//!   the folder of the file the link leads to and is renamed onto that
//!   file; the link stays a link. `-o /dev/stdout` with stdout redirected
//!   to a file (`> got.parquet`) thus writes `got.parquet`, atomically;
//! * a link that leads nowhere (a loop, a missing folder) is refused with
//!   one line.

use std::fs::File;
use std::io::{self, BufWriter, Stdout, Write};
use std::path::{Path, PathBuf};

use crate::cleanup;
use crate::error::{Error, Result};

/// The destination named on a command line: `-` is standard output.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum OutputTarget {
    /// `-`: standard output.
    Stdout,
    /// A file, written atomically.
    File(PathBuf),
}

impl OutputTarget {
    /// Parses a command-line argument: `-` means standard output.
    pub fn parse(arg: &str) -> Self {
        if arg == "-" {
            OutputTarget::Stdout
        } else {
            OutputTarget::File(PathBuf::from(arg))
        }
    }

    /// The name to show in messages.
    pub fn display_name(&self) -> PathBuf {
        match self {
            OutputTarget::Stdout => PathBuf::from("-"),
            OutputTarget::File(p) => p.clone(),
        }
    }

    /// Opens the destination for writing (a temporary file for a path).
    pub fn open(&self) -> Result<Output> {
        match self {
            OutputTarget::Stdout => Ok(Output {
                inner: Inner::Stdout(BufWriter::with_capacity(1 << 20, io::stdout())),
            }),
            OutputTarget::File(path) => Output::create_file(path),
        }
    }
}

impl std::str::FromStr for OutputTarget {
    type Err = std::convert::Infallible;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(OutputTarget::parse(s))
    }
}

enum Inner {
    Stdout(BufWriter<Stdout>),
    /// A device or FIFO, written in place.
    Direct(BufWriter<File>, PathBuf),
    File {
        writer: Option<BufWriter<File>>,
        temp: PathBuf,
        /// The name given, for messages.
        target: PathBuf,
        /// The file renamed onto: `target` through its symbolic links.
        resolved: PathBuf,
    },
}

/// An open output. Write to it, then call [`Output::commit`].
pub struct Output {
    inner: Inner,
}

impl Output {
    fn create_file(target: &Path) -> Result<Output> {
        creatable(target)?;
        // metadata follows the links: a magic link of /proc (a pipe's
        // `pipe:[N]`) is no path, but it opens.
        if let Ok(meta) = std::fs::metadata(target)
            && !meta.is_file()
        {
            let file = std::fs::OpenOptions::new()
                .write(true)
                .open(target)
                .map_err(|e| Error::io(target, e))?;
            return Ok(Output {
                inner: Inner::Direct(
                    BufWriter::with_capacity(1 << 20, file),
                    target.to_path_buf(),
                ),
            });
        }
        let resolved = resolve(target)?;
        let (dir, file_name) = creatable(&resolved)?;
        let temp = dir.join(cleanup::temp_name(&file_name, std::process::id()));
        cleanup::watch_signals();
        // Created and registered under the lock: a signal's cleanup sees
        // every temporary that exists.
        let mut registry = cleanup::lock();
        cleanup::remove_stale(&dir, &file_name);
        let file = File::create(&temp).map_err(|e| Error::io(target, e))?;
        registry.push(temp.clone());
        drop(registry);
        Ok(Output {
            inner: Inner::File {
                writer: Some(BufWriter::with_capacity(1 << 20, file)),
                temp,
                target: target.to_path_buf(),
                resolved,
            },
        })
    }

    /// Flushes and, for a file, renames the temporary to its final name.
    /// On any failure the temporary is removed.
    pub fn commit(mut self) -> Result<()> {
        match &mut self.inner {
            Inner::Stdout(w) => w.flush().map_err(|e| Error::io("-", e)),
            Inner::Direct(w, path) => w.flush().map_err(|e| Error::io(&*path, e)),
            Inner::File {
                writer,
                temp,
                target,
                resolved,
            } => {
                let Some(w) = writer.take() else {
                    return Ok(());
                };
                let done = w
                    .into_inner()
                    .map_err(|e| Error::io(&*target, e.into_error()))
                    .and_then(|file| file.sync_data().map_err(|e| Error::io(&*target, e)));
                // The rename under the lock: a signal arriving now finds
                // either the temporary (and removes it) or the whole file.
                let mut registry = cleanup::lock();
                let done = done.and_then(|()| {
                    std::fs::rename(&*temp, &*resolved).map_err(|e| Error::io(&*target, e))
                });
                if done.is_err() {
                    let _ = std::fs::remove_file(&*temp);
                }
                cleanup::unregister(&mut registry, temp);
                done
            }
        }
    }
}

/// `target` through its symbolic links: itself when it is none; the file
/// a link leads to (or the name it gives in an existing folder); an error
/// for a link that leads nowhere.
fn resolve(target: &Path) -> Result<PathBuf> {
    let is_link = std::fs::symlink_metadata(target).is_ok_and(|m| m.file_type().is_symlink());
    if !is_link {
        return Ok(target.to_path_buf());
    }
    if let Ok(end) = target.canonicalize() {
        return Ok(end);
    }
    // A link to a name that does not exist yet: its folder must.
    let mut at = target.to_path_buf();
    for _ in 0..40 {
        let Ok(next) = std::fs::read_link(&at) else {
            break;
        };
        at = match at.parent() {
            Some(dir) => dir.join(next),
            None => next,
        };
        if std::fs::symlink_metadata(&at).is_err() {
            if let (Some(dir), Some(name)) = (at.parent(), at.file_name())
                && let Ok(dir) = if dir.as_os_str().is_empty() {
                    Path::new(".").canonicalize()
                } else {
                    dir.canonicalize()
                }
            {
                return Ok(dir.join(name));
            }
            break;
        }
    }
    Err(Error::Invalid {
        path: target.to_path_buf(),
        problem:
            "is a symbolic link that leads nowhere (a loop, or a folder that does not exist); \
                  name the file itself"
                .into(),
    })
}

/// The folder and file name of a file target, or why it cannot be created:
/// a folder, a name ending in `/`, a folder that does not exist.
pub(crate) fn creatable(target: &Path) -> Result<(PathBuf, std::ffi::OsString)> {
    let invalid = |problem: String| Error::Invalid {
        path: target.to_path_buf(),
        problem,
    };
    if target.is_dir() {
        return Err(invalid("is a folder; expected a file name".into()));
    }
    let text = target.as_os_str().to_string_lossy();
    let file_name = match target.file_name() {
        Some(n) if !text.ends_with('/') => n.to_os_string(),
        _ => return Err(invalid("expected a file name, not a folder".into())),
    };
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        let problem = if dir.exists() {
            format!("{} is not a folder", dir.display())
        } else {
            format!("the folder {} does not exist", dir.display())
        };
        return Err(invalid(problem));
    }
    Ok((dir, file_name))
}

impl Write for Output {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match &mut self.inner {
            Inner::Stdout(w) => w.write(buf),
            Inner::Direct(w, _) => w.write(buf),
            Inner::File { writer, .. } => open_writer(writer)?.write(buf),
        }
    }
    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        match &mut self.inner {
            Inner::Stdout(w) => w.write_all(buf),
            Inner::Direct(w, _) => w.write_all(buf),
            Inner::File { writer, .. } => open_writer(writer)?.write_all(buf),
        }
    }
    fn flush(&mut self) -> io::Result<()> {
        match &mut self.inner {
            Inner::Stdout(w) => w.flush(),
            Inner::Direct(w, _) => w.flush(),
            Inner::File { writer, .. } => open_writer(writer)?.flush(),
        }
    }
}

fn open_writer(writer: &mut Option<BufWriter<File>>) -> io::Result<&mut BufWriter<File>> {
    writer
        .as_mut()
        .ok_or_else(|| io::Error::other("the output was already committed"))
}

impl Drop for Output {
    fn drop(&mut self) {
        if let Inner::File { writer, temp, .. } = &mut self.inner
            && writer.is_some()
        {
            // Not committed: throw the partial file away.
            writer.take();
            let mut registry = cleanup::lock();
            let _ = std::fs::remove_file(&*temp);
            cleanup::unregister(&mut registry, temp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_appears_only_on_commit() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.bin");
        let mut out = OutputTarget::File(path.clone()).open().unwrap();
        out.write_all(b"hello").unwrap();
        assert!(!path.exists(), "target must not exist before commit");
        out.commit().unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"hello");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn dropped_output_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.bin");
        {
            let mut out = OutputTarget::File(path.clone()).open().unwrap();
            out.write_all(b"partial").unwrap();
        }
        assert!(!path.exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    /// `-o /dev/null` must not replace the device with a regular file.
    #[cfg(unix)]
    #[test]
    fn devices_are_written_in_place() {
        use std::os::unix::fs::FileTypeExt;
        let mut out = OutputTarget::parse("/dev/null").open().unwrap();
        out.write_all(b"discarded").unwrap();
        out.commit().unwrap();
        let meta = std::fs::metadata("/dev/null").unwrap();
        assert!(
            meta.file_type().is_char_device(),
            "/dev/null is no longer a device"
        );
        let stray = std::fs::read_dir("/dev")
            .unwrap()
            .filter_map(|e| e.ok())
            .any(|e| e.file_name().to_string_lossy().starts_with(".null.tmp-"));
        assert!(!stray, "a temporary was left in /dev");
    }

    /// A failed final rename (the target became a folder meanwhile) leaves
    /// no temporary: `commit()` takes the writer out of the sink, so it
    /// removes the temporary itself when the rename fails rather than
    /// leaving that to `Drop`.
    #[test]
    fn failed_rename_removes_the_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.bin");
        let mut out = OutputTarget::File(path.clone()).open().unwrap();
        out.write_all(b"whole").unwrap();
        std::fs::create_dir(&path).unwrap();
        std::fs::write(path.join("inside"), b"x").unwrap();
        let err = out.commit().unwrap_err();
        assert!(err.to_string().contains("out.bin"), "{err}");
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("out.bin")]);
        assert!(
            !cleanup::lock().iter().any(|p| p.starts_with(dir.path())),
            "still registered"
        );
    }

    /// A folder as target is refused when the output opens, before any work.
    #[test]
    fn a_folder_is_no_target() {
        let dir = tempfile::tempdir().unwrap();
        for target in [dir.path().to_path_buf(), dir.path().join("new/")] {
            let err = OutputTarget::File(target).open().err().unwrap();
            assert!(err.to_string().contains("folder"), "{err}");
        }
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    /// The temporary of a process that is gone (kill -9) is removed by the
    /// next output to the same target.
    #[test]
    fn stale_temporaries_are_removed_on_open() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.bin");
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        let stale = dir.path().join(format!(".out.bin.tmp-{dead}"));
        std::fs::write(&stale, b"partial").unwrap();
        let out = OutputTarget::File(path.clone()).open().unwrap();
        assert!(!stale.exists());
        out.commit().unwrap();
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn missing_folder_is_named() {
        let err = OutputTarget::parse("/no/such/folder/x.parquet")
            .open()
            .err()
            .unwrap();
        assert!(err.to_string().contains("/no/such/folder"), "{err}");
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    /// An output through a symbolic link writes the file it leads to (the
    /// rename happens in that file's folder) and leaves the link a link;
    /// a link to a device writes the device in place; a link that leads
    /// nowhere is refused.
    #[cfg(unix)]
    #[test]
    fn links_are_written_through_never_replaced() {
        use std::os::unix::fs::symlink;
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::create_dir(d.join("data")).unwrap();
        std::fs::write(d.join("data/real.bin"), b"old").unwrap();
        symlink("data/real.bin", d.join("link.bin")).unwrap();
        symlink("data/new.bin", d.join("dangling.bin")).unwrap();
        symlink("/dev/null", d.join("null")).unwrap();
        symlink("loop", d.join("loop")).unwrap();
        symlink("no/such/x.bin", d.join("nowhere.bin")).unwrap();
        for (link, end) in [
            ("link.bin", "data/real.bin"),
            ("dangling.bin", "data/new.bin"),
        ] {
            let mut out = OutputTarget::File(d.join(link)).open().unwrap();
            out.write_all(link.as_bytes()).unwrap();
            out.commit().unwrap();
            let meta = std::fs::symlink_metadata(d.join(link)).unwrap();
            assert!(meta.file_type().is_symlink(), "{link} was replaced");
            assert_eq!(std::fs::read(d.join(end)).unwrap(), link.as_bytes());
        }
        let mut out = OutputTarget::File(d.join("null")).open().unwrap();
        out.write_all(b"discarded").unwrap();
        out.commit().unwrap();
        assert!(
            std::fs::symlink_metadata(d.join("null"))
                .unwrap()
                .file_type()
                .is_symlink()
        );
        for bad in ["loop", "nowhere.bin"] {
            let err = OutputTarget::File(d.join(bad)).open().err().unwrap();
            assert!(err.to_string().contains("leads nowhere"), "{bad}: {err}");
        }
        assert_eq!(
            names(d),
            [
                "dangling.bin",
                "data",
                "link.bin",
                "loop",
                "nowhere.bin",
                "null"
            ]
        );
        assert_eq!(names(&d.join("data")), ["new.bin", "real.bin"]);
    }

    /// `/proc/self/fd/N` (what `/dev/stdout` leads to) on a regular file is
    /// written through to that file; on a pipe, in place.
    #[cfg(target_os = "linux")]
    #[test]
    fn proc_fd_links_reach_the_file_or_the_pipe() {
        use std::os::fd::AsRawFd;
        let dir = tempfile::tempdir().unwrap();
        let got = dir.path().join("got.bin");
        let held = File::create(&got).unwrap();
        let fd = PathBuf::from(format!("/proc/self/fd/{}", held.as_raw_fd()));
        let mut out = OutputTarget::File(fd.clone()).open().unwrap();
        out.write_all(b"through").unwrap();
        out.commit().unwrap();
        assert_eq!(std::fs::read(&got).unwrap(), b"through");
        assert_eq!(names(dir.path()), ["got.bin"]);
        let (mut rx, tx) = std::io::pipe().unwrap();
        let fd = PathBuf::from(format!("/proc/self/fd/{}", tx.as_raw_fd()));
        let mut out = OutputTarget::File(fd).open().unwrap();
        out.write_all(b"streamed").unwrap();
        out.commit().unwrap();
        drop(tx);
        let mut read = Vec::new();
        std::io::Read::read_to_end(&mut rx, &mut read).unwrap();
        assert_eq!(read, b"streamed");
    }

    /// A legal 253-byte name is written (its temporary's name fits too).
    #[test]
    fn the_longest_names_are_written() {
        let dir = tempfile::tempdir().unwrap();
        for len in [240, 253, 255] {
            let path = dir.path().join("n".repeat(len));
            let mut out = OutputTarget::File(path.clone()).open().unwrap();
            out.write_all(b"x").unwrap();
            out.commit().unwrap();
            assert_eq!(std::fs::read(&path).unwrap(), b"x");
        }
        assert_eq!(names(dir.path()).len(), 3);
    }
}
