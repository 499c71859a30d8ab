//! Figures (PNG and SVG) and the report page of the chain toolkit.
//!
//! * [`heatmap`]: space–time heatmaps of kinetic-energy density with a
//!   logarithmic colour scale and a colour bar (Figs. 1, 2, 9);
//! * [`xy`]: every other plot kind (time series, κ(t) curves, log–log
//!   scatter with error bars and fitted lines, histograms with a fitted
//!   Maxwell–Boltzmann curve, means against a parameter, spectra);
//! * [`data`]: reading Parquet tables and single values from metadata or
//!   fit-result JSON;
//! * [`render`]: PNG + SVG + provenance sidecar, written atomically;
//! * [`page`]: the self-contained HTML report;
//! * [`cli`]: the subcommands of the `chain-report` binary.
//!
//! `docs/report.md` in the repository is the user's guide.

pub mod cli;
pub mod data;
pub mod error;
pub mod fits;
pub mod font;
pub mod heatmap;
pub mod page;
pub mod render;
pub mod style;
pub mod xy;

pub use error::{Error, Result};
