//! `chain-report means`: means with error bars against a parameter.

use chain_report::Result;
use chain_report::plot::means::Means;

use super::PointArgs;

/// Means with error bars against a parameter, one point per input
/// (Figs. 6b, d, 7).
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Points as for `scatter` (value specs on each file, series:, panel:, fit:), drawn as markers joined by a \
thin line, on a log x and a linear y axis.

Examples:
  chain-sim run preset:steel-n38-dw-5 --t-end-us 20000 -o dw5.parquet
  chain-analyze contacts dw5.parquet -o contacts-dw5.parquet
  chain-analyze contacts traj.parquet -o contacts-dw19.parquet
  chain-report means --x dw \\
      series:grain–grain y:/grain_grain_mean err:/grain_grain_std \\
      contacts-dw5.parquet contacts-dw19.parquet \\
      series:grain–wall y:/grain_wall_mean err:/grain_wall_std \\
      contacts-dw5.parquet contacts-dw19.parquet --title \"Fig. 7(a)\" -o fig7")]
pub struct Args {
    #[command(flatten)]
    pub points: PointArgs,
}

pub fn run(a: Args) -> Result<()> {
    a.points.run(Means)
}
