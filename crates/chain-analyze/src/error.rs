//! The one error type of `chain-analyze`.

/// Everything an analysis can refuse. Each message is one line that names
/// the file, option or row, and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading the trajectory or writing the output.
    #[error(transparent)]
    Io(#[from] chain_io::Error),
    /// An option that does not fit the input (time range, grain, bins …).
    #[error("{input}: {problem}")]
    Input { input: String, problem: String },
    /// An option that is wrong whatever the input.
    #[error("option {option}: {problem}")]
    Option { option: String, problem: String },
    #[error("{path}: {source}")]
    Write {
        path: String,
        #[source]
        source: std::io::Error,
    },
}

impl Error {
    pub(crate) fn input(input: impl std::fmt::Display, problem: impl Into<String>) -> Self {
        Error::Input {
            input: input.to_string(),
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

/// Shorthand used across the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;
