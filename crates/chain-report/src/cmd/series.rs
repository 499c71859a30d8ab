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

Ensembles: an ensemble table (`chain-analyze ensemble`) holds C_mean, C_std, C_sem per time; `--y-col vmax_mm_per_us_mean --band-col vmax_mm_per_us_std` draws the mean with a band of one standard deviation across members. `--x-scale log` shows every decade of a long run (the sample at t = 0 is left out). `--x-over-clock` and `--y-over-kick` divide each table's times by its run's clock factor (ρD/ρD_steel)^{2/5} and its speeds by the kick v0: homogeneous chains of every material then fall on one curve, if the exact Hertz scaling holds.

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
      --time-unit us --x-range 0:5000 -o two
  # An ensemble of 4: the mean with a band of one standard deviation, on a
  # logarithmic time axis; then the scaled form (t over the clock factor,
  # |v_max| over v0):
  chain-sim run my-chain.json --members 4 -q -o ens.parquet
  chain-analyze vmax ens.parquet -o vmax4.parquet
  chain-analyze ensemble vmax4.parquet -o vmax4-mean.parquet
  chain-report series vmax4-mean.parquet --y-col vmax_mm_per_us_mean \\
      --band-col vmax_mm_per_us_std --x-scale log -o fig3-log
  chain-report series vmax4-mean.parquet --y-col vmax_mm_per_us_mean \\
      --x-over-clock --y-over-kick --x-scale log -o collapse")]
pub struct Args {
    #[command(flatten)]
    pub lines: LineArgs,
}

pub fn run(a: Args) -> Result<()> {
    a.lines.run(Series)
}
