//! `means`: means with error bars against a parameter, joined by a thin
//! line, one point per input (Figs. 6b, 7: contacts, impulse slopes and
//! kinetic energies against D_w), on a log x and a linear y axis.

use crate::draw::xy::Mark;
use crate::plot::Scale;
use crate::plot::points::PointKind;

/// Markers joined by a line, log x, linear y.
#[derive(Debug, Clone, Copy, Default)]
pub struct Means;

impl PointKind for Means {
    const NAME: &'static str = "means";
    const SCALES: (Scale, Scale) = (Scale::Log, Scale::Lin);
    const MARK: Mark = Mark::PointsLine;
}
