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
