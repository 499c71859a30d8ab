//! Building a [`Chain`] from a run config: the grains' runs, the contacts
//! between them and the walls, the initial velocities and kicks, and the
//! loads, every field checked.

use std::f64::consts::PI;

use chain_io::{ContactKind, ContactRecord, GrainRecord, LaterKickRecord};

use chain_physics::hertz;
use chain_physics::power_law::Law;

use crate::config::{RunConfig, Wall, resolve_material, resolve_wall};
use crate::error::SimError;
use crate::loads::{self, Loads};
use crate::materials::Material;

use super::time_scales::linearised_stiffnesses;
use super::{Chain, MAX_KICK_MM_PER_US};

impl Chain {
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
        let GrainRuns {
            grains,
            materials,
            segments,
            laws,
            n,
        } = grain_runs(config, source)?;
        let masses: Vec<f64> = grains
            .iter()
            .flat_map(|g| std::iter::repeat_n(g.mass_mg, g.count as usize))
            .collect();
        let left = resolve_wall(&config.walls.left, source, "walls.left")?;
        let right = resolve_wall(&config.walls.right, source, "walls.right")?;

        let contacts = contact_runs(&segments, &laws, [&left, &right], n);
        let prefactors: Vec<f64> = contacts
            .iter()
            .flat_map(|c| std::iter::repeat_n(c.a_mg_per_sqrt_mm_per_us2, c.count as usize))
            .collect();
        check_prefactors(&contacts, n, &err)?;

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
            Some(t) => thermal_velocities(t, &masses, &err)?,
        };
        let later_kicks = apply_kicks(config, &mut v0, n, &err)?;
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
        chain.resolve_loads(config, from_file, source, &err)?;
        Ok(chain)
    }

    /// Resolves the loads of `config` ([`crate::loads::resolve`]) on the
    /// elastic chain; then the initial displacements are the file's, when
    /// a run starts from one, or the thermal ones, and each contact record
    /// carries its damping.
    fn resolve_loads(
        &mut self,
        config: &RunConfig,
        from_file: Option<crate::initial_state::State>,
        source: &str,
        err: &dyn Fn(String, String) -> SimError,
    ) -> Result<(), SimError> {
        self.loads = loads::resolve(
            config,
            &loads::Context {
                physics: &self.elastic_physics(),
                walls: [self.walls[0] != Wall::Free, self.walls[1] != Wall::Free],
                v_max: self.v0.iter().fold(0.0f64, |m, v| m.max(v.abs())),
            },
            source,
        )?;
        if let Some(state) = from_file {
            // The file's displacements; a static load still places the walls.
            self.loads.x0 = state.x;
        }
        if let Some(t) = config.thermal.as_ref().filter(|t| t.displacements) {
            self.displace_thermally(t, err)?;
        }
        self.contacts = with_damping(std::mem::take(&mut self.contacts), &self.loads.damping);
        Ok(())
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
}

/// The grains of a config as runs of identical records, with per segment
/// its span, radius and material and its contacts' law.
struct GrainRuns {
    grains: Vec<GrainRecord>,
    /// The material of each record of `grains`.
    materials: Vec<Material>,
    /// Per segment: (first grain, count, radius, material).
    segments: Vec<(usize, usize, f64, Material)>,
    /// Per segment: its contacts' law, None for Hertz of the materials.
    laws: Vec<Option<Law>>,
    /// The number of grains.
    n: usize,
}

/// The segments of `config.grains`, repeats and profiles written out, each
/// checked (radius, material, mass, law); equal consecutive segments are
/// one run.
fn grain_runs(config: &RunConfig, source: &str) -> Result<GrainRuns, SimError> {
    let err = |field: String, problem: String| SimError::Config {
        path: source.into(),
        field,
        problem,
    };
    // Repeats written out, once; the counts and the total checked first,
    // on the compact form, before anything is allocated.
    let expanded = crate::segments::expand(&config.grains, source)?;
    let mut grains: Vec<GrainRecord> = Vec::new();
    let mut materials: Vec<Material> = Vec::new();
    let mut segments: Vec<(usize, usize, f64, Material)> = Vec::new();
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
                format!("the grain mass ρ·(4/3)πR³ = {mass} mg is not a positive finite number"),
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
    Ok(GrainRuns {
        grains,
        materials,
        segments,
        laws,
        n: first - 1,
    })
}

/// The contacts of the grain runs as runs: the wall, within each segment
/// its identical grain–grain contacts, between segments one contact, the
/// wall.
fn contact_runs(
    segments: &[(usize, usize, f64, Material)],
    laws: &[Option<Law>],
    [left, right]: [&Wall; 2],
    n: usize,
) -> Vec<ContactRecord> {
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
        wall_contact(0, ContactKind::LeftWall, left, m_first, *r_first),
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
        wall_contact(n, ContactKind::RightWall, right, m_last, *r_last),
        laws[segments.len() - 1],
    ));
    contacts
}

/// Every contact's Hertz prefactor is positive and finite (a free end's is
/// 0); an error names the wall, or the grains, it belongs to.
fn check_prefactors(
    contacts: &[ContactRecord],
    n: usize,
    err: &dyn Fn(String, String) -> SimError,
) -> Result<(), SimError> {
    for c in contacts {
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
    Ok(())
}

/// The velocities of a thermal state of `spec` for grains of `masses`
/// ([`crate::thermal::velocities`]), its energy and fastest grain checked.
fn thermal_velocities(
    spec: &crate::thermal::ThermalSpec,
    masses: &[f64],
    err: &dyn Fn(String, String) -> SimError,
) -> Result<Vec<f64>, SimError> {
    let e = spec.kinetic_energy_mg_mm2_per_us2;
    if !(e.is_finite() && e > 0.0) {
        return Err(err(
            "thermal.kinetic_energy_mg_mm2_per_us2".into(),
            format!("must be a number > 0, got {}", crate::numfmt::echo(e)),
        ));
    }
    if masses.len() < 2 {
        return Err(err(
            "thermal".into(),
            "one grain has no motion of zero momentum; a thermal state needs N ≥ 2".into(),
        ));
    }
    let v = crate::thermal::velocities(masses, spec);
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
    Ok(v)
}

/// Adds the config's kicks at t = 0 to `v0`, each grain's sum capped, and
/// returns the later ones, in time order (kicks at one time act in the
/// config's order).
fn apply_kicks(
    config: &RunConfig,
    v0: &mut [f64],
    n: usize,
    err: &dyn Fn(String, String) -> SimError,
) -> Result<Vec<LaterKickRecord>, SimError> {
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
    later_kicks.sort_by(|a, b| a.at_us.total_cmp(&b.at_us));
    Ok(later_kicks)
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
