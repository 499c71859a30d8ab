//! The one error type of `chain-report`.

use std::path::PathBuf;

/// Everything that can go wrong while drawing a figure or writing the page.
/// Each variant prints as one line naming the file (the field `path`) and
/// what was expected.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A problem reported by `chain-io` (missing file, bad Parquet, missing
    /// column, bad metadata, a value spec that does not resolve); its
    /// message already names the file.
    #[error(transparent)]
    Io(#[from] chain_io::Error),
    /// A fit result that `chain-fit`'s library cannot read or evaluate; its
    /// message names the file.
    #[error(transparent)]
    Fit(#[from] chain_fit::Error),
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    File {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A file that is there but does not hold what was expected.
    #[error("{path}: {problem}")]
    Input { path: PathBuf, problem: String },
    /// A command-line mistake found after parsing (a bad ITEMS token, an
    /// impossible colour range): exit status 2, like clap's own.
    #[error("{0}")]
    Usage(String),
    /// plotters could not draw, or the PNG could not be encoded.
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

    /// Whether this is a mistake on the command line (exit status 2)
    /// rather than in a file (exit status 1).
    pub fn is_usage(&self) -> bool {
        matches!(
            self,
            Error::Usage(_)
                | Error::Io(chain_io::Error::Usage(_))
                | Error::Fit(chain_fit::Error::Usage(_))
        )
    }
}

/// Shorthand used across the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;
