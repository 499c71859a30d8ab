//! `forces`: per sample, member and contact the overlap, the elastic force
//! k δ^p, the damping's share and the whole compressive force, from the
//! laws the run record holds (`chain_physics::power_law`,
//! `chain_physics::dissipation`) — what TaperChain's interface output
//! gives its users. The walls are where the run put them (a driven wall
//! where each sample has it; a damped contact with a driven wall is
//! refused, the trajectory not carrying the wall's velocity), and the damping
//! takes the sample's own velocities, as the engine does at the start of a
//! step, so a row is the force the integrator applied there.
//!
//! ```
//! use chain_analyze::contact_force;
//! use chain_physics::Chain;
//! // One grain pressed 0.01 mm into the right wall (a = 2): F = (5/2)·2·δ^{3/2}.
//! let chain = Chain::new(vec![1.0], vec![2.0, 2.0]);
//! let f = contact_force(&chain, &[0.01], &[0.0], 1);
//! assert_eq!(f.overlap_mm, 0.01);
//! assert!((f.force_mg_mm_per_us2 - 5.0 * 0.001).abs() < 1e-15);
//! assert_eq!(f.damping_force_mg_mm_per_us2, 0.0);
//! ```

use chain_io::Frame;
use chain_io::tables::forces::{Results, Row, Rows};
use chain_physics::Chain;
use serde_json::json;

use crate::analysis::{Context, MemberInfo, MemberState, Needs, PerMember, TimeRange};
use crate::error::{Error, Result};

/// One contact's state at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactForce {
    /// δ, mm (negative when the contact is open).
    pub overlap_mm: f64,
    /// The contact law's force k δ^p at the closed overlap, mg mm/µs².
    pub elastic_force_mg_mm_per_us2: f64,
    /// The damping's share: the whole force less the elastic, mg mm/µs².
    pub damping_force_mg_mm_per_us2: f64,
    /// The whole compressive force, as the integrator applies it, mg mm/µs².
    pub force_mg_mm_per_us2: f64,
}

/// Contact `k`'s overlap and forces at displacements `x` and velocities
/// `v` (grains 1..=N).
pub fn contact_force(chain: &Chain, x: &[f64], v: &[f64], k: usize) -> ContactForce {
    let n = chain.len();
    let delta = chain.overlap_at(x, k);
    let law = chain.law(k);
    let closed = if delta > 0.0 { delta } else { 0.0 };
    let elastic = law.force(closed);
    let force = match chain.damping(k) {
        Some(d) => {
            let left = if k == 0 { 0.0 } else { v[k - 1] };
            let right = if k == n { 0.0 } else { v[k] };
            d.total(elastic, closed, left - right)
        }
        None => elastic,
    };
    ContactForce {
        overlap_mm: delta,
        elastic_force_mg_mm_per_us2: elastic,
        damping_force_mg_mm_per_us2: force - elastic,
        force_mg_mm_per_us2: force,
    }
}

/// Contact forces member by member.
pub type Forces = PerMember<ForcesMember>;

/// One member's share of [`Forces`].
#[derive(Debug, Clone)]
pub struct ForcesMember {
    chain: Chain,
    member: u32,
    range: TimeRange,
    contacts: Vec<u32>,
    samples: u64,
    /// (F, contact, t) of the largest force so far.
    max: Option<(f64, u32, f64)>,
}

impl Forces {
    /// Rows of `contacts` (0..=N each; checked) over `range`.
    pub fn new(ctx: &Context, range: TimeRange, contacts: Vec<u32>) -> Result<Forces> {
        let n = ctx.chain.len() as u32;
        let drives = ctx.chain.drives();
        for (slot, k) in [(0, 0), (n as usize + 1, n as usize)] {
            if drives.iter().any(|d| d.slot == slot) && ctx.chain.damping(k).is_some() {
                return Err(Error::input(
                    &ctx.input,
                    format!(
                        "contact {k} is damped against a driven wall, whose velocity the trajectory does not carry; forces cannot give its damping force"
                    ),
                ));
            }
        }
        if let Some(bad) = contacts.iter().find(|&&k| k > n) {
            return Err(Error::input(
                &ctx.input,
                format!("--contacts: contact {bad} is not one of 0..={n} (0 and N are the walls)"),
            ));
        }
        let proto = ForcesMember {
            chain: ctx.chain.clone(),
            member: 0,
            range,
            contacts,
            samples: 0,
            max: None,
        };
        Ok(PerMember::from_proto(proto, Some(ctx)))
    }
}

impl MemberState for ForcesMember {
    type Rows = Rows;
    type Results = Results;
    type Pooled = ();

    fn name(&self) -> &'static str {
        "forces"
    }
    fn needs(&self) -> Needs {
        Needs { x: true, v: true }
    }
    fn parameters(&self) -> serde_json::Value {
        json!({"from_us": self.range.from_us, "to_us": self.range.to_us, "contacts": self.contacts})
    }
    fn for_member(&self, _slot: usize, member: u32, _info: Option<&MemberInfo>) -> Result<Self> {
        Ok(ForcesMember {
            member,
            ..self.clone()
        })
    }
    fn push(&mut self, frame: &Frame<'_>, rows: &mut Rows) -> Result<()> {
        if !self.range.contains(frame.t_us) {
            return Ok(());
        }
        self.samples += 1;
        // A driven wall is where the sample has it.
        let walls = frame.scalars.walls_or(self.chain.wall_x());
        let moved = (walls != self.chain.wall_x()).then(|| self.chain.clone().with_walls_at(walls));
        let chain = moved.as_ref().unwrap_or(&self.chain);
        for &k in &self.contacts {
            let f = contact_force(chain, frame.x_mm, frame.v_mm_per_us, k as usize);
            if self.max.is_none_or(|(m, _, _)| f.force_mg_mm_per_us2 > m) {
                self.max = Some((f.force_mg_mm_per_us2, k, frame.t_us));
            }
            rows.push(Row {
                t_us: frame.t_us,
                member: self.member,
                contact: k,
                overlap_mm: f.overlap_mm,
                elastic_force_mg_mm_per_us2: f.elastic_force_mg_mm_per_us2,
                damping_force_mg_mm_per_us2: f.damping_force_mg_mm_per_us2,
                force_mg_mm_per_us2: f.force_mg_mm_per_us2,
            });
        }
        Ok(())
    }
    fn finish(&mut self, _rows: &mut Rows) -> Result<Results> {
        Ok(Results {
            from_us: self.range.from_us,
            to_us: self.range.to_us,
            samples: self.samples,
            contacts: self.contacts.clone(),
            max_force_mg_mm_per_us2: self.max.map(|m| m.0),
            max_force_contact: self.max.map(|m| m.1),
            max_force_t_us: self.max.map(|m| m.2),
        })
    }
}

/// The contacts of a `--contacts` list: numbers and inclusive ranges
/// separated by commas (`0,19-21,38`), in the order given, each once;
/// `None` for an empty or malformed list (the caller names the option).
pub fn parse_contacts(text: &str) -> Option<Vec<u32>> {
    let mut out: Vec<u32> = Vec::new();
    for part in text.split(',') {
        let part = part.trim();
        let (a, b) = match part.split_once('-') {
            Some((a, b)) => (a.trim().parse().ok()?, b.trim().parse().ok()?),
            None => {
                let k: u32 = part.parse().ok()?;
                (k, k)
            }
        };
        if a > b || (b - a) > 20_000_000 {
            return None;
        }
        for k in a..=b {
            if !out.contains(&k) {
                out.push(k);
            }
        }
    }
    (!out.is_empty()).then_some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use chain_physics::dissipation::{Damping, Model};
    use chain_physics::power_law::Law;

    #[test]
    fn lists_of_contacts() {
        assert_eq!(parse_contacts("0,19-21,38"), Some(vec![0, 19, 20, 21, 38]));
        assert_eq!(parse_contacts("3, 1-2, 3"), Some(vec![3, 1, 2]));
        for bad in ["", "a", "3-1", "1-", "-2", "1,,2"] {
            assert_eq!(parse_contacts(bad), None, "{bad}");
        }
    }

    /// A damped power-law contact closing at rate 0.5: F_el = k δ^p,
    /// F_d = γ δ̇, and the clamp on the way out.
    #[test]
    fn forces_of_a_damped_power_law_contact() {
        let law = Law {
            exponent: 2.0,
            stiffness: 3.0,
        };
        let damping = Damping {
            model: Model::Viscous,
            gamma: 4.0,
            clamp: true,
        };
        let chain = Chain::with_laws(vec![1.0, 1.0], vec![law; 3]).with_damping(vec![
            None,
            Some(damping),
            None,
        ]);
        // δ_1 = x_1 − x_2 = 0.1, closing at v_1 − v_2 = 0.5.
        let f = contact_force(&chain, &[0.05, -0.05], &[0.25, -0.25], 1);
        assert!((f.elastic_force_mg_mm_per_us2 - 0.03).abs() < 1e-15);
        assert!((f.damping_force_mg_mm_per_us2 - 2.0).abs() < 1e-15);
        // Opening fast: the clamp holds the force at 0.
        let f = contact_force(&chain, &[0.05, -0.05], &[-0.25, 0.25], 1);
        assert_eq!(f.force_mg_mm_per_us2, 0.0);
        assert!((f.damping_force_mg_mm_per_us2 + 0.03).abs() < 1e-15);
        // An open contact carries nothing; the walls move with a static load.
        let f = contact_force(&chain, &[0.05, -0.05], &[0.0, 0.0], 0);
        assert_eq!((f.overlap_mm, f.force_mg_mm_per_us2), (-0.05, 0.0));
        let moved = chain.clone().with_walls_at([0.1, 0.0]);
        assert!(
            (contact_force(&moved, &[0.05, -0.05], &[0.0, 0.0], 0).overlap_mm - 0.05).abs() < 1e-16
        );
    }
}
