//! The one error type of `chain-fit`.

/// Everything that stops a fit. Each message is one line naming the input
/// (file or `-`), the column or row, and what was expected, so the binary
/// prints it as it is and exits non-zero.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading or writing a file of the data contract failed.
    #[error(transparent)]
    Io(#[from] chain_io::Error),
    /// A column is absent, of the wrong type, or holds a bad value.
    #[error("{input}: column `{column}`: {problem}")]
    Column {
        input: String,
        column: String,
        problem: String,
    },
    /// The data cannot support the fit (too few points, constant series,
    /// non-positive values for a log-space fit, …).
    #[error("{input}: {problem}")]
    Data { input: String, problem: String },
    /// A command-line option has a value that makes no sense.
    #[error("{0}")]
    Usage(String),
    /// The optimiser itself failed (not the same as "did not converge",
    /// which is a result with `converged: false`).
    #[error("{input}: the {model} fit failed: {problem}")]
    Solver {
        input: String,
        model: String,
        problem: String,
    },
    /// Writing JSON or a table failed.
    #[error("{path}: {problem}")]
    Output { path: String, problem: String },
}

impl Error {
    pub fn data(input: &str, problem: impl Into<String>) -> Self {
        Error::Data {
            input: input.to_owned(),
            problem: problem.into(),
        }
    }
}

/// Shorthand used across the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;
