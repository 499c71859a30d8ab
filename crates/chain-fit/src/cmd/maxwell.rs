//! `chain-fit maxwell`: a Maxwell–Boltzmann fit of a velocity histogram.

use chain_fit::models::{MaxwellOptions, ModelChoice, maxwell::DEFAULT_COLUMNS};

/// A Maxwell–Boltzmann fit of a velocity histogram → k_BT (Fig. 6)
///
/// y = norm/(√(2π)·s)·exp(−(v − mean)²/(2s²)) with s² = k_BT/m. With the
/// grain mass m the fit derives k_BT = m·s², with N grains the kinetic
/// energy N·k_BT/2 of 1D equipartition, and its ratio to the measured
/// ⟨Σ m v²/2⟩. The input is a `chain-analyze velocities` table, whose
/// columns and run record give m, N and ⟨Σ m v²/2⟩ unless the options do.
#[derive(Debug, clap::Args)]
#[command(
    mut_arg("x", |a| a.default_value(DEFAULT_COLUMNS.0)),
    mut_arg("y", |a| a.default_value(DEFAULT_COLUMNS.1)),
    after_help = EXAMPLES,
)]
pub struct Args {
    #[command(flatten)]
    pub fit: super::FitArgs,
    /// Fix the mean velocity at 0.
    #[arg(long)]
    pub zero_mean: bool,
    /// Grain mass for k_BT = m s² [default: column mass_ref_mg, else the
    /// run's grain mass if all are equal].
    #[arg(long, value_name = "MG", value_parser = super::positive, allow_hyphen_values = true)]
    pub mass_mg: Option<f64>,
    /// Number of grains N for N k_BT/2 [default: chain.run grain_count].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub grains: Option<u32>,
    /// Measured ⟨Σ m v²/2⟩ to compare with [default: column
    /// mean_kinetic_mg_mm2_per_us2].
    #[arg(
        long,
        value_name = "MG_MM2_PER_US2",
        value_parser = super::positive,
        allow_hyphen_values = true
    )]
    pub mean_kinetic: Option<f64>,
}

const EXAMPLES: &str = concat!(
    "\
Examples:
  # the histogram of the last 10 % of a run, then k_BT and N k_BT/2 (Fig. 6):
  chain-analyze velocities traj.parquet -o velocities.parquet
  chain-fit maxwell velocities.parquet --zero-mean -o mb.json

  # the mean fitted too, and the fitted curve beside the result, to plot:
  chain-fit maxwell velocities.parquet --curve mb-curve.parquet -o mb-mean.json

",
    output_and_exit!()
);

pub fn run(args: Args) -> chain_fit::Result<chain_fit::Done> {
    let options = MaxwellOptions {
        zero_mean: args.zero_mean,
        mass_mg: args.mass_mg,
        grains: args.grains,
        mean_kinetic: args.mean_kinetic,
    };
    args.fit.run(ModelChoice::Maxwell(options))
}
