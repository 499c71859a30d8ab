//! Figures (PNG and SVG) and the report page of the chain toolkit.
//!
//! * [`plot`]: the plot kinds, one file each behind the [`plot::Plot`]
//!   trait (what a kind reads from its inputs, how it lays them out):
//!   heatmap, series, kappa, spectrum, hist, scatter, means;
//! * [`items`]: the ITEMS of the x–y kinds (files and `panel:`, `series:`,
//!   `fit:` … tokens);
//! * [`source`]: an input opened by path and the label it shows (what it
//!   says about itself is `chain_io::pick::Source`);
//! * [`draw`]: the drawing machinery: [`draw::xy`] panels and
//!   [`draw::heat`] maps; [`style`] and [`font`] their look;
//! * [`figure`]: a figure on disk: PNG + SVG + provenance sidecar, written
//!   atomically;
//! * [`page`]: the self-contained HTML report (discover, measure, render,
//!   and what it may publish);
//! * [`sha256`]: the image hashes of the sidecars.
//!
//! Fitted curves and their legends come from chain-fit's library
//! ([`chain_fit::FitResult`]); values picked out of an input's provenance
//! from chain-io ([`chain_io::pick::ValueSpec`]). `docs/report.md` in the
//! repository is the user's guide.
//!
//! # Example
//!
//! Draw a one-panel log–log figure from points in memory:
//!
//! ```
//! use chain_report::draw::xy::{Mark, Panel, Series, XyFigure};
//! use chain_report::figure::{Provenance, write_figure};
//!
//! let dir = tempfile::tempdir()?;
//! let x: Vec<f64> = (1..=10).map(f64::from).collect();
//! let y: Vec<f64> = x.iter().map(|x| x.powf(-0.5)).collect();
//! let panel = Panel {
//!     x_label: "N".into(),
//!     y_label: "κ".into(),
//!     x_log: true,
//!     y_log: true,
//!     series: vec![Series::new(Some("κ ∝ N^-1/2".into()), x, y, Mark::Points)],
//!     ..Panel::default()
//! };
//! let fig = XyFigure::new(Some("example".into()), vec![panel], 1);
//! let written = write_figure(&fig, &dir.path().join("kappa"), &Provenance::new("scatter", None, None))?;
//! assert!(written.png.is_file() && written.svg.is_file() && written.json.is_file());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod draw;
pub mod error;
pub mod figure;
pub mod font;
pub mod items;
pub mod page;
pub mod plot;
pub mod sha256;
pub mod source;
pub mod style;

pub use error::{Error, Result};
