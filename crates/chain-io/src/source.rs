//! Where a stage reads: a file, or `-` for standard input.
//!
//! Parquet keeps its index in a footer at the end of the file, so a reader
//! needs random access. Standard input from a pipe is therefore spooled to
//! an anonymous temporary file first (unlinked at once, gone when the
//! process ends): memory stays bounded whatever the size of the stream; the
//! disk holds one copy while the stage runs. Standard input that is a
//! regular file at its start (`- < FILE`, or a descriptor a script hands
//! over) is read in place, without the copy.

use std::fs::File;
use std::io::{self, Seek};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// An input opened for random access, with the name to use in messages.
pub struct Input {
    /// The open file (standard input spooled to a temporary file).
    pub file: File,
    /// The name used in messages (`-` for standard input).
    pub name: PathBuf,
}

/// A standard stream as a file of its own (a duplicate descriptor), when it
/// is a regular file at its start (so its offsets are a table's); `None`
/// for a pipe or a terminal. Standard input read in place, and standard
/// output written in place (`table::writer`), both take it from here.
pub(crate) fn regular_file_at_start(stream: std::os::fd::BorrowedFd<'_>) -> Option<File> {
    let mut file = File::from(stream.try_clone_to_owned().ok()?);
    let regular = file.metadata().ok()?.file_type().is_file();
    (regular && file.stream_position().ok()? == 0).then_some(file)
}

/// Opens `arg` (`-` is standard input) for random-access reading.
pub fn open_input(arg: &str) -> Result<Input> {
    if arg == "-" {
        if let Some(file) = regular_file_at_start(std::os::fd::AsFd::as_fd(&io::stdin())) {
            return Ok(Input {
                file,
                name: PathBuf::from("-"),
            });
        }
        let mut spool = tempfile::tempfile().map_err(|e| Error::io("-", e))?;
        io::copy(&mut io::stdin().lock(), &mut spool).map_err(|e| Error::io("-", e))?;
        spool.rewind().map_err(|e| Error::io("-", e))?;
        Ok(Input {
            file: spool,
            name: PathBuf::from("-"),
        })
    } else {
        let path = Path::new(arg);
        let file = File::open(path).map_err(|e| Error::io(path, e))?;
        if file.metadata().map(|m| m.is_dir()).unwrap_or(false) {
            return Err(Error::Invalid {
                path: path.to_path_buf(),
                problem: "is a folder, expected a file".into(),
            });
        }
        Ok(Input {
            file,
            name: path.to_path_buf(),
        })
    }
}
