//! One module per model. [`ModelKind`] is the name on the command line.

pub mod erfc;
pub mod line;
pub mod maxwell;
pub mod powerlaw;
pub mod quadratic;

pub use erfc::Erfc;
pub use line::Line;
pub use maxwell::Maxwell;
pub use powerlaw::{PowerLaw, Space};
pub use quadratic::Quadratic;

/// The models `chain-fit` knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelKind {
    /// |v_max|(t) = v_a·erfc((t − τ*)/σ) + v_b, Eq. (4) (Figs. 3, 4)
    Erfc,
    /// y = a·x^b, fitted in log10–log10 by default (Figs. 4c, d; 5b, d)
    Powerlaw,
    /// y = intercept + slope·x (impulse slope, Fig. 7b, d)
    Line,
    /// log10 y = c0 + c1 log10 x + c2 (log10 x)² (Fig. 8, soft walls)
    Quadratic,
    /// Gaussian velocity distribution → k_BT (Fig. 6)
    Maxwell,
}

impl ModelKind {
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Erfc => "erfc",
            ModelKind::Powerlaw => "powerlaw",
            ModelKind::Line => "line",
            ModelKind::Quadratic => "quadratic",
            ModelKind::Maxwell => "maxwell",
        }
    }

    /// Default (x, y) columns: the names `chain-analyze` writes
    /// (docs/analyses.md); `None` where there is no natural default.
    pub fn default_columns(self) -> (Option<&'static str>, Option<&'static str>) {
        match self {
            ModelKind::Erfc => (Some("t_us"), Some("vmax_mm_per_us")),
            ModelKind::Powerlaw => (Some("t_end_us"), Some("kappa")),
            ModelKind::Line => (Some("t_us"), Some("impulse_left_mg_mm_per_us")),
            ModelKind::Quadratic => (None, None),
            ModelKind::Maxwell => (Some("v_mid_mm_per_us"), Some("density_per_mm_per_us")),
        }
    }
}
