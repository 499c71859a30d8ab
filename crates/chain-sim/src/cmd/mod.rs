//! One file per subcommand, each with its clap `Args` (a one-line about,
//! usage text and worked examples) and `run(args)`; the shared exits.

pub mod check;
pub mod clock;
pub mod continue_run;
pub mod kernels;
pub mod materials;
pub mod plan;
pub mod preset;
pub mod presets;
pub mod resume;
pub mod run;
pub mod schema;

use chain_sim::SimError;

/// Prints to stdout. A closed pipe (`| head`) is a quiet exit; any other
/// failure is an I/O error on `-`.
pub fn print_out(text: &str) -> Result<(), SimError> {
    Ok(chain_io::cli::print_stdout(text)?)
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

/// The trajectory's output, `-` for stdout: refused when stdout is a
/// terminal (Parquet is no text).
pub fn trajectory_target(output: &str) -> Result<chain_io::OutputTarget, SimError> {
    let target = chain_io::OutputTarget::parse(output);
    if target == chain_io::OutputTarget::Stdout
        && std::io::IsTerminal::is_terminal(&std::io::stdout())
    {
        return Err(SimError::Usage(
            "-o -: stdout is a terminal; pipe it into the next stage or give a file name".into(),
        ));
    }
    Ok(target)
}
