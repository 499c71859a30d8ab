//! The one error type of `chain-analyze`.

/// Everything an analysis can refuse. Each message is one line that names
/// the file, option or row, and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading the trajectory or writing the output.
    #[error(transparent)]
    Io(#[from] chain_io::Error),
    /// An option that does not fit the input `path` (time range, grain, …).
    #[error("{path}: {problem}")]
    Input {
        /// The input's name (`-` for stdin).
        path: String,
        /// What is wrong and what was expected.
        problem: String,
    },
    /// An option that is wrong whatever the input.
    #[error("option {option}: {problem}")]
    Option {
        /// The option's flag (`--bins`).
        option: String,
        /// What is wrong and what was expected.
        problem: String,
    },
    /// Writing a JSON output (`path` is `-` for stdout).
    #[error("{path}: {source}")]
    Write {
        /// The output's name (`-` for stdout).
        path: String,
        /// The failed write.
        #[source]
        source: std::io::Error,
    },
}

impl Error {
    pub(crate) fn input(path: impl std::fmt::Display, problem: impl Into<String>) -> Self {
        Error::Input {
            path: path.to_string(),
            problem: problem.into(),
        }
    }

    pub(crate) fn option(option: &str, problem: impl Into<String>) -> Self {
        Error::Option {
            option: option.to_owned(),
            problem: problem.into(),
        }
    }
}

impl chain_io::cli::Failure for Error {
    /// A write into a closed pipe (`| head`): the reader has all it
    /// wanted, which is no failure.
    fn is_broken_pipe(&self) -> bool {
        let io = match self {
            Error::Io(chain_io::Error::Io { source, .. }) | Error::Write { source, .. } => source,
            _ => return false,
        };
        chain_io::cli::is_broken_pipe(io)
    }
}

/// Shorthand used across the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;
