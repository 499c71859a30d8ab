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

/// The names of the models, in the order of [`ModelKind`].
pub const NAMES: &[&str] = &["erfc", "powerlaw", "line", "quadratic", "maxwell"];

/// The model that wrote a result, from its name, columns and settings
/// (`None` for an unknown name). The settings are those the model records
/// (`Model::settings`); a missing setting takes the command line's default.
pub fn rebuild(
    name: &str,
    x_column: &str,
    y_column: &str,
    settings: &serde_json::Value,
) -> Option<Box<dyn crate::Model>> {
    let space = || match settings.get("space").and_then(|s| s.as_str()) {
        Some("linear") => Space::Linear,
        _ => Space::Log,
    };
    Some(match name {
        "erfc" => Box::new(Erfc::new(x_column, y_column)),
        "powerlaw" => Box::new(PowerLaw::new(x_column, y_column, space())),
        "line" => Box::new(Line::new(x_column, y_column)),
        "quadratic" => Box::new(Quadratic { space: space() }),
        "maxwell" => {
            let zero_mean = settings
                .get("zero_mean")
                .and_then(|z| z.as_bool())
                .unwrap_or(false);
            let mut m = Maxwell::new(x_column, y_column, zero_mean);
            m.mass_mg = settings.get("mass_mg").and_then(|v| v.as_f64());
            m.grains = settings
                .get("grains")
                .and_then(|v| v.as_u64())
                .map(|g| g as u32);
            m.mean_kinetic = settings
                .get("mean_kinetic_mg_mm2_per_us2")
                .and_then(|v| v.as_f64());
            Box::new(m)
        }
        _ => return None,
    })
}
