//! Where a stage writes: a file that appears only when complete, or stdout.
//!
//! A file output is written to a hidden temporary name in the target's own
//! folder (so the final `rename` is atomic on one file system) and renamed
//! by [`Output::commit`]. Dropping an uncommitted [`Output`] — an error, a
//! panic, Ctrl-C unwinding through `main` — removes the temporary file, so
//! an interrupted run never leaves a file that looks whole. Killing the
//! process outright can leave the temporary (`.NAME.tmp-PID`), never `NAME`.
//!
//! A target that exists and is not a regular file (`/dev/null`, a FIFO, a
//! terminal) is written directly: renaming a temporary over it would
//! replace the device with a plain file.

use std::fs::File;
use std::io::{self, BufWriter, Stdout, Write};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// The destination named on a command line: `-` is standard output.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum OutputTarget {
    Stdout,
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
        target: PathBuf,
    },
}

/// An open output. Write to it, then call [`Output::commit`].
pub struct Output {
    inner: Inner,
}

impl Output {
    fn create_file(target: &Path) -> Result<Output> {
        if let Ok(meta) = std::fs::metadata(target)
            && !meta.is_file()
            && !meta.is_dir()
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
        let dir = match target.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if !dir.is_dir() {
            return Err(Error::Invalid {
                path: target.to_path_buf(),
                problem: format!("the folder {} does not exist", dir.display()),
            });
        }
        let file_name = target
            .file_name()
            .ok_or_else(|| Error::Invalid {
                path: target.to_path_buf(),
                problem: "expected a file name, not a folder".into(),
            })?
            .to_string_lossy()
            .into_owned();
        let temp = dir.join(format!(".{file_name}.tmp-{}", std::process::id()));
        let file = File::create(&temp).map_err(|e| Error::io(&temp, e))?;
        Ok(Output {
            inner: Inner::File {
                writer: Some(BufWriter::with_capacity(1 << 20, file)),
                temp,
                target: target.to_path_buf(),
            },
        })
    }

    /// Flushes and, for a file, renames the temporary to its final name.
    pub fn commit(mut self) -> Result<()> {
        match &mut self.inner {
            Inner::Stdout(w) => w.flush().map_err(|e| Error::io("-", e)),
            Inner::Direct(w, path) => w.flush().map_err(|e| Error::io(&*path, e)),
            Inner::File {
                writer,
                temp,
                target,
            } => {
                let w = writer.take().expect("committed once");
                let file = w
                    .into_inner()
                    .map_err(|e| Error::io(&*temp, e.into_error()))?;
                file.sync_data().map_err(|e| Error::io(&*temp, e))?;
                drop(file);
                std::fs::rename(&*temp, &*target).map_err(|e| Error::io(&*target, e))?;
                Ok(())
            }
        }
    }
}

impl Write for Output {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match &mut self.inner {
            Inner::Stdout(w) => w.write(buf),
            Inner::Direct(w, _) => w.write(buf),
            Inner::File { writer, .. } => writer.as_mut().expect("open").write(buf),
        }
    }
    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        match &mut self.inner {
            Inner::Stdout(w) => w.write_all(buf),
            Inner::Direct(w, _) => w.write_all(buf),
            Inner::File { writer, .. } => writer.as_mut().expect("open").write_all(buf),
        }
    }
    fn flush(&mut self) -> io::Result<()> {
        match &mut self.inner {
            Inner::Stdout(w) => w.flush(),
            Inner::Direct(w, _) => w.flush(),
            Inner::File { writer, .. } => writer.as_mut().expect("open").flush(),
        }
    }
}

impl Drop for Output {
    fn drop(&mut self) {
        if let Inner::File { writer, temp, .. } = &mut self.inner
            && writer.is_some()
        {
            // Not committed: throw the partial file away.
            writer.take();
            let _ = std::fs::remove_file(&*temp);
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

    #[test]
    fn missing_folder_is_named() {
        let err = OutputTarget::parse("/no/such/folder/x.parquet")
            .open()
            .err()
            .unwrap();
        assert!(err.to_string().contains("/no/such/folder"), "{err}");
    }
}
