use crate::Context;
use crate::Result;
use crate::Vmax;
use chain_io::RunRecord;
use chain_io::tables::vmax::SPEC;

const PROSE: &str = "\
One row per sample: the largest speed max_i |v_i| and the grain holding it
(the lowest index on a tie). Fig. 3, and the input of `chain-fit erfc`.";

const EXAMPLES: &str = "\
chain-analyze vmax traj.parquet -o vmax.parquet

# In a pipe on both sides:
chain-sim run my-chain.json -o - \\
    | chain-analyze vmax - -o - > vmax-piped.parquet";

/// Per sample max_i |v_i| and the grain holding it (Fig. 3).
#[derive(clap::Args)]
#[command(after_help = super::usage(PROSE, &SPEC, EXAMPLES))]
pub struct Args {
    #[command(flatten)]
    io: super::Io,
}

impl super::Single for Args {
    const NAME: &'static str = "vmax";
    type Analysis = Vmax;
    fn io(&self) -> &super::Io {
        &self.io
    }
    fn analysis(&self, _ctx: &Context, _run: &RunRecord) -> Result<Vmax> {
        Ok(Vmax::new())
    }
}
