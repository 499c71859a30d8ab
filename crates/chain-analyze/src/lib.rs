//! Analyses of Hertzian-chain trajectories, streaming: every analysis reads
//! a `chain-sim` trajectory sample by sample (memory bounded whatever the
//! file size) and writes a tidy table whose metadata carries the run record,
//! this stage's parameters and the analysis' typed results.
//!
//! Ensembles: a trajectory of K members is analysed member by member
//! ([`PerMember`]: one [`MemberState`] per member, frames routed by their
//! slot, one row buffer for the table); every per-member table has a
//! `member` column after its key, and the results of K > 1 members hold
//! the mean over the members in the one-member fields beside each member's
//! own (`chain_io::tables::EnsembleResults`). [`ensemble::reduce`] turns
//! any per-member table into mean, standard deviation and standard error
//! over the members at every key.
//!
//! Each table's columns and result object are declared once, in
//! `chain_io::tables` (`chain_io::tables::vmax::{Row, Rows, SPEC, Results}`
//! …), and described in `docs/analyses.md`; the contact law comes from
//! `chain_physics` (through `chain_io::RunRecord::chain`).
//!
//! | module | analysis | paper |
//! |---|---|---|
//! | [`energy`] | K, V, E, relative error, K/E | Sec. III (virial 5/9) |
//! | [`ke_density`] | kinetic energy per grain / normalising energy | Figs. 1, 2, 9 |
//! | [`vmax`] | max_i \|v_i\| and its grain | Fig. 3 |
//! | [`fluctuation`] | σ_K (Eq. 5), κ (Eq. 6) | Fig. 5 |
//! | [`velocities`] | velocity histogram, ⟨Σ m v²/2⟩ | Fig. 6 |
//! | [`contacts`] | grain–grain and grain–wall contacts | Fig. 7a, c |
//! | [`forces`] | per contact: overlap, elastic, damping and whole force | the next study (TaperChain's interface output) |
//! | [`impulse`] | wall forces, I(t), ⟨δ^{3/2}⟩ | Figs. 7b, d, 8 |
//! | [`spectrum`] | DCT-II of v² of one grain | Fig. 10 |
//! | [`walls`] | grain–wall contact episodes, the ISW's dwell at the far wall | Sec. III (≈ 1600 µs at D_w = 19) |
//! | [`ergodicity`] | Thirumalai–Mountain Ω(t), time against ensemble averages | Sec. III ("found to be ergodic") |
//! | [`waves`] | the leading solitary wave: position, speed, amplitude; V_s against Nesterenko | Nesterenko (2001) |
//! | [`lyapunov`] | the largest Lyapunov exponent from an ensemble's distances from member 0 | how fast `chain-sim`'s ensemble members part (1/λ ≈ 0.5 ms for the paper's D_w = 19 chain) |
//! | [`transmission`] | a pulse's energy across an interface: reflected, transmitted, near | Nesterenko (2001): light → heavy reflects, heavy → light breaks into a train |
//! | [`summary`] | the headline numbers as JSON | |
//! | [`fanout`] | several analyses over one read of a trajectory (`many`) | |
//! | [`ensemble`] | mean, std, sem over the members of any per-member table | |
//!
//! # Example
//!
//! The fastest grain of a hand-built two-sample, two-member trajectory:
//!
//! ```
//! use chain_analyze::{run_in_memory, vmax::Vmax};
//! use chain_io::{Frame, tables};
//!
//! let x = [0.0; 3];
//! let frames = [
//!     Frame { index: 0, t_us: 0.0, member: 0, slot: 0, x_mm: &x, v_mm_per_us: &[1.0, 0.0, 0.0], scalars: Default::default() },
//!     Frame { index: 0, t_us: 0.0, member: 1, slot: 1, x_mm: &x, v_mm_per_us: &[0.0, 2.0, 0.0], scalars: Default::default() },
//!     Frame { index: 1, t_us: 1.0, member: 0, slot: 0, x_mm: &x, v_mm_per_us: &[0.0, -0.5, 0.25], scalars: Default::default() },
//!     Frame { index: 1, t_us: 1.0, member: 1, slot: 1, x_mm: &x, v_mm_per_us: &[0.0, 0.0, 3.0], scalars: Default::default() },
//! ];
//! let (batches, results) = run_in_memory(&mut Vmax::new(), frames)?;
//! let b = &batches[0];
//! assert_eq!(b.num_rows(), 4);
//! assert_eq!(b.schema(), tables::vmax::SPEC.schema());
//! // Two members: the ensemble form of the result.
//! assert_eq!(results.ensemble().unwrap().members, 2);
//! # Ok::<(), chain_analyze::Error>(())
//! ```

pub mod analysis;
pub mod contacts;
pub mod energy;
pub mod ensemble;
pub mod ergodicity;
pub mod error;
pub mod fanout;
pub mod fluctuation;
pub mod forces;
pub mod impulse;
pub mod ke_density;
pub mod lyapunov;
pub mod spectrum;
pub mod summary;
pub mod transmission;
pub mod velocities;
pub mod vmax;
pub mod walls;
pub mod waves;

pub use analysis::{
    Analysis, Context, MemberInfo, MemberState, Needs, PerMember, RangeSpec, TimeRange,
    run_in_memory, run_to_table, stream,
};
pub use error::{Error, Result};
