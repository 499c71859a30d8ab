//! `scatter`: log–log points with error bars and fitted lines, one point
//! per input or per table row (Figs. 4, 5b–d, 6d, 8: σ and τ* of erfc fits
//! against ρD_w, κ(∞) against N, ⟨δ^{3/2}⟩ against ρD_w). Each series gets
//! its own colour and marker.

use crate::draw::xy::Mark;
use crate::plot::Scale;
use crate::plot::points::PointKind;

/// Markers on log–log axes.
#[derive(Debug, Clone, Copy, Default)]
pub struct Scatter;

impl PointKind for Scatter {
    const NAME: &'static str = "scatter";
    const SCALES: (Scale, Scale) = (Scale::Log, Scale::Log);
    const MARK: Mark = Mark::Points;
}
