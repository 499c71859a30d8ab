use crate::Context;
use crate::Impulse;
use crate::Result;
use chain_io::RunRecord;
use chain_io::tables::impulse::SPEC;

const PROSE: &str = "\
One row per sample: the force of each wall on its end grain and the cumulative
impulse I(t) = ∫F dt (trapezoid rule over the samples; the left wall pushes
right, F ≥ 0, the right wall left, F ≤ 0). The result holds, over a time range
(default the last 10 % of the run), the mean force, the least-squares slope of
I(t) and ⟨δ^{3/2}⟩, and the totals beside the simulator's exact impulses
(Figs. 7b, d and 8).";

const EXAMPLES: &str = "\
chain-analyze impulse traj.parquet -o impulse.parquet

# Statistics over 15 000 µs ≤ t ≤ 20 000 µs:
chain-analyze impulse traj.parquet -o impulse-late.parquet \\
    --from-us 15000 --to-us 20000";

/// Wall forces and cumulative impulse; mean force and ⟨δ^{3/2}⟩ over a range (Figs. 7b, d, 8).
#[derive(clap::Args)]
#[command(after_help = super::usage(PROSE, &SPEC, EXAMPLES))]
pub struct Args {
    #[command(flatten)]
    io: super::Io,
    #[command(flatten)]
    range: super::Range,
}

impl super::Single for Args {
    const NAME: &'static str = "impulse";
    type Analysis = Impulse;
    fn io(&self) -> &super::Io {
        &self.io
    }
    fn analysis(&self, ctx: &Context, _run: &RunRecord) -> Result<Impulse> {
        ctx.require_hertz("impulse (⟨δ^{3/2}⟩ from the Hertz force)")?;
        let range = self.range.spec(super::LAST_TENTH).resolve(ctx)?;
        Ok(Impulse::new(ctx, range))
    }
}
