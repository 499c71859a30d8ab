//! From a run description to the chain that is simulated: per-grain radius,
//! mass and material; per-contact D and a (walls included); initial
//! velocities; and the time step and sampling plan.

use std::f64::consts::PI;

use chain_io::{
    ClockRecord, ContactKind, ContactRecord, GrainRecord, KickRecord, WallRecord, WallsRecord,
};

use chain_physics::hertz;

use crate::config::{RunConfig, TimeStep, Wall, resolve_material, resolve_wall};
use crate::error::SimError;
use crate::materials::Material;

/// The automatic time step is the shortest two-body collision time among
/// the contacts, at the largest initial speed, divided by this. Velocity
/// Verlet's energy error scales as (dt/t_c)²: on the N = 38 steel chain it
/// is 1.0e-6 at t_c/1180 and 4e-7 at t_c/2000, so 2000 keeps |ΔE/E| ≤ 1e-6
/// on the paper's systems with a margin (checked by the
/// `auto_dt_keeps_energy_error_below_1e_6_*` tests and the presets test).
pub const AUTO_DT_DIVISOR: f64 = 2000.0;

pub use crate::materials::CLOCK_REFERENCE;

/// The resolved chain.
#[derive(Debug, Clone)]
pub struct Chain {
    pub grains: Vec<GrainRecord>,
    pub materials: Vec<Material>,
    pub walls: [Wall; 2],
    /// N+1 contacts; contact k joins grain k and k+1 (0 and N+1: walls).
    pub contacts: Vec<ContactRecord>,
    /// Initial velocities of grains 1..=N.
    pub v0: Vec<f64>,
}

impl Chain {
    pub fn len(&self) -> usize {
        self.grains.len()
    }

    pub fn is_empty(&self) -> bool {
        self.grains.is_empty()
    }

    pub fn masses(&self) -> Vec<f64> {
        self.grains.iter().map(|g| g.mass_mg).collect()
    }

    pub fn prefactors(&self) -> Vec<f64> {
        self.contacts
            .iter()
            .map(|c| c.a_mg_per_sqrt_mm_per_us2)
            .collect()
    }

    /// The chain as the contact law sees it (masses and prefactors): its
    /// energies, reduced masses and wall forces are `chain_physics`'s.
    pub fn physics(&self) -> chain_physics::Chain {
        chain_physics::Chain::new(self.masses(), self.prefactors())
    }

    /// The shortest two-body Hertz collision time among the contacts at
    /// relative speed `v` (None when no contact can act or v = 0).
    pub fn shortest_collision_time(&self, v: f64) -> Option<f64> {
        if v <= 0.0 {
            return None;
        }
        let physics = self.physics();
        self.contacts
            .iter()
            .enumerate()
            .filter(|(_, c)| c.a_mg_per_sqrt_mm_per_us2 > 0.0)
            .map(|(k, c)| {
                hertz::contact_time(physics.reduced_mass(k), c.a_mg_per_sqrt_mm_per_us2, v)
            })
            .min_by(f64::total_cmp)
    }

    /// Builds the chain from a config, checking every field. `source`
    /// names the file in errors.
    pub fn from_config(config: &RunConfig, source: &str) -> Result<Chain, SimError> {
        let err = |field: String, problem: String| SimError::Config {
            path: source.into(),
            field,
            problem,
        };
        if config.grains.is_empty() {
            return Err(err(
                "grains".into(),
                "expected at least one segment of grains".into(),
            ));
        }
        let mut grains = Vec::new();
        let mut materials = Vec::new();
        for (s, seg) in config.grains.iter().enumerate() {
            if seg.count < 1 {
                return Err(err(
                    format!("grains[{s}].count"),
                    format!("must be ≥ 1, got {}", seg.count),
                ));
            }
            if seg.count > 100_000_000 {
                return Err(err(
                    format!("grains[{s}].count"),
                    format!("{} grains is more than this tool handles (10⁸)", seg.count),
                ));
            }
            if !(seg.radius_mm.is_finite() && seg.radius_mm > 0.0) {
                return Err(err(
                    format!("grains[{s}].radius_mm"),
                    format!("must be a number > 0 (mm), got {}", seg.radius_mm),
                ));
            }
            let material =
                resolve_material(&seg.material, source, &format!("grains[{s}].material"))?;
            let mass = material.density_mg_per_mm3 * 4.0 / 3.0 * PI * seg.radius_mm.powi(3);
            for _ in 0..seg.count {
                grains.push(GrainRecord {
                    grain: grains.len() as u32 + 1,
                    radius_mm: seg.radius_mm,
                    mass_mg: mass,
                    material: material.record(),
                });
                materials.push(material.clone());
            }
        }
        let n = grains.len();
        let left = resolve_wall(&config.walls.left, source, "walls.left")?;
        let right = resolve_wall(&config.walls.right, source, "walls.right")?;

        let mut contacts = Vec::with_capacity(n + 1);
        contacts.push(wall_contact(
            0,
            ContactKind::LeftWall,
            &left,
            &materials[0],
            grains[0].radius_mm,
        ));
        for k in 1..n {
            let d = materials[k - 1].prefactor_with(&materials[k]);
            let r_eff = hertz::effective_radius(grains[k - 1].radius_mm, grains[k].radius_mm);
            contacts.push(ContactRecord {
                contact: k as u32,
                kind: ContactKind::GrainGrain,
                d_mm_us2_per_mg: Some(d),
                radius_eff_mm: r_eff,
                a_mg_per_sqrt_mm_per_us2: hertz::prefactor(d, r_eff),
            });
        }
        contacts.push(wall_contact(
            n,
            ContactKind::RightWall,
            &right,
            &materials[n - 1],
            grains[n - 1].radius_mm,
        ));

        let mut v0 = vec![0.0; n];
        for (i, kick) in config.kicks.iter().enumerate() {
            if kick.grain < 1 || kick.grain as usize > n {
                return Err(err(
                    format!("kicks[{i}].grain"),
                    format!("must be a grain index in 1..={n}, got {}", kick.grain),
                ));
            }
            if !kick.v_mm_per_us.is_finite() {
                return Err(err(
                    format!("kicks[{i}].v_mm_per_us"),
                    "must be a finite number".into(),
                ));
            }
            // Two kicks on one grain add up.
            v0[kick.grain as usize - 1] += kick.v_mm_per_us;
        }
        Ok(Chain {
            grains,
            materials,
            walls: [left, right],
            contacts,
            v0,
        })
    }

    /// The clock factor against stainless steel when every grain is of one
    /// material and radius (`None` otherwise, e.g. the toy models).
    pub fn clock(&self) -> Option<ClockRecord> {
        let first = self.materials.first()?;
        let r = self.grains.first()?.radius_mm;
        if self.materials.iter().any(|m| m != first) || self.grains.iter().any(|g| g.radius_mm != r)
        {
            return None;
        }
        Some(first.clock())
    }

    pub fn walls_record(&self) -> WallsRecord {
        let rec = |w: &Wall, k: usize| WallRecord {
            kind: match w {
                Wall::Material(_) => "material",
                Wall::Prefactor(_) => "d_w",
                Wall::Free => "free",
            }
            .into(),
            material: match w {
                Wall::Material(m) => Some(m.record()),
                _ => None,
            },
            d_w_mm_us2_per_mg: self.contacts[k].d_mm_us2_per_mg,
        };
        let n = self.len();
        WallsRecord {
            left: rec(&self.walls[0], 0),
            right: rec(&self.walls[1], n),
        }
    }

    pub fn kicks_record(&self) -> Vec<KickRecord> {
        self.v0
            .iter()
            .enumerate()
            .filter(|(_, v)| **v != 0.0)
            .map(|(i, v)| KickRecord {
                grain: i as u32 + 1,
                v_mm_per_us: *v,
            })
            .collect()
    }
}

fn wall_contact(
    k: usize,
    kind: ContactKind,
    wall: &Wall,
    grain: &Material,
    radius: f64,
) -> ContactRecord {
    let r_eff = hertz::effective_radius_on_wall(radius);
    let d = match wall {
        Wall::Material(m) => Some(grain.prefactor_with(m)),
        Wall::Prefactor(d) => Some(*d),
        Wall::Free => None,
    };
    ContactRecord {
        contact: k as u32,
        kind: if d.is_some() {
            kind
        } else {
            ContactKind::FreeEnd
        },
        d_mm_us2_per_mg: d,
        radius_eff_mm: r_eff,
        a_mg_per_sqrt_mm_per_us2: d.map_or(0.0, |d| hertz::prefactor(d, r_eff)),
    }
}

/// The time step and the sampling plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub dt_us: f64,
    pub steps_per_sample: u64,
    /// Samples at t = k · sample_every_us for k = 0..samples.
    pub samples: u64,
    pub sample_every_us: f64,
    pub t_end_us: f64,
    pub shortest_collision_time_us: Option<f64>,
    /// A note for the user about rounding, if any.
    pub note: Option<String>,
}

impl Plan {
    pub fn steps(&self) -> u64 {
        (self.samples - 1) * self.steps_per_sample
    }

    /// Time of the last sample.
    pub fn t_last_us(&self) -> f64 {
        (self.samples - 1) as f64 * self.sample_every_us
    }

    pub fn from_config(config: &RunConfig, chain: &Chain, source: &str) -> Result<Plan, SimError> {
        let err = |field: &str, problem: String| SimError::Config {
            path: source.into(),
            field: field.into(),
            problem,
        };
        let t_end = config.t_end_us;
        if !(t_end.is_finite() && t_end > 0.0) {
            return Err(err(
                "t_end_us",
                format!("must be a number > 0 (µs), got {t_end}"),
            ));
        }
        let every = config.sample_every_us;
        if !(every.is_finite() && every > 0.0) {
            return Err(err(
                "sample_every_us",
                format!("must be a number > 0 (µs), got {every}"),
            ));
        }
        if every > t_end {
            return Err(err(
                "sample_every_us",
                format!("{every} µs is longer than the run (t_end_us = {t_end})"),
            ));
        }
        let intervals = (t_end / every * (1.0 + 1e-12)).floor();
        if intervals > 1e12 {
            return Err(err(
                "sample_every_us",
                format!("{intervals} samples is too many"),
            ));
        }
        let samples = intervals as u64 + 1;
        let mut note = None;
        let t_last = intervals * every;
        if (t_last - t_end).abs() > 1e-9 * t_end {
            note = Some(format!(
                "t_end_us = {t_end} is not a multiple of sample_every_us = {every}: the run ends at the last sample, {t_last} µs"
            ));
        }
        let v_max = chain.v0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let t_c = chain.shortest_collision_time(v_max);
        let (dt, steps_per_sample) = match config.dt_us {
            TimeStep::Fixed(dt) => {
                if !(dt.is_finite() && dt > 0.0) {
                    return Err(err(
                        "dt_us",
                        format!("must be a number > 0 (µs) or \"auto\", got {dt}"),
                    ));
                }
                if dt > every * (1.0 + 1e-12) {
                    return Err(err(
                        "dt_us",
                        format!(
                            "{dt} µs is longer than the sample interval sample_every_us = {every}"
                        ),
                    ));
                }
                let ratio = every / dt;
                let steps = ratio.round();
                if (ratio - steps).abs() > 1e-6 * steps.max(1.0) {
                    return Err(err(
                        "sample_every_us",
                        format!(
                            "{every} µs is not a multiple of dt_us = {dt} ({ratio:.4} steps); choose a dt that divides it, or \"auto\""
                        ),
                    ));
                }
                if steps > 1e12 {
                    return Err(err(
                        "dt_us",
                        format!("{steps} steps per sample is too many"),
                    ));
                }
                // Steps are counted per sample, so the sample times stay
                // exact multiples of sample_every_us.
                (every / steps, steps as u64)
            }
            TimeStep::Auto => match t_c {
                Some(t_c) => {
                    let steps = (every / (t_c / AUTO_DT_DIVISOR)).ceil().max(1.0);
                    (every / steps, steps as u64)
                }
                // Nothing moves: one step per sample is exact.
                None => (every, 1),
            },
        };
        Ok(Plan {
            dt_us: dt,
            steps_per_sample,
            samples,
            sample_every_us: every,
            t_end_us: t_end,
            shortest_collision_time_us: t_c,
            note,
        })
    }
}
