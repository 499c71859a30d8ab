//! Materials: Table I of the paper, shipped in `data/materials.csv` and
//! compiled into the binary so that it runs anywhere.
//!
//! The elastic arithmetic (Eq. (2), ρD, the clock factor) is
//! `chain_physics::elastic`'s; this module only looks materials up.
//!
//! ```
//! use chain_sim::materials::lookup;
//!
//! let steel = lookup("stainless-steel").unwrap();
//! assert!((steel.prefactor_with(steel) - 0.0071).abs() < 1e-4); // D_g of Sec. III
//! assert_eq!(steel.clock().factor, 1.0); // the reference runs on its own clock
//! let teflon = lookup("teflon").unwrap();
//! assert!((teflon.clock().factor - 3.994).abs() < 1e-3);
//! ```

use std::sync::OnceLock;

use chain_io::ClockRecord;
use chain_physics::elastic;

/// The material whose clock the clock factors are measured against.
pub const CLOCK_REFERENCE: &str = "stainless-steel";

/// The CSV as committed (comment lines start with `#`).
pub const MATERIALS_CSV: &str = include_str!("../../../data/materials.csv");

/// Elastic constants of one material, in the toolkit's units
/// (1 GPa = 1 mg mm⁻¹ µs⁻²).
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// Table I slug such as `stainless-steel`; `None` for an inline material.
    pub slug: Option<String>,
    /// The name the paper prints (`Stainless steel`).
    pub name: String,
    /// Young's modulus E, GPa.
    pub youngs_gpa: f64,
    /// Poisson's ratio σ.
    pub poisson: f64,
    /// Density ρ, mg/mm³.
    pub density_mg_per_mm3: f64,
    /// The paper's ρD column, kept to check the table against Eq. (2).
    pub rho_d_paper: Option<f64>,
}

impl Material {
    /// An inline material given by its constants.
    pub fn inline(youngs_gpa: f64, poisson: f64, density_mg_per_mm3: f64) -> Self {
        Material {
            slug: None,
            name: "inline".into(),
            youngs_gpa,
            poisson,
            density_mg_per_mm3,
            rho_d_paper: None,
        }
    }

    /// (1 − σ²)/Y: this material's half of the bracket in Eq. (2).
    pub fn compliance(&self) -> f64 {
        elastic::compliance(self.youngs_gpa, self.poisson)
    }

    /// D of Eq. (2) for a contact of this material with `other` (a grain or
    /// a wall), mm µs² mg⁻¹.
    pub fn prefactor_with(&self, other: &Material) -> f64 {
        elastic::contact_d(self.compliance(), other.compliance())
    }

    /// ρD for two grains of this material, (mm/µs)⁻², the paper's sort key.
    pub fn rho_d(&self) -> f64 {
        elastic::rho_d(self.density_mg_per_mm3, self.prefactor_with(self))
    }

    /// The clock of a homogeneous chain of this material against
    /// [`CLOCK_REFERENCE`]: factor (ρD/ρD_steel)^{2/5}.
    pub fn clock(&self) -> ClockRecord {
        let reference = lookup(CLOCK_REFERENCE).expect("Table I has the reference material");
        let (rho_d, rho_d_ref) = (self.rho_d(), reference.rho_d());
        ClockRecord {
            reference: CLOCK_REFERENCE.into(),
            rho_d_reference_us2_per_mm2: rho_d_ref,
            rho_d_us2_per_mm2: rho_d,
            factor: elastic::clock_factor(rho_d, rho_d_ref),
        }
    }

    /// The record written into a trajectory's metadata.
    pub fn record(&self) -> chain_io::MaterialRecord {
        chain_io::MaterialRecord {
            name: self.slug.clone(),
            youngs_gpa: self.youngs_gpa,
            poisson: self.poisson,
            density_mg_per_mm3: self.density_mg_per_mm3,
        }
    }
}

/// All rows of Table I, hardest first.
pub fn table() -> &'static [Material] {
    static TABLE: OnceLock<Vec<Material>> = OnceLock::new();
    TABLE.get_or_init(|| parse_csv(MATERIALS_CSV).expect("data/materials.csv is valid"))
}

/// Looks a material up by slug, ignoring case (and `_` for `-`).
pub fn lookup(name: &str) -> Option<&'static Material> {
    let wanted = name.trim().to_ascii_lowercase().replace('_', "-");
    table()
        .iter()
        .find(|m| m.slug.as_deref() == Some(wanted.as_str()))
}

/// The problem with an unknown material `name`, for an error message: the
/// three known slugs closest to it (by edit distance, a slug that contains
/// it or that it contains first), not all of Table I.
pub fn unknown(name: &str) -> String {
    let wanted = name.trim().to_ascii_lowercase().replace('_', "-");
    let mut slugs: Vec<(usize, &str)> = table()
        .iter()
        .filter_map(|m| m.slug.as_deref())
        .map(|s| {
            let inside = !wanted.is_empty() && (s.contains(&wanted) || wanted.contains(s));
            (
                if inside {
                    0
                } else {
                    1 + edit_distance(&wanted, s)
                },
                s,
            )
        })
        .collect();
    slugs.sort();
    let closest: Vec<&str> = slugs.iter().take(3).map(|(_, s)| *s).collect();
    format!(
        "unknown material `{}`; closest: {} (`chain-sim materials` lists all {})",
        chain_io::clip(name),
        closest.join(", "),
        slugs.len()
    )
}

/// Levenshtein distance of two names, in characters.
pub(crate) fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let above = row[j + 1];
            row[j + 1] = (above + 1)
                .min(row[j] + 1)
                .min(diagonal + usize::from(ca != *cb));
            diagonal = above;
        }
    }
    row[b.len()]
}

/// Parses the materials CSV: header `slug,name,youngs_gpa,poisson,density_mg_per_mm3,rho_d_paper`,
/// `#` comment lines, names may be double-quoted.
pub fn parse_csv(text: &str) -> Result<Vec<Material>, String> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let (_, header) = lines.next().ok_or("no header line")?;
    let expected = "slug,name,youngs_gpa,poisson,density_mg_per_mm3,rho_d_paper";
    if header.trim() != expected {
        return Err(format!("header is `{header}`, expected `{expected}`"));
    }
    let mut out = Vec::new();
    for (lineno, line) in lines {
        let fields = split_csv_line(line);
        if fields.len() != 6 {
            return Err(format!(
                "line {}: expected 6 fields, found {}",
                lineno + 1,
                fields.len()
            ));
        }
        let num = |i: usize, what: &str| -> Result<f64, String> {
            fields[i].trim().parse::<f64>().map_err(|_| {
                format!(
                    "line {}: {what} `{}` is not a number",
                    lineno + 1,
                    fields[i]
                )
            })
        };
        out.push(Material {
            slug: Some(fields[0].trim().to_ascii_lowercase()),
            name: fields[1].trim().to_owned(),
            youngs_gpa: num(2, "youngs_gpa")?,
            poisson: num(3, "poisson")?,
            density_mg_per_mm3: num(4, "density_mg_per_mm3")?,
            rho_d_paper: Some(num(5, "rho_d_paper")?),
        });
    }
    Ok(out)
}

fn split_csv_line(line: &str) -> Vec<String> {
    let mut fields = Vec::new();
    let mut current = String::new();
    let mut quoted = false;
    for ch in line.chars() {
        match ch {
            '"' => quoted = !quoted,
            ',' if !quoted => fields.push(std::mem::take(&mut current)),
            _ => current.push(ch),
        }
    }
    fields.push(current);
    fields
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An unknown material is answered with the closest names, not all
    /// eighteen, in a short line.
    #[test]
    fn unknown_materials_suggest_the_closest() {
        let m = unknown("stainles_steel");
        assert!(m.contains("closest: stainless-steel,"), "{m}");
        assert!(unknown("Steel").contains("closest: stainless-steel,"));
        assert!(unknown("polyurethane").contains("closest: polyurethane-i"));
        assert!(!m.contains("diamond"), "{m}");
        assert_eq!(m.matches(", ").count(), 2, "{m}");
        let long = unknown(&"x".repeat(5000));
        assert!(long.chars().count() < 200, "{long}");
        let named = table().iter().filter(|m| m.slug.is_some()).count();
        assert!(long.contains(&format!("lists all {named}")), "{long}");
    }

    #[test]
    fn table_has_the_papers_eighteen_rows() {
        assert_eq!(table().len(), 18);
        assert_eq!(table()[0].slug.as_deref(), Some("diamond"));
        assert_eq!(table()[17].slug.as_deref(), Some("silicone-rubber"));
        assert_eq!(lookup("Rubber-Hard").unwrap().name, "Rubber, hard");
        assert_eq!(lookup("stainless_steel").unwrap().youngs_gpa, 193.0);
        assert!(lookup("unobtainium").is_none());
    }

    /// Eq. (2) recomputed from Y, σ, ρ reproduces the paper's ρD column.
    #[test]
    fn rho_d_matches_the_papers_column_within_0_3_percent() {
        for m in table() {
            let paper = m.rho_d_paper.unwrap();
            let rel = (m.rho_d() / paper - 1.0).abs();
            assert!(
                rel < 0.003,
                "{}: ρD = {} vs paper {} ({:.3} %)",
                m.name,
                m.rho_d(),
                paper,
                rel * 100.0
            );
        }
    }

    /// The paper's quoted prefactors: steel D_g = 0.0071, steel grain on a
    /// rubber wall D_w ≈ 19, on a diamond wall 0.0041.
    #[test]
    fn quoted_prefactors() {
        let steel = lookup("stainless-steel").unwrap();
        let rubber = lookup("rubber-hard").unwrap();
        let diamond = lookup("diamond").unwrap();
        assert!((steel.prefactor_with(steel) - 0.0071).abs() < 0.0001);
        assert!((steel.prefactor_with(rubber) - 19.0).abs() < 0.3);
        assert!((steel.prefactor_with(diamond) - 0.0041).abs() < 0.0001);
    }

    #[test]
    fn bad_csv_is_reported_with_its_line() {
        let err = parse_csv(
            "slug,name,youngs_gpa,poisson,density_mg_per_mm3,rho_d_paper\nx,X,abc,0.3,1,1\n",
        )
        .unwrap_err();
        assert!(err.contains("line 2") && err.contains("abc"), "{err}");
    }
}
