//! `energy`: per sample and member K, V (walls included), E, the relative
//! energy error and K/E. Over a long run the time average of K/E must come
//! out as 5/9, the virial share for a potential of degree 5/2.
//!
//! With loads (`chain_sim::loads`): V_g = −Σ m_i g x_i enters E beside V,
//! and a damped run's trajectory carries the energy dissipated W_d at
//! every sample, so the balance E + W_d − E_ref is checked sample by
//! sample (`balance_error`, and `max_abs_balance_error` in the result).
//! A driven run's carries the drives' work W_drive too, and the balance
//! is (E − E_ref) − (W_drive − W_d), over max(|E_ref|, ½ M V²) with V the
//! drives' largest speed (a chain driven from rest has E_ref = 0), as
//! chain-sim measures it; V then takes the walls where each sample has
//! them.
//!
//! A later kick (`chain.run.later_kicks`) changes E at its sample: from
//! there on E_ref is raised by the change of E + W_d − W_drive from the
//! sample before, so the errors measure the drift since the kick on top
//! of the drift before it (the one sample interval that ends at the kick
//! is not measured).

use chain_io::Frame;
use chain_io::tables::energy::{Results, Row, Rows};
use chain_physics::Chain;
use chain_physics::equilibrium::VIRIAL_KINETIC_FRACTION;
use serde_json::json;

use crate::analysis::{Context, MemberInfo, MemberState, Needs, PerMember, RefEnergy};
use crate::error::{Error, Result};

/// Energy bookkeeping over a trajectory, member by member.
pub type Energy = PerMember<EnergyMember>;

/// One member's share of [`Energy`].
#[derive(Debug, Clone)]
pub struct EnergyMember {
    chain: Chain,
    input: String,
    member: u32,
    e_ref: RefEnergy,
    reported: Option<f64>,
    keep_rows: bool,
    samples: u64,
    sum_fraction: f64,
    max_abs_err: f64,
    /// Whether the trajectory carries W_d or W_drive, and the largest
    /// balance error.
    damped: bool,
    /// With drives: ½ M V² at their largest speed (the chain-sim
    /// measure), which the balance is taken over beside |E_ref|.
    driven: Option<f64>,
    max_abs_balance: f64,
    /// The later kicks' sample indices, the sample interval, what they
    /// added to E_ref so far and E + W_d − W_drive at the last sample.
    kick_samples: Vec<u64>,
    sample_every_us: f64,
    kicked: f64,
    last_total: Option<f64>,
}

impl Energy {
    /// Each member's reference energy and reported error from its record.
    pub fn new(ctx: &Context) -> Energy {
        PerMember::from_proto(EnergyMember::new(ctx), Some(ctx))
    }

    /// Results only, no table rows (for `summary`).
    pub fn without_rows(mut self) -> Self {
        self.proto_mut().keep_rows = false;
        self
    }
}

impl EnergyMember {
    /// The prototype: the options, no member yet.
    pub fn new(ctx: &Context) -> EnergyMember {
        EnergyMember {
            chain: ctx.chain.clone(),
            input: ctx.input.clone(),
            member: 0,
            e_ref: RefEnergy::new(None),
            reported: None,
            keep_rows: true,
            samples: 0,
            sum_fraction: 0.0,
            max_abs_err: 0.0,
            damped: !ctx.chain.is_conservative(),
            driven: (!ctx.chain.drives().is_empty()).then(|| {
                chain_physics::drive::energy_scale(
                    ctx.chain.masses().iter().sum(),
                    ctx.chain.drives(),
                    ctx.t_last_us,
                )
            }),
            max_abs_balance: 0.0,
            kick_samples: ctx
                .later_kick_times_us
                .iter()
                .map(|t| (t / ctx.sample_every_us).round() as u64)
                .collect(),
            sample_every_us: ctx.sample_every_us,
            kicked: 0.0,
            last_total: None,
        }
    }

    /// Results only, no table rows.
    pub fn without_rows(mut self) -> Self {
        self.keep_rows = false;
        self
    }
}

/// a/b, and 0 for 0/0 (a chain driven from rest, at its first sample).
fn ratio(a: f64, b: f64) -> f64 {
    if a == 0.0 && b == 0.0 { 0.0 } else { a / b }
}

/// The member's record, or an error naming the input when the analysis was
/// built without one.
pub(crate) fn info<'a>(
    input: &str,
    member: u32,
    info: Option<&'a MemberInfo>,
) -> Result<&'a MemberInfo> {
    info.ok_or_else(|| {
        Error::input(
            input,
            format!("member {member}: the run record does not describe it"),
        )
    })
}

impl MemberState for EnergyMember {
    type Rows = Rows;
    type Results = Results;
    type Pooled = ();

    fn name(&self) -> &'static str {
        "energy"
    }
    fn needs(&self) -> Needs {
        Needs { x: true, v: true }
    }
    /// Without gravity the series' V is this table's V, bit for bit (V_g
    /// is +0); with it the series' V holds V_g, which the table keeps
    /// apart. A series has no damping or drives.
    fn reads_energy_series(&self) -> bool {
        self.chain.gravity() == 0.0
    }
    fn parameters(&self) -> serde_json::Value {
        json!({})
    }
    fn for_member(&self, _slot: usize, member: u32, i: Option<&MemberInfo>) -> Result<Self> {
        let i = info(&self.input, member, i)?;
        Ok(EnergyMember {
            member,
            e_ref: RefEnergy::new(i.recorded_energy).allowing_rest(!self.kick_samples.is_empty()),
            reported: Some(i.reported_max_rel_energy_error),
            ..self.clone()
        })
    }
    fn run_ended(&mut self, info: &MemberInfo) {
        self.reported = Some(info.reported_max_rel_energy_error);
    }

    fn push(&mut self, frame: &Frame<'_>, rows: &mut Rows) -> Result<()> {
        let e0 = self.e_ref.get(&self.chain, frame, &self.input)?;
        let k = frame.kinetic(&self.chain);
        // V_g is +0 without gravity, and V ≥ 0: E is K + V bit for bit then.
        let (v, vg) = match frame.energies {
            Some(series) => (series.potential, 0.0),
            None => {
                let walls = frame.scalars.walls_or(self.chain.wall_x());
                (
                    self.chain.elastic_potential_walls_at(frame.x_mm, walls),
                    self.chain.gravity_potential(frame.x_mm),
                )
            }
        };
        let e = k + v + vg;
        let w = frame.scalars.dissipated.unwrap_or(0.0);
        let w_drive = frame.scalars.drive_work.unwrap_or(0.0);
        if !self.kick_samples.is_empty() {
            // The balanced total E + W_d − W_drive, which only a kick moves.
            let total = e + w - w_drive;
            let sample = (frame.t_us / self.sample_every_us).round() as u64;
            if let Some(before) = self.last_total
                && self.kick_samples.contains(&sample)
            {
                self.kicked += total - before;
            }
            self.last_total = Some(total);
        }
        let e0 = e0 + self.kicked;
        let scale = self.driven.map_or(e0.abs(), |d| e0.abs().max(d));
        let err = ratio(e - e0, if self.driven.is_some() { scale } else { e0 });
        let frac = ratio(k, e);
        let balance = ratio((e - e0) - (w_drive - w), scale);
        self.samples += 1;
        self.sum_fraction += frac;
        self.max_abs_err = self.max_abs_err.max(err.abs());
        self.max_abs_balance = self.max_abs_balance.max(balance.abs());
        if self.keep_rows {
            rows.push(Row {
                t_us: frame.t_us,
                member: self.member,
                kinetic_mg_mm2_per_us2: k,
                potential_mg_mm2_per_us2: v,
                total_mg_mm2_per_us2: e,
                rel_energy_error: err,
                kinetic_fraction: frac,
                gravity_potential_mg_mm2_per_us2: vg,
                dissipated_mg_mm2_per_us2: w,
                drive_work_mg_mm2_per_us2: w_drive,
                balance_error: balance,
            });
        }
        Ok(())
    }

    fn finish(&mut self, _rows: &mut Rows) -> Result<Results> {
        Ok(Results {
            samples: self.samples,
            e_ref_mg_mm2_per_us2: self.e_ref.value(),
            max_abs_rel_energy_error: self.max_abs_err,
            reported_max_rel_energy_error: self.reported,
            max_abs_balance_error: (self.damped || self.driven.is_some())
                .then_some(self.max_abs_balance),
            mean_kinetic_fraction: (self.samples > 0)
                .then(|| self.sum_fraction / self.samples as f64),
            virial_kinetic_fraction: VIRIAL_KINETIC_FRACTION,
        })
    }
}
