//! The chain's parts as the simulator resolved them: grains, contacts
//! (with their laws and damping), walls and kicks.
//!
//! Grains and contacts are stored as runs of identical ones, and a periodic
//! chain as blocks of strided runs ([`crate::runs`]), so that `chain.run`
//! stays small for any N; [`compact_grains`] and [`compact_contacts`] build
//! them.

use chain_physics::dissipation::{Damping, Model as DampingModel};
use chain_physics::power_law::Law;
use serde::{Deserialize, Serialize};

use crate::runs::{self, Run};

/// Elastic constants of a material, in the toolkit's units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MaterialRecord {
    /// Table I slug (`stainless-steel`), or `None` for an inline material.
    pub name: Option<String>,
    /// Young's modulus, GPa.
    pub youngs_gpa: f64,
    /// Poisson's ratio.
    pub poisson: f64,
    /// Density, mg/mm³.
    pub density_mg_per_mm3: f64,
}

fn one() -> u32 {
    1
}

fn is_one(x: &u32) -> bool {
    *x == 1
}

/// A run of `count` identical grains, the first of them 1-based `grain`,
/// `stride` apart (`count` is 1 in files written before runs were merged;
/// `stride` is written only when not 1, and is 1 in files written before
/// strides). A chain of one material and radius is one record, whatever
/// its N; a periodic one (R₁, R₂, R₁, R₂, …) one block of records of stride
/// the period (docs/data-contract.md gives the layout), so `chain.run` stays small
/// for any N.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GrainRecord {
    /// The first grain of the run, 1-based.
    pub grain: u32,
    /// How many grains the record stands for.
    #[serde(default = "one")]
    pub count: u32,
    /// The distance between them.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub stride: u32,
    /// Radius, mm.
    pub radius_mm: f64,
    /// Mass, mg.
    pub mass_mg: f64,
    /// The grains' material.
    pub material: MaterialRecord,
}

/// What sits on either side of a contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ContactKind {
    /// Between grains `contact` and `contact + 1`.
    GrainGrain,
    /// Grain 1 against the left wall (`contact` = 0).
    LeftWall,
    /// Grain N against the right wall (`contact` = N).
    RightWall,
    /// An end with no wall: never any force (`a` = 0).
    FreeEnd,
}

/// One of the N+1 contacts. Contact `k` joins grain `k` and grain `k+1`,
/// where grain 0 and grain N+1 stand for the left and right walls (fixed,
/// displacement 0). With `x` the displacements from the barely-touching rest
/// positions, the overlap is `δ_k = x_k − x_{k+1}` and the potential
/// `a·δ_k^{5/2}` for `δ_k > 0`.
///
/// A record stands for `count` identical contacts, the first of them
/// `contact`, `stride` apart (`count` 1 in files written before runs were
/// merged; `stride` as for [`GrainRecord`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactRecord {
    /// The first contact of the run, 0-based.
    pub contact: u32,
    /// How many contacts the record stands for.
    #[serde(default = "one")]
    pub count: u32,
    /// The distance between them.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub stride: u32,
    /// What sits on either side.
    pub kind: ContactKind,
    /// The prefactor D of Eq. (2) (for a wall, D_w); `None` at a free end.
    pub d_mm_us2_per_mg: Option<f64>,
    /// R_i R_j / (R_i + R_j), or the grain radius R at a wall.
    pub radius_eff_mm: f64,
    /// a = 2/(5D) · sqrt(radius_eff), Eq. (1); 0 at a free end.
    pub a_mg_per_sqrt_mm_per_us2: f64,
    /// p of the law F = k δ^p when the config set one; absent for the
    /// Hertz law of `a` (p = 3/2, k = (5/2) a), as in files written before.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exponent: Option<f64>,
    /// k of F = k δ^p in mg·mm^{1−p}·µs⁻², beside `exponent`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<f64>,
    /// The damping of these contacts; absent when undamped.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<DampingRecord>,
}

/// A contact's damping as resolved (`chain_physics::dissipation`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DampingRecord {
    /// `viscous` (F_d = γ δ̇) or `viscoelastic` (F_d = γ δ^{1/2} δ̇).
    pub model: String,
    /// γ: mg/µs (viscous) or mg·mm^{−1/2}/µs (viscoelastic).
    pub gamma: f64,
    /// Whether the contact force is clamped at 0 (never attractive).
    pub clamp: bool,
    /// The restitution γ was set for, when the config gave one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restitution: Option<f64>,
    /// The impact speed that restitution holds at (mm/µs), when it
    /// depends on one (every law but the unclamped linear spring).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub impact_speed_mm_per_us: Option<f64>,
}

impl DampingRecord {
    /// The damping law this record describes; `None` for an unknown
    /// model name.
    pub fn damping(&self) -> Option<Damping> {
        Some(Damping {
            model: DampingModel::from_name(&self.model)?,
            gamma: self.gamma,
            clamp: self.clamp,
        })
    }
}

/// A static load (`precompression` in the config): every contact carries
/// `force` at rest, besides the weights under gravity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PrecompressionRecord {
    /// F0 as given, N.
    pub force_n: f64,
    /// F0 in the toolkit's units, mg·mm/µs² (F0 / 1000).
    pub force_mg_mm_per_us2: f64,
}
impl ContactRecord {
    /// The law of these contacts: `exponent` and `stiffness` when given
    /// (k = (5/2) a when only p is), Hertz of `a` otherwise; no force at a
    /// free end.
    pub fn law(&self) -> Law {
        let hertz = Law::hertz(self.a_mg_per_sqrt_mm_per_us2);
        match self.exponent {
            _ if self.kind == ContactKind::FreeEnd => Law {
                stiffness: 0.0,
                ..hertz
            },
            None => hertz,
            Some(p) => Law {
                exponent: p,
                stiffness: self.stiffness.unwrap_or(hertz.stiffness),
            },
        }
    }
}

impl Run for GrainRecord {
    fn first(&self) -> u64 {
        self.grain.into()
    }
    fn count(&self) -> u64 {
        self.count.into()
    }
    fn stride(&self) -> u64 {
        self.stride.into()
    }
    fn placed(&self, grain: u32, count: u32, stride: u32) -> Self {
        GrainRecord {
            grain,
            count,
            stride,
            ..self.clone()
        }
    }
}

impl Run for ContactRecord {
    fn first(&self) -> u64 {
        self.contact.into()
    }
    fn count(&self) -> u64 {
        self.count.into()
    }
    fn stride(&self) -> u64 {
        self.stride.into()
    }
    fn placed(&self, contact: u32, count: u32, stride: u32) -> Self {
        ContactRecord {
            contact,
            count,
            stride,
            ..self.clone()
        }
    }
}

/// Contiguous runs of grains (as chain-sim builds them) in the fewest
/// records `runs::compact` finds: a periodic chain becomes blocks of
/// strided records; any other keeps its runs.
pub fn compact_grains(grains: &[GrainRecord]) -> Vec<GrainRecord> {
    runs::compact(grains, |g| {
        let m = &g.material;
        (
            g.radius_mm.to_bits(),
            g.mass_mg.to_bits(),
            m.name.clone(),
            [m.youngs_gpa, m.poisson, m.density_mg_per_mm3].map(f64::to_bits),
        )
    })
}

/// Contiguous runs of contacts in the fewest records, as
/// [`compact_grains`].
pub fn compact_contacts(contacts: &[ContactRecord]) -> Vec<ContactRecord> {
    runs::compact(contacts, |c| {
        (
            c.kind,
            [
                c.d_mm_us2_per_mg,
                Some(c.radius_eff_mm),
                Some(c.a_mg_per_sqrt_mm_per_us2),
                c.exponent,
                c.stiffness,
            ]
            .map(|x| x.map(f64::to_bits)),
        )
    })
}

/// A wall as resolved.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WallRecord {
    /// `material`, `d_w` or `free`.
    pub kind: String,
    /// The wall's material (`material` walls).
    pub material: Option<MaterialRecord>,
    /// D_w, mm·µs²/mg (`material` and `d_w` walls; `None` for a free end).
    pub d_w_mm_us2_per_mg: Option<f64>,
    /// The wall's displacement from the touching position, mm, when a
    /// static load moved it in; absent: 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x_mm: Option<f64>,
}

/// The two walls.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WallsRecord {
    /// The left wall.
    pub left: WallRecord,
    /// The right wall.
    pub right: WallRecord,
}

/// An initial velocity given to one grain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KickRecord {
    /// The grain, 1-based.
    pub grain: u32,
    /// Its velocity, mm/µs (+ towards the right wall).
    pub v_mm_per_us: f64,
}

/// A kick after the start: at a sample time, a velocity added to a grain's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LaterKickRecord {
    /// The grain, 1-based.
    pub grain: u32,
    /// The velocity added, mm/µs (+ towards the right wall).
    pub v_mm_per_us: f64,
    /// When, µs: a sample time of the run (the sample there shows the
    /// kicked velocity).
    pub at_us: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::provenance::{RunRecord, alternating};
    use chain_physics::Side;

    #[test]
    fn strided_records_round_trip_and_expand() {
        let run = alternating(9);
        // Grains: a block of two (1, 3, 5, 7 and 2, 4, 6, 8), then grain 9.
        let layout: Vec<_> = run
            .grains
            .iter()
            .map(|g| (g.grain, g.count, g.stride))
            .collect();
        assert_eq!(layout, [(1, 4, 2), (2, 4, 2), (9, 1, 1)]);
        let layout: Vec<_> = run
            .contacts
            .iter()
            .map(|c| (c.contact, c.count, c.stride))
            .collect();
        assert_eq!(layout, [(0, 1, 1), (1, 4, 2), (2, 4, 2), (9, 1, 1)]);
        let text = run.to_metadata().1;
        assert!(text.contains(r#""stride":2"#), "{text}");
        let back = RunRecord::from_json(&text).unwrap();
        assert_eq!(back, run);
        let masses: Vec<f64> = (0..9).map(|i| [7.0, 2.0][i % 2]).collect();
        assert_eq!(back.masses_mg(), masses);
        assert_eq!(
            back.prefactors(),
            [5.0, 3.0, 1.0, 3.0, 1.0, 3.0, 1.0, 3.0, 1.0, 6.0]
        );
        for i in 1..=9 {
            assert_eq!(back.grain(i).unwrap().mass_mg, masses[i as usize - 1]);
        }
        assert_eq!(back.grain(0), None);
        assert_eq!(back.grain(10), None);
        assert_eq!(back.contact(4).unwrap().a_mg_per_sqrt_mm_per_us2, 1.0);
        assert_eq!(back.contact(10), None);
        assert_eq!(back.end_grain(Side::Right).mass_mg, 7.0);
        assert_eq!(back.chain().masses(), masses.as_slice());
        // The laws expand with the strides too.
        let mut lawful = back.clone();
        lawful.contacts[1].exponent = Some(2.0);
        lawful.contacts[1].stiffness = Some(4.0);
        let chain = lawful.chain();
        assert_eq!((chain.law(1).exponent, chain.law(3).stiffness), (2.0, 4.0));
        assert_eq!(chain.law(2).exponent, 1.5);
    }

    #[test]
    fn records_of_plain_chains_are_written_as_before() {
        // A homogeneous chain: runs, and no `stride` anywhere.
        let mut run = RunRecord::synthetic(&[1.0; 5], &[2.0, 1.0, 1.0, 1.0, 1.0, 2.0], 1.0);
        run.grains = compact_grains(&run.grains);
        run.contacts = compact_contacts(&run.contacts);
        assert_eq!((run.grains.len(), run.contacts.len()), (1, 3));
        assert!(!run.to_metadata().1.contains("stride"));
    }

    #[test]
    fn files_without_stride_or_count_still_read() {
        let mut value = serde_json::to_value(RunRecord::synthetic(
            &[1.0, 2.0, 3.0],
            &[1.0, 1.0, 1.0, 1.0],
            1.0,
        ))
        .unwrap();
        for list in ["grains", "contacts"] {
            for r in value[list].as_array_mut().unwrap() {
                let r = r.as_object_mut().unwrap();
                assert!(r.remove("count").is_some() && !r.contains_key("stride"));
            }
        }
        let run = RunRecord::from_json(&value.to_string()).unwrap();
        assert!(run.grains.iter().all(|g| (g.count, g.stride) == (1, 1)));
        assert_eq!(run.masses_mg(), [1.0, 2.0, 3.0]);
        assert_eq!(run.grain(2).unwrap().mass_mg, 2.0);
    }

    /// An alternating chain of 10⁵ grains, one record per grain, would
    /// make an 83 MB footer. Compacted, with its config in the repeat
    /// form, `chain.run` is a few kilobytes.
    #[test]
    fn an_alternating_chain_of_1e5_grains_has_a_small_record() {
        let n = 100_000;
        let mut run = alternating(n);
        run.config = serde_json::json!({
            "grains": [{"repeat": n / 2, "grains": [
                {"count": 1, "radius_mm": 6.0, "material": "stainless-steel"},
                {"count": 1, "radius_mm": 4.0, "material": "stainless-steel"}
            ]}],
            "walls": {"left": {"material": "stainless-steel"}, "right": {"d_w": 19.0}},
            "kicks": [{"grain": 1, "v_mm_per_us": 9.899e-5}],
            "t_end_us": 2.0, "sample_every_us": 2.0
        });
        let text = run.to_metadata().1;
        assert!(text.len() < 20_000, "{} bytes", text.len());
        // Contacts: the walls, a block of two over contacts 1..=99998, contact 99999.
        assert_eq!((run.grains.len(), run.contacts.len()), (2, 5));
        let back = RunRecord::from_json(&text).unwrap();
        assert_eq!(back.masses_mg().len(), n);
        assert_eq!(back.grain(n as u32).unwrap().mass_mg, 2.0);
    }
}
