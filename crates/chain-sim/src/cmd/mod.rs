//! One file per subcommand, each with its clap `Args` (a one-line about,
//! usage text and worked examples) and `run(args)`; the shared exits.

pub mod check;
pub mod clock;
pub mod materials;
pub mod preset;
pub mod presets;
pub mod run;

use std::io::Write;
use std::process::ExitCode;

use chain_sim::SimError;

/// Prints to stdout. A closed pipe (`| head`) is a quiet exit; any other
/// failure is an I/O error on `-`.
pub fn print_out(text: &str) -> Result<(), SimError> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|_| out.flush())
        .map_err(|e| SimError::io("-", e))
}

/// The exit of a command: 0, or its error as one line and 1. A closed
/// stdout pipe is not an error (the reader has what it wanted).
pub fn finish(result: Result<(), SimError>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(SimError::Io(chain_io::Error::Io { source, .. }))
            if source.kind() == std::io::ErrorKind::BrokenPipe =>
        {
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("chain-sim: error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// A command-line mistake: clap's first line, exit 2. `--help` and
/// `--version` print and exit 0.
pub fn usage_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        e.exit();
    }
    // clap's first line names the problem; when it ends in a colon, the
    // indented lines after it name the arguments (`--output <OUT>`).
    let text = e.render().to_string();
    let mut lines = text.lines();
    let mut first = lines.next().unwrap_or("bad arguments").to_owned();
    if first.ends_with(':') {
        let named: Vec<&str> = lines
            .take_while(|l| l.starts_with("  "))
            .map(str::trim)
            .collect();
        first = format!("{first} {}", named.join(", "));
    }
    let first = first.strip_prefix("error: ").unwrap_or(&first);
    eprintln!("chain-sim: error: {first} (see chain-sim --help)");
    ExitCode::from(2)
}

/// A number > 0 (for clap).
pub fn positive(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(x) if x > 0.0 && x.is_finite() => Ok(x),
        _ => Err(format!(
            "expected a number > 0, got `{}`",
            chain_io::clip(text)
        )),
    }
}
