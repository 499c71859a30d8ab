use crate::Context;
use crate::Result;
use crate::{Error, RangeSpec};
use crate::{Forces, parse_contacts};
use chain_io::RunRecord;
use chain_io::tables::forces::SPEC;

const PROSE: &str = "\
One row per sample, member and contact: the overlap δ_k = x_k − x_{k+1} (the
walls where the run put them; negative when open), the elastic force k δ^p of
the contact's law, the damping's share (0 when undamped; the clamp included)
and the whole compressive force, as the integrator applied it. Contact k joins
grain k and k + 1; 0 and N are the walls. The result holds the largest force,
its contact and time.";

const EXAMPLES: &str = "\
chain-analyze forces traj.parquet -o forces.parquet

# The interface of a two-segment chain and both walls, first 5 ms:
chain-analyze forces traj.parquet -o interface.parquet \\
    --contacts 0,19,38 --to-us 5000

# A damped run's contact forces straight from the simulator:
chain-sim run preset:damped-n38-e0.95 --t-end-us 2000 -o - \\
    | chain-analyze forces - -o damped-forces.parquet --contacts 1-3";

/// Per sample, member and contact: overlap, elastic, damping and whole force.
#[derive(clap::Args)]
#[command(after_help = super::usage(PROSE, &SPEC, EXAMPLES))]
pub struct Args {
    #[command(flatten)]
    io: super::Io,
    #[command(flatten)]
    range: super::Range,
    /// The contacts, e.g. 0,19-21,38 (default: all N + 1).
    #[arg(long, value_name = "LIST")]
    contacts: Option<String>,
}

impl super::Single for Args {
    const NAME: &'static str = "forces";
    type Analysis = Forces;
    fn io(&self) -> &super::Io {
        &self.io
    }
    fn analysis(&self, ctx: &Context, _run: &RunRecord) -> Result<Forces> {
        let range = self.range.spec(RangeSpec::Whole).resolve(ctx)?;
        let contacts = match &self.contacts {
            None => (0..=ctx.chain.len() as u32).collect(),
            Some(text) => parse_contacts(text).ok_or_else(|| Error::Option {
                option: "--contacts".into(),
                problem: format!(
                    "`{}`: expected contacts and ranges such as 0,19-21,38",
                    chain_io::clip(text)
                ),
            })?,
        };
        Forces::new(ctx, range, contacts)
    }
}
