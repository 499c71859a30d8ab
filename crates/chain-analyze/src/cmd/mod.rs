//! One file per subcommand, each with its usage text and worked examples;
//! here what they share: the input/output pair, the time range, opening a
//! trajectory and writing an analysis' table, and [`Single`], how each
//! analysis' arguments build its analysis (for its own subcommand and for
//! `many`, which runs several over one read).

pub mod contacts;
pub mod energy;
pub mod ensemble;
pub mod ergodicity;
pub mod fluctuation;
pub mod forces;
pub mod impulse;
pub mod ke_density;
pub mod lyapunov;
pub mod many;
pub mod spectrum;
pub mod summary;
pub mod transmission;
pub mod velocities;
pub mod vmax;
pub mod walls;
pub mod waves;

use crate::{Analysis, Context, RangeSpec, Result, run_to_table};
use chain_io::{OutputTarget, RunRecord, TableSpec, TrajectoryReader};

/// The trajectory read and the table written.
#[derive(clap::Args)]
pub struct Io {
    /// The trajectory (Parquet from chain-sim), `-` for stdin.
    #[arg(value_name = "IN")]
    pub input: String,
    /// The output table, `-` for stdout (written only when complete).
    #[arg(short = 'o', long = "output", value_name = "OUT")]
    pub output: String,
}

impl Io {
    /// Opens the input, once the output is known to be creatable and not
    /// the input itself.
    pub fn open(&self) -> Result<(TrajectoryReader, Context)> {
        chain_io::guard::check([&self.input], [&self.output])?;
        open(&self.input)
    }

    /// Runs `analysis` over every sample of `reader` into the output.
    pub fn write<A: Analysis>(&self, reader: TrajectoryReader, mut analysis: A) -> Result<()> {
        run_to_table(reader, &mut analysis, &OutputTarget::parse(&self.output)).map(|_| ())
    }
}

/// A subcommand that runs one analysis into one table: its arguments (the
/// clap struct of its file, [`Io`] flattened in) and how they build the
/// analysis. `run` runs it alone; `many` parses the same struct from its
/// prefixed options and runs several over one read, so that an option
/// means the same in both and each output is the same.
pub trait Single: clap::Args + clap::FromArgMatches + 'static {
    /// The subcommand (`vmax`, `ke-density`, …): `analysis(…).name()`.
    const NAME: &'static str;
    type Analysis: Analysis + Send + 'static;
    fn io(&self) -> &Io;
    /// The analysis these arguments ask for over the run of `reader`
    /// (`ctx` its context). Its errors (an option that does not fit the
    /// run) come before any sample is read.
    fn analysis(&self, ctx: &Context, run: &RunRecord) -> Result<Self::Analysis>;
}

/// Runs a [`Single`] subcommand: checks the output, opens the input, builds
/// the analysis and writes its table.
pub fn run<S: Single>(args: S) -> Result<()> {
    let (reader, ctx) = args.io().open()?;
    let analysis = args.analysis(&ctx, reader.run())?;
    args.io().write(reader, analysis)
}

/// The time range of a range statistic.
#[derive(clap::Args)]
pub struct Range {
    /// Start of the time range, µs (inclusive).
    #[arg(
        long,
        value_name = "T0",
        conflicts_with = "last_fraction",
        allow_negative_numbers = true
    )]
    pub from_us: Option<f64>,
    /// End of the time range, µs (inclusive).
    #[arg(
        long,
        value_name = "T1",
        conflicts_with = "last_fraction",
        allow_negative_numbers = true
    )]
    pub to_us: Option<f64>,
    /// The last fraction of the run, e.g. 0.1 for the last 10 %.
    #[arg(long, value_name = "F", allow_negative_numbers = true)]
    pub last_fraction: Option<f64>,
}

impl Range {
    /// The range asked for, `default` when no option is given.
    pub fn spec(&self, default: RangeSpec) -> RangeSpec {
        match (self.from_us, self.to_us, self.last_fraction) {
            (_, _, Some(f)) => RangeSpec::LastFraction(f),
            (None, None, None) => default,
            (from_us, to_us, None) => RangeSpec::Between { from_us, to_us },
        }
    }
}

/// The default range of the range statistics: the last 10 % of the run.
pub const LAST_TENTH: RangeSpec = RangeSpec::LastFraction(0.1);

/// Opens a trajectory and the context the analyses are built from.
pub fn open(input: &str) -> Result<(TrajectoryReader, Context)> {
    let reader = TrajectoryReader::open(input)?;
    let ctx = Context::new(
        &reader.name().display().to_string(),
        reader.run(),
        reader.samples(),
    );
    Ok((reader, ctx))
}

/// The usage text of an analysis' help page: what it computes, the columns
/// of its table (from the table's contract, so they cannot drift) and its
/// worked examples (`examples`: the lines under `Examples:`, indented here).
pub fn usage(prose: &str, spec: &TableSpec, examples: &str) -> String {
    let columns = format!(
        "Columns of the output (docs/analyses.md describes each): {}.",
        spec.names().join(", ")
    );
    let examples: Vec<String> = examples
        .lines()
        .map(|l| {
            if l.is_empty() {
                String::new()
            } else {
                format!("  {l}")
            }
        })
        .collect();
    format!(
        "{prose}\n\n{}\n\nExamples:\n{}",
        wrap(&columns, 80),
        examples.join("\n")
    )
}

/// `text` broken into lines of at most `width` characters at spaces.
fn wrap(text: &str, width: usize) -> String {
    let mut out = String::new();
    let mut line = 0;
    for word in text.split(' ') {
        let n = word.chars().count();
        if line > 0 && line + 1 + n > width {
            out.push('\n');
            line = 0;
        } else if line > 0 {
            out.push(' ');
            line += 1;
        }
        out.push_str(word);
        line += n;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_breaks_at_spaces_within_the_width() {
        assert_eq!(wrap("aa bb cc", 5), "aa bb\ncc");
        assert_eq!(wrap("aaaaaa b", 3), "aaaaaa\nb");
        assert_eq!(wrap("one", 80), "one");
    }
}
