//! The structural checks of a run record, which every reader relies on
//! ([`RunRecord::check`]): whatever a file's `chain.run` says, a record that
//! passes describes a chain the physics can run, so no reader has to
//! guard against a malformed one.

use chain_physics::elastic;

use super::{ContactKind, ContactRecord, MAX_KICK_MM_PER_US, RunRecord};
use crate::runs;

impl ContactRecord {
    /// The contact's law sound: the prefactor finite and > 0 (0 only at a
    /// free end), an exponent > 0, a stiffness > 0 (any finite one at a
    /// free end) and a damping model known, its gamma ≥ 0.
    fn check(&self) -> Result<(), String> {
        let a = self.a_mg_per_sqrt_mm_per_us2;
        let free = self.kind == ContactKind::FreeEnd;
        if !(a.is_finite() && (a > 0.0 || (free && a == 0.0))) {
            return Err(format!(
                "contact {}: prefactor a = {a} must be > 0 (0 only at a free end)",
                self.contact
            ));
        }
        if let Some(p) = self.exponent
            && !(p.is_finite() && p > 0.0)
        {
            return Err(format!(
                "contact {}: exponent {p} must be > 0",
                self.contact
            ));
        }
        if let Some(k) = self.stiffness
            && !(k.is_finite() && (k > 0.0 || free))
        {
            return Err(format!(
                "contact {}: stiffness {k} must be > 0",
                self.contact
            ));
        }
        if let Some(d) = &self.damping {
            let Some(law) = d.damping() else {
                return Err(format!(
                    "contact {}: damping model `{}` is not viscous or viscoelastic",
                    self.contact,
                    crate::error::clip(&d.model)
                ));
            };
            if !(law.gamma.is_finite() && law.gamma >= 0.0) {
                return Err(format!(
                    "contact {}: damping gamma {} must be ≥ 0",
                    self.contact, law.gamma
                ));
            }
        }
        Ok(())
    }
}

impl RunRecord {
    /// The structural checks every reader relies on: grains 1..N and
    /// contacts 0..N each covered exactly once, in order, by contiguous
    /// runs and blocks of strided records (`runs::covered`); masses, radii and the
    /// sample interval positive and finite; prefactors finite, positive
    /// except at a free end (0); kicks on grains 1..N, finite and at most
    /// [`MAX_KICK_MM_PER_US`]; initial energies finite, ≥ 0 and the total
    /// their sum; a clock
    /// factor finite, > 0 and (ρD/ρD_ref)^{2/5} of its own ρDs; the
    /// per-member records in the members' order.
    pub fn check(&self) -> Result<(), String> {
        let n = self.grain_count as u64;
        if n == 0 {
            return Err("grain_count is 0: a chain has at least one grain".into());
        }
        self.check_grains(n)?;
        self.check_contacts(n)?;
        self.check_times()?;
        self.check_kicks(n)?;
        self.check_energy_signs()?;
        self.check_placement(n)?;
        self.check_energy_sum()?;
        self.check_clock()?;
        self.check_ensemble()
    }

    /// Grains 1..N covered once each, in order, with masses and radii
    /// positive and finite.
    fn check_grains(&self, n: u64) -> Result<(), String> {
        let next = runs::covered(&self.grains, 1, "grain")?;
        for g in &self.grains {
            if !(g.mass_mg.is_finite() && g.mass_mg > 0.0) {
                return Err(format!(
                    "grain {}: mass_mg {} must be > 0",
                    g.grain, g.mass_mg
                ));
            }
            if !(g.radius_mm.is_finite() && g.radius_mm > 0.0) {
                return Err(format!(
                    "grain {}: radius_mm {} must be > 0",
                    g.grain, g.radius_mm
                ));
            }
        }
        if next != n + 1 {
            return Err(format!(
                "grain_count {n} does not match the {} grains listed",
                next - 1
            ));
        }
        Ok(())
    }

    /// Contacts 0..N covered once each, in order, each one's law sound
    /// ([`ContactRecord::check`]).
    fn check_contacts(&self, n: u64) -> Result<(), String> {
        let next = runs::covered(&self.contacts, 0, "contact")?;
        for c in &self.contacts {
            c.check()?;
        }
        if next != n + 1 {
            return Err(format!(
                "{next} contacts listed; a chain of {n} grains has {}",
                n + 1
            ));
        }
        Ok(())
    }

    /// The sample interval positive and finite, the end time ≥ 0.
    fn check_times(&self) -> Result<(), String> {
        if !(self.sample_every_us.is_finite() && self.sample_every_us > 0.0) {
            return Err(format!(
                "sample_every_us {} must be > 0",
                self.sample_every_us
            ));
        }
        if !(self.t_end_us.is_finite() && self.t_end_us >= 0.0) {
            return Err(format!("t_end_us {} must be ≥ 0", self.t_end_us));
        }
        Ok(())
    }

    /// Kicks on grains 1..N, finite and at most [`MAX_KICK_MM_PER_US`].
    fn check_kicks(&self, n: u64) -> Result<(), String> {
        for k in &self.kicks {
            if !(1..=n).contains(&(k.grain as u64)) {
                return Err(format!(
                    "kicks: grain {} is not one of grains 1..{n}",
                    k.grain
                ));
            }
            if !(k.v_mm_per_us.is_finite() && k.v_mm_per_us.abs() <= MAX_KICK_MM_PER_US) {
                return Err(format!(
                    "kicks: grain {}: v_mm_per_us {:e} must be finite and at most \
                     {MAX_KICK_MM_PER_US} in size",
                    k.grain, k.v_mm_per_us
                ));
            }
        }
        for k in &self.later_kicks {
            if !(1..=n).contains(&(k.grain as u64)) {
                return Err(format!(
                    "later_kicks: grain {} is not one of grains 1..{n}",
                    k.grain
                ));
            }
            if !(k.v_mm_per_us.is_finite() && k.v_mm_per_us.abs() <= MAX_KICK_MM_PER_US) {
                return Err(format!(
                    "later_kicks: grain {}: v_mm_per_us {:e} must be finite and at most \
                     {MAX_KICK_MM_PER_US} in size",
                    k.grain, k.v_mm_per_us
                ));
            }
            if !(k.at_us.is_finite() && k.at_us > 0.0) {
                return Err(format!(
                    "later_kicks: grain {}: at_us {:e} must be a time after the start",
                    k.grain, k.at_us
                ));
            }
        }
        Ok(())
    }

    /// The initial energies finite and ≥ 0; under gravity the potential
    /// (0 at the touching positions) and so the total may be negative.
    fn check_energy_signs(&self) -> Result<(), String> {
        let e = &self.initial_energy;
        let gravity = self.gravity_mm_per_us2.is_some_and(|g| g != 0.0);
        for (what, v) in [
            ("kinetic", e.kinetic_mg_mm2_per_us2),
            ("potential", e.potential_mg_mm2_per_us2),
            ("total", e.total_mg_mm2_per_us2),
        ] {
            if !(v.is_finite() && (v >= 0.0 || (gravity && what != "kinetic"))) {
                return Err(format!("initial_energy: {what} {v} must be ≥ 0"));
            }
        }
        Ok(())
    }

    /// Gravity and the walls' positions finite, and the drives ones the
    /// chain can carry ([`crate::drives::resolve`]).
    fn check_placement(&self, n: u64) -> Result<(), String> {
        if let Some(g) = self.gravity_mm_per_us2
            && !g.is_finite()
        {
            return Err(format!("gravity_mm_per_us2 {g} must be finite"));
        }
        for (side, w) in [("left", &self.walls.left), ("right", &self.walls.right)] {
            if let Some(x) = w.x_mm
                && !x.is_finite()
            {
                return Err(format!("walls.{side}.x_mm {x} must be finite"));
            }
        }
        crate::drives::resolve(&self.drives, n as usize, self.walls_present())
            .map_err(|e| format!("{}: {}", e.field, e.problem))?;
        Ok(())
    }

    /// The total initial energy the sum of kinetic and potential (within
    /// rounding).
    fn check_energy_sum(&self) -> Result<(), String> {
        let e = &self.initial_energy;
        let sum = e.kinetic_mg_mm2_per_us2 + e.potential_mg_mm2_per_us2;
        if (e.total_mg_mm2_per_us2 - sum).abs() > 1e-12 * sum.abs() {
            return Err(format!(
                "initial_energy: total {} is not kinetic + potential = {sum}",
                e.total_mg_mm2_per_us2
            ));
        }
        Ok(())
    }

    /// A clock factor finite, > 0 and (ρD/ρD_ref)^{2/5} of its own ρDs.
    fn check_clock(&self) -> Result<(), String> {
        let Some(c) = &self.clock else {
            return Ok(());
        };
        let (rho, rho_ref) = (c.rho_d_us2_per_mm2, c.rho_d_reference_us2_per_mm2);
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if !(positive(c.factor) && positive(rho) && positive(rho_ref)) {
            return Err(format!(
                "clock: factor {} (ρD {rho}, reference {rho_ref}) must be > 0",
                c.factor
            ));
        }
        let expected = elastic::clock_factor(rho, rho_ref);
        if (c.factor - expected).abs() > 1e-9 * expected {
            return Err(format!(
                "clock: factor {} is not (ρD/ρD_ref)^(2/5) = {expected}",
                c.factor
            ));
        }
        Ok(())
    }

    /// An ensemble's members within its count, one per-member record for
    /// each in the members' order with an initial energy ≥ 0, and a
    /// perturbation ≥ 0.
    fn check_ensemble(&self) -> Result<(), String> {
        let Some(e) = &self.ensemble else {
            return Ok(());
        };
        let ids = e.member_ids();
        if e.members == 0 || ids.is_empty() || ids.iter().any(|&m| m >= e.members) {
            return Err(format!(
                "ensemble of {} members lists members {:?}",
                e.members,
                crate::error::clip(&format!("{ids:?}"))
            ));
        }
        if e.per_member.len() != ids.len() {
            return Err(format!(
                "ensemble: {} per-member records for {} members",
                e.per_member.len(),
                ids.len()
            ));
        }
        if !(e.perturbation.is_finite() && e.perturbation >= 0.0) {
            return Err(format!(
                "ensemble: perturbation {} must be ≥ 0",
                e.perturbation
            ));
        }
        for (m, &id) in e.per_member.iter().zip(&ids) {
            let e0 = m.initial_energy_mg_mm2_per_us2;
            if m.member != id || !(e0.is_finite() && e0 >= 0.0) {
                return Err(format!(
                    "ensemble: per-member record of member {} (initial energy {e0}) where \
                     member {id} with an energy ≥ 0 was expected",
                    m.member
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::provenance::alternating;

    #[test]
    fn records_with_the_wrong_contact_count_are_refused() {
        let mut run = RunRecord::synthetic(&[1.0, 2.0], &[1.0, 1.0, 1.0], 1.0);
        run.contacts.pop();
        let err = RunRecord::from_json(&run.to_metadata().1).unwrap_err();
        assert!(
            err.contains("2 contacts listed; a chain of 2 grains has 3"),
            "{err}"
        );
    }

    #[test]
    fn records_that_miss_or_repeat_a_grain_or_contact_are_refused() {
        let run = alternating(9);
        let refused = |edit: &dyn Fn(&mut RunRecord), what: &str| {
            let mut bad = run.clone();
            edit(&mut bad);
            let err = RunRecord::from_json(&bad.to_metadata().1).unwrap_err();
            assert!(err.contains(what), "{what}: {err}");
            assert!(err.chars().count() <= 200, "{err}");
        };
        // Overlap: the block reaches grain 9, listed again.
        refused(&|r| r.grains[0].count = 5, "record 2 of the block");
        refused(
            &|r| {
                r.grains[0].count = 5;
                r.grains[1].count = 5;
            },
            "grains: grain 9 is listed twice",
        );
        // Gap: grain 9 missing.
        refused(&|r| r.grains[2].grain = 10, "grains: grain 9 is not listed");
        refused(&|r| r.contacts[1].stride = 3, "record 2 of the block");
        refused(&|r| r.contacts[0].stride = 0, "count 1 and stride 0");
        refused(
            &|r| {
                r.contacts.remove(0);
            },
            "contacts: contact 0 is not listed",
        );
        refused(
            &|r| r.grain_count = 10,
            "grain_count 10 does not match the 9",
        );
    }
}
