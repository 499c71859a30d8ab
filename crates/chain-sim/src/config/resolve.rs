//! Resolving the materials and walls a run description names: a preset
//! material by name or an inline one, a wall of a material, of a given
//! prefactor or free.

use super::{MaterialSpec, Wall, WallSpec};
use crate::error::SimError;
use crate::materials::{self, Material};

/// Resolves a material spec; `field` names it in errors.
pub fn resolve_material(
    spec: &MaterialSpec,
    source: &str,
    field: &str,
) -> Result<Material, SimError> {
    let err = |problem: String| SimError::Config {
        path: source.into(),
        field: field.into(),
        problem,
    };
    match spec {
        MaterialSpec::Named(name) => materials::lookup(name)
            .cloned()
            .ok_or_else(|| err(materials::unknown(name))),
        MaterialSpec::Inline(m) => {
            if !(m.youngs_gpa.is_finite() && m.youngs_gpa > 0.0) {
                return Err(err(format!(
                    "youngs_gpa must be > 0, got {}",
                    crate::numfmt::echo(m.youngs_gpa)
                )));
            }
            if !(m.poisson > -1.0 && m.poisson <= 0.5) {
                return Err(err(format!(
                    "poisson must be in (-1, 0.5], got {}",
                    crate::numfmt::echo(m.poisson)
                )));
            }
            if !(m.density_mg_per_mm3.is_finite() && m.density_mg_per_mm3 > 0.0) {
                return Err(err(format!(
                    "density_mg_per_mm3 must be > 0, got {}",
                    crate::numfmt::echo(m.density_mg_per_mm3)
                )));
            }
            Ok(Material::inline(
                m.youngs_gpa,
                m.poisson,
                m.density_mg_per_mm3,
            ))
        }
    }
}

/// Resolves a wall spec: exactly one of `material`, `d_w`, `free: true`.
pub fn resolve_wall(spec: &WallSpec, source: &str, field: &str) -> Result<Wall, SimError> {
    let err = |f: &str, problem: String| SimError::Config {
        path: source.into(),
        field: if f.is_empty() {
            field.to_owned()
        } else {
            format!("{field}.{f}")
        },
        problem,
    };
    let given = [
        spec.material.is_some(),
        spec.d_w.is_some(),
        spec.free.is_some(),
    ]
    .iter()
    .filter(|b| **b)
    .count();
    if given != 1 {
        return Err(err(
            "",
            "expected exactly one of {\"material\": NAME}, {\"d_w\": NUMBER} or {\"free\": true}"
                .into(),
        ));
    }
    if let Some(m) = &spec.material {
        return Ok(Wall::Material(resolve_material(
            m,
            source,
            &format!("{field}.material"),
        )?));
    }
    if let Some(d) = spec.d_w {
        if !(d.is_finite() && d > 0.0) {
            return Err(err(
                "d_w",
                format!(
                    "must be a number > 0 (mm µs² mg⁻¹), got {}",
                    crate::numfmt::echo(d)
                ),
            ));
        }
        return Ok(Wall::Prefactor(d));
    }
    match spec.free {
        Some(true) => Ok(Wall::Free),
        _ => Err(err(
            "free",
            "only `true` is meaningful; give a wall instead".into(),
        )),
    }
}
