//! One module per model. [`ModelChoice`] is a model as a command line (or
//! a result's recorded settings) chooses it; it builds the [`Model`] for
//! each input.
//!
//! ```
//! use chain_fit::models::{ModelChoice, Space, rebuild};
//!
//! let choice = ModelChoice::PowerLaw { space: Space::Linear };
//! let model = choice.build("n", "kappa", None);
//! assert_eq!(model.fit_space(), "linear");
//! // A result records the settings; the same model comes back from them.
//! let again = rebuild("powerlaw", "n", "kappa", &model.settings()).unwrap();
//! assert_eq!(again.settings(), model.settings());
//! ```

pub mod erfc;
pub mod kappa_tail;
pub mod line;
pub mod maxwell;
pub mod powerlaw;
pub mod quadratic;

pub use erfc::Erfc;
pub use kappa_tail::KappaTail;
pub use line::Line;
pub use maxwell::{Maxwell, MaxwellOptions};
pub use powerlaw::{PowerLaw, Space};
pub use quadratic::Quadratic;

use crate::model::Model;
use crate::table::Table;

/// The names of the models, in the order of [`ModelChoice`].
pub const NAMES: &[&str] = &[
    "erfc",
    "powerlaw",
    "line",
    "quadratic",
    "maxwell",
    "kappa-tail",
];

/// A model with the options it was chosen with.
#[derive(Debug, Clone, PartialEq)]
pub enum ModelChoice {
    /// |v_max|(t) = v_a·erfc((t − τ*)/σ) + v_b, Eq. (4) (Figs. 3, 4)
    Erfc,
    /// y = a·x^b, fitted in log10–log10 by default (Figs. 4c, d; 5b, d)
    PowerLaw {
        /// Where the residuals are taken.
        space: Space,
    },
    /// y = intercept + slope·x (impulse slope, Fig. 7b, d)
    Line,
    /// log10 y = c0 + c1 log10 x + c2 (log10 x)² (Fig. 8, soft walls)
    Quadratic {
        /// Where the residuals are taken.
        space: Space,
    },
    /// Gaussian velocity distribution → k_BT (Fig. 6)
    Maxwell(MaxwellOptions),
    /// κ(t) = κ∞ + A·t^(−b) over the late part of the running κ (Fig. 5)
    KappaTail {
        /// Points with x below this fraction of the largest x are not
        /// fitted.
        late_fraction: f64,
    },
}

impl ModelChoice {
    /// The name on the command line and in results.
    pub fn name(&self) -> &'static str {
        match self {
            ModelChoice::Erfc => "erfc",
            ModelChoice::PowerLaw { .. } => "powerlaw",
            ModelChoice::Line => "line",
            ModelChoice::Quadratic { .. } => "quadratic",
            ModelChoice::Maxwell(_) => "maxwell",
            ModelChoice::KappaTail { .. } => "kappa-tail",
        }
    }

    /// Default (x, y) columns: those of the `chain-analyze` table the model
    /// is made for (`chain_io::tables`); `None` where there is no natural
    /// default.
    pub fn default_columns(&self) -> Option<(&'static str, &'static str)> {
        match self {
            ModelChoice::Erfc => Some(erfc::DEFAULT_COLUMNS),
            ModelChoice::PowerLaw { .. } => Some(powerlaw::DEFAULT_COLUMNS),
            ModelChoice::Line => Some(line::DEFAULT_COLUMNS),
            ModelChoice::Quadratic { .. } => None,
            ModelChoice::Maxwell(_) => Some(maxwell::DEFAULT_COLUMNS),
            ModelChoice::KappaTail { .. } => Some(kappa_tail::DEFAULT_COLUMNS),
        }
    }

    /// Checks the options the command line gave the model (a usage error
    /// names the option).
    pub fn check(&self) -> crate::Result<()> {
        match self {
            ModelChoice::Maxwell(options) => options.check(),
            _ => Ok(()),
        }
    }

    /// Columns read when present (maxwell's mass and mean kinetic energy).
    pub fn optional_columns(&self) -> &'static [&'static str] {
        match self {
            ModelChoice::Maxwell(_) => &maxwell::OPTIONAL_COLUMNS,
            _ => &[],
        }
    }

    /// The model for one input: maxwell fills what its options leave open
    /// from the input's columns and run record. With no input, the model
    /// as the options alone give it.
    pub fn build(&self, x_column: &str, y_column: &str, input: Option<&Table>) -> Box<dyn Model> {
        match self {
            ModelChoice::Erfc => Box::new(Erfc::new(x_column, y_column)),
            ModelChoice::PowerLaw { space } => Box::new(PowerLaw::new(x_column, y_column, *space)),
            ModelChoice::Line => Box::new(Line::new(x_column, y_column)),
            ModelChoice::Quadratic { space } => Box::new(Quadratic { space: *space }),
            ModelChoice::Maxwell(options) => Box::new(options.build(x_column, y_column, input)),
            ModelChoice::KappaTail { late_fraction } => Box::new(KappaTail {
                late_fraction: *late_fraction,
            }),
        }
    }

    /// The choice a result records: its model name and settings
    /// (`Model::settings`); a missing setting takes the command line's
    /// default. `None` for an unknown name.
    pub fn from_settings(name: &str, settings: &serde_json::Value) -> Option<ModelChoice> {
        let space = || match settings.get("space").and_then(|s| s.as_str()) {
            Some("linear") => Space::Linear,
            _ => Space::Log,
        };
        Some(match name {
            "erfc" => ModelChoice::Erfc,
            "powerlaw" => ModelChoice::PowerLaw { space: space() },
            "line" => ModelChoice::Line,
            "quadratic" => ModelChoice::Quadratic { space: space() },
            "maxwell" => ModelChoice::Maxwell(MaxwellOptions::from_settings(settings)),
            "kappa-tail" => ModelChoice::KappaTail {
                late_fraction: settings
                    .get("late_fraction")
                    .and_then(|v| v.as_f64())
                    .unwrap_or(kappa_tail::DEFAULT_LATE_FRACTION),
            },
            _ => return None,
        })
    }
}

/// The model that wrote a result, from its name, columns and settings
/// (`None` for an unknown name). The settings are those the model records
/// (`Model::settings`); a missing setting takes the command line's default.
pub fn rebuild(
    name: &str,
    x_column: &str,
    y_column: &str,
    settings: &serde_json::Value,
) -> Option<Box<dyn Model>> {
    ModelChoice::from_settings(name, settings).map(|c| c.build(x_column, y_column, None))
}
