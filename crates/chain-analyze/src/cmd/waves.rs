use crate::defaults::waves;
use crate::{Context, Result};
use crate::{Waves, WavesOptions as Options, radii};
use chain_io::RunRecord;
use chain_io::tables::waves::SPEC;

const PROSE: &str = "\
One row per sample and member: the leading solitary wave running right (the
right-most velocity peak of at least --threshold × the sample's largest
velocity), its position below the grain spacing (the vertex of the parabola
through the peak grain's and its neighbours' velocities, also in mm between
the grains' rest centres), its speed over a trailing window of --window-us
and its amplitude. The result: the wave's first pass, up to the sample where
the peak reaches grain N − margin/2: each grain's largest velocity and its
time (parabolas through the samples around them) over grains 1 + margin to
N − margin, whose time of flight (rest centre against peak time, least
squares) is the speed V_s and whose mean peak is the amplitude v_m; for a
chain of identical Hertz grains beside Nesterenko's continuum speed at v_m,
V_s = (16/25)^{1/5} c^{4/5} v_m^{1/5}, c² = A d^{5/2}/m (docs/analyses.md).
Sample finely enough to resolve the peaks: a few samples per grain transit.";

const EXAMPLES: &str = "\
chain-analyze waves traj.parquet -o waves.parquet

# The paper's steel grains, 160 of them, every µs: V_s against Nesterenko:
chain-sim run preset:sweep-steel-n160 --t-end-us 5000 \\
    --sample-every-us 1 -q -o n160.parquet
chain-analyze waves n160.parquet -o waves-n160.parquet --margin 20";

/// The leading solitary wave: position, speed, amplitude; V_s against Nesterenko.
#[derive(clap::Args)]
#[command(after_help = super::usage(PROSE, &SPEC, EXAMPLES))]
pub struct Args {
    #[command(flatten)]
    io: super::Io,
    /// A peak leads only if its velocity is at least this share of the
    /// sample's largest.
    #[arg(long, default_value_t = waves::THRESHOLD, value_name = "F",
          allow_negative_numbers = true)]
    threshold: f64,
    /// The trailing window of the speed column, µs.
    #[arg(long, default_value_t = waves::WINDOW_US, value_name = "W",
          allow_negative_numbers = true)]
    window_us: f64,
    /// Grains left out of the first-pass fit at each end.
    #[arg(long, default_value_t = waves::MARGIN, value_name = "GRAINS")]
    margin: u32,
}

impl super::Single for Args {
    const NAME: &'static str = "waves";
    type Analysis = Waves;
    fn io(&self) -> &super::Io {
        &self.io
    }
    fn analysis(&self, ctx: &Context, run: &RunRecord) -> Result<Waves> {
        let opts = Options {
            threshold: self.threshold,
            window_us: self.window_us,
            margin: self.margin,
        };
        Waves::new(ctx, &radii(run), opts)
    }
}
