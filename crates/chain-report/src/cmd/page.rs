//! `chain-report page`: the report page.

use std::path::PathBuf;

use chain_report::Result;
use chain_report::page::{DEFAULT_TITLE, PageOptions, discover, write_page};

/// The report page: every figure and a table of fitted values beside
/// what the paper states.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Searches --figures (recursively) for the STEM.json sidecars chain-report writes, copies STEM.png and \
STEM.svg beside the page, and --fits for chain-fit results. With --values (data/paper-values.json) \
the page shows each statement of the paper beside the value measured here and whether it agrees. \
One HTML file, inline CSS, no scripts, nothing fetched; images first, the page last, all atomically.

Examples:
  chain-analyze vmax traj.parquet -o vmax.parquet
  chain-report series vmax.parquet \\
      --title \"Fig. 3: speed of the fastest grain\" -o fig3
  chain-fit erfc vmax.parquet -o erfc.json
  chain-report page --figures . --fits . -o index.html --expect fig3")]
pub struct Args {
    /// Folder searched (recursively) for figures: STEM.png with its STEM.json.
    #[arg(long)]
    pub figures: PathBuf,
    /// The paper's values (data/paper-values.json); without it the page has no such table.
    #[arg(long)]
    pub values: Option<PathBuf>,
    /// Folder searched (recursively) for chain-fit results, and the base of
    /// the `measured.file` paths in the values file.
    #[arg(long)]
    pub fits: PathBuf,
    /// Output page; the images are copied beside it.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Title of the page.
    #[arg(long, default_value = DEFAULT_TITLE)]
    pub title: String,
    /// Figure stems that must be present (comma separated, e.g. fig1,fig2): an error otherwise.
    #[arg(long, value_delimiter = ',')]
    pub expect: Vec<String>,
}

pub fn run(a: Args) -> Result<()> {
    // The page must not replace a file it reads: the values, a figure
    // (image or record) or a fit result.
    let mut inputs: Vec<PathBuf> = a.values.iter().cloned().collect();
    if a.figures.is_dir() {
        for f in discover::find_figures(&a.figures, None)? {
            inputs.push(f.png.with_extension("json"));
            inputs.extend(f.svg);
            inputs.push(f.png);
        }
    }
    if a.fits.is_dir() {
        inputs.extend(discover::find_fits(&a.fits)?.into_iter().map(|f| f.path));
    }
    chain_io::guard::check(&inputs, [&a.output])?;
    write_page(&PageOptions {
        figures: a.figures,
        values: a.values,
        fits: a.fits,
        output: a.output,
        title: a.title,
        expect: a.expect,
    })
}
