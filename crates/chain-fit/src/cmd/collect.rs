//! `chain-fit collect`: one point per input into an x–y table.

use chain_fit::collect::{Collect, DEFAULT_X, Point, parse_items};

/// One point per input (a table or a fit result) into an x–y table to fit
///
/// Each input gives one row: x, y and err from value specs evaluated on
/// its provenance, the `series:` label and the input's name. The table
/// (columns x, y, err, series, input; sorted by x) is what `chain-fit
/// powerlaw TABLE --x x --y y` and `chain-fit quadratic` fit, for the
/// fits across runs of Figs. 4, 5 and 8.
///
/// Value specs: `n` (N), `dw` (D_w of the right wall), `d` (D of the
/// grains), `rho-dw` (ρD_w: grain N's density × D_w of the right wall),
/// `rho-d` (ρD of the grains), `clock` (the clock factor), `run:/POINTER`
/// (into chain.run), `/POINTER` or `result:/POINTER` (into a table's
/// chain.analyze.result, or into a fit result: /parameters/sigma_us/value,
/// /parameters/sigma_us/stderr, /statistics/r_squared); `abs:SPEC` and
/// `neg:SPEC` take the absolute value or the negation.
#[derive(Debug, clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// Input files (Parquet tables, `.json` fit results), and tokens for
    /// the files after them: `series:LABEL`, `x:SPEC`, `y:SPEC`,
    /// `err:SPEC` (an item starting with `./` is always a file).
    #[arg(required = true, value_name = "ITEMS")]
    pub items: Vec<String>,
    /// Output Parquet table; `-` is standard output.
    #[arg(short = 'o', long = "output", default_value = "-", value_name = "OUT")]
    pub output: String,
    /// The x value of each input.
    #[arg(long, default_value = DEFAULT_X, value_name = "SPEC", allow_hyphen_values = true)]
    pub x: String,
    /// The y value of each input (or `y:SPEC` items).
    #[arg(long, value_name = "SPEC", allow_hyphen_values = true)]
    pub y: Option<String>,
    /// The error of y [default: none, the err column is 0].
    #[arg(long, value_name = "SPEC", allow_hyphen_values = true)]
    pub err: Option<String>,
}

const EXAMPLES: &str = "\
Examples:
  # sigma of Eq. (4) against rho*D_w of the walls (Fig. 4): one erfc fit
  # per run, one point per fit, then the power law through the points:
  chain-analyze vmax traj.parquet -o - | chain-fit erfc - -o erfc-dw19.json
  chain-sim run preset:steel-n38-dw-5 --t-end-us 20000 -o - \\
      | chain-analyze vmax - -o - | chain-fit erfc - -o erfc-dw5.json
  chain-sim run preset:steel-n38-dw-75 --t-end-us 20000 -o - \\
      | chain-analyze vmax - -o - | chain-fit erfc - -o erfc-dw75.json
  chain-fit collect --x rho-dw --y /parameters/sigma_us/value \\
      --err /parameters/sigma_us/stderr erfc-dw*.json -o sigma.parquet
  chain-fit powerlaw sigma.parquet --x x --y y -o sigma-vs-rhod.json

  # kappa at the end of two runs from their fluctuation tables, as two
  # series of one table:
  chain-analyze fluctuation traj.parquet -o fluct-dw19.parquet
  chain-analyze fluctuation toy39.parquet -o fluct-toy.parquet
  chain-fit collect --x n --y /kappa_final series:rubber-walls \\
      fluct-dw19.parquet series:toy fluct-toy.parquet -o kappa.parquet

Exit status: 0 written; 1 bad input (one line on stderr naming the file
and the spec); 2 bad command line.";

pub fn run(args: Args) -> chain_fit::Result<Vec<Point>> {
    let inputs: Vec<_> = parse_items(&args.items)?
        .into_iter()
        .map(|e| e.path)
        .collect();
    chain_io::guard::check(&inputs, [&args.output])?;
    Collect {
        items: args.items,
        x: args.x,
        y: args.y,
        err: args.err,
        output: args.output,
    }
    .run()
}
