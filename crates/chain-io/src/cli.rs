//! What the four binaries share on the command line: one way to run and
//! end ([`main`]), with one form for mistakes, one form for errors, and
//! stdout that may be a closed pipe.
//!
//! [`main`] parses the command line, runs the command and maps its end to
//! an exit status, the same in every tool:
//!
//! * success: the status the command returns ([`Success`]: 0, or
//!   chain-fit's 3 for a fit that did not converge);
//! * `--help` / `--version`: printed, exit 0 (a closed pipe included);
//! * a command-line mistake (clap's, or an error whose
//!   [`Failure::is_usage`] holds): one line `TOOL: error: … (see TOOL
//!   --help)`, exit status [`EXIT_USAGE`];
//! * a write to a closed pipe (`| head`, [`Failure::is_broken_pipe`]):
//!   nothing printed, exit 0; the reader has what it wanted;
//! * any other error: one line `TOOL: error: …`, exit status
//!   [`EXIT_ERROR`].
//!
//! Every line these print (errors, mistakes, warnings) goes through
//! [`line()`]: control characters are escaped the way Rust's `escape_debug`
//! writes them (a newline in a file name is `\n`, so the line stays one
//! line), and a line longer than [`LINE_LIMIT`] characters is cut in the
//! middle, keeping its start (the tool, the file) and its end (what was
//! expected). [`print_stdout`] writes text to stdout; a failure is an I/O
//! error naming `-`.

use std::io::Write;
use std::process::ExitCode;

use crate::error::{Error, Result};

/// Exit status of an error (bad input, failed run).
pub const EXIT_ERROR: u8 = 1;
/// Exit status of a command-line mistake.
pub const EXIT_USAGE: u8 = 2;

/// An error a tool's command ends with, as [`main`] maps it to an exit.
pub trait Failure: std::fmt::Display {
    /// Whether this is a write into a closed pipe: a quiet exit 0.
    fn is_broken_pipe(&self) -> bool;

    /// Whether this is a command-line mistake found after parsing: exit
    /// status [`EXIT_USAGE`] and a pointer to `--help`. None by default:
    /// only chain-report counts its own checks of the arguments so.
    fn is_usage(&self) -> bool {
        false
    }

    /// For a command-line mistake ([`Failure::is_usage`]), the command
    /// whose `--help` explains it, when that is not the tool's own (a
    /// tool that passes part of its command line on to another's parser).
    fn see(&self) -> Option<&'static str> {
        None
    }
}

impl Failure for Error {
    fn is_broken_pipe(&self) -> bool {
        Error::is_broken_pipe(self)
    }
}

/// What a command's success ends with: its exit status.
pub trait Success {
    /// The exit status.
    fn code(self) -> u8;
}

impl Success for () {
    fn code(self) -> u8 {
        0
    }
}

impl Success for u8 {
    fn code(self) -> u8 {
        self
    }
}

/// The one way every binary runs: parses the command line of `tool` into
/// `C`, runs `command` on it and maps its end to an exit status (see the
/// module's list). First it keeps freed memory for reuse
/// ([`crate::allocator`]).
pub fn main<C, T, E>(tool: &str, command: impl FnOnce(C) -> std::result::Result<T, E>) -> ExitCode
where
    C: clap::Parser,
    T: Success,
    E: Failure,
{
    crate::allocator::keep_freed_memory();
    match try_parse::<C>(tool) {
        Ok(cli) => exit(tool, command(cli)),
        Err(code) => code,
    }
}

/// The exit of a command's `result`: its status, a quiet 0 for a closed
/// pipe, or one line on stderr and [`EXIT_USAGE`] or [`EXIT_ERROR`].
pub fn exit<T: Success, E: Failure>(tool: &str, result: std::result::Result<T, E>) -> ExitCode {
    match result {
        Ok(done) => ExitCode::from(done.code()),
        // `| head` closed the pipe: the reader has what it wanted.
        Err(e) if e.is_broken_pipe() => ExitCode::SUCCESS,
        Err(e) if e.is_usage() => match e.see() {
            Some(command) => usage_seeing(tool, &e.to_string(), command),
            None => usage(tool, &e.to_string()),
        },
        Err(e) => fail(tool, &e),
    }
}

/// Parses the command line of `tool`; `--help` and `--version` printed
/// (exit 0), or a mistake printed as one line (exit [`EXIT_USAGE`]), are
/// the exit status to end with.
pub fn try_parse<C: clap::Parser>(tool: &str) -> std::result::Result<C, ExitCode> {
    let e = match C::try_parse() {
        Ok(cli) => return Ok(cli),
        Err(e) => e,
    };
    use clap::error::ErrorKind;
    Err(match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
            // A closed pipe (`TOOL --help | head`) is no error.
            let _ = e.print();
            ExitCode::SUCCESS
        }
        ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            usage(tool, "a subcommand is required")
        }
        _ => usage(tool, &usage_line(&e.render().to_string())),
    })
}

/// Prints `TOOL: error: MESSAGE (see TOOL --help)` and returns
/// [`EXIT_USAGE`].
pub fn usage(tool: &str, message: &str) -> ExitCode {
    usage_seeing(tool, message, tool)
}

/// Prints `TOOL: error: MESSAGE (see COMMAND --help)` and returns
/// [`EXIT_USAGE`].
pub fn usage_seeing(tool: &str, message: &str, command: &str) -> ExitCode {
    eprintln!(
        "{}",
        line(
            &format!("{tool}: error: "),
            message,
            &format!(" (see {command} --help)")
        )
    );
    ExitCode::from(EXIT_USAGE)
}

/// The characters of a message's first field (up to the first `: `, the
/// file a message names) kept when [`line()`] shortens it.
const FIRST_FIELD_KEPT: usize = 32;

/// `message` with its first field (the file it names: `PATH: problem`)
/// cut in its middle (its start and its end, the file's name, kept) as far as
/// needed to fit in `room`, so that the problem stays whole.
fn shorten_first_field(message: Vec<char>, room: usize) -> Vec<char> {
    if message.len() <= room {
        return message;
    }
    let Some(end) = message.windows(2).position(|w| w == [':', ' ']) else {
        return message;
    };
    let droppable = end.saturating_sub(FIRST_FIELD_KEPT);
    if droppable < 2 {
        return message;
    }
    let drop = (message.len() - room + 1).min(droppable);
    // Its start and its end stay (a path's root and its file's name, a
    // value's first characters).
    let start = FIRST_FIELD_KEPT / 2;
    let mut out = message[..start].to_vec();
    out.push('…');
    out.extend_from_slice(&message[start + drop..]);
    out
}

/// The longest line, in characters, that [`line()`] lets through.
pub const LINE_LIMIT: usize = 200;

/// `head`, `message` and `tail` as one line of at most [`LINE_LIMIT`]
/// characters: control characters of `message` escaped (`\n`, `\t`,
/// `\u{1b}`), and a message too long cut in its middle (`…`).
pub fn line(head: &str, message: &str, tail: &str) -> String {
    let escaped: Vec<char> = message
        .chars()
        .flat_map(|c| -> Vec<char> {
            if c.is_control() {
                c.escape_debug().collect()
            } else {
                vec![c]
            }
        })
        .collect();
    let room = LINE_LIMIT.saturating_sub(head.chars().count() + tail.chars().count());
    let escaped = shorten_first_field(escaped, room);
    let body: String = if escaped.len() <= room {
        escaped.into_iter().collect()
    } else {
        let keep = room.saturating_sub(3);
        let front = keep - keep / 2;
        let back = keep / 2;
        let a: String = escaped[..front].iter().collect();
        let b: String = escaped[escaped.len() - back..].iter().collect();
        format!("{a} … {b}")
    };
    format!("{head}{body}{tail}")
}

/// clap's message as one line: its first paragraph without `error: `, the
/// indented lines that complete it joined on (they name the arguments of
/// "the following required arguments were not provided:").
pub fn usage_line(rendered: &str) -> String {
    let first: Vec<&str> = rendered
        .lines()
        .take_while(|l| !l.trim().is_empty())
        .map(str::trim)
        .collect();
    let line = first.join(" ");
    let line = line.strip_prefix("error: ").unwrap_or(&line);
    if line.is_empty() {
        return "bad arguments".into();
    }
    // clap quotes the value it refused whole: keep the line short, its
    // start (the value's beginning) and its end (the option, what was
    // expected).
    let chars: Vec<char> = line.chars().collect();
    if chars.len() <= USAGE_LINE_LIMIT {
        return line.to_owned();
    }
    let head: String = chars[..USAGE_LINE_LIMIT / 2].iter().collect();
    let tail: String = chars[chars.len() - USAGE_LINE_LIMIT / 2..].iter().collect();
    format!("{head}…{tail}")
}

/// The longest command-line mistake [`usage_line`] prints whole.
const USAGE_LINE_LIMIT: usize = 300;

/// Prints `TOOL: error: ERR` and returns the error exit status.
/// (One [`line()`].)
pub fn fail(tool: &str, err: &dyn std::fmt::Display) -> ExitCode {
    eprintln!(
        "{}",
        line(&format!("{tool}: error: "), &err.to_string(), "")
    );
    ExitCode::from(EXIT_ERROR)
}

/// Prints `TOOL: warning: TEXT` (one [`line()`]).
pub fn warn(tool: &str, text: &dyn std::fmt::Display) {
    eprintln!(
        "{}",
        line(&format!("{tool}: warning: "), &text.to_string(), "")
    );
}

/// Writes `text` to stdout and flushes; a failure is an I/O error on `-`.
pub fn print_stdout(text: &str) -> Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|_| out.flush())
        .map_err(|e| Error::io("-", e))
}

/// Whether an I/O error is a reader closing the pipe (EPIPE).
pub fn is_broken_pipe(err: &std::io::Error) -> bool {
    err.kind() == std::io::ErrorKind::BrokenPipe
}

impl Error {
    /// Whether this is a write to `-` that failed because the reader closed
    /// the pipe: the reader has what it wanted, so it is no error.
    pub fn is_broken_pipe(&self) -> bool {
        matches!(self, Error::Io { source, .. } if is_broken_pipe(source))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clap_messages_become_one_line() {
        let rendered = "error: the following required arguments were not provided:\n  --output <OUT>\n\nUsage: chain-analyze vmax --output <OUT> <INPUT>\n\nFor more information, try '--help'.\n";
        assert_eq!(
            usage_line(rendered),
            "the following required arguments were not provided: --output <OUT>"
        );
        assert_eq!(
            usage_line("error: unexpected argument '-x' found\n\nUsage: …\n"),
            "unexpected argument '-x' found"
        );
        assert_eq!(usage_line(""), "bad arguments");
        let long = format!(
            "error: invalid value '{}' for '--y-range <LO:HI>': expected LO:HI\n",
            "1".repeat(20_000)
        );
        let line = usage_line(&long);
        assert!(line.chars().count() <= 301, "{}", line.len());
        assert!(
            line.starts_with("invalid value '111")
                && line.ends_with("'--y-range <LO:HI>': expected LO:HI")
        );
    }

    /// Control characters are escaped, never printed; a long message is cut
    /// to the limit keeping both ends.
    #[test]
    fn lines_are_one_line_and_short() {
        let l = line("t: error: ", "a\nb.parquet: bad\tx\u{1b}[2J", "");
        assert_eq!(l, "t: error: a\\nb.parquet: bad\\tx\\u{1b}[2J");
        assert_eq!(l.lines().count(), 1);
        assert_eq!(line("t: ", "µs ok", ""), "t: µs ok");
        let long = format!("START{}END", "x\n".repeat(500));
        let l = line("tool: error: ", &long, " (see tool --help)");
        assert_eq!(l.chars().count(), LINE_LIMIT, "{l}");
        assert!(l.starts_with("tool: error: START") && l.ends_with("END (see tool --help)"));
        assert_eq!(l.lines().count(), 1);
        // A long path gives way first: the problem stays whole.
        let path = format!("/{}minimal.json", "dir/".repeat(40));
        let problem = "grains[0].material: inline material: unknown field `youngs`, expected one of `youngs_gpa`, `poisson`";
        let l = line("chain-sim: error: ", &format!("{path}: {problem}"), "");
        assert_eq!(l.chars().count(), LINE_LIMIT, "{l}");
        assert!(
            l.starts_with("chain-sim: error: /dir/dir/dir/dir…")
                && l.ends_with(&format!("/dir/minimal.json: {problem}")),
            "{l}"
        );
        let just = "y".repeat(LINE_LIMIT - 3);
        assert_eq!(line("t: ", &just, ""), format!("t: {just}"));
    }
}
