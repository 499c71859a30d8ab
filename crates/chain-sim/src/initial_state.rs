//! A run that starts from a state in a trajectory: one member's
//! displacements and velocities at one of its samples.
//!
//! ```json
//! "initial_state": {"from": "equilibrated.parquet", "at_us": 50000.0, "member": 3}
//! ```
//!
//! * `from`: a trajectory written by `chain-sim run` (a path, relative to
//!   the current folder);
//! * `at_us`: a sample time of the file, or `"last"` (its last sample);
//! * `member`: which member of an ensemble file (default 0).
//!
//! The state replaces the rest state: the grains start at the sample's
//! displacements and velocities; the config's kicks add to those
//! velocities, an ensemble's perturbations act on top of it, and a static
//! load still places the walls. The file must hold the config's chain:
//! as many grains, each of the same mass (bit for bit, as its record has
//! it), and no driven walls (a sample of driven walls holds them moved).
//! A thermal state and an initial state exclude each other.
//!
//! ```no_run
//! use chain_sim::{RunConfig, Simulation};
//! let json = r#"{"grains": [{"count": 38, "radius_mm": 6.0, "material": "stainless-steel"}],
//!   "walls": {"left": {"material": "stainless-steel"}, "right": {"d_w": 19.0}},
//!   "initial_state": {"from": "dw19.parquet", "at_us": "last"},
//!   "t_end_us": 10000.0, "sample_every_us": 10.0}"#;
//! let sim = Simulation::new(&RunConfig::from_json(json, "cfg.json")?, "cfg.json")?;
//! # Ok::<(), chain_sim::SimError>(())
//! ```

use serde::{Deserialize, Serialize};

use crate::error::SimError;

/// `"initial_state"` of a config.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InitialStateSpec {
    /// The trajectory.
    pub from: String,
    /// A sample time, µs, or `"last"`.
    pub at_us: SampleAt,
    /// The member of an ensemble file (default 0).
    #[serde(default)]
    pub member: u32,
}

/// Which sample: a time, or the last.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SampleAt {
    Time(f64),
    Last,
}

impl Serialize for SampleAt {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            SampleAt::Time(t) => s.serialize_f64(*t),
            SampleAt::Last => s.serialize_str("last"),
        }
    }
}

impl<'de> Deserialize<'de> for SampleAt {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match serde_json::Value::deserialize(d)? {
            serde_json::Value::String(s) if s == "last" => Ok(SampleAt::Last),
            serde_json::Value::Number(n) if n.as_f64().is_some_and(f64::is_finite) => {
                Ok(SampleAt::Time(n.as_f64().unwrap_or(f64::NAN)))
            }
            other => Err(serde::de::Error::custom(format!(
                "expected a sample time in µs or \"last\", found {other}"
            ))),
        }
    }
}

/// The state read: displacements and velocities of grains 1..=N.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    pub x: Vec<f64>,
    pub v: Vec<f64>,
}

/// Member `spec.member`'s state at `spec.at_us` in `spec.from`, checked
/// against the chain's `masses`; errors name the field (`source` the
/// config's name).
pub fn read(spec: &InitialStateSpec, masses: &[f64], source: &str) -> Result<State, SimError> {
    let err = |field: &str, problem: String| SimError::Config {
        path: source.into(),
        field: format!("initial_state.{field}"),
        problem,
    };
    let reader = chain_io::TrajectoryReader::open(&spec.from)
        .map_err(|e| err("from", chain_io::clip(&e.to_string())))?;
    reader
        .require_grains("an initial state")
        .map_err(|e| err("from", e.to_string()))?;
    let record = reader.run().clone();
    let n = masses.len();
    if reader.grains() != n {
        return Err(err(
            "from",
            format!("{}: {} grains, the config {n}", spec.from, reader.grains()),
        ));
    }
    let recorded = record.masses_mg();
    if let Some(k) = recorded.iter().zip(masses).position(|(a, b)| a != b) {
        return Err(err(
            "from",
            format!(
                "{}: grain {} weighs {} mg, in the config {} mg (another chain)",
                spec.from,
                k + 1,
                crate::numfmt::echo(recorded[k]),
                crate::numfmt::echo(masses[k])
            ),
        ));
    }
    if !record.drives.is_empty() {
        return Err(err(
            "from",
            format!("{}: a driven run (its samples hold moved walls)", spec.from),
        ));
    }
    let Some(slot) = reader.members().iter().position(|&m| m == spec.member) else {
        return Err(err(
            "member",
            format!(
                "{}: no member {} (it holds {:?})",
                spec.from,
                spec.member,
                reader.members()
            ),
        ));
    };
    let samples = reader.samples();
    let index = sample_index(spec, samples, &record, &err)?;
    let mut state = None;
    reader
        .for_each_frame(true, true, |f| {
            if f.index == index && f.slot == slot {
                state = Some(State {
                    x: f.x_mm.to_vec(),
                    v: f.v_mm_per_us.to_vec(),
                });
            }
            Ok(())
        })
        .map_err(|e| err("from", chain_io::clip(&e.to_string())))?;
    state.ok_or_else(|| err("at_us", format!("{}: sample {index} not found", spec.from)))
}

/// The index of the sample `spec.at_us` names among the `samples` of the
/// run `record` (the last, or one at a sample time).
fn sample_index(
    spec: &InitialStateSpec,
    samples: u64,
    record: &chain_io::RunRecord,
    err: &dyn Fn(&str, String) -> SimError,
) -> Result<u64, SimError> {
    let every = record.sample_every_us;
    Ok(match spec.at_us {
        SampleAt::Last => samples.saturating_sub(1),
        SampleAt::Time(t) => {
            let i = (t / every).round();
            if !(i >= 0.0 && (i as u64) < samples && (i * every - t).abs() <= 1e-9 * every) {
                return Err(err(
                    "at_us",
                    format!(
                        "{} µs is no sample of {} (every {} µs from 0 to {} µs)",
                        crate::numfmt::echo(t),
                        spec.from,
                        crate::numfmt::echo(every),
                        crate::numfmt::echo(record.t_end_us)
                    ),
                ));
            }
            i as u64
        }
    })
}
