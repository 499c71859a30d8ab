//! The one error type of `chain-sim`.

/// Everything that stops a run. Each message is one line that names the
/// file (or preset) and the field, and says what was expected.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A problem with the run description.
    #[error("{file}: {}{problem}", if field.is_empty() { String::new() } else { format!("{field}: ") })]
    Config {
        file: String,
        field: String,
        problem: String,
    },
    /// Reading or writing a file of the data contract.
    #[error(transparent)]
    Io(#[from] chain_io::Error),
    /// The run went wrong: the state stopped being finite, or the energy
    /// error passed the limit under `--strict`.
    #[error("{file}: {problem}")]
    Run { file: String, problem: String },
    /// Anything about the command line itself.
    #[error("{0}")]
    Usage(String),
}
