//! `chain-sim`: one-dimensional chains of spheres between walls, with
//! Hertz (or power-law) contacts, optionally damped, driven, under gravity
//! or a static load, integrated with velocity Verlet (Sec. II of
//! Przedborski, Harroun & Sen, PRE 91, 042207).
//!
//! At the root, what a run needs:
//!
//! * [`RunConfig`]: the JSON run description, read by [`load_config`]
//!   (a file, `-` or `preset:NAME`) with the command line's [`Overrides`].
//! * [`Chain`]: grains, contacts (D and a, walls included); [`Plan`]: the
//!   time step and the samples.
//! * [`Simulation`]: one or more members integrated sample by sample.
//! * [`run()`], [`resume`], [`continue_run`]: the driver, sampling to a
//!   Parquet trajectory (`chain-io`), from a checkpoint, or on past a
//!   finished run's end; [`run_analyzed`]: no trajectory, every frame handed
//!   to a [`FrameSink`] in the process (`chain-sim run --analyze`).
//! * [`SimError`]: every error, as one line.
//!
//! and, as namespaces:
//!
//! * [`materials`]: Table I (`data/materials.csv`).
//! * [`presets`]: the paper's systems, generated from the study's constants.
//! * [`engine`]: what advances the members, and its kernels;
//!   [`integrator`]: the scheme (velocity Verlet) and the chain's state.
//! * [`checkpoint`]: a run's checkpoint folder; [`cost`]: what a run costs;
//!   [`plan`]: sweeps; [`pointer`](mod@pointer): `--set POINTER=VALUE`;
//!   [`schema`]: the run description's JSON Schema; [`thermal`]: a thermal
//!   initial state.
//!
//! The modules behind the items at the root (`config`, `chain`,
//! `simulation`, `run`, `continuation`, `steel_clock`, `error`, and the
//! parts of a config: `segments`, `chain_table`, `profiles`,
//! `contact_laws`, `loads`, `initial_state`, `ensemble`) are private, each
//! with a module doc of its own; the public modules are those whose names
//! read better as namespaces (each says why where it is declared).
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

#![warn(missing_docs)]

mod chain;
mod chain_table;
// pub: a run's checkpoint folder and its files (`checkpoint::open`,
// `checkpoint::load`, `checkpoint::Header`, `checkpoint::LOCK`): names
// that say what they are only beside `checkpoint`.
pub mod checkpoint;
mod config;
mod contact_laws;
mod continuation;
// pub: what a run costs (`cost::Cost`, `cost::slots`, `cost::bytes`,
// `cost::refuse_past_memory`): generic names that read as a run's cost
// only beside `cost`.
pub mod cost;
// pub: the engines and their kernels (`engine::select`,
// `engine::kernel::KernelRequest`, `engine::cpu::Cpu::this`): a kernel, a
// CPU and a selection are the engine's.
pub mod engine;
mod ensemble;
mod error;
mod initial_state;
// pub: the schemes and their state (`integrator::VelocityVerlet`,
// `integrator::ensemble::EnsembleState`), which the benchmarks and the
// kernel tests drive without a simulation around them.
pub mod integrator;
mod loads;
// pub: Table I (`materials::table`, `materials::lookup`,
// `materials::MATERIALS_CSV`): a table and a lookup are the materials'.
pub mod materials;
pub use chain_io::numfmt;
// pub: sweeps (`plan::parse`, `plan::load`, `plan::parts`,
// `plan::report`, `plan::makefile`): each names a step of a plan.
pub mod plan;
// pub: JSON pointers into a run description (`pointer::split`,
// `pointer::set`): `split` and `set` alone would not say into what.
pub mod pointer;
// pub: the paper's systems (`presets::get`, `presets::all`,
// `presets::generate::KICK_MM_PER_US`): a preset's lookup and constants.
pub mod presets;
mod profiles;
mod run;
mod sample_writer;
// pub: the JSON Schema of the run description (`schema::run_description`).
pub mod schema;
mod segments;
mod simulation;
mod steel_clock;
// pub: a thermal initial state (`thermal::velocities`,
// `thermal::displacements`, `thermal::ThermalSpec`): the draws read as
// thermal only beside `thermal`.
pub mod thermal;

pub use chain::{AUTO_DT_DIVISOR, Chain, Plan};
pub use config::{RunConfig, TimeStep};
pub use continuation::continue_run;
pub use error::SimError;
pub use profiles::taper_radius;
pub use run::{
    DEFAULT_ENERGY_TOLERANCE, FrameSink, RunOptions, RunOutcome, resume, run, run_analyzed,
};
pub use segments::grain_total;
pub use simulation::{Simulation, SimulationOptions};
pub use steel_clock::on_steel_clock;

/// Command-line changes to a config, applied before it is checked.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    /// `t_end_us`, µs.
    pub t_end_us: Option<f64>,
    /// `sample_every_us`, µs.
    pub sample_every_us: Option<f64>,
    /// A number, or `auto`.
    pub dt_us: Option<String>,
    /// `ensemble.members` (adds an ensemble to a config without one).
    pub members: Option<i64>,
    /// `ensemble.seed`.
    pub seed: Option<u64>,
    /// `ensemble.perturbation`.
    pub perturbation: Option<f64>,
    /// `--set POINTER=VALUE`, in order, before the flags above
    /// ([`pointer`](mod@pointer)): (pointer, value as typed).
    pub set: Vec<(String, String)>,
}

impl Overrides {
    /// The overrides as a user typed them; numbers in Rust's shortest
    /// round-trip form (`{:?}`: 5e-324, not 324 digits of `{}`).
    fn describe(&self) -> Vec<String> {
        let mut out: Vec<String> = self
            .set
            .iter()
            .map(|(p, v)| format!("--set {p}={}", chain_io::clip(v)))
            .collect();
        if let Some(t) = self.t_end_us {
            out.push(format!("--t-end-us {t:?}"));
        }
        if let Some(s) = self.sample_every_us {
            out.push(format!("--sample-every-us {s:?}"));
        }
        if let Some(d) = &self.dt_us {
            out.push(format!("--dt-us {}", chain_io::clip(d)));
        }
        if let Some(k) = self.members {
            out.push(format!("--members {k}"));
        }
        if let Some(s) = self.seed {
            out.push(format!("--seed {s}"));
        }
        if let Some(e) = self.perturbation {
            out.push(format!("--perturbation {e:?}"));
        }
        out
    }
}

/// A config read from a file, stdin (`-`) or a preset (`preset:NAME`).
#[derive(Debug, Clone)]
pub struct LoadedConfig {
    /// The parsed description, overrides applied.
    pub config: RunConfig,
    /// The JSON as given (with any command-line overrides applied).
    pub as_given: serde_json::Value,
    /// Where it came from, for messages and metadata.
    pub source: String,
}

/// Reads a run description. `arg` is a path, `-`, or `preset:NAME`.
pub fn load_config(arg: &str, overrides: &Overrides) -> Result<LoadedConfig, SimError> {
    let (text, source) = read_text(arg)?;
    // The typed parse gives precise messages (line, field path) and checks
    // that the text is one JSON object.
    let config = RunConfig::from_json(&text, &source)?;
    let changes = overrides.describe();
    let mut as_given: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| SimError::Config {
            path: source.clone(),
            field: String::new(),
            problem: format!("malformed JSON: {e}"),
        })?;
    if changes.is_empty() {
        return Ok(LoadedConfig {
            config,
            as_given,
            source,
        });
    }
    apply_overrides(&mut as_given, overrides, &source)?;
    let source = format!("{source} (with {})", changes.join(" "));
    let config = RunConfig::from_json(&as_given.to_string(), &source)?;
    Ok(LoadedConfig {
        config,
        as_given,
        source,
    })
}

/// The text of a run description and the name it goes by: a preset's, a
/// file's (at most `config::parse::CONFIG_LIMIT` bytes) or stdin's (`-`).
fn read_text(arg: &str) -> Result<(String, String), SimError> {
    Ok(if let Some(name) = arg.strip_prefix("preset:") {
        let preset = presets::get(name).ok_or_else(|| SimError::Config {
            path: arg.into(),
            field: String::new(),
            problem: format!(
                "no such preset; `chain-sim presets` lists the {}",
                presets::names().len()
            ),
        })?;
        (preset.json(), arg.to_owned())
    } else if arg == "-" {
        (
            config::read_limited(std::io::stdin().lock(), "-")?,
            "-".to_owned(),
        )
    } else {
        let file = config::open_config_file(std::path::Path::new(arg), arg)?;
        (config::read_limited(file, arg)?, arg.to_owned())
    })
}

/// The command line's overrides applied to the description `as_given`
/// (from `source`): pointers first, then the times, the step and the
/// ensemble.
fn apply_overrides(
    as_given: &mut serde_json::Value,
    overrides: &Overrides,
    source: &str,
) -> Result<(), SimError> {
    for (p, v) in &overrides.set {
        pointer::set(as_given, p, pointer::value(v)).map_err(|problem| SimError::Config {
            path: source.to_owned(),
            field: p.clone(),
            problem,
        })?;
    }
    let Some(obj) = as_given.as_object_mut() else {
        return Err(SimError::Config {
            path: source.to_owned(),
            field: String::new(),
            problem: "expected a JSON object".into(),
        });
    };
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
                        "--dt-us: expected a number of µs or `auto`, got `{}`",
                        chain_io::clip(d)
                    )));
                }
            }
        };
        obj.insert("dt_us".into(), value);
    }
    if overrides.members.is_some() || overrides.seed.is_some() || overrides.perturbation.is_some() {
        let ensemble = obj
            .entry("ensemble")
            .or_insert_with(|| serde_json::json!({}));
        let Some(e) = ensemble.as_object_mut() else {
            return Err(SimError::Config {
                path: source.to_owned(),
                field: "ensemble".into(),
                problem: "expected an object {\"members\": K, …}".into(),
            });
        };
        if let Some(k) = overrides.members {
            e.insert("members".into(), serde_json::json!(k));
        }
        if let Some(s) = overrides.seed {
            e.insert("seed".into(), serde_json::json!(s));
        }
        if let Some(p) = overrides.perturbation {
            e.insert("perturbation".into(), serde_json::json!(p));
        }
        if !e.contains_key("members") {
            return Err(SimError::Usage(
                "--seed and --perturbation set up an ensemble: give --members K too".into(),
            ));
        }
    }
    Ok(())
}
