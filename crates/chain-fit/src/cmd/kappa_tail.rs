//! `chain-fit kappa-tail`: κ(t) = κ∞ + A·t^(−b) through the running κ.

use chain_fit::models::{
    ModelChoice,
    kappa_tail::{DEFAULT_COLUMNS, DEFAULT_LATE_FRACTION},
};

/// The tail of the running κ(t) of Eq. (6): κ∞ + A·t^(−b) (Fig. 5)
///
/// The input is a `chain-analyze fluctuation` table: x = `t_end_us`, y =
/// `kappa`, the running mean of σ_K over windows 1..m, which approaches its
/// plateau κ∞ as 1/t in the paper (b = 1). Only the late part is fitted:
/// t ≥ --late-fraction × the last t (with --range, both apply). A table of
/// several members is fitted through their mean, with jackknife errors
/// over the members (`stderr`, kind `members-jackknife`); successive points of a running
/// mean are correlated, so the classical errors of one member mean little.
#[derive(Debug, clap::Args)]
#[command(
    mut_arg("x", |a| a.default_value(DEFAULT_COLUMNS.0)),
    mut_arg("y", |a| a.default_value(DEFAULT_COLUMNS.1)),
    after_help = EXAMPLES,
)]
pub struct Args {
    #[command(flatten)]
    pub fit: super::FitArgs,
    /// Fit only t ≥ F × the last t (the late part; 0 fits every point).
    #[arg(long, default_value_t = DEFAULT_LATE_FRACTION, value_name = "F")]
    pub late_fraction: f64,
}

const EXAMPLES: &str = concat!(
    "\
Examples:
  # κ(t) of four members of a 200 ms run in windows of 100 µs (the exact
  # kernel: the same realisations on every machine), then its tail from
  # 10 % of the run, with jackknife errors over the members:
  chain-sim run my-chain.json --t-end-us 200000 --members 4 --exact -q -o - \\
      | chain-analyze fluctuation - -o fluct.parquet
  chain-fit kappa-tail fluct.parquet -o kappa-tail.json

  # from the second half of the run on:
  chain-fit kappa-tail fluct.parquet --late-fraction 0.5 -o tail-half.json

",
    output_and_exit!()
);

pub fn run(args: Args) -> chain_fit::Result<chain_fit::Done> {
    args.fit.run(ModelChoice::KappaTail {
        late_fraction: args.late_fraction,
    })
}
