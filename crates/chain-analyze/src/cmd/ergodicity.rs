use crate::Context;
use crate::Result;
use crate::defaults::ergodicity;
use crate::{Ergodicity, ErgodicityOptions as Options, GrainEnergy};
use chain_io::RunRecord;
use chain_io::tables::ergodicity::SPEC;

const PROSE: &str = "\
The energy metric of Thirumalai and Mountain: with e_i each grain's energy
(kinetic, half of each grain-grain contact's potential, all of its wall
contact's: Σ e_i = E) and ē_i(t) its mean over the samples from t₀ (the first
at or after --from-us) to t, Ω(t) = (1/N) Σ_i (ē_i − ⟨ē⟩)². One row per
sample from t₀ and member: Ω/E_ref² and Ω(t₀)/Ω(t), which grows linearly in
t for an ergodic system (fitted over the last --fit-fraction of [t₀, t_end]).
For an ensemble, each grain's time-averaged energy over the last
--late-fraction of the run is compared with the ensemble average over the
members at --snapshots instants of that part, in standard errors.
--energy kinetic averages m v²/2 alone (equipartition: the same mean for
every grain, walls and masses notwithstanding). Verdict \"ergodic\" only if
every member's ratio grows linearly (slope > 0, R² ≥ --min-r2) and every
grain is within --max-z standard errors; otherwise \"not shown\" and why
(one member is never enough).";

const EXAMPLES: &str = "\
chain-analyze ergodicity traj.parquet -o ergodicity.parquet

# An ensemble of 4, the metric from 5000 µs on:
chain-sim run my-chain.json --members 4 -q -o ens4.parquet
chain-analyze ergodicity ens4.parquet -o ergodicity-ens.parquet \\
    --from-us 5000 --late-fraction 0.5

# Kinetic energies only, the ensemble average at the last sample alone:
chain-analyze ergodicity ens4.parquet -o ergodicity-ke.parquet \\
    --energy kinetic --snapshots 1";

/// The Thirumalai–Mountain energy metric Ω(t) and an ergodicity verdict.
#[derive(clap::Args)]
#[command(after_help = super::usage(PROSE, &SPEC, EXAMPLES))]
pub struct Args {
    #[command(flatten)]
    io: super::Io,
    /// Start of the time averages t₀, µs.
    #[arg(
        long,
        default_value_t = 0.0,
        value_name = "T0",
        allow_negative_numbers = true
    )]
    from_us: f64,
    /// Fit Ω(t₀)/Ω(t) over the last F of [t₀, t_end].
    #[arg(long, default_value_t = ergodicity::FIT_FRACTION, value_name = "F",
          allow_negative_numbers = true)]
    fit_fraction: f64,
    /// Time averages against the ensemble over the last F of the run.
    #[arg(long, default_value_t = ergodicity::LATE_FRACTION, value_name = "F",
          allow_negative_numbers = true)]
    late_fraction: f64,
    /// Smallest R² of the line for "grows linearly".
    #[arg(long, default_value_t = ergodicity::MIN_R2, value_name = "R2",
          allow_negative_numbers = true)]
    min_r2: f64,
    /// Largest |time average − ensemble average| in standard errors.
    #[arg(long, default_value_t = ergodicity::MAX_Z, value_name = "Z",
          allow_negative_numbers = true)]
    max_z: f64,
    /// Instants of the ensemble average, spread evenly over the late part.
    #[arg(long, default_value_t = ergodicity::SNAPSHOTS, value_name = "S")]
    snapshots: u32,
    /// The grain energy averaged: total (Σ e_i = E) or kinetic.
    #[arg(long, value_enum, default_value_t = Energy::Total)]
    energy: Energy,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Energy {
    Total,
    Kinetic,
}

impl super::Single for Args {
    const NAME: &'static str = "ergodicity";
    type Analysis = Ergodicity;
    fn io(&self) -> &super::Io {
        &self.io
    }
    fn analysis(&self, ctx: &Context, _run: &RunRecord) -> Result<Ergodicity> {
        ctx.require_plain("ergodicity (local energies with the walls at 0)")?;
        let opts = Options {
            from_us: self.from_us,
            fit_fraction: self.fit_fraction,
            late_fraction: self.late_fraction,
            min_r2: self.min_r2,
            max_z: self.max_z,
            snapshots: self.snapshots,
            energy: match self.energy {
                Energy::Total => GrainEnergy::Total,
                Energy::Kinetic => GrainEnergy::Kinetic,
            },
        };
        Ergodicity::new(ctx, opts)
    }
}
