use chain_analyze::spectrum::Spectrum;
use chain_analyze::{RangeSpec, Result};
use chain_io::tables::spectrum::SPEC;

const PROSE: &str = "\
One row per component of the DCT-II (unnormalised) of v² of one grain over a
time range (default: the whole run), on a frequency axis in Hz; components
below --cut-hz are removed (Fig. 10). The samples of the range must be
uniform.";

const EXAMPLES: &str = "\
# Fig. 10: grain 19 of the toy chain over the first 10 000 µs:
chain-analyze spectrum toy39.parquet -o dct.parquet --grain 19 --to-us 10000

# Every component, none cut:
chain-analyze spectrum traj.parquet -o dct-all.parquet --grain 1 --cut-hz 0";

/// DCT-II of v² of one grain over a range, in Hz, low components removed (Fig. 10).
#[derive(clap::Args)]
#[command(after_help = super::usage(PROSE, &SPEC, EXAMPLES))]
pub struct Args {
    #[command(flatten)]
    io: super::Io,
    #[command(flatten)]
    range: super::Range,
    /// The grain (1-based).
    #[arg(long)]
    grain: u32,
    /// Remove components below this frequency, Hz.
    #[arg(
        long,
        default_value_t = 200.0,
        value_name = "HZ",
        allow_negative_numbers = true
    )]
    cut_hz: f64,
}

pub fn run(args: Args) -> Result<()> {
    let (reader, ctx) = args.io.open()?;
    let range = args.range.spec(RangeSpec::Whole).resolve(&ctx)?;
    let analysis = Spectrum::new(&ctx, args.grain, range, args.cut_hz)?;
    args.io.write(reader, analysis)
}
