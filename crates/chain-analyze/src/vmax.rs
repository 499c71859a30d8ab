//! `vmax`: per sample the largest speed max_i |v_i| and the grain holding it
//! (Fig. 3; the input of the erfc fit of Eq. (4)), for every member.

use chain_io::Frame;
use chain_io::tables::vmax::{Results, Row, Rows};
use serde_json::json;

use crate::analysis::{MemberInfo, MemberState, Needs, PerMember};
use crate::error::Result;

/// The fastest grain of every sample of every member.
pub type Vmax = PerMember<VmaxMember>;

/// One member's share of [`Vmax`].
#[derive(Debug, Clone, Default)]
pub struct VmaxMember {
    member: u32,
}

impl Vmax {
    /// Needs nothing of the run record: any members, as they come.
    pub fn new() -> Vmax {
        PerMember::from_proto(VmaxMember::default(), None)
    }
}

impl Default for Vmax {
    fn default() -> Self {
        Vmax::new()
    }
}

/// max_i |v_i| and its 1-based grain (the lowest index on a tie).
#[inline]
pub fn fastest(v: &[f64]) -> (f64, u32) {
    let mut best = -1.0f64;
    let mut at = 0usize;
    // Branch-free selects: the fastest grain jumps around unpredictably.
    for (i, v) in v.iter().enumerate() {
        let s = v.abs();
        let gt = s > best;
        best = if gt { s } else { best };
        at = if gt { i } else { at };
    }
    (best, at as u32 + 1)
}

impl MemberState for VmaxMember {
    type Rows = Rows;
    type Results = Results;
    type Pooled = ();

    fn name(&self) -> &'static str {
        "vmax"
    }
    fn needs(&self) -> Needs {
        Needs { x: false, v: true }
    }
    fn parameters(&self) -> serde_json::Value {
        json!({})
    }
    fn for_member(&self, _slot: usize, member: u32, _info: Option<&MemberInfo>) -> Result<Self> {
        Ok(VmaxMember { member })
    }
    #[inline]
    fn push(&mut self, frame: &Frame<'_>, rows: &mut Rows) -> Result<()> {
        let (vmax_mm_per_us, grain) = fastest(frame.v_mm_per_us);
        rows.push(Row {
            t_us: frame.t_us,
            member: self.member,
            vmax_mm_per_us,
            grain,
        });
        Ok(())
    }
    fn finish(&mut self, _rows: &mut Rows) -> Result<Results> {
        Ok(Results {})
    }
}
