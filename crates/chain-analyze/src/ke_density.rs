//! `ke-density`: per sample, grain and member the kinetic energy m_i v_i²/2
//! divided by a normalising energy (Figs. 1, 2 and 9).
//!
//! Rows are sorted by time, grain, then member: each member's N energies of
//! a sample wait (K × N numbers) until the sample's last member arrives.

use chain_io::Frame;
use chain_io::tables::ke_density::{Results, Row, Rows};
use chain_physics::Chain;
use serde_json::json;

pub use chain_io::tables::ke_density::Normalize;

use crate::analysis::{Context, MemberInfo, MemberState, Needs, PerMember, RefEnergy};
use crate::energy::info;
use crate::error::{Error, Result};

/// Kinetic energy per grain, member by member.
pub type KeDensity = PerMember<KeDensityMember>;

/// One member's share of [`KeDensity`].
#[derive(Debug, Clone)]
pub struct KeDensityMember {
    chain: Chain,
    input: String,
    member: u32,
    normalize: Normalize,
    stride: u64,
    e_ref: RefEnergy,
    kick_energy: f64,
    needs_x: bool,
    used: Option<f64>,
    /// The sample waiting for [`MemberState::end_sample`]: its time, 1/E
    /// and the grains' kinetic energies (empty when none waits).
    t_us: f64,
    inv: f64,
    kinetic: Vec<f64>,
}

impl KeDensity {
    /// Each grain's kinetic energy over `normalize`'s energy, at every
    /// `stride`-th sample.
    pub fn new(ctx: &Context, normalize: Normalize, stride: u64) -> Result<KeDensity> {
        if stride == 0 {
            return Err(Error::option("--stride", "0: expected 1 or more"));
        }
        if normalize == Normalize::Kick
            && ctx.kick_energy.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
        {
            return Err(Error::input(
                &ctx.input,
                "--normalize kick: the run record lists no kick (chain.run.kicks is empty)",
            ));
        }
        let proto = KeDensityMember {
            chain: ctx.chain.clone(),
            input: ctx.input.clone(),
            member: 0,
            normalize,
            stride,
            e_ref: RefEnergy::new(None),
            kick_energy: ctx.kick_energy,
            needs_x: normalize == Normalize::Total && ctx.needs_first_sample_energy(),
            used: None,
            t_us: 0.0,
            inv: 0.0,
            kinetic: Vec::new(),
        };
        Ok(PerMember::from_proto(proto, Some(ctx)))
    }
}

impl MemberState for KeDensityMember {
    type Rows = Rows;
    type Results = Results;
    type Pooled = ();
    const ENDS_SAMPLES: bool = true;

    fn name(&self) -> &'static str {
        "ke-density"
    }
    fn needs(&self) -> Needs {
        Needs {
            x: self.needs_x,
            v: true,
        }
    }
    fn parameters(&self) -> serde_json::Value {
        json!({"normalize": self.normalize, "stride": self.stride})
    }
    fn for_member(&self, _slot: usize, member: u32, i: Option<&MemberInfo>) -> Result<Self> {
        let i = info(&self.input, member, i)?;
        Ok(KeDensityMember {
            member,
            e_ref: RefEnergy::new(i.recorded_energy),
            kick_energy: i.kick_energy,
            kinetic: Vec::with_capacity(self.chain.len()),
            ..self.clone()
        })
    }
    fn push(&mut self, frame: &Frame<'_>, _rows: &mut Rows) -> Result<()> {
        let e = match self.normalize {
            Normalize::Total => self.e_ref.get(&self.chain, frame, &self.input)?,
            Normalize::Kick => self.kick_energy,
        };
        self.used = Some(e);
        if !frame.index.is_multiple_of(self.stride) {
            return Ok(());
        }
        self.t_us = frame.t_us;
        self.inv = 1.0 / e;
        self.kinetic.clear();
        self.kinetic.extend(
            self.chain
                .masses()
                .iter()
                .zip(frame.v_mm_per_us)
                .map(|(m, v)| 0.5 * m * v * v),
        );
        Ok(())
    }
    /// Grain by grain, every member's row.
    fn end_sample(states: &mut [Self], rows: &mut Rows) {
        let n = states.iter().map(|s| s.kinetic.len()).max().unwrap_or(0);
        for i in 0..n {
            for s in states.iter() {
                if let Some(&k) = s.kinetic.get(i) {
                    rows.push(Row {
                        t_us: s.t_us,
                        grain: i as u32 + 1,
                        member: s.member,
                        kinetic_mg_mm2_per_us2: k,
                        ke_norm: k * s.inv,
                    });
                }
            }
        }
        for s in states.iter_mut() {
            s.kinetic.clear();
        }
    }
    fn finish(&mut self, _rows: &mut Rows) -> Result<Results> {
        Ok(Results {
            normalize: self.normalize,
            normalizing_energy_mg_mm2_per_us2: self.used,
        })
    }
}
