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
    #[error("{}: {source}", show_path(path))]
    File {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: std::io::Error,
    },
    /// A file that is there but does not hold what was expected.
    #[error("{}: {problem}", show_path(path))]
    Input {
        /// The file.
        path: PathBuf,
        /// What it holds instead of what was expected.
        problem: String,
    },
    /// A command-line mistake found after parsing (a bad ITEMS token, an
    /// impossible colour range): exit status 2, like clap's own.
    #[error("{0}")]
    Usage(String),
    /// plotters could not draw, or the PNG could not be encoded.
    #[error("drawing {}: {problem}", show_path(path))]
    Draw {
        /// The image being written.
        path: PathBuf,
        /// What plotters or the encoder said.
        problem: String,
    },
}

/// The longest path a message shows whole; longer ones keep their end
/// (the file name).
const PATH_LIMIT: usize = 120;
/// The longest error line [`one_line`] lets through.
pub const LINE_LIMIT: usize = 600;

/// A path as a message shows it: control characters escaped (`\n`, as
/// `escape_debug` writes them), at most [`PATH_LIMIT`] characters (`…` and
/// the end of a longer one).
pub fn show_path(path: &std::path::Path) -> String {
    let s: String = path
        .display()
        .to_string()
        .chars()
        .flat_map(|c| -> Vec<char> {
            if c.is_control() {
                c.escape_debug().collect()
            } else {
                vec![c]
            }
        })
        .collect();
    let n = s.chars().count();
    if n <= PATH_LIMIT {
        s
    } else {
        format!(
            "…{}",
            s.chars().skip(n - (PATH_LIMIT - 1)).collect::<String>()
        )
    }
}

/// An error message as one short line, whatever it echoes: control
/// characters (a newline in a file name or a value) as spaces, and a line
/// longer than `LINE_LIMIT` (600) characters cut in the middle, so that its
/// start (the file) and its end (what was expected) stay. The binary
/// prints every error through this; the messages themselves clip what
/// they echo (`chain_io::clip`), this is the backstop.
pub fn one_line(message: &str) -> String {
    let s: Vec<char> = message
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect();
    if s.len() <= LINE_LIMIT {
        return s.into_iter().collect();
    }
    let head: String = s[..LINE_LIMIT / 2].iter().collect();
    let tail: String = s[s.len() - (LINE_LIMIT / 2 - 3)..].iter().collect();
    format!("{head} … {tail}")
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

impl chain_io::cli::Failure for Error {
    /// A write into a closed pipe: a quiet exit 0.
    fn is_broken_pipe(&self) -> bool {
        matches!(self, Error::Io(e) if e.is_broken_pipe())
    }

    /// A mistake on the command line (exit status 2) rather than in a file
    /// (exit status 1).
    fn is_usage(&self) -> bool {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_stay_one_short_line() {
        assert_eq!(one_line("a\nb\tc"), "a b c");
        let long = format!("start {} end", "x".repeat(100_000));
        let cut = one_line(&long);
        assert!(cut.chars().count() <= LINE_LIMIT);
        assert!(cut.starts_with("start ") && cut.ends_with(" end"));
        let p = PathBuf::from(format!("/{}/fig1.json", "d".repeat(5000)));
        let shown = show_path(&p);
        assert!(shown.chars().count() <= PATH_LIMIT && shown.ends_with("/fig1.json"));
        assert_eq!(show_path(std::path::Path::new("a\nb.json")), "a\\nb.json");
    }
}
