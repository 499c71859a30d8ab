use crate::Context;
use crate::Result;
use crate::{Scale, Velocities};
use chain_io::RunRecord;
use chain_io::tables::velocities::SPEC;

const PROSE: &str = "\
One row per bin of a normalised histogram of every grain's velocity at every
sample of a time range (default: the last 10 % of the run), spanning the
fastest value unless --v-max fixes the span (Fig. 6; the input of the
Maxwell–Boltzmann fit of chain-fit).

Mixed masses: --scale mass (default) bins u = v·sqrt(m/m_ref), m_ref the mean
mass, so that every grain follows the same Maxwell–Boltzmann curve.

Ensembles: one histogram pools every member's velocities (rows carry member
4294967295, the result pooled_members = K); --per-member writes one histogram
per member instead, all on one span (rows sorted by bin, then member), the
input of `chain-analyze ensemble`.";

const EXAMPLES: &str = "\
# The last 10 % of the run, 61 bins:
chain-analyze velocities traj.parquet -o vel.parquet

# 81 bins over ±10⁻⁴ mm/µs from t = 10 000 µs, raw velocities:
chain-analyze velocities traj.parquet -o vel-raw.parquet --bins 81 \\
    --from-us 10000 --scale none --v-max 1e-4

# One histogram per member of an ensemble, and their mean:
chain-sim run my-chain.json --members 4 -q -o ens.parquet
chain-analyze velocities ens.parquet -o vel-4.parquet --per-member
chain-analyze ensemble vel-4.parquet -o vel-mean.parquet";

/// How velocities of grains of different masses are put on one axis.
#[derive(Clone, Copy, clap::ValueEnum)]
enum ScaleArg {
    /// u_i = v_i·sqrt(m_i/m_ref): one distribution for mixed masses.
    Mass,
    /// The raw velocities.
    None,
}

impl From<ScaleArg> for Scale {
    fn from(arg: ScaleArg) -> Scale {
        match arg {
            ScaleArg::Mass => Scale::Mass,
            ScaleArg::None => Scale::None,
        }
    }
}

/// Normalised histogram of grain velocities over a range, default the last 10 % (Fig. 6).
#[derive(clap::Args)]
#[command(after_help = super::usage(PROSE, &SPEC, EXAMPLES))]
pub struct Args {
    #[command(flatten)]
    io: super::Io,
    #[command(flatten)]
    range: super::Range,
    /// Number of bins.
    #[arg(long, default_value_t = 61)]
    bins: usize,
    /// How velocities of grains of different masses are put on one axis.
    #[arg(long, value_enum, default_value = "mass")]
    scale: ScaleArg,
    /// Bins span ±V mm/µs (default: the largest |u| in the range).
    #[arg(long, value_name = "V", allow_negative_numbers = true)]
    v_max: Option<f64>,
    /// An ensemble: one histogram per member (default: one of all members).
    #[arg(long)]
    per_member: bool,
}

impl super::Single for Args {
    const NAME: &'static str = "velocities";
    type Analysis = Velocities;
    fn io(&self) -> &super::Io {
        &self.io
    }
    fn analysis(&self, ctx: &Context, _run: &RunRecord) -> Result<Velocities> {
        let range = self.range.spec(super::LAST_TENTH).resolve(ctx)?;
        Ok(
            Velocities::new(ctx, range, self.bins, self.scale.into(), self.v_max)?
                .per_member(self.per_member),
        )
    }
}
