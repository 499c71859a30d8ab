//! `chain-report heatmap`: space–time heatmaps of ke-density tables.

use chain_io::tables::ke_density;
use chain_report::Result;
use chain_report::TimeUnit;
use chain_report::draw::heat::ColorMapName;
use chain_report::plot::heatmap::{Agg, HeatColumns, HeatmapPlot};
use chain_report::plot::{self};

use super::FigArgs;

/// Space–time heatmap of kinetic-energy density, log colour scale
/// (Figs. 1, 2, 9). One panel per input (a ke-density table).
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Each table is one panel: time across, grain up, log10 of the value in colour. All panels share one \
colour scale and one colour bar: by default --decades below the largest value, rounded up to a power \
of ten; values ≤ 0 get the lowest colour. A time bin holding several samples shows their maximum \
(--agg max keeps the solitary-wave tracks visible). `label:TITLE` before a table titles its panel. \
Each table is streamed twice (ranges, then bins), so it must be a file, not `-`.

Examples:
  chain-analyze ke-density traj.parquet -o ke.parquet
  chain-report heatmap ke.parquet --label-from dw -o fig1
  chain-report heatmap ke.parquet --t-max-us 5000 --time-unit us \\
      --colormap jet --vmin 1e-5 -o early
  chain-analyze ke-density toy39.parquet --normalize kick -o ke-toy.parquet
  chain-report heatmap label:\"3 soft grains, N = 39\" ke-toy.parquet \\
      --colorbar-label \"kinetic energy / E_kick\" --title \"Fig. 9\" -o fig9")]
pub struct Args {
    #[command(flatten)]
    pub fig: FigArgs,
    /// ke-density tables, one panel each; `label:TEXT` before a file titles its panel.
    #[arg(required = true, value_name = "ITEMS")]
    pub items: Vec<String>,
    /// Time column.
    #[arg(long, default_value = ke_density::col::t_us)]
    pub t_col: String,
    /// Grain column (1-based index).
    #[arg(long, default_value = ke_density::col::grain)]
    pub grain_col: String,
    /// Value column (coloured on a log scale).
    #[arg(long, default_value = ke_density::col::ke_norm)]
    pub value_col: String,
    /// Time bins per panel (at most one per sample).
    #[arg(long, default_value_t = 600)]
    pub bins: usize,
    /// What a bin holding several samples shows.
    #[arg(long, value_enum, default_value_t = Agg::Max)]
    pub agg: Agg,
    /// Of a per-member table (`member` column), draw member M: required
    /// there (one heatmap shows one run).
    #[arg(long, value_name = "M")]
    pub member: Option<u32>,
    /// Unit of the time axis.
    #[arg(long, value_enum, default_value_t = TimeUnit::Ms)]
    pub time_unit: TimeUnit,
    /// Start of the time axis in µs: one value, or one per panel (comma separated).
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "US",
        allow_hyphen_values = true
    )]
    pub t_min_us: Vec<f64>,
    /// End of the time axis in µs: one value, or one per panel.
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "US",
        allow_hyphen_values = true
    )]
    pub t_max_us: Vec<f64>,
    /// Value at the bottom of the colour scale (default: --decades below the top).
    #[arg(long, allow_hyphen_values = true)]
    pub vmin: Option<f64>,
    /// Value at the top of the colour scale (default: the largest value, rounded up to a power of ten).
    #[arg(long, allow_hyphen_values = true)]
    pub vmax: Option<f64>,
    /// Decades shown when --vmin is not given.
    #[arg(long, default_value_t = 6.0, allow_hyphen_values = true)]
    pub decades: f64,
    /// Colour map, dark (low) to light (high).
    #[arg(long, value_enum, default_value_t = ColorMapName::Viridis)]
    pub colormap: ColorMapName,
    /// Label of the colour bar.
    #[arg(long, default_value = "kinetic energy / E")]
    pub colorbar_label: String,
    /// Label of the grain axis.
    #[arg(long, default_value = "grain")]
    pub grain_label: String,
}

pub fn run(a: Args) -> Result<()> {
    super::guard(&a.items, &a.fig.output)?;
    let plot = HeatmapPlot {
        columns: HeatColumns {
            t: a.t_col,
            grain: a.grain_col,
            value: a.value_col,
        },
        bins: a.bins,
        agg: a.agg,
        member: a.member,
        time_unit: a.time_unit,
        t_min_us: a.t_min_us,
        t_max_us: a.t_max_us,
        vmin: a.vmin,
        vmax: a.vmax,
        decades: a.decades,
        colormap: a.colormap,
        colorbar_label: a.colorbar_label,
        grain_label: a.grain_label,
    };
    plot::write(&plot, &a.items, &a.fig.options()).map(|_| ())
}
