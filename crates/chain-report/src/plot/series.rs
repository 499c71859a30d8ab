//! `series`: time series, one curve per table (Fig. 3: |v_max|(t) of the
//! vmax tables), on linear axes, thinned to `--max-points` per curve.

use chain_io::tables::vmax;

use crate::draw::xy::Mark;
use crate::plot::Scale;
use crate::plot::lines::LineKind;

/// Time series of the vmax tables.
#[derive(Debug, Clone, Copy, Default)]
pub struct Series;

impl LineKind for Series {
    const NAME: &'static str = "series";
    const COLUMNS: (&'static str, &'static str) = (vmax::col::t_us, vmax::col::vmax_mm_per_us);
    const SCALES: (Scale, Scale) = (Scale::Lin, Scale::Lin);
    const MARK: Mark = Mark::Line;
    const THIN: bool = true;
    const MEAN_BY_DEFAULT: bool = true;
}
