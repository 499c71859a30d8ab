//! The one error type of `chain-report`.

use std::path::PathBuf;

/// Everything that can go wrong while drawing a figure or writing the page.
/// Each variant prints as one line naming the file and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A problem reported by `chain-io` (missing file, bad Parquet, missing
    /// column, bad metadata); its message already names the file.
    #[error(transparent)]
    Io(#[from] chain_io::Error),
    #[error("{path}: {source}")]
    File {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: column `{column}`: {problem}")]
    Column {
        path: PathBuf,
        column: String,
        problem: String,
    },
    #[error("{path}: {problem}")]
    Input { path: PathBuf, problem: String },
    #[error("{0}")]
    Usage(String),
    #[error("drawing {path}: {problem}")]
    Draw { path: PathBuf, problem: String },
}

impl Error {
    pub(crate) fn file(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::File {
            path: path.into(),
            source,
        }
    }

    pub(crate) fn input(path: impl Into<PathBuf>, problem: impl Into<String>) -> Self {
        Error::Input {
            path: path.into(),
            problem: problem.into(),
        }
    }

    pub(crate) fn usage(problem: impl Into<String>) -> Self {
        Error::Usage(problem.into())
    }
}

/// Shorthand used across the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;
