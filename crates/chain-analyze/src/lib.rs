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
//! Everything sits at the crate root but three namespaces: [`fanout`] (one
//! read, many tables), [`ensemble`] (the reduction over members) and
//! [`defaults`] (each analysis' tunable defaults, which the binary's flags
//! show), and [`cmd`], the command line of every subcommand (one file
//! each, with its usage text), which the binary (`src/main.rs`) only
//! dispatches and `chain-sim run --analyze` parses for `many`'s analyses.
//!
//! | type | analysis | paper |
//! |---|---|---|
//! | [`Energy`] | K, V, E, relative error, K/E | Sec. III (virial 5/9) |
//! | [`KeDensity`] | kinetic energy per grain / normalising energy | Figs. 1, 2, 9 |
//! | [`Vmax`] | max_i \|v_i\| and its grain | Fig. 3 |
//! | [`Fluctuation`] | σ_K (Eq. 5), κ (Eq. 6) | Fig. 5 |
//! | [`Velocities`] | velocity histogram, ⟨Σ m v²/2⟩ | Fig. 6 |
//! | [`Contacts`] | grain–grain and grain–wall contacts | Fig. 7a, c |
//! | [`Forces`] | per contact: overlap, elastic, damping and whole force | the next study (TaperChain's interface output) |
//! | [`Impulse`] | wall forces, I(t), ⟨δ^{3/2}⟩ | Figs. 7b, d, 8 |
//! | [`Spectrum`] | DCT-II of v² of one grain | Fig. 10 |
//! | [`Walls`] | grain–wall contact episodes, the ISW's dwell at the far wall | Sec. III (≈ 1600 µs at D_w = 19) |
//! | [`Ergodicity`] | Thirumalai–Mountain Ω(t), time against ensemble averages | Sec. III ("found to be ergodic") |
//! | [`Waves`] | the leading solitary wave: position, speed, amplitude; V_s against Nesterenko | Nesterenko (2001) |
//! | [`Lyapunov`] | the largest Lyapunov exponent from an ensemble's distances from member 0 | how fast `chain-sim`'s ensemble members part (1/λ ≈ 0.5 ms for the paper's D_w = 19 chain) |
//! | [`Transmission`] | a pulse's energy across an interface: reflected, transmitted, near | Nesterenko (2001): light → heavy reflects, heavy → light breaks into a train |
//! | [`summarize`] | the headline numbers as JSON | |
//! | [`fanout`] | several analyses over one read of a trajectory (`many`) | |
//! | [`ensemble`] | mean, std, sem over the members of any per-member table | |
//!
//! # Example
//!
//! The fastest grain of a hand-built two-sample, two-member trajectory:
//!
//! ```
//! use chain_analyze::{Vmax, run_in_memory};
//! use chain_io::{Frame, tables};
//!
//! let x = [0.0; 3];
//! let frames = [
//!     Frame { index: 0, t_us: 0.0, member: 0, slot: 0, x_mm: &x, v_mm_per_us: &[1.0, 0.0, 0.0], scalars: Default::default(), energies: None },
//!     Frame { index: 0, t_us: 0.0, member: 1, slot: 1, x_mm: &x, v_mm_per_us: &[0.0, 2.0, 0.0], scalars: Default::default(), energies: None },
//!     Frame { index: 1, t_us: 1.0, member: 0, slot: 0, x_mm: &x, v_mm_per_us: &[0.0, -0.5, 0.25], scalars: Default::default(), energies: None },
//!     Frame { index: 1, t_us: 1.0, member: 1, slot: 1, x_mm: &x, v_mm_per_us: &[0.0, 0.0, 3.0], scalars: Default::default(), energies: None },
//! ];
//! let (batches, results) = run_in_memory(&mut Vmax::new(), frames)?;
//! let b = &batches[0];
//! assert_eq!(b.num_rows(), 4);
//! assert_eq!(b.schema(), tables::vmax::SPEC.schema());
//! // Two members: the ensemble form of the result.
//! assert_eq!(results.ensemble().unwrap().members, 2);
//! # Ok::<(), chain_analyze::Error>(())
//! ```

#![warn(missing_docs)]

mod analysis;
// pub: each subcommand's arguments and usage text (`cmd::NAME::Args`), for
// the binary and for `chain-sim run --analyze` (`cmd::many`), which runs
// `many`'s analyses on a run's frames in its own process.
#[allow(missing_docs)]
pub mod cmd;
mod contacts;
mod energy;
// pub: `ensemble::reduce` and its table, the reduction of any per-member
// table, named by what it reduces over.
pub mod ensemble;
mod ergodicity;
mod error;
// pub: `fanout::run_to_tables` and `fanout::AnyAnalysis`, the `many`
// subcommand's one read for several analyses, named by what it does.
pub mod fanout;
mod fluctuation;
mod forces;
mod impulse;
mod ke_density;
mod lyapunov;
mod spectrum;
mod summary;
mod transmission;
mod velocities;
mod vmax;
mod walls;
mod waves;

pub use analysis::{
    Analysis, Context, MemberInfo, MemberState, Needs, PerMember, RangeSpec, TimeRange,
    run_in_memory, run_to_table, stream,
};
pub use contacts::Contacts;
pub use energy::Energy;
pub use ergodicity::{Ergodicity, GrainEnergy, Options as ErgodicityOptions, grain_energies};
pub use error::{Error, Result};
pub use fluctuation::Fluctuation;
pub use forces::{ContactForce, Forces, contact_force, parse_contacts};
pub use impulse::Impulse;
pub use ke_density::{KeDensity, Normalize};
pub use lyapunov::Lyapunov;
pub use spectrum::{Spectrum, dct2};
pub use summary::{SummaryOptions, SummaryReport, summarize};
pub use transmission::{Options as TransmissionOptions, Transmission};
pub use velocities::{Scale, Velocities};
pub use vmax::Vmax;
pub use walls::{Walls, far_wall};
pub use waves::{Options as WavesOptions, Waves, nesterenko_speed, radii};

/// The defaults of each analysis' tunable parameters, one module per
/// analysis: what its options start from and what its command's `--help`
/// shows.
pub mod defaults {
    /// `ergodicity`'s defaults (see [`ErgodicityOptions`](crate::ErgodicityOptions)).
    pub mod ergodicity {
        pub use crate::ergodicity::{FIT_FRACTION, LATE_FRACTION, MAX_Z, MIN_R2, SNAPSHOTS};
    }
    /// `fluctuation`'s defaults.
    pub mod fluctuation {
        pub use crate::fluctuation::LATE_FRACTION;
    }
    /// `lyapunov`'s defaults.
    pub mod lyapunov {
        pub use crate::lyapunov::MAX_DISTANCE;
    }
    /// `spectrum`'s defaults.
    pub mod spectrum {
        pub use crate::spectrum::{BAND_FRACTION, SMOOTH_HZ};
    }
    /// `transmission`'s defaults (see [`TransmissionOptions`](crate::TransmissionOptions)).
    pub mod transmission {
        pub use crate::transmission::{FLOOR, NEAR};
    }
    /// `waves`' defaults (see [`WavesOptions`](crate::WavesOptions)).
    pub mod waves {
        pub use crate::waves::{MARGIN, THRESHOLD, WINDOW_US};
    }
}
