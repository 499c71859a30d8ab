//! The sequence of frames a trajectory must hold, checked against its run
//! record ([`Order`]): times on the record's sample grid and increasing,
//! the listed members in order at every sample time, and each member's
//! first sample holding the initial energy the record states.

use std::path::PathBuf;

use crate::error::{Error, Result};
use crate::provenance::RunRecord;

/// The expected sequence of (time, member) frames, checked against the
/// run record: sample `i` at `i × sample_every_us` (within rounding), the
/// listed members in order, and each member's first sample holding the
/// initial energy the record states.
pub(super) struct Order {
    members: Vec<u32>,
    slot: usize,
    index: u64,
    t: f64,
    sample_every_us: f64,
    /// The chain and each slot's recorded E(0), when some E(0) is recorded
    /// (> 0; a record of 0 states none).
    energy: Option<(chain_physics::Chain, Vec<f64>)>,
    name: PathBuf,
}

/// How far a sample time may be from its place on the record's grid, and
/// a recomputed E(0) from the recorded one, relative: rounding, nothing
/// more (chain-sim writes both exactly).
const GRID_TOLERANCE: f64 = 1e-9;
/// The tool that writes trajectories (`chain.run.tool.name`).
const SIMULATOR: &str = "chain-sim";
const ENERGY_TOLERANCE: f64 = 1e-9;

impl Order {
    /// The checks of a file whose first sample is sample `first_sample`.
    pub(super) fn new(
        run: &RunRecord,
        members: Vec<u32>,
        name: PathBuf,
        first_sample: u64,
    ) -> Order {
        let recorded: Vec<f64> = match &run.ensemble {
            Some(e) => e
                .per_member
                .iter()
                .map(|m| m.initial_energy_mg_mm2_per_us2)
                .collect(),
            None => vec![run.initial_energy.total_mg_mm2_per_us2],
        };
        // chain-sim records E(0) as the K + V of each member's first
        // sample; a hand-built record (`RunRecord::synthetic`) may state
        // any reference energy.
        let energy =
            (first_sample == 0 && run.tool.name == SIMULATOR && recorded.iter().any(|&e| e > 0.0))
                .then(|| (run.chain(), recorded));
        Order {
            members,
            slot: 0,
            index: first_sample,
            t: f64::NEG_INFINITY,
            sample_every_us: run.sample_every_us,
            energy,
            name,
        }
    }

    /// Checks the next frame's time, member and (at the first sample) its
    /// energy, K + V as `energy` computes it for the record's chain;
    /// returns its sample index and member slot.
    pub(super) fn next(
        &mut self,
        t: f64,
        member: u32,
        energy: impl FnOnce(&chain_physics::Chain) -> f64,
        row: u64,
    ) -> Result<(u64, usize)> {
        let expected = self.members[self.slot];
        if member != expected {
            return Err(Error::Row {
                path: self.name.clone(),
                row,
                problem: format!(
                    "member {member} where member {expected} was expected (rows must be sorted by \
                     time, then member, every sample holding each of the {} members)",
                    self.members.len()
                ),
            });
        }
        self.check_time(t, member, row)?;
        self.check_energy(member, energy, row)?;
        let out = (self.index, self.slot);
        self.slot += 1;
        if self.slot == self.members.len() {
            self.slot = 0;
            self.index += 1;
        }
        Ok(out)
    }

    /// The frame's time: at a sample's first member, later than the last
    /// sample and on the record's grid (then it is the sample's time); at
    /// any other member, the sample's time.
    fn check_time(&mut self, t: f64, member: u32, row: u64) -> Result<()> {
        if self.slot == 0 {
            if !t.is_finite() || t <= self.t {
                return Err(Error::Row {
                    path: self.name.clone(),
                    row,
                    problem: format!(
                        "t_us = {t} does not increase on the previous sample ({})",
                        self.t
                    ),
                });
            }
            let on_grid = self.index as f64 * self.sample_every_us;
            if (t - on_grid).abs() > GRID_TOLERANCE * on_grid.max(self.sample_every_us) {
                return Err(Error::Row {
                    path: self.name.clone(),
                    row,
                    problem: format!(
                        "t_us = {t} at sample {}, expected {on_grid} (sample × \
                         chain.run.sample_every_us = {})",
                        self.index, self.sample_every_us
                    ),
                });
            }
            self.t = t;
        } else if t != self.t {
            return Err(Error::Row {
                path: self.name.clone(),
                row,
                problem: format!(
                    "member {member} at t_us = {t}, but the sample's first member is at {}: the \
                     members have different samples",
                    self.t
                ),
            });
        }
        Ok(())
    }

    /// At sample 0, when the record states an E(0) for this member: the
    /// frame's K + V is that energy, within rounding.
    fn check_energy(
        &self,
        member: u32,
        energy: impl FnOnce(&chain_physics::Chain) -> f64,
        row: u64,
    ) -> Result<()> {
        if self.index == 0
            && let Some((chain, recorded)) = &self.energy
        {
            let e0 = recorded[self.slot];
            let e = energy(chain);
            let off = (e - e0).abs();
            if e0 > 0.0 && (off.is_nan() || off > ENERGY_TOLERANCE * e0) {
                return Err(Error::Row {
                    path: self.name.clone(),
                    row,
                    problem: format!(
                        "member {member}'s first sample has K + V = {e}, but chain.run records an \
                         initial energy of {e0}"
                    ),
                });
            }
        }
        Ok(())
    }

    pub(super) fn finish(self) -> Result<()> {
        if self.slot != 0 {
            return Err(Error::Invalid {
                path: self.name,
                problem: format!(
                    "the last sample holds {} of the {} members; is the file truncated?",
                    self.slot,
                    self.members.len()
                ),
            });
        }
        Ok(())
    }
}
