use chain_analyze::Result;
use chain_analyze::fluctuation::Fluctuation;
use chain_io::tables::fluctuation::SPEC;

const PROSE: &str = "\
One row per window of τ from the first sample: σ_K of Eq. (5), the spread of
K about the virial value ⟨K⟩_v = 5/9·E_ref (not the window mean) over ⟨K⟩_v,
and κ of Eq. (6), the running mean of σ_K (Fig. 5). A last window whose
samples do not reach its end is dropped.";

const EXAMPLES: &str = "\
chain-analyze fluctuation traj.parquet -o kappa.parquet

# Shorter windows:
chain-analyze fluctuation traj.parquet -o kappa-50.parquet --tau-us 50";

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
}

pub fn run(args: Args) -> Result<()> {
    let (reader, ctx) = args.io.open()?;
    args.io.write(reader, Fluctuation::new(&ctx, args.tau_us)?)
}
