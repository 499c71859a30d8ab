use crate::Context;
use crate::Result;
use crate::{KeDensity, Normalize};
use chain_io::RunRecord;
use chain_io::tables::ke_density::SPEC;

const PROSE: &str = "\
One row per sample and grain: the grain's kinetic energy m_i v_i²/2 and that
divided by a normalising energy, the reference total energy E_ref (Figs. 1, 2)
or the energy of the initial kicks listed in chain.run (Fig. 9).";

const EXAMPLES: &str = "\
# Figs. 1, 2: over the total energy, every sample:
chain-analyze ke-density traj.parquet -o ke.parquet

# Fig. 9: over the initial kick energy, every 10th sample:
chain-analyze ke-density toy39.parquet -o ke-kick.parquet \\
    --normalize kick --stride 10";

/// What the kinetic energies are divided by.
#[derive(Clone, Copy, clap::ValueEnum)]
enum NormalizeArg {
    /// The reference total energy E_ref (Figs. 1, 2).
    Total,
    /// The energy of the initial kicks (Fig. 9).
    Kick,
}

impl From<NormalizeArg> for Normalize {
    fn from(arg: NormalizeArg) -> Normalize {
        match arg {
            NormalizeArg::Total => Normalize::Total,
            NormalizeArg::Kick => Normalize::Kick,
        }
    }
}

/// Per sample and grain the kinetic energy over a normalising energy (Figs. 1, 2, 9).
#[derive(clap::Args)]
#[command(after_help = super::usage(PROSE, &SPEC, EXAMPLES))]
pub struct Args {
    #[command(flatten)]
    io: super::Io,
    /// Divide by the total energy E_ref or by the initial kick energy.
    #[arg(long, value_enum, default_value = "total")]
    normalize: NormalizeArg,
    /// Keep every K-th sample.
    #[arg(long, default_value_t = 1, value_name = "K")]
    stride: u64,
}

impl super::Single for Args {
    const NAME: &'static str = "ke-density";
    type Analysis = KeDensity;
    fn io(&self) -> &super::Io {
        &self.io
    }
    fn analysis(&self, ctx: &Context, _run: &RunRecord) -> Result<KeDensity> {
        KeDensity::new(ctx, self.normalize.into(), self.stride)
    }
}
