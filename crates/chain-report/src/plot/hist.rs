//! `hist`: velocity histograms drawn as bars, with the fitted
//! Maxwell–Boltzmann curve of a `fit:` item over them (Fig. 6a, c:
//! velocities tables, chain-fit maxwell results). Every bar is drawn.

use chain_io::tables::velocities;

use crate::draw::xy::Mark;
use crate::plot::Scale;
use crate::plot::lines::LineKind;

/// Histograms of the velocities tables.
#[derive(Debug, Clone, Copy, Default)]
pub struct Hist;

impl LineKind for Hist {
    const NAME: &'static str = "hist";
    const COLUMNS: (&'static str, &'static str) = (
        velocities::col::v_mid_mm_per_us,
        velocities::col::density_per_mm_per_us,
    );
    const SCALES: (Scale, Scale) = (Scale::Lin, Scale::Lin);
    const MARK: Mark = Mark::Steps;
    const THIN: bool = false;
}
