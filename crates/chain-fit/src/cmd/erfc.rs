//! `chain-fit erfc`: Eq. (4) through |v_max|(t).

use chain_fit::models::{ModelChoice, erfc::DEFAULT_COLUMNS};

/// Eq. (4), the erfc relaxation of |v_max|(t) (Figs. 3, 4)
///
/// |v_max|(t) = v_a·erfc((t − τ*)/σ) + v_b: the fastest grain's speed
/// relaxes from the solitary-wave level 2v_a + v_b to the
/// quasi-equilibrium level v_b around τ* over σ (both in µs). The input is
/// a `chain-analyze vmax` table, the whole run by default; of an ensemble
/// (`member` column) the members' mean |v_max|(t) is fitted, with jackknife
/// errors over the members as `stderr` (the classical ones beside them as
/// `stderr_classical`).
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
  # |v_max|(t) of a run, then Eq. (4) through it:
  chain-analyze vmax traj.parquet -o vmax.parquet
  chain-fit erfc vmax.parquet -o fit.json

  # the same straight from the simulator, through pipes:
  chain-sim run my-chain.json -o - | chain-analyze vmax - -o - \\
      | chain-fit erfc - -o fit.json

  # an ensemble of 4 members: the fit of their mean |v_max|(t), with
  # jackknife standard errors over the members:
  chain-sim run my-chain.json --members 4 -q -o - \\
      | chain-analyze vmax - -o vmax4.parquet
  chain-fit erfc vmax4.parquet -o fit4.json

  # only t in [0, 15000] µs, fitting the running maximum over 500 µs
  # windows (robust to the soft-wall gaps of Fig. 3a, b):
  chain-fit erfc vmax.parquet --range 0:15000 --envelope 500 -o fit-env.json

  # a sweep (Fig. 4a, b): one erfc fit per run, one row per fit, then the
  # power law of sigma_us against rho*D_w through the fits:
  chain-sim run preset:steel-n38-dw-5 --t-end-us 20000 -o - \\
      | chain-analyze vmax - -o vmax-dw5.parquet
  chain-sim run preset:steel-n38-dw-75 --t-end-us 20000 -o - \\
      | chain-analyze vmax - -o vmax-dw75.parquet
  chain-fit erfc vmax.parquet vmax-dw5.parquet vmax-dw75.parquet \\
      -o erfc-sweep.parquet
  chain-fit powerlaw erfc-sweep.parquet --x rho_d_w_us2_per_mm2 \\
      --y sigma_us --where converged=true -o sigma-vs-rhod.json

  # the fitted points beside the result, for plotting the fit over its data:
  chain-fit erfc vmax.parquet --curve erfc-curve.parquet -o fit.json

",
    output_and_exit!()
);

pub fn run(args: Args) -> chain_fit::Result<chain_fit::Done> {
    args.fit.run(ModelChoice::Erfc)
}
