//! `chain-report kappa`: κ(t) curves of fluctuation tables.

use chain_report::Result;
use chain_report::plot::kappa::Kappa;

use super::LineArgs;

/// κ(t) curves of several systems in one panel (Fig. 5a: fluctuation tables).
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Defaults: x column t_end_us (shown in --time-unit), y column kappa (a fluctuation table; --y-col \
sigma_k for σ_K of each window), log–log axes. Tokens as for `series`; `slope:B` draws a guide ∝ x^B.

Examples:
  chain-analyze fluctuation traj.parquet -o fluct.parquet
  chain-report kappa fluct.parquet --label-from dw -o fig5a
  chain-fit powerlaw fluct.parquet --range 5000: -o tail.json
  chain-report kappa fluct.parquet fit:tail.json slope:-0.5 -o fig5a-fit
  chain-report kappa fluct.parquet --y-col sigma_k --y-scale lin -o sigma-k")]
pub struct Args {
    #[command(flatten)]
    pub lines: LineArgs,
}

pub fn run(a: Args) -> Result<()> {
    a.lines.run(Kappa)
}
