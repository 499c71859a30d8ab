use crate::Context;
use crate::Result;
use crate::{Walls, far_wall};
use chain_io::RunRecord;
use chain_io::tables::walls::SPEC;

const PROSE: &str = "\
One row per grain–wall contact episode (wall 0 = left, 1 = right): start and
end at the overlap's zero crossings, interpolated linearly between samples
(the time resolution is the sample interval: sample finely, e.g.
--sample-every-us 2), the largest overlap, the impulse ∫F dt of the Hertz
wall law, the speeds in and out and the two-body Hertz contact time at the
speed in. The result gives the episodes per wall and the dwell of the
initial solitary wave at the far wall (the first episode at the wall
opposite the kicked end) beside the two-body Hertz contact time of the end
grain on that wall. An episode still open at the last sample is flagged
(censored = 2): its duration is a lower bound.";

const EXAMPLES: &str = "\
chain-analyze walls traj.parquet -o walls.parquet

# The ISW's dwell at a soft wall (D_w = 19), finely sampled:
chain-sim run preset:steel-n38-dw-19 --t-end-us 5000 \\
    --sample-every-us 2 -q -o dw19.parquet
chain-analyze walls dw19.parquet -o walls-dw19.parquet";

/// Grain–wall contact episodes and the ISW's dwell at the far wall.
#[derive(clap::Args)]
#[command(after_help = super::usage(PROSE, &SPEC, EXAMPLES))]
pub struct Args {
    #[command(flatten)]
    io: super::Io,
}

impl super::Single for Args {
    const NAME: &'static str = "walls";
    type Analysis = Walls;
    fn io(&self) -> &super::Io {
        &self.io
    }
    fn analysis(&self, ctx: &Context, run: &RunRecord) -> Result<Walls> {
        ctx.require_hertz("walls (episodes against a two-body Hertz bounce)")?;
        Ok(Walls::new(ctx, far_wall(run)))
    }
}
