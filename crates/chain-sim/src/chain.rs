//! From a run description to the chain that is simulated: per-grain radius,
//! mass and material; per-contact D and a (walls included); initial
//! velocities; and the time step and sampling plan.

use std::f64::consts::PI;

use chain_io::{
    ClockRecord, ContactKind, ContactRecord, GrainRecord, KickRecord, LaterKickRecord, WallRecord,
    WallsRecord,
};

use chain_physics::drive::{Motion, Profile};
use chain_physics::hertz;
use chain_physics::power_law::{self, Law};

use crate::config::{RunConfig, TimeStep, Wall, resolve_material, resolve_wall};
use crate::error::SimError;
use crate::loads::{self, Loads};
use crate::materials::Material;

/// The automatic time step is the shortest two-body collision time among
/// the contacts, at the largest initial speed, divided by this. Velocity
/// Verlet's energy error scales as (dt/t_c)²: on the N = 38 steel chain it
/// is 1.0e-6 at t_c/1180 and 4e-7 at t_c/2000, so 2000 keeps |ΔE/E| ≤ 1e-6
/// on the paper's systems with a margin (checked by the
/// `auto_dt_keeps_energy_error_below_1e_6_*` tests and the presets test).
/// docs/time-step.md compares the figures' numbers at t_c/250 … t_c/4000.
pub const AUTO_DT_DIVISOR: f64 = 2000.0;

pub use crate::materials::CLOCK_REFERENCE;

/// The largest kick speed accepted, mm/µs (1 km/s; the paper's kick is
/// 9.9·10⁻⁵): beyond it the collision times underflow the time step.
pub const MAX_KICK_MM_PER_US: f64 = 1.0;

/// The most grains one chain may have, over all its segments: tested (a
/// short run and `check` at this N, `make bench`). One member of this N
/// holds ≈ 1.8 GB once built (what `check` builds, 1.72 GB measured) and
/// ≈ 6.5 GB while it runs and writes (5.95 GB measured): about 320 bytes
/// per grain, ≈ 150 more per grain and member of an ensemble
/// ([`crate::cost::run_memory`], checked against the memory available
/// before anything is allocated).
pub const MAX_GRAINS: u64 = 20_000_000;

/// The resolved chain. Grains and contacts are kept as runs of identical
/// records (a homogeneous chain is one grain record and three contact
/// records whatever its N), with the per-grain masses and per-contact
/// prefactors expanded for the kernels.
#[derive(Debug, Clone)]
pub struct Chain {
    /// Runs of identical grains, left to right (`count` each).
    pub grains: Vec<GrainRecord>,
    /// The material of each record of `grains`.
    pub materials: Vec<Material>,
    pub walls: [Wall; 2],
    /// Runs of identical contacts 0..=N; contact k joins grain k and k+1
    /// (0 and N+1: the walls).
    pub contacts: Vec<ContactRecord>,
    /// Initial velocities of grains 1..=N.
    pub v0: Vec<f64>,
    /// The kicks after the start (`at_us` > 0), in time order.
    pub later_kicks: Vec<LaterKickRecord>,
    /// The static state's displacements when thermal displacements moved
    /// the grains off it (`loads.x0` holds the displaced ones).
    static_x: Option<Vec<f64>>,
    /// Gravity, damping and the static state ([`crate::loads`]); its
    /// `x0` are the initial displacements.
    pub loads: Loads,
    masses: Vec<f64>,
    prefactors: Vec<f64>,
}

impl Chain {
    pub fn len(&self) -> usize {
        self.masses.len()
    }

    pub fn is_empty(&self) -> bool {
        self.masses.is_empty()
    }

    /// m_1..m_N.
    pub fn masses(&self) -> Vec<f64> {
        self.masses.clone()
    }

    /// a_0..a_N.
    pub fn prefactors(&self) -> Vec<f64> {
        self.prefactors.clone()
    }

    /// The record of contact `k` (0..=N).
    pub fn contact(&self, k: usize) -> &ContactRecord {
        let at = self.contacts.partition_point(|c| c.contact as usize <= k);
        &self.contacts[at - 1]
    }

    /// The grain record and material of grain `i` (1-based).
    pub fn grain(&self, i: usize) -> (&GrainRecord, &Material) {
        let at = self.grains.partition_point(|g| g.grain as usize <= i);
        (&self.grains[at - 1], &self.materials[at - 1])
    }

    /// The chain as the contact law sees it (masses and prefactors, and
    /// each contact's law when a segment sets one): its energies, reduced
    /// masses and wall forces are `chain_physics`'s.
    ///
    /// With the loads: the walls where the static state puts them,
    /// gravity and each contact's damping.
    pub fn physics(&self) -> chain_physics::Chain {
        let physics = self.elastic_physics();
        if self.loads.is_none() {
            return physics;
        }
        let physics = physics
            .with_walls_at(self.loads.wall_x)
            .with_gravity(self.loads.gravity)
            .with_drives(self.loads.resolved_drives.clone());
        if self.loads.damping.is_empty() {
            return physics;
        }
        physics.with_damping(
            self.loads
                .damping
                .iter()
                .map(|d| d.as_ref().map(loads::law_of))
                .collect(),
        )
    }

    /// The masses and contact laws alone.
    fn elastic_physics(&self) -> chain_physics::Chain {
        if self.contacts.iter().all(|c| c.exponent.is_none()) {
            return chain_physics::Chain::new(self.masses(), self.prefactors());
        }
        let laws = self
            .contacts
            .iter()
            .flat_map(|c| std::iter::repeat_n(c.law(), c.count as usize))
            .collect();
        chain_physics::Chain::with_laws(self.masses(), laws)
    }

    /// The energy of the rest state the run starts from (0 without a
    /// static load), `physics` being this chain's [`Chain::physics`]:
    /// what the energy error is measured above.
    pub fn rest_energy(&self, physics: &chain_physics::Chain) -> f64 {
        if !self.loads.is_static() {
            return 0.0;
        }
        physics.potential(self.static_x.as_ref().unwrap_or(&self.loads.x0))
    }

    /// The shortest time the step must resolve: the two-body collision
    /// time at the largest initial speed ([`Chain::shortest_collision_time`]),
    /// half the period π√(μ/K) of every contact's small oscillation about
    /// a static state (K = p k δ₀^{p−1}), half the period of every sine
    /// drive, and 2μ/γ_eff for every damped
    /// contact (γ_eff = γ, or γ√δ for the viscoelastic model at the
    /// larger of δ₀ and δ_max); `None` when nothing moves or acts.
    pub fn shortest_time_scale(&self, v: f64) -> Option<f64> {
        let physics = self.physics();
        let mut best = collision_time_of(&physics, v);
        if self.loads.is_none() {
            return best;
        }
        let x0 = &self.loads.x0;
        let mut keep = |t: f64| {
            if t.is_finite() && t > 0.0 && best.is_none_or(|b| t < b) {
                best = Some(t);
            }
        };
        for d in &self.loads.resolved_drives {
            if let Motion::Displacement(Profile::Sine { omega, .. })
            | Motion::Velocity(Profile::Sine { omega, .. }) = d.motion
                && omega > 0.0
            {
                // Half the drive's period.
                keep(PI / omega);
            }
        }
        let stiffness = linearised_stiffnesses(&physics, x0);
        for (k, &stiff) in stiffness.iter().enumerate() {
            let law = physics.law(k);
            if law.stiffness <= 0.0 {
                continue;
            }
            let mu = physics.reduced_mass(k);
            let delta0 = physics.overlap_at(x0, k).max(0.0);
            if delta0 > 0.0 {
                keep(PI * (mu / stiff).sqrt());
            }
            if let Some(d) = physics.damping(k)
                && d.gamma > 0.0
            {
                let gamma = match d.model {
                    chain_physics::dissipation::Model::Viscous => d.gamma,
                    chain_physics::dissipation::Model::Viscoelastic => {
                        let dmax = if v > 0.0 {
                            power_law::max_overlap(law.exponent, mu, law.stiffness, v)
                        } else {
                            0.0
                        };
                        d.gamma * delta0.max(dmax).sqrt()
                    }
                };
                if gamma > 0.0 {
                    keep(2.0 * mu / gamma);
                }
            }
        }
        best
    }

    /// The shortest two-body collision time among the contacts at
    /// relative speed `v` (None when no contact can act or v = 0): Hertz's
    /// of a_k, or [`power_law::contact_time`] of each contact's law when
    /// some p ≠ 3/2.
    pub fn shortest_collision_time(&self, v: f64) -> Option<f64> {
        collision_time_of(&self.physics(), v)
    }

    /// The contact whose two-body Hertz collision at relative speed `v`
    /// compresses furthest against the radius of its smaller body: its
    /// index k (0..=N), δ_max = (½μv²/a)^{2/5} (`hertz::max_overlap`) and
    /// that radius (a grain's against a wall). `None` when no contact can
    /// act or v = 0.
    pub fn largest_overlap(&self, v: f64) -> Option<(usize, f64, f64)> {
        if v.is_nan() || v <= 0.0 {
            return None;
        }
        let n = self.len();
        let radius = |i: usize| self.grain(i).0.radius_mm;
        let mut best: Option<(usize, f64, f64)> = None;
        let mut last: Option<(f64, f64, f64, f64)> = None;
        for (k, &a) in self.prefactors.iter().enumerate() {
            if a.is_nan() || a <= 0.0 {
                continue;
            }
            let mu = match k {
                0 => hertz::reduced_mass_on_wall(self.masses[0]),
                k if k == n => hertz::reduced_mass_on_wall(self.masses[n - 1]),
                k => hertz::reduced_mass(self.masses[k - 1], self.masses[k]),
            };
            let r = match k {
                0 => radius(1),
                k if k == n => radius(n),
                k => radius(k).min(radius(k + 1)),
            };
            // Runs of identical contacts (a homogeneous chain's N − 1) cost
            // one evaluation.
            let delta = match last {
                Some((la, lmu, lr, d)) if la == a && lmu == mu && lr == r => d,
                _ => hertz::max_overlap(mu, a, v),
            };
            last = Some((a, mu, r, delta));
            if best.is_none_or(|(_, bd, br)| delta / r > bd / br) {
                best = Some((k, delta, r));
            }
        }
        best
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
        // Repeats written out, once; the counts and the total checked first,
        // on the compact form, before anything is allocated.
        let expanded = crate::segments::expand(&config.grains, source)?;
        let mut grains: Vec<GrainRecord> = Vec::new();
        let mut materials: Vec<Material> = Vec::new();
        // Per segment: (first grain, count, radius, material).
        let mut segments: Vec<(usize, usize, f64, Material)> = Vec::new();
        // Per segment: its contacts' law, None for Hertz of the materials.
        let mut laws: Vec<Option<Law>> = Vec::new();
        let mut first = 1usize;
        let mut pieces = Vec::with_capacity(expanded.len());
        for &(s, seg) in &expanded {
            for piece in crate::profiles::write_out(seg, &s.to_string(), source)? {
                pieces.push((s, piece));
            }
        }
        for (s, seg) in &pieces {
            let s = *s;
            if !(seg.radius_mm.is_finite() && seg.radius_mm > 0.0) {
                return Err(err(
                    format!("{s}.radius_mm"),
                    format!(
                        "must be a number > 0 (mm), got {}",
                        crate::numfmt::echo(seg.radius_mm)
                    ),
                ));
            }
            let material = resolve_material(&seg.material, source, &format!("{s}.material"))?;
            let mass = seg
                .mass_mg
                .unwrap_or(material.density_mg_per_mm3 * 4.0 / 3.0 * PI * seg.radius_mm.powi(3));
            if !(mass.is_finite() && mass > 0.0) {
                return Err(err(
                    format!("{s}"),
                    format!(
                        "the grain mass ρ·(4/3)πR³ = {mass} mg is not a positive finite number"
                    ),
                ));
            }
            let count = seg.count as usize;
            let record = GrainRecord {
                grain: first as u32,
                count: count as u32,
                stride: 1,
                radius_mm: seg.radius_mm,
                mass_mg: mass,
                material: material.record(),
            };
            match grains.last_mut() {
                // Equal consecutive segments are one run.
                Some(last)
                    if last.radius_mm == record.radius_mm
                        && last.mass_mg == record.mass_mg
                        && last.material == record.material =>
                {
                    last.count += count as u32;
                }
                _ => {
                    grains.push(record);
                    materials.push(material.clone());
                }
            }
            segments.push((first, count, seg.radius_mm, material));
            laws.push(seg.law(source, s)?);
            first += count;
        }
        let n = first - 1;
        let masses: Vec<f64> = grains
            .iter()
            .flat_map(|g| std::iter::repeat_n(g.mass_mg, g.count as usize))
            .collect();
        let left = resolve_wall(&config.walls.left, source, "walls.left")?;
        let right = resolve_wall(&config.walls.right, source, "walls.right")?;

        // Contacts as runs: the wall, within each segment its identical
        // grain–grain contacts, between segments one contact, the wall.
        let mut contacts: Vec<ContactRecord> = Vec::new();
        let mut push = |c: ContactRecord| match contacts.last_mut() {
            Some(last)
                if last.kind == c.kind
                    && last.d_mm_us2_per_mg == c.d_mm_us2_per_mg
                    && last.radius_eff_mm == c.radius_eff_mm
                    && last.a_mg_per_sqrt_mm_per_us2 == c.a_mg_per_sqrt_mm_per_us2
                    && last.exponent == c.exponent
                    && last.stiffness == c.stiffness
                    && last.contact + last.count == c.contact =>
            {
                last.count += c.count
            }
            _ => contacts.push(c),
        };
        let (_, _, r_first, m_first) = &segments[0];
        push(with_law(
            wall_contact(0, ContactKind::LeftWall, &left, m_first, *r_first),
            laws[0],
        ));
        for (i, (start, count, r, m)) in segments.iter().enumerate() {
            if i > 0 {
                // Between the last grain of the previous segment and this
                // one, with the previous (left) segment's law.
                let (_, _, r0, m0) = &segments[i - 1];
                push(with_law(
                    grain_contact(start - 1, 1, m0, *r0, m, *r),
                    laws[i - 1],
                ));
            }
            if *count > 1 {
                push(with_law(
                    grain_contact(*start, count - 1, m, *r, m, *r),
                    laws[i],
                ));
            }
        }
        let (_, _, r_last, m_last) = &segments[segments.len() - 1];
        push(with_law(
            wall_contact(n, ContactKind::RightWall, &right, m_last, *r_last),
            laws[segments.len() - 1],
        ));
        let prefactors: Vec<f64> = contacts
            .iter()
            .flat_map(|c| std::iter::repeat_n(c.a_mg_per_sqrt_mm_per_us2, c.count as usize))
            .collect();
        for c in &contacts {
            let a = c.a_mg_per_sqrt_mm_per_us2;
            if !(a.is_finite() && (a > 0.0 || c.kind == ContactKind::FreeEnd)) {
                return Err(err(
                    if c.contact == 0 {
                        "walls.left".into()
                    } else if c.contact as usize == n {
                        "walls.right".into()
                    } else {
                        "grains".into()
                    },
                    format!(
                        "contact {}: the Hertz prefactor a = {} is not a positive finite number (D = {} mm µs² mg⁻¹, R_eff = {} mm)",
                        c.contact,
                        crate::numfmt::echo(a),
                        c.d_mm_us2_per_mg
                            .map_or_else(|| "none".to_owned(), crate::numfmt::echo),
                        crate::numfmt::echo(c.radius_eff_mm)
                    ),
                ));
            }
        }

        if config.thermal.is_some() && config.initial_state.is_some() {
            return Err(err(
                "initial_state".into(),
                "a run starts from a thermal state or from a file's, not both".into(),
            ));
        }
        let from_file = config
            .initial_state
            .as_ref()
            .map(|spec| crate::initial_state::read(spec, &masses, source))
            .transpose()?;
        let mut v0 = match &config.thermal {
            None => from_file
                .as_ref()
                .map_or_else(|| vec![0.0; n], |s| s.v.clone()),
            Some(t) => {
                let e = t.kinetic_energy_mg_mm2_per_us2;
                if !(e.is_finite() && e > 0.0) {
                    return Err(err(
                        "thermal.kinetic_energy_mg_mm2_per_us2".into(),
                        format!("must be a number > 0, got {}", crate::numfmt::echo(e)),
                    ));
                }
                if n < 2 {
                    return Err(err(
                        "thermal".into(),
                        "one grain has no motion of zero momentum; a thermal state needs N ≥ 2"
                            .into(),
                    ));
                }
                let v = crate::thermal::velocities(&masses, t);
                if let Some(fastest) = v.iter().map(|v| v.abs()).reduce(f64::max)
                    && fastest > MAX_KICK_MM_PER_US
                {
                    return Err(err(
                        "thermal.kinetic_energy_mg_mm2_per_us2".into(),
                        format!(
                            "draws a grain at {} mm/µs; at most {MAX_KICK_MM_PER_US} mm/µs in size per grain",
                            crate::numfmt::echo(fastest)
                        ),
                    ));
                }
                v
            }
        };
        let mut later_kicks = Vec::new();
        for (i, kick) in config.kicks.iter().enumerate() {
            if kick.grain < 1 || kick.grain as usize > n {
                return Err(err(
                    format!("kicks[{i}].grain"),
                    format!("must be a grain index in 1..={n}, got {}", kick.grain),
                ));
            }
            if !(kick.v_mm_per_us.is_finite() && kick.v_mm_per_us.abs() <= MAX_KICK_MM_PER_US) {
                return Err(err(
                    format!("kicks[{i}].v_mm_per_us"),
                    format!(
                        "must be a finite number of at most {MAX_KICK_MM_PER_US} mm/µs in size, got {}",
                        crate::numfmt::echo(kick.v_mm_per_us)
                    ),
                ));
            }
            if let Some(at) = kick.at_us
                && at != 0.0
            {
                let every = config.sample_every_us;
                let on_grid = (at / every).round() * every - at;
                if !(at.is_finite() && at > 0.0 && on_grid.abs() <= 1e-9 * at) {
                    return Err(err(
                        format!("kicks[{i}].at_us"),
                        format!(
                            "must be a sample time (0 or a multiple of sample_every_us = {} µs), got {}",
                            crate::numfmt::echo(every),
                            crate::numfmt::echo(at)
                        ),
                    ));
                }
                later_kicks.push(LaterKickRecord {
                    grain: kick.grain as u32,
                    v_mm_per_us: kick.v_mm_per_us,
                    at_us: at,
                });
                continue;
            }
            // Two kicks on one grain add up, and the cap is on the sum.
            let v = &mut v0[kick.grain as usize - 1];
            *v += kick.v_mm_per_us;
            if v.abs() > MAX_KICK_MM_PER_US {
                return Err(err(
                    format!("kicks[{i}].v_mm_per_us"),
                    format!(
                        "the kicks on grain {} add up to {} mm/µs; at most {MAX_KICK_MM_PER_US} mm/µs in size per grain",
                        kick.grain,
                        crate::numfmt::echo(*v)
                    ),
                ));
            }
        }
        // In time order; kicks at one time act in the config's order.
        later_kicks.sort_by(|a, b| a.at_us.total_cmp(&b.at_us));
        let contacts = crate::contact_laws::apply(contacts, &config.contacts, n, source)?;
        let mut chain = Chain {
            grains,
            materials,
            walls: [left, right],
            contacts,
            v0,
            later_kicks,
            static_x: None,
            loads: Loads::default(),
            masses,
            prefactors,
        };
        chain.loads = loads::resolve(
            config,
            &loads::Context {
                physics: &chain.elastic_physics(),
                walls: [chain.walls[0] != Wall::Free, chain.walls[1] != Wall::Free],
                v_max: chain.v0.iter().fold(0.0f64, |m, v| m.max(v.abs())),
            },
            source,
        )?;
        if let Some(state) = from_file {
            // The file's displacements; a static load still places the walls.
            chain.loads.x0 = state.x;
        }
        if let Some(t) = config.thermal.as_ref().filter(|t| t.displacements) {
            chain.displace_thermally(t, &err)?;
        }
        chain.contacts = with_damping(std::mem::take(&mut chain.contacts), &chain.loads.damping);
        Ok(chain)
    }

    /// Adds the harmonic thermal displacements of `spec`
    /// ([`crate::thermal::displacements`]) to the static state: the
    /// contacts linearised at their static overlaps, which must be held
    /// closed by a static load, and stay closed.
    fn displace_thermally(
        &mut self,
        spec: &crate::thermal::ThermalSpec,
        err: &dyn Fn(String, String) -> SimError,
    ) -> Result<(), SimError> {
        let field = || "thermal.displacements".to_owned();
        if !self.loads.is_static() {
            return Err(err(
                field(),
                "needs a static load (precompression or gravity): an uncompressed chain has no harmonic modes".into(),
            ));
        }
        let physics = self.elastic_physics().with_walls_at(self.loads.wall_x);
        let x0 = &self.loads.x0;
        let stiffness = linearised_stiffnesses(&physics, x0);
        let u = crate::thermal::displacements(
            &stiffness,
            spec.kinetic_energy_mg_mm2_per_us2,
            spec.seed,
        )
        .map_err(|problem| err(field(), problem))?;
        let x: Vec<f64> = x0.iter().zip(&u).map(|(x, u)| x + u).collect();
        if let Some(k) =
            (0..=self.len()).find(|&k| stiffness[k] > 0.0 && physics.overlap_at(&x, k) <= 0.0)
        {
            return Err(err(
                field(),
                format!(
                    "the draw opens contact {k}: the thermal energy is too large for this static load (the displacements are harmonic)"
                ),
            ));
        }
        self.static_x = Some(std::mem::replace(&mut self.loads.x0, x));
        Ok(())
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
            d_w_mm_us2_per_mg: self.contact(k).d_mm_us2_per_mg,
            x_mm: {
                let x = self.loads.wall_x[usize::from(k != 0)];
                (x != 0.0).then_some(x)
            },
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

/// K_k = p k δ_k^{p−1} of every contact 0..=N linearised at the
/// displacements `x` (the walls where `physics` has them): the stiffness
/// of its small motions about a static state; 0 where the contact is open
/// or has no stiffness.
fn linearised_stiffnesses(physics: &chain_physics::Chain, x: &[f64]) -> Vec<f64> {
    (0..=physics.len())
        .map(|k| {
            let law = physics.law(k);
            let delta0 = physics.overlap_at(x, k);
            if delta0 > 0.0 && law.stiffness > 0.0 {
                chain_physics::statics::linearised_stiffness(law.exponent, law.stiffness, delta0)
            } else {
                0.0
            }
        })
        .collect()
}

/// `count` identical grain–grain contacts from contact `first` on, between
/// grains of materials `m1`, `m2` and radii `r1`, `r2`.
fn grain_contact(
    first: usize,
    count: usize,
    m1: &Material,
    r1: f64,
    m2: &Material,
    r2: f64,
) -> ContactRecord {
    let d = m1.prefactor_with(m2);
    let r_eff = hertz::effective_radius(r1, r2);
    ContactRecord {
        contact: first as u32,
        count: count as u32,
        stride: 1,
        kind: ContactKind::GrainGrain,
        d_mm_us2_per_mg: Some(d),
        radius_eff_mm: r_eff,
        a_mg_per_sqrt_mm_per_us2: hertz::prefactor(d, r_eff),
        exponent: None,
        stiffness: None,
        damping: None,
    }
}

/// [`Chain::shortest_collision_time`] of the chain `physics`.
fn collision_time_of(physics: &chain_physics::Chain, v: f64) -> Option<f64> {
    if v <= 0.0 {
        return None;
    }
    if !physics.is_hertz() {
        return (0..=physics.len())
            .map(|k| (k, physics.law(k)))
            .filter(|(_, law)| law.stiffness > 0.0)
            .map(|(k, law)| {
                power_law::contact_time(law.exponent, physics.reduced_mass(k), law.stiffness, v)
            })
            .min_by(f64::total_cmp);
    }
    physics
        .prefactors()
        .iter()
        .enumerate()
        .filter(|(_, a)| **a > 0.0)
        .map(|(k, &a)| hertz::contact_time(physics.reduced_mass(k), a, v))
        .min_by(f64::total_cmp)
}

/// The contact records with each contact's damping, runs split where the
/// damping changes (γ set from a restitution depends on the reduced mass,
/// which the other fields of a record do not fix).
fn with_damping(
    contacts: Vec<ContactRecord>,
    damping: &[Option<chain_io::DampingRecord>],
) -> Vec<ContactRecord> {
    if damping.is_empty() {
        return contacts;
    }
    crate::contact_laws::edit_each(contacts, |k, c| {
        c.damping = damping[k as usize].clone();
        Ok::<(), std::convert::Infallible>(())
    })
    .unwrap_or_else(|never| match never {})
}

/// `contact` with the law F = k δ^p of its segment recorded (`None`: the
/// Hertz law of its materials, nothing recorded); a free end keeps none.
fn with_law(mut contact: ContactRecord, law: Option<Law>) -> ContactRecord {
    if let Some(law) = law
        && contact.kind != ContactKind::FreeEnd
    {
        contact.exponent = Some(law.exponent);
        contact.stiffness = Some(law.stiffness);
    }
    contact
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
        count: 1,
        stride: 1,
        kind: if d.is_some() {
            kind
        } else {
            ContactKind::FreeEnd
        },
        d_mm_us2_per_mg: d,
        radius_eff_mm: r_eff,
        a_mg_per_sqrt_mm_per_us2: d.map_or(0.0, |d| hertz::prefactor(d, r_eff)),
        exponent: None,
        stiffness: None,
        damping: None,
    }
}

/// The largest overlap a run may reach, as a fraction of the radius of the
/// smaller body of the contact (a grain's against a wall), by the two-body
/// Hertz estimate at the largest initial speed: δ_max = (½μv²/a)^{2/5}
/// (`chain_physics::hertz::max_overlap`). Past it a run is refused (one
/// kick of 1 mm/µs on a steel grain against a wall of D_w = 19 reaches
/// 14 radii): the contact law describes overlaps small against the radii,
/// and at half the radius the spheres are no longer spheres.
pub const MAX_OVERLAP_OF_RADIUS: f64 = 0.5;
/// Past this fraction of the radius a run warns (the paper's kick of
/// 9.9·10⁻⁵ mm/µs reaches under 1 %).
pub const WARN_OVERLAP_OF_RADIUS: f64 = 0.1;

/// At most this many steps per sample interval.
pub const MAX_STEPS_PER_SAMPLE: f64 = 1e12;
/// At most this many steps in one run (the paper's literal dt = 10⁻⁵ µs
/// over 10⁶ µs is 10¹¹).
pub const MAX_STEPS: f64 = 1e15;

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
                format!(
                    "must be a number > 0 (µs), got {}",
                    crate::numfmt::echo(t_end)
                ),
            ));
        }
        let every = config.sample_every_us;
        if !(every.is_finite() && every > 0.0) {
            return Err(err(
                "sample_every_us",
                format!(
                    "must be a number > 0 (µs), got {}",
                    crate::numfmt::echo(every)
                ),
            ));
        }
        if every > t_end {
            return Err(err(
                "sample_every_us",
                format!(
                    "{} µs is longer than the run (t_end_us = {})",
                    crate::numfmt::echo(every),
                    crate::numfmt::echo(t_end)
                ),
            ));
        }
        let intervals = (t_end / every * (1.0 + 1e-12)).floor();
        if intervals.is_nan() || intervals > 1e12 {
            return Err(err(
                "sample_every_us",
                format!("{intervals:e} samples; at most 1e12"),
            ));
        }
        let samples = intervals as u64 + 1;
        let mut note = None;
        let t_last = intervals * every;
        if (t_last - t_end).abs() > 1e-9 * t_end {
            note = Some(format!(
                "t_end_us = {} is not a multiple of sample_every_us = {}: the run ends at the last sample, {} µs",
                crate::numfmt::echo(t_end),
                crate::numfmt::echo(every),
                crate::numfmt::echo(t_last)
            ));
        }
        // A later kick adds its velocity to whatever the grain has then:
        // its own size decides, as an initial kick's does.
        let v_max = chain
            .v0
            .iter()
            .chain(chain.later_kicks.iter().map(|k| &k.v_mm_per_us))
            .fold(0.0f64, |m, v| m.max(v.abs()));
        // A drive moves its target at up to its own speed, and a grain it
        // pushes at up to twice that.
        let v_max = v_max
            .max(2.0 * chain_physics::drive::largest_speed(&chain.loads.resolved_drives, t_end));
        let t_c = chain.shortest_time_scale(v_max);
        if let Some(t) = t_c
            && !(t.is_finite() && t > 0.0)
        {
            return Err(err(
                "kicks",
                format!(
                    "the shortest two-body collision time is {} µs: the kick speed {} mm/µs and the contacts' prefactors are beyond what double precision resolves",
                    crate::numfmt::echo(t),
                    crate::numfmt::echo(v_max)
                ),
            ));
        }
        // Hertz's law holds for overlaps small against the radii: the
        // two-body estimate at the largest initial speed decides.
        if let Some((k, delta, r)) = chain.largest_overlap(v_max) {
            let what = || {
                format!(
                    "kick {} mm/µs: contact {k} ({}) reaches δ_max ≈ {} mm, {}× the radius {} mm",
                    crate::numfmt::echo(v_max),
                    if k == 0 {
                        "the left wall".to_owned()
                    } else if k == chain.len() {
                        "the right wall".to_owned()
                    } else {
                        format!("grains {k} and {}", k + 1)
                    },
                    crate::numfmt::significant(delta, 3),
                    crate::numfmt::significant(delta / r, 2),
                    crate::numfmt::echo(r)
                )
            };
            if delta > MAX_OVERLAP_OF_RADIUS * r {
                return Err(err(
                    "kicks",
                    format!(
                        "{}; past {MAX_OVERLAP_OF_RADIUS}× Hertz fails: kick less",
                        what()
                    ),
                ));
            }
            if delta > WARN_OVERLAP_OF_RADIUS * r {
                let warning = format!(
                    "{}: Hertz's law assumes overlaps much smaller than the radius",
                    what()
                );
                note = Some(match note {
                    Some(n) => format!("{n}; {warning}"),
                    None => warning,
                });
            }
        }
        let (dt, steps_per_sample) = match config.dt_us {
            TimeStep::Fixed(dt) => {
                if !(dt.is_finite() && dt > 0.0) {
                    return Err(err(
                        "dt_us",
                        format!(
                            "must be a number > 0 (µs) or \"auto\", got {}",
                            crate::numfmt::echo(dt)
                        ),
                    ));
                }
                if dt > every * (1.0 + 1e-12) {
                    return Err(err(
                        "dt_us",
                        format!(
                            "{} µs is longer than the sample interval sample_every_us = {}",
                            crate::numfmt::echo(dt),
                            crate::numfmt::echo(every)
                        ),
                    ));
                }
                let ratio = every / dt;
                let steps = ratio.round();
                if (ratio - steps).abs() > 1e-6 * steps.max(1.0) {
                    return Err(err(
                        "sample_every_us",
                        format!(
                            "{} µs is not a multiple of dt_us = {} ({ratio:.4} steps); choose a dt that divides it, or \"auto\"",
                            crate::numfmt::echo(every),
                            crate::numfmt::echo(dt)
                        ),
                    ));
                }
                if steps > MAX_STEPS_PER_SAMPLE {
                    return Err(err(
                        "dt_us",
                        format!("{steps:e} steps per sample; at most {MAX_STEPS_PER_SAMPLE:e}"),
                    ));
                }
                // Steps are counted per sample, so the sample times stay
                // exact multiples of sample_every_us.
                (every / steps, steps as u64)
            }
            TimeStep::Auto => match t_c {
                Some(t_c) => {
                    let steps = (every / (t_c / AUTO_DT_DIVISOR)).ceil().max(1.0);
                    if !(steps.is_finite() && steps <= MAX_STEPS_PER_SAMPLE) {
                        return Err(err(
                            "sample_every_us",
                            format!(
                                "the automatic step t_c/{AUTO_DT_DIVISOR} = {:e} µs needs {steps:e} steps per sample of {} µs; at most {MAX_STEPS_PER_SAMPLE:e}",
                                t_c / AUTO_DT_DIVISOR,
                                crate::numfmt::echo(every)
                            ),
                        ));
                    }
                    (every / steps, steps as u64)
                }
                // Nothing moves: one step per sample is exact.
                None => (every, 1),
            },
        };
        if !(dt.is_finite() && dt > 0.0) {
            return Err(err("dt_us", format!("the time step came out as {dt} µs")));
        }
        match (samples - 1).checked_mul(steps_per_sample) {
            Some(total) if total as f64 <= MAX_STEPS => {}
            _ => {
                return Err(err(
                    "t_end_us",
                    format!(
                        "{samples} samples × {steps_per_sample} steps is more than the {MAX_STEPS:e} steps one run may take; shorten t_end_us or lengthen dt_us"
                    ),
                ));
            }
        }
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
