use crate::Context;
use crate::Spectrum;
use crate::{RangeSpec, Result};
use chain_io::RunRecord;
use chain_io::tables::spectrum::SPEC;

const PROSE: &str = "\
One row per component of the DCT-II (unnormalised) of v² of one grain over a
time range (default: the whole run), on a frequency axis in Hz; components
below --cut-hz are removed (Fig. 10). The samples of the range must be
uniform. Bands (in the result): the power X_k² above the cut, smoothed by a
centred moving average of --smooth-hz, and every contiguous range of
components where it exceeds --band-fraction of its largest value, each with
its edges, the frequency of its largest smoothed power and its share of the
power above the cut.";

const EXAMPLES: &str = "\
# Fig. 10: grain 19 of the toy chain over the first 10 000 µs:
chain-analyze spectrum toy39.parquet -o dct.parquet --grain 19 --to-us 10000

# Every component, none cut:
chain-analyze spectrum traj.parquet -o dct-all.parquet --grain 1 --cut-hz 0

# Bands where the power, smoothed over 300 Hz, exceeds 10 % of its maximum:
chain-analyze spectrum toy39.parquet -o dct-bands.parquet --grain 19 \\
    --band-fraction 0.1 --smooth-hz 300";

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
    /// A band: smoothed power above this fraction of its largest value.
    #[arg(
        long,
        default_value_t = crate::defaults::spectrum::BAND_FRACTION,
        value_name = "F",
        allow_negative_numbers = true
    )]
    band_fraction: f64,
    /// Width of the moving average smoothing the power for the bands, Hz.
    #[arg(
        long,
        default_value_t = crate::defaults::spectrum::SMOOTH_HZ,
        value_name = "HZ",
        allow_negative_numbers = true
    )]
    smooth_hz: f64,
}

impl super::Single for Args {
    const NAME: &'static str = "spectrum";
    type Analysis = Spectrum;
    fn io(&self) -> &super::Io {
        &self.io
    }
    fn analysis(&self, ctx: &Context, _run: &RunRecord) -> Result<Spectrum> {
        let range = self.range.spec(RangeSpec::Whole).resolve(ctx)?;
        Spectrum::new(ctx, self.grain, range, self.cut_hz)?
            .bands(self.band_fraction, self.smooth_hz)
    }
}
