//! The contracts of the analysis tables (`chain-analyze`): one module per
//! table, each declared once with [`table_contract!`](crate::table_contract).
//! The analyses write their rows with these `Rows` buffers; `chain-fit` and
//! `chain-report` name the columns by the `col::` constants. The prose
//! description of each table is `docs/analyses.md`, tested against these
//! specs.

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
