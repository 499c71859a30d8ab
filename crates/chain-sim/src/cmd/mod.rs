//! One file per subcommand, each with its usage text and examples.

pub mod check;
pub mod materials;
pub mod presets;
pub mod run;

/// Prints to stdout, turning a closed pipe (`| head`) into a quiet exit.
pub fn print_out(text: &str) -> Result<(), chain_sim::SimError> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => std::process::exit(0),
        Err(e) => Err(chain_sim::SimError::Usage(format!("-: {e}"))),
    }
}
