//! Model fits of the chain toolkit, with argmin.
//!
//! The study's fits (paper.md): Eq. (4), the erfc relaxation of |v_max|
//! (Figs. 3, 4); power laws (Figs. 4c, d and 5b, d); straight lines (the
//! impulse slope, Fig. 7); a quadratic in log–log space (Fig. 8); and a
//! Maxwell–Boltzmann fit of a velocity histogram (Fig. 6). One module per
//! model in [`models`], each a [`Model`]; [`fit()`] does the rest: range
//! selection, the optional windowed envelope, the input checks (finite,
//! enough points, not constant, positive for logs), least squares with
//! argmin (the private `solver`, set by [`SolverOptions`]), and the
//! statistics: standard errors from cov = s²(JᵀJ)⁻¹ at the optimum, R²,
//! residual standard deviation. Results are [`FitResult`]s (JSON,
//! `chain-fit/2`, its parts in [`result`]); [`sweep`] writes one Parquet
//! row per fit for fits of fits, and [`fit_members`] fits an ensemble's
//! mean with jackknife errors over its [`Members`].
//!
//! What the binary runs lives here too: [`FitJob`] fits a model over input
//! tables ([`Table`]: columns, `--where` [`Condition`]s, `--group-by`, the
//! typed `chain.run`) to a JSON result or a sweep table; [`collect`] makes
//! the x–y table of a fit across runs from one value per input.
//! [`FitResult::eval`] and [`FitResult::curve`] evaluate a result's fitted
//! curve, so that a reader (chain-report) draws fits without a copy of any
//! model. The binary (`src/main.rs`,
//! `src/cmd/NAME.rs`) only parses the command line.
//!
//! # Example
//!
//! ```
//! use chain_fit::{Data, FitOptions, fit, models::Line};
//!
//! let x: Vec<f64> = (0..20).map(|i| i as f64).collect();
//! let y: Vec<f64> = x.iter().map(|x| 1.0 + 2.0 * x + if (*x as i32) % 2 == 0 { 0.1 } else { -0.1 }).collect();
//! let data = Data::new("example", x, y);
//! let r = fit(&Line::new("t_us", "y_mm"), &data, "t_us", "y_mm", &FitOptions::default())?;
//! assert!(r.solver.converged);
//! assert!((r.value("slope").unwrap() - 2.0).abs() < 3.0 * r.stderr("slope").unwrap());
//! # Ok::<(), chain_fit::Error>(())
//! ```

#![warn(missing_docs)]

// pub: the collect table's columns (`collect::col`, `collect::COLUMNS`) are
// a contract its tests check against docs/fit.md, beside `Collect` itself.
pub mod collect;
mod curve;
mod data;
mod ensemble;
mod error;
mod fit;
mod job;
mod model;
// pub: one module per model (`models::Line`, `models::erfc::erfc`), the
// namespace the binary, the tests and chain-report name models by.
pub mod models;
// pub: FitResult's parts (`result::ParamValue`, `result::Statistics`, …), the
// JSON schema `chain-fit/2` that readers walk field by field.
pub mod result;
mod solver;
mod special;
mod stats;
// pub: the sweep table's columns (`sweep::col`, `LEADING`, `RUN_COLUMNS`)
// are a contract its tests check against docs/fit.md.
pub mod sweep;
mod table;

pub use data::{Data, Range};
pub use ensemble::{Members, fit_members};
pub use error::{Error, Result};
pub use fit::{Curve, FitOptions, fit, fit_from, fit_starting, fit_with_curve};
pub use job::{Done, FitJob};
pub use model::{Derived, Model, ParamSpec, Start};
pub use result::{FitResult, StderrKind};
pub use solver::{ClosedForm, SolverOptions};
pub use table::{Condition, Table};
