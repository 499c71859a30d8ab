//! `chain-fit line`: y = intercept + slope·x.

use chain_fit::models::{ModelChoice, line::DEFAULT_COLUMNS};

/// A straight line y = intercept + slope·x (the mean wall force, Fig. 7b, d)
///
/// The defaults fit the left wall's cumulative impulse I(t) of a
/// `chain-analyze impulse` table: its slope is the mean force. The points
/// of a cumulative series are strongly correlated, so the standard errors
/// (which assume independent residuals) understate the slope's uncertainty.
#[derive(Debug, clap::Args)]
#[command(
    mut_arg("x", |a| a.default_value(DEFAULT_COLUMNS.0)),
    mut_arg("y", |a| a.default_value(DEFAULT_COLUMNS.1)),
    after_help = EXAMPLES,
)]
pub struct Args {
    #[command(flatten)]
    pub fit: super::FitArgs,
}

const EXAMPLES: &str = concat!(
    "\
Examples:
  # the mean force of the left wall over the last 2000 µs of a run (Fig. 7b):
  chain-analyze impulse traj.parquet -o impulse.parquet
  chain-fit line impulse.parquet --range 18000: -o slope.json

  # the right wall's (negative) impulse:
  chain-fit line impulse.parquet --y impulse_right_mg_mm_per_us \\
      --range 18000: -o slope-right.json

",
    output_and_exit!()
);

pub fn run(args: Args) -> chain_fit::Result<chain_fit::Done> {
    args.fit.run(ModelChoice::Line)
}
