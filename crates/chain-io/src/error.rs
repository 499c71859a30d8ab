//! The one error type of `chain-io`.

use std::path::PathBuf;

/// Everything that can go wrong while reading or writing a file of the
/// contract. Each variant names the file (or `-` for a pipe) so that a
/// binary can print it as one line and exit.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading or writing the file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file (`-` for a pipe).
        path: PathBuf,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// The parquet crate could not read or write the file.
    #[error("{path}: not a readable Parquet file ({})", reason(source))]
    Parquet {
        /// The file (`-` for a pipe).
        path: PathBuf,
        /// What the parquet crate said.
        #[source]
        source: parquet::errors::ParquetError,
    },
    /// A column is missing or holds what it may not.
    #[error("{path}: column `{}`: {problem}", clip(column))]
    Column {
        /// The file (`-` for a pipe).
        path: PathBuf,
        /// The column's name.
        column: String,
        /// What is wrong with it.
        problem: String,
    },
    /// A key-value metadata entry is missing or not what it should be.
    #[error("{path}: metadata `{}`: {problem}", clip(key))]
    Metadata {
        /// The file (`-` for a pipe).
        path: PathBuf,
        /// The entry's key.
        key: String,
        /// What is wrong with it.
        problem: String,
    },
    /// A row does not fit the contract.
    #[error("{path}: row {row}: {problem}")]
    Row {
        /// The file (`-` for a pipe).
        path: PathBuf,
        /// The row it is in.
        row: u64,
        /// What is wrong with it.
        problem: String,
    },
    /// The file as a whole is not what it should be (damaged, empty).
    #[error("{path}: {problem}")]
    Invalid {
        /// The file (`-` for a pipe).
        path: PathBuf,
        /// What is wrong with it.
        problem: String,
    },
    /// A malformed argument (a value spec, an option), not tied to a file.
    #[error("{0}")]
    Usage(String),
}

/// The longest text an error message echoes back before cutting it.
pub const ECHO_LIMIT: usize = 80;

/// `text` cut to [`ECHO_LIMIT`] characters (with `…` when cut), so that an
/// error that quotes what it was given stays one readable line.
pub fn clip(text: &str) -> String {
    let one_line: String = text
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect();
    if one_line.chars().count() <= ECHO_LIMIT {
        one_line
    } else {
        let cut: String = one_line.chars().take(ECHO_LIMIT - 1).collect();
        format!("{cut}…")
    }
}

/// A Parquet or Arrow error as a message says it: arrow's reasons can end in a
/// Rust debug dump (`Utf8Error { …, error_len: Some(1), … }`, kilobytes
/// long), which is cut off; the rest is clipped.
pub(crate) fn reason(e: &dyn std::fmt::Display) -> String {
    let text = e.to_string();
    let cut = text.find(" {").map_or(text.as_str(), |i| &text[..i]);
    clip(cut)
}

impl Error {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    /// A Parquet error, or the I/O error it carries (a full disk, `EFBIG`
    /// past a file-size limit, `EIO`): that is no unreadable file, and is
    /// said as the system says it.
    pub(crate) fn parquet(path: impl Into<PathBuf>, source: parquet::errors::ParquetError) -> Self {
        use parquet::errors::ParquetError;
        let path = path.into();
        let source = match source {
            ParquetError::External(inner) => match inner.downcast::<std::io::Error>() {
                Ok(io) => return Error::Io { path, source: *io },
                Err(inner) => match inner.downcast::<arrow_schema::ArrowError>() {
                    Ok(arrow) => match *arrow {
                        arrow_schema::ArrowError::IoError(_, io) => {
                            return Error::Io { path, source: io };
                        }
                        other => ParquetError::External(Box::new(other)),
                    },
                    Err(inner) => ParquetError::External(inner),
                },
            },
            other => other,
        };
        Error::Parquet { path, source }
    }
}

/// Shorthand used across the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parquet_reasons_are_short_and_never_debug_dumps() {
        let e = parquet::errors::ParquetError::General(format!(
            "Unable to get root as message: Utf8Error {{ error_len: Some(1), {} }}",
            "x".repeat(5000)
        ));
        let r = reason(&e);
        assert!(r.ends_with("Utf8Error") && !r.contains("Some("), "{r}");
        assert!(r.chars().count() <= ECHO_LIMIT);
    }

    /// An I/O error inside a Parquet error (a write past `ulimit -f`) is an
    /// I/O error, not an unreadable file.
    #[test]
    fn io_errors_inside_parquet_errors_are_io_errors() {
        let efbig = std::io::Error::from_raw_os_error(27);
        let e = Error::parquet("t.parquet", efbig.into());
        let text = e.to_string();
        assert!(matches!(e, Error::Io { .. }), "{text}");
        assert!(!text.contains("Parquet"), "{text}");
        let arrow = arrow_schema::ArrowError::IoError(
            "write".into(),
            std::io::Error::from_raw_os_error(28),
        );
        let e = Error::parquet("t.parquet", arrow.into());
        assert!(matches!(e, Error::Io { .. }), "{e}");
        let e = Error::parquet("t.parquet", parquet::errors::ParquetError::EOF("x".into()));
        assert!(e.to_string().contains("not a readable Parquet file"), "{e}");
    }
}
