//! Figures (PNG and SVG) and the report page of the chain toolkit.
//!
//! * [`plot`]: the plot kinds, one file each behind the [`plot::Plot`]
//!   trait (what a kind reads from its inputs, how it lays them out):
//!   heatmap, series, kappa, spectrum, hist, scatter, means;
//! * [`items`]: the ITEMS of the x–y kinds (files and `panel:`, `series:`,
//!   `fit:` … tokens);
//! * `source` (private): an input opened by path and the label it shows
//!   ([`LabelFrom`]; what it says about itself is `chain_io::pick::Source`);
//! * [`draw`]: the drawing machinery: [`draw::xy`] panels and
//!   [`draw::heat`] maps; `style` and `font` (private) their look;
//! * [`figure`]: a figure on disk: PNG + SVG + provenance sidecar, written
//!   atomically;
//! * [`page`]: the self-contained HTML report (discover, measure, render,
//!   and what it may publish);
//! * [`sha256_hex`]: the image hashes of the sidecars.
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

#![warn(missing_docs)]

// pub: the drawing API (`draw::xy`, `draw::heat`, `draw::limits`) for
// figures built in code, as the example above does.
pub mod draw;
mod error;
// pub: the `Figure` trait and the sidecar's records (`Provenance`,
// `InputRecord`, `Written`) that plot kinds and their callers name.
pub mod figure;
mod font;
// pub: the ITEMS grammar's types (`PanelItems`, `Entry`, `Theory`) that the
// binary parses and plot options hold.
pub mod items;
// pub: the page's stages (`discover`, `measure`, `render`, `publish`) are
// each used and tested on their own.
pub mod page;
// pub: one module per plot kind (`plot::series::Series`, …), the namespace
// the binary and the tests name them by.
pub mod plot;
mod sha256;
mod source;
mod style;

pub use error::{Error, Result, one_line};
pub use sha256::sha256_hex;
pub use source::{LabelFrom, MAX_JSON_BYTES};
pub use style::TimeUnit;
