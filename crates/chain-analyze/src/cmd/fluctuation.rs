use crate::Context;
use crate::Fluctuation;
use crate::Result;
use chain_io::RunRecord;
use chain_io::tables::fluctuation::SPEC;

const PROSE: &str = "\
One row per window of τ from the first sample: σ_K of Eq. (5), the spread of
K about the virial value ⟨K⟩_v = 5/9·E_ref (not the window mean) over ⟨K⟩_v,
and κ of Eq. (6), the running mean of σ_K (Fig. 5). A last window whose
samples do not reach its end is dropped. The result reports, over the late
windows (those starting in the last --late-fraction of the run), both the
mean of σ_K (Eq. (6)'s estimator) and its RMS beside κ_eq = √(8/(9N+10)):
for short windows the mean sits below κ_eq (an estimator property: the mean
of a square root is below the root of the mean), the RMS matches it. It reads
K alone, so it also takes the run's energy series (`chain-sim run
--energies-only`, N times smaller), to the same table byte for byte.";

const EXAMPLES: &str = "\
chain-analyze fluctuation traj.parquet -o kappa.parquet

# Shorter windows:
chain-analyze fluctuation traj.parquet -o kappa-50.parquet --tau-us 50

# From the energy series alone, straight from the simulator:
chain-sim run preset:steel-n38-dw-19 --members 8 --t-end-us 20000 \\
    --energies-only -q -o - | chain-analyze fluctuation - -o kappa.parquet

# Mean and RMS of σ_K over the last 20 % of the run:
chain-analyze fluctuation traj.parquet -o kappa-late.parquet \\
    --late-fraction 0.2";

/// σ_K over windows of τ (Eq. 5, ⟨K⟩_v = 5/9·E) and κ, its running mean (Eq. 6).
#[derive(clap::Args)]
#[command(after_help = super::usage(PROSE, &SPEC, EXAMPLES))]
pub struct Args {
    #[command(flatten)]
    io: super::Io,
    /// Window length τ, µs.
    #[arg(
        long,
        default_value_t = 100.0,
        value_name = "TAU",
        allow_negative_numbers = true
    )]
    tau_us: f64,
    /// The late part for sigma_k_mean_late and sigma_k_rms_late: the last F
    /// of the run.
    #[arg(
        long,
        default_value_t = crate::defaults::fluctuation::LATE_FRACTION,
        value_name = "F",
        allow_negative_numbers = true
    )]
    late_fraction: f64,
}

impl super::Single for Args {
    const NAME: &'static str = "fluctuation";
    type Analysis = Fluctuation;
    fn io(&self) -> &super::Io {
        &self.io
    }
    fn analysis(&self, ctx: &Context, _run: &RunRecord) -> Result<Fluctuation> {
        Fluctuation::new(ctx, self.tau_us)?.late_fraction(ctx, self.late_fraction)
    }
}
