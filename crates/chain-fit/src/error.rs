//! The one error type of `chain-fit`.

use std::path::PathBuf;

/// Everything that stops a fit. Each message is one line naming the input
/// (`path`: a file, `-`, or a label), the column or row, and what was
/// expected, so the binary prints it as it is and exits non-zero.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading or writing a file of the data contract failed (an I/O
    /// failure on standard output is one of these, naming `-`).
    #[error(transparent)]
    Io(#[from] chain_io::Error),
    /// A column is absent, of the wrong type, or holds a bad value.
    #[error("{}: column `{column}`: {problem}", path.display())]
    Column {
        /// The input.
        path: PathBuf,
        /// The column's name.
        column: String,
        /// What is wrong with it.
        problem: String,
    },
    /// The data cannot support the fit (too few points, constant series,
    /// non-positive values for a log-space fit, …).
    #[error("{}: {problem}", path.display())]
    Data {
        /// The input.
        path: PathBuf,
        /// Why the data cannot be fitted.
        problem: String,
    },
    /// A command-line option has a value that makes no sense.
    #[error("{0}")]
    Usage(String),
    /// The optimiser itself failed (not the same as "did not converge",
    /// which is a result with `converged: false`).
    #[error("{}: the {model} fit failed: {problem}", path.display())]
    Solver {
        /// The input.
        path: PathBuf,
        /// The model's name.
        model: String,
        /// What the optimiser reported.
        problem: String,
    },
    /// Building JSON or a table in memory failed (writing it is `Io`).
    #[error("{}: {problem}", path.display())]
    Output {
        /// The output.
        path: PathBuf,
        /// What failed.
        problem: String,
    },
}

impl Error {
    /// An [`Error::Data`] of `path`.
    pub fn data(path: impl Into<PathBuf>, problem: impl Into<String>) -> Self {
        Error::Data {
            path: path.into(),
            problem: problem.into(),
        }
    }

    /// An [`Error::Column`] of `path`.
    pub fn column(
        path: impl Into<PathBuf>,
        column: impl Into<String>,
        problem: impl Into<String>,
    ) -> Self {
        Error::Column {
            path: path.into(),
            column: column.into(),
            problem: problem.into(),
        }
    }

    /// An I/O failure writing to `path` (`-` for standard output).
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io(chain_io::Error::Io {
            path: path.into(),
            source,
        })
    }
}

impl chain_io::cli::Failure for Error {
    /// A write to a closed pipe (`chain-fit … | head`): the binary exits
    /// quietly with status 0.
    fn is_broken_pipe(&self) -> bool {
        matches!(self, Error::Io(e) if e.is_broken_pipe())
    }
}

/// Shorthand used across the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;
