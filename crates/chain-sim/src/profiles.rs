//! Profiles along a segment: a taper, a mass given outright, intruders.
//!
//! ```json
//! "grains": [
//!   {"count": 20, "radius_mm": 6.0, "material": "stainless-steel",
//!    "taper": {"ratio": 0.95}},
//!   {"count": 30, "radius_mm": 4.0, "material": "stainless-steel",
//!    "intruders": [{"grain": 10, "radius_mm": 6.0, "material": "boron-carbide"},
//!                  {"grain": 20, "mass_mg": 50.0}]}
//! ]
//! ```
//!
//! * `taper`: `{"ratio": q}`, q > 0: grain i of the segment (1-based) has
//!   radius R_i = R_1·q^{i−1} ([`taper_radius`]: q^{i−1} by repeated
//!   squaring in plain multiplications, the same bits on every machine and
//!   build), its mass from its own radius.
//! * `mass_mg`: every grain of the segment has this mass instead of
//!   ρ·(4/3)πR³ (the radius still sets the contacts).
//! * `intruders`: grains of the segment (1-based within it) that differ in
//!   `radius_mm`, `material` and/or `mass_mg` (what is not given is the
//!   segment's); an intruder's contacts take the segment's law.
//! * `disorder`: `{"of": "radius" | "mass", "distribution": "uniform" |
//!   "normal" | "lognormal", "width": w, "seed": s}`: each grain's radius
//!   (after the taper) or mass x̄ becomes x̄(1 + w u) with u uniform in
//!   [−1, 1) (the ensembles' `next_symmetric`), x̄(1 + w z) with z standard normal, or x̄ exp(w z); w < 1 for
//!   the first two (a draw ≤ 0 of the normal one is drawn again, and a
//!   grain that draws ≤ 0 64 times is refused), w ≤ 5 for the last. The
//!   draws are SplitMix64 seeded with s, in grain order, z by Box–Muller
//!   ([`crate::thermal::normal`]: √(−2 ln u₁) cos 2πu₂, the std libm's
//!   ln and cos); intruders keep their
//!   own values. The values drawn are in `chain.run`'s grain records, so a
//!   run is rerun from its record alone.
//!
//! [`write_out`] turns a segment with a profile into plain segments, one
//! per run of equal grains, before the chain is built (so that everything
//! downstream sees plain segments); a segment without one is borrowed as
//! it is.

use std::borrow::Cow;

use serde::{Deserialize, Serialize};

use crate::config::{MaterialSpec, Segment};
use crate::error::SimError;
use crate::numfmt::echo;
use crate::thermal::normal;

/// `"taper"` of a segment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TaperSpec {
    /// q > 0: R_i = R_1 q^{i−1}.
    pub ratio: f64,
}

/// `"disorder"` of a segment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DisorderSpec {
    /// `radius` or `mass`.
    #[schemars(extend("enum" = ["radius", "mass"]))]
    pub of: String,
    /// `uniform`, `normal` or `lognormal`.
    #[schemars(extend("enum" = ["uniform", "normal", "lognormal"]))]
    pub distribution: String,
    /// w, relative.
    pub width: f64,
    pub seed: u64,
}

/// The most times a normal draw that is ≤ 0 is drawn again.
pub const MAX_REDRAWS: u32 = 64;

impl DisorderSpec {
    /// Checks the spec; `field` names it (`grains[0].disorder`).
    fn check(&self, field: &str, source: &str) -> Result<(), SimError> {
        let err = |f: &str, problem: String| SimError::Config {
            path: source.into(),
            field: format!("{field}.{f}"),
            problem,
        };
        if self.of != "radius" && self.of != "mass" {
            return Err(err(
                "of",
                format!(
                    "expected radius or mass, got `{}`",
                    chain_io::clip(&self.of)
                ),
            ));
        }
        let most = match self.distribution.as_str() {
            "uniform" | "normal" => 1.0,
            "lognormal" => 5.0,
            other => {
                return Err(err(
                    "distribution",
                    format!(
                        "expected uniform, normal or lognormal, got `{}`",
                        chain_io::clip(other)
                    ),
                ));
            }
        };
        let open = self.distribution != "lognormal";
        if !(self.width.is_finite()
            && self.width > 0.0
            && (if open {
                self.width < most
            } else {
                self.width <= most
            }))
        {
            return Err(err(
                "width",
                format!(
                    "must be a number in (0, {most}{} for {}, got {}",
                    if open { ")" } else { "]" },
                    self.distribution,
                    echo(self.width)
                ),
            ));
        }
        Ok(())
    }

    /// The factors x/x̄ of `count` grains, in order.
    fn factors(&self, count: usize) -> Result<Vec<f64>, u32> {
        let mut rng = crate::ensemble::SplitMix64::new(self.seed);
        let w = self.width;
        let mut out = Vec::with_capacity(count);
        for i in 0..count {
            let f = match self.distribution.as_str() {
                "uniform" => 1.0 + w * rng.next_symmetric(),
                "lognormal" => (w * normal(&mut rng)).exp(),
                _ => {
                    let mut tries = 0;
                    loop {
                        let f = 1.0 + w * normal(&mut rng);
                        if f > 0.0 {
                            break f;
                        }
                        tries += 1;
                        if tries >= MAX_REDRAWS {
                            return Err(i as u32 + 1);
                        }
                    }
                }
            };
            out.push(f);
        }
        Ok(out)
    }
}

/// One of a segment's `"intruders"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Intruder {
    /// The grain within the segment, 1-based.
    pub grain: i64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_mm: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<MaterialSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_mg: Option<f64>,
}

/// Whether `seg` has a profile that [`write_out`] expands.
pub fn has_profile(seg: &Segment) -> bool {
    seg.taper.is_some() || !seg.intruders.is_empty() || seg.disorder.is_some()
}

/// `seg` as plain segments (no taper, no intruders), left to right: one
/// per grain of a taper, the stretches between intruders and each
/// intruder; `seg` itself, borrowed, when it has no profile. `field`
/// names it in errors (`grains[2]`).
pub fn write_out<'a>(
    seg: &'a Segment,
    field: &str,
    source: &str,
) -> Result<Vec<Cow<'a, Segment>>, SimError> {
    let err = |f: String, problem: String| SimError::Config {
        path: source.into(),
        field: format!("{field}.{f}"),
        problem,
    };
    if let Some(m) = seg.mass_mg
        && !(m.is_finite() && m > 0.0)
    {
        return Err(err(
            "mass_mg".into(),
            format!("must be a number > 0 (mg), got {}", echo(m)),
        ));
    }
    if !has_profile(seg) {
        return Ok(vec![Cow::Borrowed(seg)]);
    }
    let count = seg.count.max(0) as usize;
    let plain = Segment {
        taper: None,
        intruders: Vec::new(),
        disorder: None,
        ..seg.clone()
    };
    let drawn = disorder_factors(seg, count, field, source)?;
    // Per grain: its radius, and the intruder that replaces it.
    let radius = |i: usize| match &seg.taper {
        Some(t) => taper_radius(seg.radius_mm, t.ratio, i as u64),
        None => seg.radius_mm,
    };
    if let Some(t) = &seg.taper {
        check_taper(t.ratio, count, &radius, &err)?;
    }
    let by_grain = intruders_by_grain(seg, count, &err)?;
    // A mass drawn about the one the material gives, as the chain forms it.
    let density = match &drawn {
        Some((false, _)) if seg.mass_mg.is_none() => Some(
            crate::config::resolve_material(&seg.material, source, &format!("{field}.material"))?
                .density_mg_per_mm3,
        ),
        _ => None,
    };
    let material_mass =
        |r: f64| density.unwrap_or(f64::NAN) * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let grain = |i: usize| -> Segment {
        match by_grain[i] {
            Some(x) => Segment {
                count: 1,
                radius_mm: x.radius_mm.unwrap_or(radius(i)),
                material: x.material.clone().unwrap_or_else(|| seg.material.clone()),
                mass_mg: x.mass_mg.or(seg.mass_mg),
                ..plain.clone()
            },
            None => match &drawn {
                Some((true, f)) => Segment {
                    count: 1,
                    radius_mm: radius(i) * f[i],
                    ..plain.clone()
                },
                Some((false, f)) => Segment {
                    count: 1,
                    radius_mm: radius(i),
                    mass_mg: Some(f[i] * seg.mass_mg.unwrap_or_else(|| material_mass(radius(i)))),
                    ..plain.clone()
                },
                None => Segment {
                    count: 1,
                    radius_mm: radius(i),
                    ..plain.clone()
                },
            },
        }
    };
    Ok(runs((0..count).map(grain)))
}

/// Plain one-grain segments as runs: equal consecutive grains are one
/// segment of their count.
fn runs<'a>(grains: impl Iterator<Item = Segment>) -> Vec<Cow<'a, Segment>> {
    let mut out: Vec<Cow<'a, Segment>> = Vec::new();
    for g in grains {
        match out.last_mut() {
            Some(Cow::Owned(last))
                if Segment {
                    count: 1,
                    ..last.clone()
                } == g =>
            {
                last.count += 1;
            }
            _ => out.push(Cow::Owned(g)),
        }
    }
    out
}

/// The factors a segment's disorder draws, one per grain, and whether they
/// scale the radius (else the mass); `None` without disorder.
fn disorder_factors(
    seg: &Segment,
    count: usize,
    field: &str,
    source: &str,
) -> Result<Option<(bool, Vec<f64>)>, SimError> {
    Ok(match &seg.disorder {
        None => None,
        Some(d) => {
            let at = format!("{field}.disorder");
            d.check(&at, source)?;
            Some((
                d.of == "radius",
                d.factors(count).map_err(|grain| SimError::Config {
                    path: source.into(),
                    field: format!("{at}.width"),
                    problem: format!(
                        "grain {grain} drew a non-positive value {MAX_REDRAWS} times; narrow the width"
                    ),
                })?,
            ))
        }
    })
}

/// A taper's ratio is positive and keeps the radii, `radius(i)` of grain
/// i + 1, finite and at least [`MIN_RADIUS_MM`] down to grain `count`.
fn check_taper(
    ratio: f64,
    count: usize,
    radius: &dyn Fn(usize) -> f64,
    err: &dyn Fn(String, String) -> SimError,
) -> Result<(), SimError> {
    if !(ratio.is_finite() && ratio > 0.0) {
        return Err(err(
            "taper.ratio".into(),
            format!("must be a number > 0, got {}", echo(ratio)),
        ));
    }
    let last = radius(count.saturating_sub(1));
    if !(last.is_finite() && last >= MIN_RADIUS_MM && radius(0).is_finite()) {
        return Err(err(
            "taper.ratio".into(),
            format!(
                "takes grain {count}'s radius to {} mm; radii must stay finite and ≥ {MIN_RADIUS_MM:e} mm",
                echo(last)
            ),
        ));
    }
    Ok(())
}

/// Per grain of the segment, the intruder that replaces it, each checked
/// (a grain of the segment, one intruder a grain, radius and mass > 0).
fn intruders_by_grain<'a>(
    seg: &'a Segment,
    count: usize,
    err: &dyn Fn(String, String) -> SimError,
) -> Result<Vec<Option<&'a Intruder>>, SimError> {
    let mut by_grain: Vec<Option<&Intruder>> = vec![None; count];
    for (j, intruder) in seg.intruders.iter().enumerate() {
        let at = |f: &str| format!("intruders[{j}].{f}");
        let i = intruder.grain;
        if !(1..=count as i64).contains(&i) {
            return Err(err(
                at("grain"),
                format!("grain {i} is not one of the segment's 1..={count}"),
            ));
        }
        if by_grain[i as usize - 1].is_some() {
            return Err(err(
                at("grain"),
                format!("grain {i} is already an intruder"),
            ));
        }
        if let Some(r) = intruder.radius_mm
            && !(r.is_finite() && r > 0.0)
        {
            return Err(err(
                at("radius_mm"),
                format!("must be a number > 0 (mm), got {}", echo(r)),
            ));
        }
        if let Some(m) = intruder.mass_mg
            && !(m.is_finite() && m > 0.0)
        {
            return Err(err(
                at("mass_mg"),
                format!("must be a number > 0 (mg), got {}", echo(m)),
            ));
        }
        by_grain[i as usize - 1] = Some(intruder);
    }
    Ok(by_grain)
}

/// R_1·q^k: the radius of the grain k places down a taper. q^k by
/// repeated squaring, in plain multiplications (`powi` is not used: a
/// compiler may fold it for constant arguments to other bits than it
/// computes at run time).
pub fn taper_radius(r1: f64, q: f64, k: u64) -> f64 {
    let (mut power, mut base, mut k) = (1.0f64, q, k);
    while k > 0 {
        if k & 1 == 1 {
            power *= base;
        }
        base *= base;
        k >>= 1;
    }
    r1 * power
}

/// The smallest radius a taper may reach, mm (a nanometre).
pub const MIN_RADIUS_MM: f64 = 1e-6;

#[cfg(test)]
mod tests {
    use super::*;

    fn segment(json: &str) -> Segment {
        serde_json::from_str(json).unwrap()
    }

    #[test]
    fn a_taper_gives_each_grain_r1_q_to_the_i_minus_1() {
        let s = segment(
            r#"{"count": 5, "radius_mm": 6.0, "material": "stainless-steel", "taper": {"ratio": 0.9}}"#,
        );
        let out = write_out(&s, "grains[0]", "t").unwrap();
        let radii: Vec<f64> = out.iter().map(|s| s.radius_mm).collect();
        let exact: Vec<f64> = (0..5).map(|i| taper_radius(6.0, 0.9, i)).collect();
        assert_eq!(radii, exact);
        for (i, r) in radii.iter().enumerate() {
            let closed = 6.0 * 0.9f64.powf(i as f64);
            assert!(
                (r / closed - 1.0).abs() < 4.0 * f64::EPSILON,
                "{i}: {r} vs {closed}"
            );
        }
        assert!(out.iter().all(|s| s.count == 1 && s.taper.is_none()));
    }

    #[test]
    fn intruders_split_the_segment_where_they_sit() {
        let s = segment(
            r#"{"count": 6, "radius_mm": 4.0, "material": "stainless-steel",
                "intruders": [{"grain": 3, "mass_mg": 50.0}, {"grain": 6, "radius_mm": 6.0}]}"#,
        );
        let out = write_out(&s, "grains[0]", "t").unwrap();
        let got: Vec<(i64, f64, Option<f64>)> = out
            .iter()
            .map(|s| (s.count, s.radius_mm, s.mass_mg))
            .collect();
        assert_eq!(
            got,
            [
                (2, 4.0, None),
                (1, 4.0, Some(50.0)),
                (2, 4.0, None),
                (1, 6.0, None)
            ]
        );
    }

    fn drawn(json: &str) -> Vec<(f64, Option<f64>)> {
        let s = segment(&format!(
            r#"{{"count": 4000, "radius_mm": 4.0, "material": "stainless-steel", "disorder": {json}}}"#
        ));
        write_out(&s, "grains[0]", "t")
            .unwrap()
            .iter()
            .flat_map(|s| std::iter::repeat_n((s.radius_mm, s.mass_mg), s.count as usize))
            .collect()
    }

    /// Mean and standard deviation of `x`.
    fn moments(x: &[f64]) -> (f64, f64) {
        let n = x.len() as f64;
        let mean = x.iter().sum::<f64>() / n;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
        (mean, var.sqrt())
    }

    /// A seeded draw repeats and differs between seeds, and has the
    /// moments of its distribution: over 4000 grains the mean within 4
    /// standard errors, the spread within 5 % (its standard error is
    /// about 1.1 %).
    #[test]
    fn seeded_disorder_repeats_and_has_its_distributions_moments() {
        let w = 0.1;
        for (dist, sd) in [
            ("uniform", w / 3f64.sqrt()),
            ("normal", w),
            ("lognormal", w),
        ] {
            let spec = |seed: u64| {
                format!(
                    r#"{{"of": "radius", "distribution": "{dist}", "width": {w}, "seed": {seed}}}"#
                )
            };
            let a = drawn(&spec(7));
            assert_eq!(a, drawn(&spec(7)), "{dist}");
            assert_ne!(a, drawn(&spec(8)), "{dist}");
            let factors: Vec<f64> = a.iter().map(|(r, _)| r / 4.0).collect();
            let values: Vec<f64> = if dist == "lognormal" {
                factors.iter().map(|f| f.ln()).collect()
            } else {
                factors.iter().map(|f| f - 1.0).collect()
            };
            let (mean, spread) = moments(&values);
            let se = sd / (values.len() as f64).sqrt();
            assert!(mean.abs() < 4.0 * se, "{dist}: mean {mean} vs se {se}");
            assert!(
                (spread / sd - 1.0).abs() < 0.05,
                "{dist}: sd {spread} vs {sd}"
            );
        }
        // A mass disorder keeps the radius and draws about the material's mass.
        let m = drawn(r#"{"of": "mass", "distribution": "uniform", "width": 0.2, "seed": 1}"#);
        let rho = crate::materials::lookup("stainless-steel")
            .unwrap()
            .density_mg_per_mm3;
        let nominal = rho * 4.0 / 3.0 * std::f64::consts::PI * 4.0f64.powi(3);
        assert!(
            m.iter()
                .all(|(r, mass)| *r == 4.0 && (mass.unwrap() / nominal - 1.0).abs() <= 0.2)
        );
    }

    #[test]
    fn bad_profiles_name_their_field() {
        for (json, field) in [
            (r#""taper": {"ratio": 0}"#, "grains[1].taper.ratio"),
            (r#""taper": {"ratio": 1e-30}"#, "grains[1].taper.ratio"),
            (r#""mass_mg": -1"#, "grains[1].mass_mg"),
            (
                r#""intruders": [{"grain": 7}]"#,
                "grains[1].intruders[0].grain",
            ),
            (
                r#""intruders": [{"grain": 2}, {"grain": 2}]"#,
                "grains[1].intruders[1].grain",
            ),
            (
                r#""intruders": [{"grain": 2, "radius_mm": 0}]"#,
                "grains[1].intruders[0].radius_mm",
            ),
            (
                r#""intruders": [{"grain": 2, "mass_mg": 0}]"#,
                "grains[1].intruders[0].mass_mg",
            ),
            (
                r#""disorder": {"of": "density", "distribution": "normal", "width": 0.1, "seed": 1}"#,
                "grains[1].disorder.of",
            ),
            (
                r#""disorder": {"of": "mass", "distribution": "cauchy", "width": 0.1, "seed": 1}"#,
                "grains[1].disorder.distribution",
            ),
            (
                r#""disorder": {"of": "mass", "distribution": "uniform", "width": 1.0, "seed": 1}"#,
                "grains[1].disorder.width",
            ),
            (
                r#""disorder": {"of": "radius", "distribution": "lognormal", "width": 0, "seed": 1}"#,
                "grains[1].disorder.width",
            ),
        ] {
            let s = segment(&format!(
                r#"{{"count": 6, "radius_mm": 4.0, "material": "stainless-steel", {json}}}"#
            ));
            match write_out(&s, "grains[1]", "t") {
                Err(SimError::Config { field: f, .. }) => assert_eq!(f, field, "{json}"),
                other => panic!("{json}: {other:?}"),
            }
        }
    }
}
