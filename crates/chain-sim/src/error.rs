//! The one error type of `chain-sim`.

/// Everything that stops a command. Each message is one line that names the
/// file (or preset, or `-`) in `path` and the field, and says what was
/// expected.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A problem with the run description.
    #[error("{path}: {}{problem}", if field.is_empty() { String::new() } else { format!("{field}: ") })]
    Config {
        /// The file, preset or `-` the description came from.
        path: String,
        /// The field at fault (`walls.left`), empty for the whole text.
        field: String,
        /// What was expected, and what was found.
        problem: String,
    },
    /// Reading or writing a file of the data contract, or stdout (`-`).
    #[error(transparent)]
    Io(#[from] chain_io::Error),
    /// The run went wrong: the state stopped being finite, or the energy
    /// error passed the limit under `--strict`.
    #[error("{path}: {problem}")]
    Run {
        /// The file, folder or preset it concerns.
        path: String,
        /// What went wrong.
        problem: String,
    },
    /// Anything about the command line itself.
    #[error("{0}")]
    Usage(String),
    /// A mistake in `run --analyze`'s analyses or their options, which
    /// clap hands over unparsed: exit status 2 and a pointer to
    /// `chain-analyze many --help`, as clap's own refusals point to theirs.
    #[error("--analyze: {0}")]
    Analyses(String),
}

impl chain_io::cli::Failure for SimError {
    fn is_broken_pipe(&self) -> bool {
        matches!(self, SimError::Io(e) if e.is_broken_pipe())
    }

    fn is_usage(&self) -> bool {
        matches!(self, SimError::Analyses(_))
    }

    /// `--analyze`'s options are `chain-analyze many`'s.
    fn see(&self) -> Option<&'static str> {
        matches!(self, SimError::Analyses(_)).then_some("chain-analyze many")
    }
}

impl SimError {
    /// An I/O failure on `path` (`-` for stdout).
    pub fn io(path: impl Into<std::path::PathBuf>, source: std::io::Error) -> SimError {
        SimError::Io(chain_io::Error::Io {
            path: path.into(),
            source,
        })
    }
}
