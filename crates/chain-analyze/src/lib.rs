//! Analyses of Hertzian-chain trajectories, streaming: every analysis reads
//! a `chain-sim` trajectory sample by sample (memory bounded whatever the
//! file size) and writes a tidy table whose metadata carries the run record,
//! this stage's parameters and the analysis' typed results.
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
//! | [`impulse`] | wall forces, I(t), ⟨δ^{3/2}⟩ | Figs. 7b, d, 8 |
//! | [`spectrum`] | DCT-II of v² of one grain | Fig. 10 |
//! | [`summary`] | the headline numbers as JSON | |
//!
//! # Example
//!
//! The fastest grain of a hand-built two-sample trajectory:
//!
//! ```
//! use chain_analyze::{run_in_memory, vmax::Vmax};
//! use chain_io::{Frame, tables};
//!
//! let x = [0.0; 3];
//! let frames = [
//!     Frame { index: 0, t_us: 0.0, member: 0, slot: 0, x_mm: &x, v_mm_per_us: &[1.0, 0.0, 0.0] },
//!     Frame { index: 1, t_us: 1.0, member: 0, slot: 0, x_mm: &x, v_mm_per_us: &[0.0, -0.5, 0.25] },
//! ];
//! let (batches, _results) = run_in_memory(&mut Vmax::new(), frames)?;
//! let b = &batches[0];
//! assert_eq!(b.num_rows(), 2);
//! assert_eq!(b.schema(), tables::vmax::SPEC.schema());
//! # Ok::<(), chain_analyze::Error>(())
//! ```

pub mod analysis;
pub mod contacts;
pub mod energy;
pub mod error;
pub mod fluctuation;
pub mod impulse;
pub mod ke_density;
pub mod spectrum;
pub mod summary;
pub mod velocities;
pub mod vmax;

pub use analysis::{
    Analysis, Context, Needs, RangeSpec, TimeRange, run_in_memory, run_to_table, stream,
};
pub use error::{Error, Result};
