//! `chain-fit powerlaw`: y = a·x^b.

use chain_fit::models::{ModelChoice, Space, powerlaw::DEFAULT_COLUMNS};

/// A power law y = a·x^b, in log10–log10 by default (Figs. 4c, d; 5b, d)
///
/// In log space (the default) the fit is the straight line
/// log10 y = log10_a + b·log10 x (relative errors, what a log–log plot
/// shows; every x and y must be > 0); `--space linear` fits a·x^b to y
/// itself. The defaults fit the tail of κ(t) of a `chain-analyze
/// fluctuation` table; `--x x --y y` fits a `chain-fit collect` table.
#[derive(Debug, clap::Args)]
#[command(
    mut_arg("x", |a| a.default_value(DEFAULT_COLUMNS.0)),
    mut_arg("y", |a| a.default_value(DEFAULT_COLUMNS.1)),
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
  # the late-time tail of kappa(t) ~ t^b (Fig. 5; the default columns are
  # t_end_us and kappa of chain-analyze fluctuation):
  chain-analyze fluctuation traj.parquet -o fluct.parquet
  chain-fit powerlaw fluct.parquet --range 10000: -o tail.json

  # kappa at the end against N (Fig. 5b, d): one fluctuation table per
  # chain length, one point each (chain-fit collect), then the power law:
  chain-sim run preset:sweep-dw19-n010 --t-end-us 20000 -o - \\
      | chain-analyze fluctuation - -o fluct-n010.parquet
  chain-sim run preset:sweep-dw19-n020 --t-end-us 20000 -o - \\
      | chain-analyze fluctuation - -o fluct-n020.parquet
  chain-sim run preset:sweep-dw19-n038 --t-end-us 20000 -o - \\
      | chain-analyze fluctuation - -o fluct-n038.parquet
  chain-fit collect --x n --y /kappa_final fluct-n0*.parquet -o kappa-n.parquet
  chain-fit powerlaw kappa-n.parquet --x x --y y -o kappa-vs-n.json

  # the same with absolute instead of relative errors:
  chain-fit powerlaw kappa-n.parquet --x x --y y --space linear \\
      -o kappa-vs-n-linear.json

",
    output_and_exit!()
);

pub fn run(args: Args) -> chain_fit::Result<chain_fit::Done> {
    args.fit.run(ModelChoice::PowerLaw { space: args.space })
}
