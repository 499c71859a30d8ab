use crate::Context;
use crate::Energy;
use crate::Result;
use chain_io::RunRecord;
use chain_io::tables::energy::SPEC;

const PROSE: &str = "\
One row per sample: K, V (walls included), E = K + V, the relative error
(E − E_ref)/E_ref and K/E. The result holds the largest sampled error beside
the one the simulator reported, and the time average of K/E, which over a long
run must come out as the virial value 5/9. Without gravity it also reads the
run's energy series (`chain-sim run --energies-only`) to the same table, byte
for byte.";

const EXAMPLES: &str = "\
chain-analyze energy traj.parquet -o energy.parquet

# Straight from the simulator, without a trajectory file:
chain-sim run my-chain.json -o - | chain-analyze energy - -o energy.parquet";

/// Per sample K, V, E, the relative energy error and K/E.
#[derive(clap::Args)]
#[command(after_help = super::usage(PROSE, &SPEC, EXAMPLES))]
pub struct Args {
    #[command(flatten)]
    io: super::Io,
}

impl super::Single for Args {
    const NAME: &'static str = "energy";
    type Analysis = Energy;
    fn io(&self) -> &super::Io {
        &self.io
    }
    fn analysis(&self, ctx: &Context, _run: &RunRecord) -> Result<Energy> {
        Ok(Energy::new(ctx))
    }
}
