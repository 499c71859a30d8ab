//! The drawing machinery on plotters, apart from what any one plot kind
//! reads: [`xy`] panels (lines, markers, error bars, histogram steps, log
//! or linear axes, legends) and [`heat`] maps (binned cells, a log colour
//! scale and its bar). Both are [`Figure`](crate::figure::Figure)s.
//! [`limits`] says what a figure can show: every number and every axis
//! range passes it before plotters sees it.

pub mod heat;
pub mod limits;
pub mod xy;
