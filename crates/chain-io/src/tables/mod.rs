//! The contracts of the analysis tables (`chain-analyze`): one module per
//! table, each declared once with [`table_contract!`](crate::table_contract).
//! The analyses write their rows with these `Rows` buffers; `chain-fit` and
//! `chain-report` name the columns by the `col::` constants. The prose
//! description of each table is `docs/analyses.md`, tested against these
//! specs.
//!
//! Beside each table is its typed result object, `Results`: the scalar
//! results the analysis stores as JSON under
//! [`ANALYSIS_RESULT_KEY`](crate::ANALYSIS_RESULT_KEY) (`chain.analyze.result`),
//! field for field. A consumer reads them with serde:
//!
//! ```
//! use chain_io::tables::fluctuation;
//!
//! let text = r#"{"kappa_final": 0.15, "k_virial_mg_mm2_per_us2": 1.9e-5,
//!                "tau_us": 100.0, "windows": 1999}"#;
//! let r: fluctuation::Results = serde_json::from_str(text)?;
//! assert_eq!((r.windows, r.kappa_final), (1999, Some(0.15)));
//! # Ok::<(), serde_json::Error>(())
//! ```
//!
//! A result that can be undefined (no sample, a free end) is an `Option`,
//! written as JSON `null`.

use crate::table_contract;

table_contract! {
    /// `energy`: one row per sample.
    pub mod energy = "energy" {
        /// sample time, µs
        t_us: f64,
        /// K = Σ m_i v_i²/2
        kinetic_mg_mm2_per_us2: f64,
        /// V = Σ_k a_k δ_k^{5/2} over the N+1 contacts with δ_k > 0, walls included
        potential_mg_mm2_per_us2: f64,
        /// E = K + V
        total_mg_mm2_per_us2: f64,
        /// (E − E_ref)/E_ref, signed
        rel_energy_error: f64,
        /// K/E
        kinetic_fraction: f64,
    }

    /// The result of `energy`.
    #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct Results {
        /// Samples read.
        pub samples: u64,
        /// E_ref: the recorded E(0), or K + V of the first sample (`None`
        /// without samples).
        pub e_ref_mg_mm2_per_us2: Option<f64>,
        /// max |E − E_ref|/E_ref over the samples.
        pub max_abs_rel_energy_error: f64,
        /// The simulator's `summary.max_rel_energy_error`.
        pub reported_max_rel_energy_error: Option<f64>,
        /// Time average of K/E over the whole run (`None` without samples).
        pub mean_kinetic_fraction: Option<f64>,
        /// The virial value 5/9 it is compared with.
        pub virial_kinetic_fraction: f64,
    }
}

table_contract! {
    /// `ke-density`: one row per sample and grain (Figs. 1, 2, 9).
    pub mod ke_density = "ke-density" {
        /// sample time, µs
        t_us: f64,
        /// 1-based grain index
        grain: u32,
        /// m_i v_i²/2
        kinetic_mg_mm2_per_us2: f64,
        /// kinetic energy of the grain / the normalising energy
        ke_norm: f64,
    }

    /// What the kinetic energies are divided by (`--normalize`).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
    #[serde(rename_all = "kebab-case")]
    pub enum Normalize {
        /// The reference total energy E_ref (Figs. 1, 2).
        Total,
        /// The energy of the initial kicks (Fig. 9).
        Kick,
    }

    /// The result of `ke-density`.
    #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct Results {
        pub normalize: Normalize,
        /// The energy divided by (`None` without samples).
        pub normalizing_energy_mg_mm2_per_us2: Option<f64>,
    }
}

table_contract! {
    /// `vmax`: one row per sample (Fig. 3; the input of `chain-fit erfc`).
    pub mod vmax = "vmax" {
        /// sample time, µs
        t_us: f64,
        /// max_i |v_i|
        vmax_mm_per_us: f64,
        /// the grain holding it (the lowest index on a tie)
        grain: u32,
    }

    /// The result of `vmax`: nothing beyond the rows (an empty object).
    #[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
    pub struct Results {}
}

table_contract! {
    /// `fluctuation`: one row per window of τ (Fig. 5).
    pub mod fluctuation = "fluctuation" {
        /// m, 1-based
        window: u64,
        /// t_m
        t_start_us: f64,
        /// t_m + τ
        t_end_us: f64,
        /// n_τ, samples in the window
        samples: u64,
        /// Eq. (5): sqrt(Σ (K − ⟨K⟩_v)² / n_τ) / ⟨K⟩_v with ⟨K⟩_v = 5/9·E_ref
        sigma_k: f64,
        /// Eq. (6): mean of `sigma_k` over windows 1..m
        kappa: f64,
    }

    /// The result of `fluctuation`.
    #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct Results {
        /// τ, µs.
        pub tau_us: f64,
        /// Complete windows (rows).
        pub windows: u64,
        /// ⟨K⟩_v = 5/9·E_ref (`None` without samples).
        pub k_virial_mg_mm2_per_us2: Option<f64>,
        /// κ of the last complete window (`None` without one).
        pub kappa_final: Option<f64>,
    }
}

table_contract! {
    /// `velocities`: one row per histogram bin (Fig. 6; the input of the
    /// Maxwell–Boltzmann fit).
    pub mod velocities = "velocities" {
        /// 0-based bin index
        bin: u32,
        /// lower bin edge (of u)
        v_lo_mm_per_us: f64,
        /// upper bin edge
        v_hi_mm_per_us: f64,
        /// bin centre
        v_mid_mm_per_us: f64,
        /// values in the bin
        count: u64,
        /// count / (total · bin width): integrates to 1
        density_per_mm_per_us: f64,
        /// m_ref (the same on every row)
        mass_ref_mg: f64,
        /// ⟨Σ m_i v_i²/2⟩ over the range (the same on every row)
        mean_kinetic_mg_mm2_per_us2: f64,
    }

    /// How velocities of grains of different masses share one axis (`--scale`).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
    #[serde(rename_all = "kebab-case")]
    pub enum Scale {
        /// u_i = v_i·sqrt(m_i/m_ref): one distribution for mixed masses.
        Mass,
        /// The raw velocities.
        None,
    }

    /// The result of `velocities`, over its time range.
    #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct Results {
        pub from_us: f64,
        pub to_us: f64,
        /// Samples in the range.
        pub samples: u64,
        /// Velocities binned or not: samples × N.
        pub values: u64,
        /// Values beyond the span (0 unless `--v-max` or the memory cap applies).
        pub outside: u64,
        /// The bins span ±this.
        pub span_mm_per_us: f64,
        pub scale: Scale,
        /// m_ref, the mean grain mass.
        pub mass_ref_mg: f64,
        /// ⟨Σ m_i v_i²/2⟩ over the range.
        pub mean_kinetic_mg_mm2_per_us2: f64,
        /// ⟨u²⟩, so k_BT = m_ref⟨u²⟩.
        pub mean_u2_mm2_per_us2: f64,
    }
}

table_contract! {
    /// `contacts`: one row per sample (Fig. 7a, c).
    pub mod contacts = "contacts" {
        /// sample time, µs
        t_us: f64,
        /// number of grain–grain contacts with δ > 0
        grain_grain: u32,
        /// number of grain–wall contacts with δ > 0 (0, 1 or 2; a free end never counts)
        grain_wall: u32,
    }

    /// The result of `contacts`, over its time range (population standard
    /// deviations over the samples).
    #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct Results {
        pub from_us: f64,
        pub to_us: f64,
        /// Samples in the range.
        pub samples: u64,
        pub grain_grain_mean: f64,
        pub grain_grain_std: f64,
        pub grain_wall_mean: f64,
        pub grain_wall_std: f64,
    }
}

table_contract! {
    /// `impulse`: one row per sample (Figs. 7b, d and 8).
    pub mod impulse = "impulse" {
        /// sample time, µs
        t_us: f64,
        /// force of the left wall on grain 1, 5/2·a_0·δ_0^{3/2} (≥ 0, pushes right)
        force_left_mg_mm_per_us2: f64,
        /// force of the right wall on grain N, −5/2·a_N·δ_N^{3/2} (≤ 0, pushes left)
        force_right_mg_mm_per_us2: f64,
        /// I(t) = ∫ F dt from the first sample, trapezoid rule over the samples
        impulse_left_mg_mm_per_us: f64,
        /// the same for the right wall (≤ 0)
        impulse_right_mg_mm_per_us: f64,
    }

    /// The result of `impulse`: statistics over its time range, totals over
    /// the whole file.
    #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct Results {
        pub from_us: f64,
        pub to_us: f64,
        /// Samples in the range.
        pub samples: u64,
        /// ∫F dt / duration over the range (trapezoid).
        pub mean_force_left_mg_mm_per_us2: f64,
        pub mean_force_right_mg_mm_per_us2: f64,
        /// Least-squares slope of I(t) over the range (the paper's method).
        pub impulse_slope_left_mg_mm_per_us2: Option<f64>,
        pub impulse_slope_right_mg_mm_per_us2: Option<f64>,
        /// ⟨δ^{3/2}⟩ = |F_avg|/(5/2·a) (`None` at a free end).
        pub delta32_left_mm3_2: Option<f64>,
        pub delta32_right_mm3_2: Option<f64>,
        /// I at the last sample: the integral over the whole file.
        pub impulse_total_left_mg_mm_per_us: f64,
        pub impulse_total_right_mg_mm_per_us: f64,
        /// The simulator's step-by-step `summary.wall_impulse_*`.
        pub reported_impulse_left_mg_mm_per_us: f64,
        pub reported_impulse_right_mg_mm_per_us: f64,
    }
}

table_contract! {
    /// `spectrum`: one row per DCT component (Fig. 10).
    pub mod spectrum = "spectrum" {
        /// DCT index
        k: u32,
        /// f_k
        frequency_hz: f64,
        /// X_k
        dct_mm2_per_us2: f64,
        /// X_k²
        power: f64,
    }

    /// The result of `spectrum`.
    #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct Results {
        /// The grain (1-based).
        pub grain: u32,
        pub from_us: f64,
        pub to_us: f64,
        /// L, samples transformed.
        pub samples: u64,
        /// Δt, the sample interval.
        pub dt_us: f64,
        /// Components below this were removed.
        pub cut_hz: f64,
        /// f_1, the frequency step.
        pub resolution_hz: f64,
        /// k of the largest |X_k| above the cut (`None` if all are cut).
        pub peak_k: Option<u32>,
        /// Its frequency f_k.
        pub peak_frequency_hz: Option<f64>,
    }
}

/// Every analysis table, for tests and docs.
pub const ALL: &[crate::TableSpec] = &[
    energy::SPEC,
    ke_density::SPEC,
    vmax::SPEC,
    fluctuation::SPEC,
    velocities::SPEC,
    contacts::SPEC,
    impulse::SPEC,
    spectrum::SPEC,
];
