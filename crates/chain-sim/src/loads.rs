//! What acts on a chain beyond its contact laws: gravity, damping on the
//! contacts, and a static load the run starts from. The physics is
//! `chain_physics`'s ([`chain_physics::dissipation`],
//! [`chain_physics::statics`]); this module reads the config's fields,
//! checks them and resolves them per contact.
//!
//! ```json
//! {
//!   "gravity_mm_per_us2": 9.81e-9,
//!   "damping": {"model": "viscous", "restitution": 0.9},
//!   "walls": {"left": {"d_w": 19.0, "damping": {"model": "viscous", "gamma": 0}},
//!             "right": {"material": "stainless-steel"}},
//!   "precompression": {"force_n": 10.0}
//! }
//! ```
//!
//! * `gravity_mm_per_us2`: g, + towards the right wall (9.81 m/s² is
//!   9.81·10⁻⁹ mm/µs²). With gravity the run starts at rest on the wall
//!   gravity pushes the grains against, which must be there.
//! * `damping`: every contact's, `{"model": "viscous" | "viscoelastic",
//!   "gamma": γ}` or `{"model": …, "restitution": e}` (γ then set per
//!   contact so that its two-body collision has restitution e: exactly for
//!   a linear spring without the clamp, otherwise at
//!   `impact_speed_mm_per_us`, by default the largest kick), and `"clamp"`
//!   (default true: the contact force is never attractive). A wall's own
//!   `damping` replaces it on that wall's contact (`"gamma": 0` for none).
//! * `precompression`: `{"force_n": F0}`; every contact carries F0 at rest
//!   (plus the weights under gravity), and the walls move in
//!   ([`chain_physics::statics`]); kicks start from that state.
//! * `drives`: prescribed motions of walls and grains, checked by
//!   [`chain_io::drives`] ([`chain_physics::drive`] is their physics);
//!   they start from the same state.

use std::collections::HashMap;

use chain_io::{DampingRecord, PrecompressionRecord};
use chain_physics::dissipation::{self, Damping, Model};
use chain_physics::statics;
use serde::{Deserialize, Serialize};

use crate::error::SimError;
use crate::numfmt::echo;

/// `"damping"` of the config or of a wall.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DampingSpec {
    /// `viscous` or `viscoelastic`.
    #[schemars(extend("enum" = ["viscous", "viscoelastic"]))]
    pub model: String,
    /// γ ≥ 0; exactly one of `gamma` and `restitution`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma: Option<f64>,
    /// e in (0, 1].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restitution: Option<f64>,
    /// The impact speed e holds at, mm/µs (default: the largest kick).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub impact_speed_mm_per_us: Option<f64>,
    /// Whether the contact force is clamped at 0 (default true).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clamp: Option<bool>,
}

/// `"precompression"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PrecompressionSpec {
    /// F0 ≥ 0, newtons.
    pub force_n: f64,
}

/// One newton in mg·mm/µs²: 1 kg·m/s² = 10⁶ mg · 10³ mm / 10¹² µs².
pub const MG_MM_PER_US2_PER_NEWTON: f64 = 1e-3;

/// A damping spec checked, before its γ is resolved per contact.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Checked {
    model: Model,
    strength: Strength,
    clamp: bool,
}

/// How strong a checked damping is: γ itself, or the restitution e γ is
/// set for (at the impact speed given, if one was).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Strength {
    Gamma(f64),
    Restitution { e: f64, impact_speed: Option<f64> },
}

impl DampingSpec {
    fn check(&self, source: &str, field: &str) -> Result<Checked, SimError> {
        let err = |f: &str, problem: String| SimError::Config {
            path: source.into(),
            field: format!("{field}.{f}"),
            problem,
        };
        let model = Model::from_name(&self.model).ok_or_else(|| {
            err(
                "model",
                format!(
                    "expected viscous or viscoelastic, got `{}`",
                    chain_io::clip(&self.model)
                ),
            )
        })?;
        let strength = match (self.gamma, self.restitution) {
            (Some(_), Some(_)) | (None, None) => {
                return Err(err(
                    "gamma",
                    "give exactly one of gamma and restitution".into(),
                ));
            }
            (Some(g), None) if !(g.is_finite() && g >= 0.0) => {
                return Err(err(
                    "gamma",
                    format!("must be a number ≥ 0, got {}", echo(g)),
                ));
            }
            (None, Some(e)) if !(e > 0.0 && e <= 1.0) => {
                return Err(err(
                    "restitution",
                    format!("must be in (0, 1], got {}", echo(e)),
                ));
            }
            (Some(g), None) => Strength::Gamma(g),
            (None, Some(e)) => Strength::Restitution {
                e,
                impact_speed: self.impact_speed_mm_per_us,
            },
        };
        if let Some(v) = self.impact_speed_mm_per_us
            && !(v.is_finite() && v > 0.0 && v <= crate::chain::MAX_KICK_MM_PER_US)
        {
            return Err(err(
                "impact_speed_mm_per_us",
                format!(
                    "must be a number in (0, {}] mm/µs, got {}",
                    crate::chain::MAX_KICK_MM_PER_US,
                    echo(v)
                ),
            ));
        }
        if self.impact_speed_mm_per_us.is_some() && self.restitution.is_none() {
            return Err(err(
                "impact_speed_mm_per_us",
                "only goes with restitution".into(),
            ));
        }
        Ok(Checked {
            model,
            strength,
            clamp: self.clamp.unwrap_or(true),
        })
    }
}

/// The loads of a chain, resolved.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Loads {
    /// g, mm/µs².
    pub gravity: f64,
    /// F0 as given (N) and in mg·mm/µs².
    pub precompression: Option<PrecompressionRecord>,
    /// Per contact 0..=N: its damping record, `None` when undamped (empty
    /// when no contact is).
    pub damping: Vec<Option<DampingRecord>>,
    /// The initial displacements of grains 1..=N (the static state; all 0
    /// without a static load).
    pub x0: Vec<f64>,
    /// [x_L, x_R].
    pub wall_x: [f64; 2],
    /// The drives, as given and resolved (empty when nothing is driven).
    pub drives: Vec<chain_io::DriveRecord>,
    pub resolved_drives: Vec<chain_physics::drive::Drive>,
}

impl Loads {
    /// True when nothing beyond the contact laws acts.
    pub fn is_none(&self) -> bool {
        self.gravity == 0.0
            && self.precompression.is_none()
            && self.damping.is_empty()
            && self.wall_x == [0.0; 2]
            && self.drives.is_empty()
    }

    /// Whether the run starts from a static state (precompression or
    /// gravity).
    pub fn is_static(&self) -> bool {
        self.precompression.is_some() || self.gravity != 0.0
    }
}

/// What [`resolve`] needs of the chain: its physics without loads (laws,
/// masses, reduced masses), which ends have walls, and the largest
/// initial speed.
pub struct Context<'a> {
    pub physics: &'a chain_physics::Chain,
    pub walls: [bool; 2],
    pub v_max: f64,
}

/// Reads and checks the config's loads and resolves them for `ctx`.
pub fn resolve(
    config: &crate::config::RunConfig,
    ctx: &Context<'_>,
    source: &str,
) -> Result<Loads, SimError> {
    let err = |field: &str, problem: String| SimError::Config {
        path: source.into(),
        field: field.into(),
        problem,
    };
    let n = ctx.physics.len();
    let gravity = config.gravity_mm_per_us2.unwrap_or(0.0);
    if !gravity.is_finite() || gravity.abs() > MAX_GRAVITY_MM_PER_US2 {
        return Err(err(
            "gravity_mm_per_us2",
            format!(
                "must be a finite number of at most {MAX_GRAVITY_MM_PER_US2:e} mm/µs² in size (9.81 m/s² is 9.81e-9), got {}",
                echo(gravity)
            ),
        ));
    }
    let precompression = match &config.precompression {
        None => None,
        Some(p) if !(p.force_n.is_finite() && p.force_n >= 0.0) => {
            return Err(err(
                "precompression.force_n",
                format!("must be a number ≥ 0 (N), got {}", echo(p.force_n)),
            ));
        }
        Some(p) => Some(PrecompressionRecord {
            force_n: p.force_n,
            force_mg_mm_per_us2: p.force_n * MG_MM_PER_US2_PER_NEWTON,
        }),
    };
    let damping = resolve_damping(config, ctx, source)?;
    let resolved_drives = chain_io::drives::resolve(&config.drives, n, ctx.walls)
        .map_err(|e| err(&e.field, e.problem))?;
    let mut loads = Loads {
        gravity,
        precompression,
        damping,
        x0: vec![0.0; n],
        wall_x: [0.0; 2],
        drives: config.drives.clone(),
        resolved_drives,
    };
    if loads.is_static() {
        (loads.x0, loads.wall_x) = static_state(config, ctx, &loads, &err)?;
    }
    Ok(loads)
}

/// The static state of `loads` on the chain of `ctx`: the grains'
/// displacements and the walls' positions at which the contact forces
/// balance the precompression and gravity.
fn static_state(
    config: &crate::config::RunConfig,
    ctx: &Context<'_>,
    loads: &Loads,
    err: &dyn Fn(&str, String) -> SimError,
) -> Result<(Vec<f64>, [f64; 2]), SimError> {
    let n = ctx.physics.len();
    let f0 = loads
        .precompression
        .as_ref()
        .map_or(0.0, |p| p.force_mg_mm_per_us2);
    let forces = statics::contact_forces(ctx.physics.masses(), f0, loads.gravity, ctx.walls)
        .map_err(|problem| {
            err(
                if config.precompression.is_some() {
                    "precompression"
                } else {
                    "gravity_mm_per_us2"
                },
                problem,
            )
        })?;
    let laws: Vec<(f64, f64)> = (0..=n)
        .map(|k| {
            let l = ctx.physics.law(k);
            (l.exponent, l.stiffness)
        })
        .collect();
    let overlaps = statics::overlaps(&laws, &forces);
    let (x0, wall_x) = statics::positions(&overlaps, ctx.walls);
    if !(x0.iter().all(|x| x.is_finite()) && wall_x.iter().all(|x| x.is_finite())) {
        return Err(err(
            "precompression",
            "the static state is not finite (a load far too large)".into(),
        ));
    }
    Ok((x0, wall_x))
}

/// The largest gravity accepted, mm/µs² (10⁶ g).
pub const MAX_GRAVITY_MM_PER_US2: f64 = 1e-2;

/// Each contact's damping record, empty when none is damped.
fn resolve_damping(
    config: &crate::config::RunConfig,
    ctx: &Context<'_>,
    source: &str,
) -> Result<Vec<Option<DampingRecord>>, SimError> {
    let all = match &config.damping {
        Some(d) => Some(d.check(source, "damping")?),
        None => None,
    };
    let walls = [&config.walls.left, &config.walls.right];
    let mut own = [None, None];
    for (side, (w, name)) in walls.iter().zip(["walls.left", "walls.right"]).enumerate() {
        if let Some(d) = &w.damping {
            own[side] = Some(d.check(source, &format!("{name}.damping"))?);
        }
    }
    if all.is_none() && own.iter().all(Option::is_none) {
        return Ok(Vec::new());
    }
    let n = ctx.physics.len();
    let mut restitutions = Restitutions {
        ctx,
        source,
        solved: HashMap::new(),
    };
    let mut out = Vec::with_capacity(n + 1);
    for k in 0..=n {
        let (spec, field) = match k {
            0 if own[0].is_some() => (own[0], "walls.left.damping"),
            k if k == n && own[1].is_some() => (own[1], "walls.right.damping"),
            _ => (all, "damping"),
        };
        let law = ctx.physics.law(k);
        let Some(spec) = spec else {
            out.push(None);
            continue;
        };
        if law.stiffness == 0.0 {
            // A free end: nothing to damp.
            out.push(None);
            continue;
        }
        let (gamma, restitution, impact) = match spec.strength {
            Strength::Gamma(g) => (g, None, None),
            Strength::Restitution { e, impact_speed } => {
                restitutions.gamma(&spec, e, impact_speed, k, field)?
            }
        };
        out.push(Some(DampingRecord {
            model: spec.model.name().into(),
            gamma,
            clamp: spec.clamp,
            restitution,
            impact_speed_mm_per_us: impact,
        }));
    }
    if out.iter().all(Option::is_none) {
        out.clear();
    }
    Ok(out)
}

/// γ of the restitutions asked for on the contacts of `ctx`, each distinct
/// contact solved once (an integration each).
struct Restitutions<'a> {
    ctx: &'a Context<'a>,
    source: &'a str,
    solved: HashMap<([u64; 5], bool, bool), Option<f64>>,
}

impl Restitutions<'_> {
    /// γ, e and the impact speed recorded (none where the restitution is
    /// exact at any speed) for restitution `e` on contact `k` under `spec`;
    /// `field` names the spec in errors.
    fn gamma(
        &mut self,
        spec: &Checked,
        e: f64,
        impact_speed: Option<f64>,
        k: usize,
        field: &str,
    ) -> Result<(f64, Option<f64>, Option<f64>), SimError> {
        let law = self.ctx.physics.law(k);
        let mu = self.ctx.physics.reduced_mass(k);
        let exact = law.exponent == 1.0 && spec.model == Model::Viscous && !spec.clamp;
        let v = match impact_speed {
            Some(v) => v,
            None if exact => 1.0,
            None if self.ctx.v_max > 0.0 => self.ctx.v_max,
            None => {
                return Err(SimError::Config {
                    path: self.source.into(),
                    field: format!("{field}.impact_speed_mm_per_us"),
                    problem: "restitution needs an impact speed here (no kick to take it from)"
                        .into(),
                });
            }
        };
        let key = (
            [
                law.exponent.to_bits(),
                law.stiffness.to_bits(),
                mu.to_bits(),
                v.to_bits(),
                e.to_bits(),
            ],
            spec.model == Model::Viscous,
            spec.clamp,
        );
        let gamma = *self.solved.entry(key).or_insert_with(|| {
            dissipation::gamma_for_restitution(
                law.exponent,
                law.stiffness,
                spec.model,
                spec.clamp,
                mu,
                v,
                e,
            )
        });
        let Some(gamma) = gamma else {
            return Err(SimError::Config {
                path: self.source.into(),
                field: format!("{field}.restitution"),
                problem: format!(
                    "no γ gives e = {} on contact {k} with the clamp; try \"clamp\": false or a larger e",
                    echo(e)
                ),
            });
        };
        Ok((gamma, Some(e), (!exact).then_some(v)))
    }
}

/// The damping law of a record made here.
pub fn law_of(record: &DampingRecord) -> Damping {
    record
        .damping()
        .expect("records made by resolve name a known model")
}
