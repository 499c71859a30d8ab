//! One file per subcommand: its options (the fits share [`FitArgs`]), its
//! usage text and worked examples, and `run`, which hands the options to
//! the library.

/// What every fit subcommand's help ends with (a literal, for `concat!`).
macro_rules! output_and_exit {
    () => {
        "\
Output: one input → a JSON result (schema chain-fit/2: parameters with
their standard error, its kind and the classical s²(JᵀJ)⁻¹ one, R²,
residual std, points, range, solver status, provenance); several inputs,
--group-by or --sweep → a Parquet table, one row per fit (docs/fit.md).
`-` is stdin/stdout. An input with a `member` column is fitted through the
members' mean; its stderr is the jackknife over the members
(stderr_kind members-jackknife; docs/fit.md, Ensembles).

Exit status: 0 converged; 1 bad input or failed fit (one line on stderr);
2 bad command line; 3 a fit did not converge (result still written)."
    };
}

pub mod collect;
pub mod erfc;
pub mod kappa_tail;
pub mod line;
pub mod maxwell;
pub mod powerlaw;
pub mod quadratic;

use chain_fit::models::ModelChoice;
use chain_fit::{Done, FitJob};

/// A number > 0 and finite, for options such as a mass (clap's parser:
/// `nan`, `inf`, 0 and negatives are a bad command line, exit 2).
pub fn positive(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(x) if x > 0.0 && x.is_finite() => Ok(x),
        _ => Err(format!(
            "expected a number > 0, got `{}`",
            chain_io::clip(text)
        )),
    }
}

/// The options every fit has.
#[derive(Debug, clap::Args)]
pub struct FitArgs {
    /// Input Parquet table(s); `-` is standard input. More than one makes a
    /// sweep (one row per fit).
    #[arg(required = true, value_name = "IN")]
    pub inputs: Vec<String>,
    /// Output: JSON for one fit, Parquet for a sweep; `-` is standard output.
    #[arg(short = 'o', long = "output", default_value = "-", value_name = "OUT")]
    pub output: String,
    /// The x column.
    #[arg(long = "x", value_name = "COL")]
    pub x: Option<String>,
    /// The y column.
    #[arg(long = "y", value_name = "COL")]
    pub y: Option<String>,
    /// Fit only points with LO ≤ x ≤ HI (x units; `LO:` and `:HI` are open).
    #[arg(long, value_name = "LO:HI", allow_hyphen_values = true)]
    pub range: Option<String>,
    /// Keep only rows where COL equals VALUE (repeatable; all must hold).
    #[arg(long = "where", value_name = "COL=VALUE")]
    pub conditions: Vec<String>,
    /// Fit one point per window of this width (x units): the window's
    /// maximum y at its centre (the running envelope).
    #[arg(long, value_name = "WIDTH", allow_hyphen_values = true)]
    pub envelope: Option<f64>,
    /// Fit each distinct value of COL separately (output: a sweep table).
    #[arg(long, value_name = "COL")]
    pub group_by: Option<String>,
    /// Write a sweep table even for a single fit.
    #[arg(long)]
    pub sweep: bool,
    /// Also write the fitted points (x, y, fitted in the input's units, and
    /// the fit-space residual) to this Parquet file, for plotting (one fit only).
    #[arg(long, value_name = "FILE")]
    pub curve: Option<String>,
    /// Most solver iterations per start.
    #[arg(long, default_value_t = 500, value_name = "N")]
    pub max_iters: u64,
    /// A weighted fit: COL holds the standard error of each y (e.g. `err`
    /// of a `chain-fit collect` table).
    #[arg(long, value_name = "COL")]
    pub err: Option<String>,
}

impl FitArgs {
    /// Fits `model` as these options say.
    pub fn run(self, model: ModelChoice) -> chain_fit::Result<Done> {
        let outputs = std::iter::once(&self.output).chain(self.curve.as_ref());
        chain_io::guard::check(&self.inputs, outputs)?;
        FitJob {
            model,
            inputs: self.inputs,
            output: self.output,
            x: self.x,
            y: self.y,
            range: self.range,
            conditions: self.conditions,
            envelope: self.envelope,
            group_by: self.group_by,
            sweep: self.sweep,
            curve: self.curve,
            max_iters: self.max_iters,
            err: self.err,
        }
        .run()
    }
}
