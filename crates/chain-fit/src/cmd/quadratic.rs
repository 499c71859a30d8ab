//! `chain-fit quadratic`: a quadratic in log–log space.

use chain_fit::models::{ModelChoice, Space};

/// A quadratic in log10–log10 space (Fig. 8, soft walls)
///
/// log10 y = c0 + c1·u + c2·u² with u = log10 x (every x and y must be
/// positive); `--space linear` fits y = c0 + c1·x + c2·x². The vertex
/// u* = −c1/(2c2) is derived. There are no default columns.
#[derive(Debug, clap::Args)]
#[command(
    mut_arg("x", |a| a.required(true)),
    mut_arg("y", |a| a.required(true)),
    after_help = EXAMPLES,
)]
pub struct Args {
    #[command(flatten)]
    pub fit: super::FitArgs,
    /// Residuals in log10 y against log10 x (log) or in y (linear).
    #[arg(long, value_enum, default_value_t = Space::Log)]
    pub space: Space,
}

const EXAMPLES: &str = concat!(
    "\
Examples:
  # Fig. 8: <delta^3/2> at the right wall against rho*D_w, one point per
  # run (chain-fit collect), then the quadratic through them:
  chain-analyze impulse traj.parquet -o impulse-dw19.parquet
  chain-sim run preset:steel-n38-dw-0.0071 --t-end-us 20000 -o - \\
      | chain-analyze impulse - -o impulse-dw0.0071.parquet
  chain-sim run preset:steel-n38-dw-0.5 --t-end-us 20000 -o - \\
      | chain-analyze impulse - -o impulse-dw0.5.parquet
  chain-sim run preset:steel-n38-dw-75 --t-end-us 20000 -o - \\
      | chain-analyze impulse - -o impulse-dw75.parquet
  chain-fit collect --x rho-dw --y /delta32_right_mm3_2 impulse-dw*.parquet \\
      -o delta32.parquet
  chain-fit quadratic delta32.parquet --x x --y y -o delta32-soft.json

",
    output_and_exit!()
);

pub fn run(args: Args) -> chain_fit::Result<chain_fit::Done> {
    args.fit.run(ModelChoice::Quadratic { space: args.space })
}
