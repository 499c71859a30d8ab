//! `chain-report scatter`: log–log points, one per input.

use chain_report::Result;
use chain_report::plot::scatter::Scatter;

use super::PointArgs;

/// Log–log scatter with error bars and fitted lines, one point per input
/// (Figs. 4, 5b, d, 8).
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Each file gives one point: its x, y and error bar are value specs (--x, --y, --err, or x:, y:, err: \
items before the files) on what the file says about itself: n, dw, d, rho-dw, rho-d and clock from its \
chain.run; run:/PTR a JSON pointer into chain.run; result:/PTR or /PTR into chain.analyze.result of a \
table, or into a chain-fit result (/parameters/sigma_us/value); abs: or neg: before any of them. \
`table:FILE` gives one point per row of its columns (--x-col, --y-col, --err-col, or xcol: … items; \
rows with a null are skipped, as a chain-fit sweep leaves failed fits). `series:TEXT` starts a series \
(own colour and marker), `panel:TITLE` a panel; `fit:FILE.json` draws a chain-fit result, `slope:B` a \
guide ∝ x^B through the panel's points, `theory:kappa-eq` the equilibrium κ_eq = √(8/(9N+10)) against \
x = N. Axes: log–log.

Examples:
  chain-sim run preset:steel-n38-dw-5 --t-end-us 20000 -o dw5.parquet
  chain-analyze impulse dw5.parquet -o impulse-dw5.parquet
  chain-analyze impulse traj.parquet -o impulse-dw19.parquet
  chain-report scatter --y /delta32_right_mm3_2 \\
      impulse-dw5.parquet impulse-dw19.parquet -o fig8
  chain-analyze vmax dw5.parquet -o vmax-dw5.parquet
  chain-analyze vmax traj.parquet -o vmax-dw19.parquet
  chain-fit erfc vmax-dw5.parquet -o erfc-dw5.json
  chain-fit erfc vmax-dw19.parquet -o erfc-dw19.json
  chain-report scatter panel:σ y:/parameters/sigma_us/value \\
      err:/parameters/sigma_us/stderr \\
      erfc-dw5.json erfc-dw19.json slope:0.4 \\
      panel:τ* y:/parameters/tau_star_us/value erfc-dw5.json erfc-dw19.json -o fig4")]
pub struct Args {
    #[command(flatten)]
    pub points: PointArgs,
}

pub fn run(a: Args) -> Result<()> {
    a.points.run(Scatter)
}
