//! `chain-analyze ANALYSIS IN -o OUT [options]`: the thin binary over the
//! library. Parses arguments, opens the trajectory, runs one analysis,
//! writes its table (or JSON for `summary`).

use std::io::Write;
use std::process::ExitCode;

use chain_analyze::analysis::{Analysis, Context, RangeSpec, run_to_table};
use chain_analyze::contacts::Contacts;
use chain_analyze::energy::Energy;
use chain_analyze::fluctuation::Fluctuation;
use chain_analyze::impulse::Impulse;
use chain_analyze::ke_density::{KeDensity, Normalize};
use chain_analyze::spectrum::Spectrum;
use chain_analyze::summary::{SummaryOptions, summarize};
use chain_analyze::velocities::{Scale, Velocities};
use chain_analyze::vmax::Vmax;
use chain_analyze::{Error, Result};
use chain_io::{OutputTarget, TrajectoryReader};
use clap::{Args, Parser, Subcommand};

const ABOUT: &str = "Analyses of chain-sim trajectories (Parquet in, tidy Parquet out).";

const LONG_ABOUT: &str = "\
Analyses of chain-sim trajectories. Each analysis reads a trajectory (IN, `-`
for stdin), streams it once, and writes a tidy Parquet table (OUT, `-` for
stdout) whose metadata carries the run record (`chain.run`), the stages
(`chain.stages`, this one appended) and the analysis' scalar results
(`chain.analyze.result`). The columns of every table are listed in
docs/analyses.md. Units: mm, µs, mg; frequencies in Hz.";

const EXAMPLES: &str = "\
Examples:

  The fastest grain over time, straight from the simulator:
    chain-sim run steel.json -o - | chain-analyze vmax - -o vmax.parquet

  Energies, and the check that ⟨K⟩/E is 5/9 over a long run:
    chain-analyze energy traj.parquet -o energy.parquet

  σ_K over 100 µs windows and κ(t):
    chain-analyze fluctuation traj.parquet -o kappa.parquet --tau-us 100

  Velocity histogram over the last 10 % of the run, 81 bins:
    chain-analyze velocities traj.parquet -o vel.parquet --bins 81

  Contacts and wall impulse, statistics over t ≥ 900 000 µs:
    chain-analyze contacts traj.parquet -o contacts.parquet --from-us 900000
    chain-analyze impulse traj.parquet -o impulse.parquet --from-us 900000

  DCT of v² of grain 19 over the first 100 000 µs, f < 200 Hz removed:
    chain-analyze spectrum toy39.parquet -o dct.parquet --grain 19 --to-us 100000

  Kinetic energy per grain over the initial kick energy, every 10th sample:
    chain-analyze ke-density toy39.parquet -o ke.parquet --normalize kick --stride 10

  Headline numbers as JSON:
    chain-analyze summary traj.parquet | jq .energy.mean_kinetic_fraction";

#[derive(Parser)]
#[command(name = "chain-analyze", version, about = ABOUT, long_about = LONG_ABOUT, after_help = EXAMPLES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Args)]
struct Io {
    /// The trajectory (Parquet from chain-sim), `-` for stdin.
    input: String,
    /// The output table, `-` for stdout.
    #[arg(short = 'o', long = "output", value_name = "OUT")]
    output: String,
}

#[derive(Args)]
struct Range {
    /// Start of the time range, µs (inclusive).
    #[arg(
        long,
        value_name = "T0",
        conflicts_with = "last_fraction",
        allow_negative_numbers = true
    )]
    from_us: Option<f64>,
    /// End of the time range, µs (inclusive).
    #[arg(
        long,
        value_name = "T1",
        conflicts_with = "last_fraction",
        allow_negative_numbers = true
    )]
    to_us: Option<f64>,
    /// The last fraction of the run, e.g. 0.1 for the last 10 %.
    #[arg(long, value_name = "F", allow_negative_numbers = true)]
    last_fraction: Option<f64>,
}

impl Range {
    fn spec(&self, default: RangeSpec) -> RangeSpec {
        match (self.from_us, self.to_us, self.last_fraction) {
            (_, _, Some(f)) => RangeSpec::LastFraction(f),
            (None, None, None) => default,
            (from_us, to_us, None) => RangeSpec::Between { from_us, to_us },
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Per sample K, V, E, the relative energy error and K/E.
    #[command(after_help = "Example:\n  chain-analyze energy traj.parquet -o energy.parquet")]
    Energy(#[command(flatten)] Io),
    /// Per sample and grain the kinetic energy over a normalising energy (Figs. 1, 2, 9).
    #[command(
        after_help = "Example:\n  chain-analyze ke-density traj.parquet -o ke.parquet --normalize kick --stride 10"
    )]
    KeDensity {
        #[command(flatten)]
        io: Io,
        /// Divide by the total energy E_ref or by the initial kick energy.
        #[arg(long, value_enum, default_value = "total")]
        normalize: Normalize,
        /// Keep every K-th sample.
        #[arg(long, default_value_t = 1, value_name = "K")]
        stride: u64,
    },
    /// Per sample max_i |v_i| and the grain holding it (Fig. 3).
    #[command(after_help = "Example:\n  chain-sim run c.json -o - | chain-analyze vmax - -o -")]
    Vmax(#[command(flatten)] Io),
    /// σ_K over windows of τ (Eq. 5, ⟨K⟩_v = 5/9·E) and κ, its running mean (Eq. 6).
    #[command(
        after_help = "Example:\n  chain-analyze fluctuation traj.parquet -o kappa.parquet --tau-us 100"
    )]
    Fluctuation {
        #[command(flatten)]
        io: Io,
        /// Window length τ, µs.
        #[arg(
            long,
            default_value_t = 100.0,
            value_name = "TAU",
            allow_negative_numbers = true
        )]
        tau_us: f64,
    },
    /// Normalised histogram of grain velocities over a range, default the last 10 % (Fig. 6).
    #[command(
        after_help = "Example:\n  chain-analyze velocities traj.parquet -o vel.parquet --bins 81 --last-fraction 0.1\n\nMixed masses: --scale mass (default) bins u = v·sqrt(m/m_ref), m_ref the mean\nmass, so that every grain follows the same Maxwell–Boltzmann curve."
    )]
    Velocities {
        #[command(flatten)]
        io: Io,
        #[command(flatten)]
        range: Range,
        /// Number of bins.
        #[arg(long, default_value_t = 61)]
        bins: usize,
        /// How velocities of grains of different masses are put on one axis.
        #[arg(long, value_enum, default_value = "mass")]
        scale: Scale,
        /// Bins span ±V mm/µs (default: the largest |u| in the range).
        #[arg(long, value_name = "V", allow_negative_numbers = true)]
        v_max: Option<f64>,
    },
    /// Per sample the grain–grain and grain–wall contacts; mean and spread over a range (Fig. 7a, c).
    #[command(
        after_help = "Example:\n  chain-analyze contacts traj.parquet -o contacts.parquet --last-fraction 0.1"
    )]
    Contacts {
        #[command(flatten)]
        io: Io,
        #[command(flatten)]
        range: Range,
    },
    /// Wall forces and cumulative impulse; mean force and ⟨δ^{3/2}⟩ over a range (Figs. 7b, d, 8).
    #[command(
        after_help = "Example:\n  chain-analyze impulse traj.parquet -o impulse.parquet --from-us 900000"
    )]
    Impulse {
        #[command(flatten)]
        io: Io,
        #[command(flatten)]
        range: Range,
    },
    /// DCT-II of v² of one grain over a range, in Hz, low components removed (Fig. 10).
    #[command(
        after_help = "Example:\n  chain-analyze spectrum toy39.parquet -o dct.parquet --grain 19 --to-us 100000"
    )]
    Spectrum {
        #[command(flatten)]
        io: Io,
        #[command(flatten)]
        range: Range,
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
    },
    /// Headline numbers as JSON: energy error, ⟨K⟩/E, κ at the end, contacts, wall forces.
    #[command(
        after_help = "Example:\n  chain-analyze summary traj.parquet --last-fraction 0.1 | jq .impulse"
    )]
    Summary {
        /// The trajectory, `-` for stdin.
        input: String,
        /// The JSON output, `-` for stdout.
        #[arg(short = 'o', long = "output", default_value = "-", value_name = "OUT")]
        output: String,
        #[command(flatten)]
        range: Range,
        /// Window length τ of the fluctuation, µs.
        #[arg(
            long,
            default_value_t = 100.0,
            value_name = "TAU",
            allow_negative_numbers = true
        )]
        tau_us: f64,
    },
}

fn open(input: &str) -> Result<(TrajectoryReader, Context)> {
    let reader = TrajectoryReader::open(input)?;
    let ctx = Context::new(
        &reader.name().display().to_string(),
        reader.run(),
        reader.samples(),
    );
    Ok((reader, ctx))
}

fn table(reader: TrajectoryReader, analysis: &mut dyn Analysis, output: &str) -> Result<()> {
    run_to_table(reader, analysis, &OutputTarget::parse(output)).map(|_| ())
}

fn run(cli: Cli) -> Result<()> {
    let last10 = RangeSpec::LastFraction(0.1);
    match cli.command {
        Command::Energy(io) => {
            let (r, ctx) = open(&io.input)?;
            let reported = Some(r.run().summary.max_rel_energy_error);
            table(r, &mut Energy::new(&ctx, reported), &io.output)
        }
        Command::KeDensity {
            io,
            normalize,
            stride,
        } => {
            let (r, ctx) = open(&io.input)?;
            table(r, &mut KeDensity::new(&ctx, normalize, stride)?, &io.output)
        }
        Command::Vmax(io) => {
            let (r, _) = open(&io.input)?;
            table(r, &mut Vmax::new(), &io.output)
        }
        Command::Fluctuation { io, tau_us } => {
            let (r, ctx) = open(&io.input)?;
            table(r, &mut Fluctuation::new(&ctx, tau_us)?, &io.output)
        }
        Command::Velocities {
            io,
            range,
            bins,
            scale,
            v_max,
        } => {
            let (r, ctx) = open(&io.input)?;
            let tr = range.spec(last10).resolve(&ctx)?;
            let mut a = Velocities::new(&ctx, tr, bins, scale, v_max)?;
            table(r, &mut a, &io.output)
        }
        Command::Contacts { io, range } => {
            let (r, ctx) = open(&io.input)?;
            let tr = range.spec(last10).resolve(&ctx)?;
            table(r, &mut Contacts::new(&ctx, tr), &io.output)
        }
        Command::Impulse { io, range } => {
            let (r, ctx) = open(&io.input)?;
            let tr = range.spec(last10).resolve(&ctx)?;
            let s = &r.run().summary;
            let reported = (
                s.wall_impulse_left_mg_mm_per_us,
                s.wall_impulse_right_mg_mm_per_us,
            );
            table(r, &mut Impulse::new(&ctx, tr, reported), &io.output)
        }
        Command::Spectrum {
            io,
            range,
            grain,
            cut_hz,
        } => {
            let (r, ctx) = open(&io.input)?;
            let tr = range.spec(RangeSpec::Whole).resolve(&ctx)?;
            let mut a = Spectrum::new(&ctx, grain, tr, cut_hz)?;
            table(r, &mut a, &io.output)
        }
        Command::Summary {
            input,
            output,
            range,
            tau_us,
        } => {
            let reader = TrajectoryReader::open(&input)?;
            let opts = SummaryOptions {
                tau_us,
                range: range.spec(last10),
            };
            let json = summarize(reader, &opts)?;
            let target = OutputTarget::parse(&output);
            let mut out = target.open()?;
            let text = serde_json::to_string_pretty(&json).expect("JSON serialises");
            writeln!(out, "{text}").map_err(|e| Error::Write {
                path: output.clone(),
                source: e,
            })?;
            out.commit()?;
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                e.exit();
            }
            // One line: clap's first line names the argument and the problem.
            let text = e.render().to_string();
            let first = text.lines().next().unwrap_or("bad arguments");
            let first = first.strip_prefix("error: ").unwrap_or(first);
            eprintln!("chain-analyze: {first} (see chain-analyze --help)");
            return ExitCode::from(2);
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("chain-analyze: {e}");
            ExitCode::FAILURE
        }
    }
}
