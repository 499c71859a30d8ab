//! `drives`: prescribed motions of walls and grains, as a config gives
//! them and `chain.run` records them (the same JSON), and their check.
//! The motion itself is [`chain_physics::drive`]'s.
//!
//! ```json
//! "drives": [
//!   {"target": "left-wall", "velocity": {"poly": [0.01]}, "from_us": 0, "to_us": 200},
//!   {"target": "right-wall",
//!    "displacement": {"sine": {"amplitude": 1e-4, "frequency_hz": 2000, "phase": 0}}},
//!   {"target": 20, "frozen": true, "to_us": 100}
//! ]
//! ```
//!
//! * `target`: `left-wall`, `right-wall` or a grain number 1..=N.
//! * exactly one of `displacement` (mm from where the target was when the
//!   drive started), `velocity` (mm/µs) and `"frozen": true`; a motion is
//!   `{"sine": {"amplitude", "frequency_hz", "phase"}}` (phase in radians,
//!   default 0) or `{"poly": [c0, c1, …]}` in powers of the µs since the
//!   drive started (a displacement's c0 must be 0: a drive moves its
//!   target continuously, never makes it jump).
//! * `from_us` (default 0) and `to_us` (default: the end of the run): the
//!   window. After it a wall stops where it is; a grain goes on freely
//!   with the velocity it had. Windows start and end on the step grid: the
//!   drive holds the states at steps s with from_us ≤ s·dt < to_us.
//! * Two drives of one target may not overlap in time (a frozen grain may
//!   not also be driven).

use chain_physics::drive::{self, Drive, Motion, Profile};
use serde::{Deserialize, Serialize};

/// One drive, as given and as recorded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriveRecord {
    /// `"left-wall"`, `"right-wall"` or a grain number.
    pub target: serde_json::Value,
    /// A prescribed displacement from the start.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub displacement: Option<MotionRecord>,
    /// A prescribed velocity.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<MotionRecord>,
    /// Held in place (velocity zero) over the window.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub frozen: bool,
    /// The window's start, µs (0 when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from_us: Option<f64>,
    /// The window's end, µs (never when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to_us: Option<f64>,
}

/// A motion's profile: exactly one of `sine` and `poly`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionRecord {
    /// A sine.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sine: Option<SineRecord>,
    /// A polynomial's coefficients, c₀ first.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poly: Option<Vec<f64>>,
}

/// A sin(2π f τ + φ).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SineRecord {
    /// A, mm (a displacement) or mm/µs (a velocity).
    pub amplitude: f64,
    /// f in Hz.
    pub frequency_hz: f64,
    /// φ in rad (0 when absent).
    #[serde(default)]
    pub phase: f64,
}

/// The most terms a poly may have.
pub const MAX_POLY_TERMS: usize = 16;

/// A bad drive: the field (below `drives[i]`) and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveError {
    /// The field below `drives[i]`.
    pub field: String,
    /// What is wrong with it.
    pub problem: String,
}

fn bad(field: impl Into<String>, problem: impl Into<String>) -> DriveError {
    DriveError {
        field: field.into(),
        problem: problem.into(),
    }
}

impl DriveRecord {
    /// The slot this drive moves in a chain of `n` grains with walls
    /// `walls` ([left, right] present): 0, 1..=N or N + 1.
    pub fn slot(&self, n: usize, walls: [bool; 2]) -> Result<usize, String> {
        let slot = match &self.target {
            serde_json::Value::String(s) if s == "left-wall" => 0,
            serde_json::Value::String(s) if s == "right-wall" => n + 1,
            serde_json::Value::Number(i) => match i.as_u64() {
                Some(i) if (1..=n as u64).contains(&i) => i as usize,
                _ => return Err(format!("grain {i} is not one of 1..={n}")),
            },
            other => {
                return Err(format!(
                    "expected left-wall, right-wall or a grain number, got {}",
                    crate::error::clip(&other.to_string())
                ));
            }
        };
        if (slot == 0 && !walls[0]) || (slot == n + 1 && !walls[1]) {
            return Err("that end of the chain has no wall (a free end)".into());
        }
        Ok(slot)
    }

    /// The drive as the physics takes it, checked; `dt` is not needed yet
    /// (windows are put on the step grid by the integrator).
    pub fn drive(&self, n: usize, walls: [bool; 2]) -> Result<Drive, DriveError> {
        let slot = self.slot(n, walls).map_err(|p| bad("target", p))?;
        let motion = match (&self.displacement, &self.velocity, self.frozen) {
            (Some(m), None, false) => Motion::Displacement(m.profile("displacement", true)?),
            (None, Some(m), false) => Motion::Velocity(m.profile("velocity", false)?),
            (None, None, true) => Motion::Frozen,
            _ => {
                return Err(bad(
                    "displacement",
                    "give exactly one of displacement, velocity and \"frozen\": true",
                ));
            }
        };
        if self.frozen && (slot == 0 || slot == n + 1) {
            return Err(bad("frozen", "a wall is always still unless driven"));
        }
        let from_us = self.from_us.unwrap_or(0.0);
        if !(from_us.is_finite() && from_us >= 0.0) {
            return Err(bad(
                "from_us",
                format!("must be a time ≥ 0 µs, got {from_us}"),
            ));
        }
        let to_us = self.to_us.unwrap_or(f64::INFINITY);
        if self.to_us.is_some() && !(to_us.is_finite() && to_us > from_us) {
            return Err(bad(
                "to_us",
                format!("must be a time after from_us ({from_us} µs), got {to_us}"),
            ));
        }
        Ok(Drive {
            slot,
            motion,
            from_us,
            to_us,
        })
    }
}

impl MotionRecord {
    fn profile(&self, field: &str, displacement: bool) -> Result<Profile, DriveError> {
        match (&self.sine, &self.poly) {
            (Some(s), None) => {
                for (name, v) in [
                    ("amplitude", s.amplitude),
                    ("frequency_hz", s.frequency_hz),
                    ("phase", s.phase),
                ] {
                    if !v.is_finite() {
                        return Err(bad(
                            format!("{field}.sine.{name}"),
                            format!("must be a finite number, got {v}"),
                        ));
                    }
                }
                if s.frequency_hz < 0.0 {
                    return Err(bad(
                        format!("{field}.sine.frequency_hz"),
                        format!("must be ≥ 0 Hz, got {}", s.frequency_hz),
                    ));
                }
                Ok(Profile::Sine {
                    amplitude: s.amplitude,
                    omega: drive::omega_per_us(s.frequency_hz),
                    phase: s.phase,
                })
            }
            (None, Some(c)) => {
                if c.is_empty() || c.len() > MAX_POLY_TERMS {
                    return Err(bad(
                        format!("{field}.poly"),
                        format!(
                            "must list 1 to {MAX_POLY_TERMS} coefficients, got {}",
                            c.len()
                        ),
                    ));
                }
                if let Some(j) = c.iter().position(|c| !c.is_finite()) {
                    return Err(bad(
                        format!("{field}.poly[{j}]"),
                        format!("must be a finite number, got {}", c[j]),
                    ));
                }
                if displacement && c[0] != 0.0 {
                    return Err(bad(
                        format!("{field}.poly[0]"),
                        format!(
                            "must be 0: a displacement starts where its target is (a c0 of {} would make it jump)",
                            c[0]
                        ),
                    ));
                }
                Ok(Profile::Poly(c.clone()))
            }
            _ => Err(bad(field, "give exactly one of sine and poly")),
        }
    }
}

/// Every drive of a chain of `n` grains, checked, and checked together:
/// two drives of one target may not overlap in time. An error names
/// `drives[i].field`.
pub fn resolve(
    records: &[DriveRecord],
    n: usize,
    walls: [bool; 2],
) -> Result<Vec<Drive>, DriveError> {
    let mut drives = Vec::with_capacity(records.len());
    for (i, r) in records.iter().enumerate() {
        let d = r.drive(n, walls).map_err(|e| DriveError {
            field: format!("drives[{i}].{}", e.field),
            problem: e.problem,
        })?;
        for (j, o) in drives.iter().enumerate() {
            let o: &Drive = o;
            if o.slot == d.slot && o.from_us < d.to_us && d.from_us < o.to_us {
                let frozen =
                    matches!(o.motion, Motion::Frozen) || matches!(d.motion, Motion::Frozen);
                return Err(DriveError {
                    field: format!("drives[{i}].from_us"),
                    problem: if frozen {
                        format!(
                            "its target is frozen by drives[{j}] at the same time: a frozen grain is not also driven"
                        )
                    } else {
                        format!("drives[{j}] moves the same target at the same time")
                    },
                });
            }
        }
        drives.push(d);
    }
    Ok(drives)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(json: &str) -> Vec<DriveRecord> {
        serde_json::from_str(json).unwrap()
    }

    #[test]
    fn good_drives_resolve_to_their_slots() {
        let d = resolve(
            &parse(
                r#"[{"target": "left-wall", "velocity": {"poly": [0.01]}},
                    {"target": "right-wall", "displacement": {"sine": {"amplitude": 1e-4, "frequency_hz": 1e3}}},
                    {"target": 3, "frozen": true, "to_us": 10},
                    {"target": 3, "velocity": {"poly": [0.0, 1e-3]}, "from_us": 10}]"#,
            ),
            5,
            [true, true],
        )
        .unwrap();
        assert_eq!(d.iter().map(|d| d.slot).collect::<Vec<_>>(), [0, 6, 3, 3]);
        assert_eq!(d[0].to_us, f64::INFINITY);
        assert_eq!(d[2].motion, Motion::Frozen);
    }

    #[test]
    fn bad_drives_name_their_field() {
        let cases = [
            (r#"[{"target": "top"}]"#, "drives[0].target"),
            (r#"[{"target": 9, "frozen": true}]"#, "drives[0].target"),
            (r#"[{"target": 0, "frozen": true}]"#, "drives[0].target"),
            (r#"[{"target": 2}]"#, "drives[0].displacement"),
            (
                r#"[{"target": 2, "frozen": true, "velocity": {"poly": [1]}}]"#,
                "drives[0].displacement",
            ),
            (
                r#"[{"target": 2, "velocity": {"sine": {"amplitude": 1, "frequency_hz": -1}}}]"#,
                "drives[0].velocity.sine.frequency_hz",
            ),
            (
                r#"[{"target": 2, "displacement": {"poly": [0.1, 1]}}]"#,
                "drives[0].displacement.poly[0]",
            ),
            (
                r#"[{"target": 2, "velocity": {"poly": []}}]"#,
                "drives[0].velocity.poly",
            ),
            (r#"[{"target": 2, "velocity": {}}]"#, "drives[0].velocity"),
            (
                r#"[{"target": 2, "frozen": true, "from_us": -1}]"#,
                "drives[0].from_us",
            ),
            (
                r#"[{"target": 2, "frozen": true, "from_us": 5, "to_us": 5}]"#,
                "drives[0].to_us",
            ),
            (
                r#"[{"target": "left-wall", "frozen": true}]"#,
                "drives[0].frozen",
            ),
            (
                r#"[{"target": 2, "frozen": true, "to_us": 10},
                    {"target": 2, "velocity": {"poly": [1]}, "from_us": 5}]"#,
                "drives[1].from_us",
            ),
            (
                r#"[{"target": "right-wall", "velocity": {"poly": [1]}},
                    {"target": "right-wall", "velocity": {"poly": [2]}, "from_us": 5}]"#,
                "drives[1].from_us",
            ),
        ];
        for (json, field) in cases {
            let err = resolve(&parse(json), 5, [true, true]).unwrap_err();
            assert_eq!(err.field, field, "{json}: {err:?}");
            assert!(
                !err.problem.is_empty() && err.problem.len() < 160,
                "{err:?}"
            );
        }
        let free = resolve(
            &parse(r#"[{"target": "left-wall", "velocity": {"poly": [1]}}]"#),
            5,
            [false, true],
        );
        assert_eq!(free.unwrap_err().field, "drives[0].target");
        let frozen_and_driven = resolve(
            &parse(
                r#"[{"target": 2, "frozen": true}, {"target": 2, "velocity": {"poly": [1]}, "from_us": 5}]"#,
            ),
            5,
            [true, true],
        )
        .unwrap_err();
        assert!(
            frozen_and_driven.problem.contains("frozen"),
            "{frozen_and_driven:?}"
        );
    }
}
