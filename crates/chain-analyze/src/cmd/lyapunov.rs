use crate::Lyapunov;
use crate::defaults::lyapunov;
use crate::{Context, Result};
use chain_io::RunRecord;
use chain_io::tables::lyapunov::SPEC;

const PROSE: &str = "\
The largest Lyapunov exponent from an ensemble (chain-sim run --members K,
K ≥ 2): one row per sample and perturbed member m ≥ 1 with d_m, the energy
norm of its difference from member 0 (Σ m Δv² plus the closed contacts'
stiffness × the differences of their overlaps, over 2 E_0; the walls fixed),
and its velocities' part. Per member the growth rate is the least-squares
slope of ln d_m against t from --from-us to the first sample with
d_m ≥ --max-distance (the difference still linear) or the end of the run;
λ is their mean, its standard error the spread over the members,
std/√(K − 1). A smaller --perturbation (chain-sim) gives a longer linear
stretch before saturation.";

const EXAMPLES: &str = "\
# The paper's chain, 9 members differing by ε = 1e-20:
chain-sim run preset:steel-n38-dw-19 --members 9 --perturbation 1e-20 \\
    --t-end-us 20000 --sample-every-us 10 -q -o ens.parquet
chain-analyze lyapunov ens.parquet -o lyapunov.parquet

# The fit from 2 ms on, until the distance reaches 1e-2:
chain-analyze lyapunov ens.parquet -o lyapunov-late.parquet \\
    --from-us 2000 --max-distance 1e-2";

/// The largest Lyapunov exponent from an ensemble's distances from member 0.
#[derive(clap::Args)]
#[command(after_help = super::usage(PROSE, &SPEC, EXAMPLES))]
pub struct Args {
    #[command(flatten)]
    io: super::Io,
    /// Fit from the first sample at or after this time, µs.
    #[arg(
        long,
        default_value_t = 0.0,
        value_name = "T0",
        allow_negative_numbers = true
    )]
    from_us: f64,
    /// End a member's fit at the first sample where its distance reaches
    /// this.
    #[arg(long, default_value_t = lyapunov::MAX_DISTANCE, value_name = "D",
          allow_negative_numbers = true)]
    max_distance: f64,
}

impl super::Single for Args {
    const NAME: &'static str = "lyapunov";
    type Analysis = Lyapunov;
    fn io(&self) -> &super::Io {
        &self.io
    }
    fn analysis(&self, ctx: &Context, _run: &RunRecord) -> Result<Lyapunov> {
        Lyapunov::new(ctx, self.from_us, self.max_distance)
    }
}
