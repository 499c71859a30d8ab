//! `chain-report series`: time series, one curve per table.

use chain_report::Result;
use chain_report::plot::series::Series;

use super::LineArgs;

/// Time series, one curve per input (Fig. 3: |v_max|(t) of vmax tables).
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Defaults: x column t_us (shown in --time-unit), y column vmax_mm_per_us (a vmax table), linear axes; \
each curve is thinned to --max-points, keeping the minimum and maximum of each bucket. `panel:TITLE` \
starts a panel, `label:TEXT` names the next curve, `fit:FILE.json` draws a chain-fit result over the \
panel (over the x range it fitted).

Examples:
  chain-analyze vmax traj.parquet -o vmax.parquet
  chain-report series vmax.parquet --label-from dw -o fig3
  chain-fit erfc vmax.parquet -o erfc.json
  chain-report series panel:\"steel grains, rubber walls\" vmax.parquet \\
      fit:erfc.json \\
      --title \"Fig. 3\" -o fig3-fit
  chain-analyze vmax toy39.parquet -o vmax-toy.parquet
  chain-report series label:\"toy, N = 39\" vmax-toy.parquet \\
      label:\"steel, N = 38\" vmax.parquet \\
      --time-unit us --x-range 0:5000 -o two")]
pub struct Args {
    #[command(flatten)]
    pub lines: LineArgs,
}

pub fn run(a: Args) -> Result<()> {
    a.lines.run(Series)
}
