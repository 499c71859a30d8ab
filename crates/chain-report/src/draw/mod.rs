//! The drawing machinery on plotters, apart from what any one plot kind
//! reads: [`xy`] panels (lines, markers, error bars, histogram steps, log
//! or linear axes, legends) and [`heat`] maps (binned cells, a log colour
//! scale and its bar). Both are [`Figure`](crate::figure::Figure)s.

pub mod heat;
pub mod xy;
