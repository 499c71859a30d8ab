//! `chain-report spectrum`: spectra of spectrum tables.

use chain_report::Result;
use chain_report::plot::spectrum::Spectrum;

use super::LineArgs;

/// Spectra in Hz (Fig. 10: spectrum tables).
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Defaults: x column frequency_hz, y column dct_mm2_per_us2 (a spectrum table; --y-col power for X_k²), \
linear axes. Tokens as for `series`.

Examples:
  chain-analyze spectrum toy39.parquet --grain 19 -o spectrum.parquet
  chain-report spectrum label:\"grain 19, N = 39\" spectrum.parquet \\
      --x-range 0:8000 -o fig10
  chain-report spectrum spectrum.parquet --y-col power --y-scale log -o power")]
pub struct Args {
    #[command(flatten)]
    pub lines: LineArgs,
}

pub fn run(a: Args) -> Result<()> {
    a.lines.run(Spectrum)
}
