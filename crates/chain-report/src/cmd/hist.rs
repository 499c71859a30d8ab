//! `chain-report hist`: histograms of velocities tables.

use chain_report::Result;
use chain_report::plot::hist::Hist;

use super::LineArgs;

/// Histograms with fitted Maxwell–Boltzmann curves (Fig. 6a, c:
/// velocities tables, `fit:` maxwell results).
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Defaults: x column v_mid_mm_per_us, y column density_per_mm_per_us (a velocities table), drawn as bars \
between the midpoints of neighbouring bins, linear axes; every bar is drawn. Tokens as for `series`.

Examples:
  chain-analyze velocities traj.parquet -o vel.parquet
  chain-fit maxwell --zero-mean vel.parquet -o maxwell.json
  chain-report hist vel.parquet fit:maxwell.json -o fig6a
  chain-report hist panel:\"steel grains, D_w = 19\" vel.parquet \\
      --y-col count -o counts")]
pub struct Args {
    #[command(flatten)]
    pub lines: LineArgs,
}

pub fn run(a: Args) -> Result<()> {
    a.lines.run(Hist)
}
