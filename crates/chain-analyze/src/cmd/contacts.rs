use crate::Contacts;
use crate::Context;
use crate::Result;
use chain_io::RunRecord;
use chain_io::tables::contacts::SPEC;

const PROSE: &str = "\
One row per sample: the closed (δ > 0) grain–grain contacts and grain–wall
contacts (a free end never counts). The result holds their mean and spread
over a time range, default the last 10 % of the run (Fig. 7a, c).";

const EXAMPLES: &str = "\
chain-analyze contacts traj.parquet -o contacts.parquet

# Statistics over t ≥ 15 000 µs:
chain-analyze contacts traj.parquet -o contacts-late.parquet --from-us 15000";

/// Per sample the grain–grain and grain–wall contacts; mean and spread over a range (Fig. 7a, c).
#[derive(clap::Args)]
#[command(after_help = super::usage(PROSE, &SPEC, EXAMPLES))]
pub struct Args {
    #[command(flatten)]
    io: super::Io,
    #[command(flatten)]
    range: super::Range,
}

impl super::Single for Args {
    const NAME: &'static str = "contacts";
    type Analysis = Contacts;
    fn io(&self) -> &super::Io {
        &self.io
    }
    fn analysis(&self, ctx: &Context, _run: &RunRecord) -> Result<Contacts> {
        let range = self.range.spec(super::LAST_TENTH).resolve(ctx)?;
        Ok(Contacts::new(ctx, range))
    }
}
