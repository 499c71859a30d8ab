//! `kappa`: the running fluctuation κ(t) of several systems in one panel
//! (Fig. 5a: fluctuation tables), log–log; `--y-col sigma_k` draws the
//! per-window σ_K instead.

use chain_io::tables::fluctuation;

use crate::draw::xy::Mark;
use crate::plot::Scale;
use crate::plot::lines::LineKind;

/// κ(t) of the fluctuation tables.
#[derive(Debug, Clone, Copy, Default)]
pub struct Kappa;

impl LineKind for Kappa {
    const NAME: &'static str = "kappa";
    const COLUMNS: (&'static str, &'static str) =
        (fluctuation::col::t_end_us, fluctuation::col::kappa);
    const SCALES: (Scale, Scale) = (Scale::Log, Scale::Log);
    const MARK: Mark = Mark::Line;
    const THIN: bool = true;
}
