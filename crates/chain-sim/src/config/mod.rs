//! The run description (JSON): which grains, which walls, which kicks, how
//! long and how finely to sample. Unknown keys are errors, so a typo is
//! caught instead of silently ignored.
//!
//! ```json
//! {
//!   "name": "steel chain, rubber walls",
//!   "grains": [{"count": 38, "radius_mm": 6.0, "material": "stainless-steel"}],
//!   "walls": {"left": {"material": "rubber-hard"}, "right": {"d_w": 19.0}},
//!   "kicks": [{"grain": 1, "v_mm_per_us": 9.899e-5}],
//!   "dt_us": "auto",
//!   "t_end_us": 10000.0,
//!   "sample_every_us": 1.0
//! }
//! ```
//!
//! A periodic chain is written in O(period): an entry `{"repeat": R,
//! "grains": [segment, …]}` of `grains` stands for its segments written out
//! R times (`crate::segments`); `{"table": "beads.csv"}` stands for the
//! grains a CSV or Parquet table lists (`crate::chain_table`).
//!
//! A kick with `"at_us": t` acts at the sample time t instead of at 0
//! (`crate::simulation`: the velocity is added to the grain's there, and
//! the energy check adds the change of the total).
//!
//! Besides each field's own range, the kicks are checked together
//! (`crate::chain`): kicks on one grain add up, and the sum is at most
//! `MAX_KICK_MM_PER_US` (1 mm/µs) in size per grain; and the largest
//! overlap of the two-body Hertz collision of every contact at the largest
//! initial speed, δ_max = (½μv²/a)^{2/5}, must stay below
//! `MAX_OVERLAP_OF_RADIUS` (half) of the radius of the contact's smaller
//! body (a grain's own against a wall) — past it the run is refused, since
//! the contact law describes overlaps small against the radii — and past
//! `WARN_OVERLAP_OF_RADIUS` (a tenth) the run warns.

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::error::SimError;
use crate::materials::Material;

mod parse;
mod resolve;

pub use parse::{open_config_file, read_limited};
pub use resolve::{resolve_material, resolve_wall};

/// A parsed (not yet validated) run description.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// The JSON Schema an editor checks the file against (`chain-sim
    /// schema > run.schema.json`); read by editors only, never recorded.
    #[serde(rename = "$schema", default, skip_serializing)]
    pub schema: Option<String>,
    /// A short name for the run, recorded in `chain.run`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Free text about the run, recorded in `chain.run`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Segments from left to right, or patterns of them repeated
    /// (`crate::segments`: `{"repeat": R, "grains": [...]}`).
    pub grains: Vec<crate::segments::GrainsEntry>,
    /// The left and the right wall: each of a material, with D_w given
    /// (`d_w`), or free.
    pub walls: Walls,
    /// Velocities given to single grains, mm/µs: at t = 0, or at a later
    /// sample time (`at_us`).
    #[serde(default)]
    pub kicks: Vec<Kick>,
    /// A number of µs, or `"auto"` (the default).
    #[serde(default)]
    pub dt_us: TimeStep,
    /// How long the run lasts, µs; it ends at the last sample at or before
    /// this.
    pub t_end_us: f64,
    /// The interval between two samples (rows of the trajectory), µs.
    pub sample_every_us: f64,
    /// `velocity-verlet` (the default and the only scheme).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub integrator: Option<String>,
    /// K realisations of the system instead of one (see `ensemble.rs`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ensemble: Option<EnsembleSpec>,
    /// g in mm/µs², + towards the right wall (`crate::loads`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity_mm_per_us2: Option<f64>,
    /// Every contact's damping (`crate::loads`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<crate::loads::DampingSpec>,
    /// The static load the run starts from (`crate::loads`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub precompression: Option<crate::loads::PrecompressionSpec>,
    /// The law of single contacts or ranges, over the segments'
    /// (`crate::contact_laws`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub contacts: Vec<crate::contact_laws::ContactOverride>,
    /// A seeded thermal state the kicks add to ([`crate::thermal`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thermal: Option<crate::thermal::ThermalSpec>,
    /// A state read from a trajectory, which the kicks add to
    /// (`crate::initial_state`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_state: Option<crate::initial_state::InitialStateSpec>,
    /// Prescribed motions of walls and grains ([`chain_io::drives`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    #[schemars(with = "Vec<crate::schema::Drive>")]
    pub drives: Vec<chain_io::DriveRecord>,
}

/// `"ensemble": {"members": K, "perturbation": ε, "seed": S}`: member 0 is
/// the system as described, members 1..K add a seeded perturbation of
/// kinetic energy ε × the kick energy to the initial velocities.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EnsembleSpec {
    /// K, 1 ..= `ensemble::MAX_MEMBERS`.
    pub members: i64,
    /// ε ≥ 0 (default `ensemble::DEFAULT_PERTURBATION`).
    #[serde(default = "default_perturbation")]
    pub perturbation: f64,
    /// The seed of the members' perturbations (default 0).
    #[serde(default)]
    pub seed: u64,
}

fn default_perturbation() -> f64 {
    crate::ensemble::DEFAULT_PERTURBATION
}

impl EnsembleSpec {
    /// Checks K and ε; `source` names the file in errors.
    pub fn check(&self, source: &str) -> Result<(u32, f64, u64), SimError> {
        let err = |field: &str, problem: String| SimError::Config {
            path: source.into(),
            field: format!("ensemble.{field}"),
            problem,
        };
        let max = crate::ensemble::MAX_MEMBERS;
        if self.members < 1 || self.members > max as i64 {
            return Err(err(
                "members",
                format!("must be a whole number in 1..={max}, got {}", self.members),
            ));
        }
        let most = crate::ensemble::MAX_PERTURBATION;
        if !(self.perturbation.is_finite() && (0.0..=most).contains(&self.perturbation)) {
            return Err(err(
                "perturbation",
                format!(
                    "must be a number in 0..={most} (the perturbation's kinetic energy over the kick energy), got {}",
                    crate::numfmt::echo(self.perturbation)
                ),
            ));
        }
        Ok((self.members as u32, self.perturbation, self.seed))
    }
}

/// `count` grains of one radius and one material (or a profile along
/// them: [`crate::profiles`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Segment {
    pub count: i64,
    pub radius_mm: f64,
    pub material: MaterialSpec,
    /// p of the contact law F = k δ^p of this segment's contacts (see
    /// [`Segment::law`]); absent: 3/2, Hertz.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exponent: Option<f64>,
    /// k of F = k δ^p, mg·mm^{1−p}·µs⁻² (1 N/m^p = 10^{−3(p+1)} of them);
    /// absent: (5/2) a of Eq. (1)–(2), which only p = 3/2 may take.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<f64>,
    /// R_i = R_1 q^{i−1} along the segment ([`crate::profiles`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub taper: Option<crate::profiles::TaperSpec>,
    /// Every grain's mass, mg, instead of ρ·(4/3)πR³.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_mg: Option<f64>,
    /// Grains of the segment that differ from it ([`crate::profiles`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub intruders: Vec<crate::profiles::Intruder>,
    /// Seeded disorder of the radii or masses ([`crate::profiles`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disorder: Option<crate::profiles::DisorderSpec>,
}

impl Segment {
    /// The law of the contacts of segment `s` (where it was given,
    /// `grains[3]` or `grains[1].grains[0]`), `None` for the Hertz law of its
    /// materials (no `exponent` and no `stiffness`, or `exponent` 1.5
    /// alone). A segment's law acts on every contact of its grains with
    /// the next grain to the right, and on its wall for the first (left)
    /// and last (right) segment: the contact between two segments takes
    /// the left one's law. p ≠ 3/2 needs a stiffness.
    pub fn law(
        &self,
        source: &str,
        s: impl std::fmt::Display,
    ) -> Result<Option<chain_physics::power_law::Law>, SimError> {
        use chain_physics::power_law::{HERTZ_EXPONENT, Law};
        let err = |field: &str, problem: String| SimError::Config {
            path: source.into(),
            field: format!("{s}.{field}"),
            problem,
        };
        if let Some(p) = self.exponent
            && !(p.is_finite() && p > 0.0)
        {
            return Err(err(
                "exponent",
                format!("must be a number > 0, got {}", crate::numfmt::echo(p)),
            ));
        }
        if let Some(k) = self.stiffness
            && !(k.is_finite() && k > 0.0)
        {
            return Err(err(
                "stiffness",
                format!(
                    "must be a number > 0 (mg·mm^(1−p)·µs⁻²), got {}",
                    crate::numfmt::echo(k)
                ),
            ));
        }
        let exponent = self.exponent.unwrap_or(HERTZ_EXPONENT);
        match self.stiffness {
            Some(stiffness) => Ok(Some(Law {
                exponent,
                stiffness,
            })),
            None if exponent == HERTZ_EXPONENT => Ok(None),
            None => Err(err(
                "stiffness",
                format!(
                    "exponent {} needs a stiffness k (mg·mm^(1−p)·µs⁻²); only 1.5 defaults to Hertz",
                    crate::numfmt::echo(exponent)
                ),
            )),
        }
    }
}

/// A Table I slug, or the constants inline.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(untagged)]
pub enum MaterialSpec {
    Named(String),
    Inline(InlineMaterial),
}

impl<'de> Deserialize<'de> for MaterialSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        // By hand rather than `untagged`, whose error says only that no
        // variant matched.
        match Value::deserialize(d)? {
            Value::String(s) => Ok(MaterialSpec::Named(s)),
            obj @ Value::Object(_) => serde_json::from_value(obj)
                .map(MaterialSpec::Inline)
                .map_err(|e| serde::de::Error::custom(format!("inline material: {e}"))),
            other => Err(serde::de::Error::custom(format!(
                "expected a Table I slug (see `chain-sim materials`) or \
                 {{\"youngs_gpa\": …, \"poisson\": …, \"density_mg_per_mm3\": …}}, found {other}"
            ))),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InlineMaterial {
    pub youngs_gpa: f64,
    pub poisson: f64,
    pub density_mg_per_mm3: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Walls {
    pub left: WallSpec,
    pub right: WallSpec,
}

/// A wall: of a material (D_w from Eq. (2) with the end grain), with D_w
/// given directly (the paper's contrived walls), or absent (`free`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<MaterialSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d_w: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub free: Option<bool>,
    /// This wall's contact's damping, in place of the config's `damping`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<crate::loads::DampingSpec>,
}

/// A velocity given to a grain: 1-based grain, + is towards the right
/// wall; at t = 0 (the initial state) unless `at_us` says later.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Kick {
    pub grain: i64,
    pub v_mm_per_us: f64,
    /// When the kick acts, µs: absent or 0 is the initial state; a later
    /// time must be a sample time (a multiple of `sample_every_us`), and
    /// the kick adds to the grain's velocity there, before that sample is
    /// taken. A kick after `t_end_us` acts only in a continuation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub at_us: Option<f64>,
}

/// `dt_us`: a number, or `"auto"`.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum TimeStep {
    /// `"auto"`: the chain's shortest time scale
    /// ([`Plan::shortest_collision_time_us`](crate::Plan::shortest_collision_time_us))
    /// over [`AUTO_DT_DIVISOR`](crate::AUTO_DT_DIVISOR), rounded down to
    /// divide `sample_every_us`.
    #[default]
    Auto,
    /// A step of this many µs, which must divide `sample_every_us`.
    Fixed(f64),
}

impl Serialize for TimeStep {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            TimeStep::Auto => s.serialize_str("auto"),
            TimeStep::Fixed(dt) => s.serialize_f64(*dt),
        }
    }
}

impl<'de> Deserialize<'de> for TimeStep {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match Value::deserialize(d)? {
            Value::String(s) if s == "auto" => Ok(TimeStep::Auto),
            Value::Number(n) => Ok(TimeStep::Fixed(n.as_f64().unwrap_or(f64::NAN))),
            other => Err(serde::de::Error::custom(format!(
                "expected a number of µs or \"auto\", found {other}"
            ))),
        }
    }
}

/// A resolved wall.
#[derive(Debug, Clone, PartialEq)]
pub enum Wall {
    Material(Material),
    Prefactor(f64),
    Free,
}
