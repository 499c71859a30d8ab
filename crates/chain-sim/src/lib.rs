//! `chain-sim`: one-dimensional chains of Hertzian spheres between walls,
//! without dissipation, integrated with velocity Verlet (Sec. II of
//! Przedborski, Harroun & Sen, PRE 91, 042207).
//!
//! * [`materials`]: Table I (`data/materials.csv`).
//! * [`config`]: the JSON run description.
//! * [`chain`]: grains, contacts (D and a, walls included), time step.
//! * [`integrator`]: the schemes behind one trait; velocity Verlet first.
//! * [`run`]: the driver, sampling to a Parquet trajectory (`chain-io`).
//! * [`presets`]: the paper's systems, generated from the study's constants.
//!
//! The contact law itself (overlap, potential, force, Eq. (2), reduced
//! masses, the two-body collision) is `chain_physics`'s; this crate calls it.
//!
//! # Example
//!
//! One steel grain (R = 6 mm) kicked between two steel walls presses into
//! the right wall as deep as the two-body Hertz result says:
//!
//! ```
//! use chain_physics::hertz;
//! use chain_sim::{RunConfig, Simulation};
//!
//! let config = RunConfig::from_json(r#"{
//!     "grains": [{"count": 1, "radius_mm": 6.0, "material": "stainless-steel"}],
//!     "walls": {"left": {"material": "stainless-steel"}, "right": {"material": "stainless-steel"}},
//!     "kicks": [{"grain": 1, "v_mm_per_us": 1e-4}],
//!     "t_end_us": 60.0,
//!     "sample_every_us": 0.5
//! }"#, "example")?;
//! let mut sim = Simulation::new(&config, "example")?;
//! let mut deepest = 0.0f64;
//! while sim.has_next() {
//!     sim.advance_to_next_sample("example")?;
//!     deepest = deepest.max(sim.state().x()[0]);
//! }
//! let mu = sim.chain.physics().reduced_mass(1); // the grain on the right wall
//! let a = sim.chain.contacts[1].a_mg_per_sqrt_mm_per_us2;
//! let delta_max = hertz::max_overlap(mu, a, 1e-4);
//! assert!((deepest / delta_max - 1.0).abs() < 1e-3);
//! assert!(sim.max_rel_energy_error() < 1e-6);
//! # Ok::<(), chain_sim::SimError>(())
//! ```

pub mod chain;
pub mod config;
pub mod error;
pub mod integrator;
pub mod materials;
pub mod numfmt;
pub mod plan;
pub mod presets;
pub mod run;

pub use chain::{AUTO_DT_DIVISOR, Chain, Plan};
pub use config::RunConfig;
pub use error::SimError;
pub use run::{RunOptions, RunOutcome, Simulation, run};

/// Command-line changes to a config, applied before it is checked.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    pub t_end_us: Option<f64>,
    pub sample_every_us: Option<f64>,
    /// A number, or `auto`.
    pub dt_us: Option<String>,
}

impl Overrides {
    fn describe(&self) -> Vec<String> {
        let mut out = Vec::new();
        if let Some(t) = self.t_end_us {
            out.push(format!("--t-end-us {t}"));
        }
        if let Some(s) = self.sample_every_us {
            out.push(format!("--sample-every-us {s}"));
        }
        if let Some(d) = &self.dt_us {
            out.push(format!("--dt-us {d}"));
        }
        out
    }
}

/// A config read from a file, stdin (`-`) or a preset (`preset:NAME`).
#[derive(Debug, Clone)]
pub struct LoadedConfig {
    pub config: RunConfig,
    /// The JSON as given (with any command-line overrides applied).
    pub as_given: serde_json::Value,
    /// Where it came from, for messages and metadata.
    pub source: String,
}

/// Reads a run description. `arg` is a path, `-`, or `preset:NAME`.
pub fn load_config(arg: &str, overrides: &Overrides) -> Result<LoadedConfig, SimError> {
    let (text, source) = if let Some(name) = arg.strip_prefix("preset:") {
        let preset = presets::get(name).ok_or_else(|| SimError::Config {
            path: arg.into(),
            field: String::new(),
            problem: format!("no such preset; known: {}", presets::names().join(", ")),
        })?;
        (preset.json(), arg.to_owned())
    } else if arg == "-" {
        let mut text = String::new();
        std::io::Read::read_to_string(&mut std::io::stdin(), &mut text).map_err(|e| {
            SimError::Config {
                path: "-".into(),
                field: String::new(),
                problem: format!("cannot read the run description from stdin: {e}"),
            }
        })?;
        (text, "-".to_owned())
    } else {
        let text = std::fs::read_to_string(arg).map_err(|e| SimError::Config {
            path: arg.into(),
            field: String::new(),
            problem: format!("cannot read the run description: {e}"),
        })?;
        (text, arg.to_owned())
    };
    // Parse once as typed config for precise messages (line, field path).
    let config = RunConfig::from_json(&text, &source)?;
    let mut as_given: serde_json::Value =
        serde_json::from_str(&text).expect("valid JSON parsed above");
    let changes = overrides.describe();
    if changes.is_empty() {
        return Ok(LoadedConfig {
            config,
            as_given,
            source,
        });
    }
    let obj = as_given.as_object_mut().expect("a config is a JSON object");
    if let Some(t) = overrides.t_end_us {
        obj.insert("t_end_us".into(), serde_json::json!(t));
    }
    if let Some(s) = overrides.sample_every_us {
        obj.insert("sample_every_us".into(), serde_json::json!(s));
    }
    if let Some(d) = &overrides.dt_us {
        let value = if d == "auto" {
            serde_json::json!("auto")
        } else {
            match d.parse::<f64>() {
                Ok(x) if x.is_finite() => serde_json::json!(x),
                _ => {
                    return Err(SimError::Usage(format!(
                        "--dt-us: expected a number of µs or `auto`, got `{d}`"
                    )));
                }
            }
        };
        obj.insert("dt_us".into(), value);
    }
    let source = format!("{source} (with {})", changes.join(" "));
    let config = RunConfig::from_json(&as_given.to_string(), &source)?;
    Ok(LoadedConfig {
        config,
        as_given,
        source,
    })
}
