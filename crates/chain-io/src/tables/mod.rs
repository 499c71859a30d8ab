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
        /// the ensemble member, 0-based (0 for a run without an ensemble)
        member: u32,
        /// K = Σ m_i v_i²/2
        kinetic_mg_mm2_per_us2: f64,
        /// V = Σ_k a_k δ_k^{5/2} over the N+1 contacts with δ_k > 0, walls included (each contact's k δ^{p+1}/(p+1) for power laws)
        potential_mg_mm2_per_us2: f64,
        /// E = K + V + V_g
        total_mg_mm2_per_us2: f64,
        /// (E − E_ref)/E_ref, signed
        rel_energy_error: f64,
        /// K/E
        kinetic_fraction: f64,
        /// V_g = −Σ m_i g x_i, gravity's potential (0 without gravity)
        gravity_potential_mg_mm2_per_us2: f64,
        /// W_d, the energy the damping took out since t = 0 (0 when undamped)
        dissipated_mg_mm2_per_us2: f64,
        /// W_drive, the work the drives did on the chain since t = 0 (0 without drives)
        drive_work_mg_mm2_per_us2: f64,
        /// ((E − E_ref) − (W_drive − W_d))/scale, the energy balance, signed; scale = |E_ref|, or max(|E_ref|, ½ M V²) with drives of largest speed V
        balance_error: f64,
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
        /// max |balance_error| over the samples, for a damped or driven
        /// run (absent otherwise: it is `max_abs_rel_energy_error`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub max_abs_balance_error: Option<f64>,
        /// Time average of K/E over the whole run (`None` without samples).
        pub mean_kinetic_fraction: Option<f64>,
        /// The virial value 5/9 it is compared with.
        pub virial_kinetic_fraction: f64,
    }

    /// The result object as stored: [`Results`] for one member, the
    /// ensemble form for several.
    pub type Stored = crate::tables::AnyResults<Results>;
}

table_contract! {
    /// `ke-density`: one row per sample and grain (Figs. 1, 2, 9).
    pub mod ke_density = "ke-density" {
        /// sample time, µs
        t_us: f64,
        /// 1-based grain index
        grain: u32,
        /// the ensemble member, 0-based (0 for a run without an ensemble)
        member: u32,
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
        /// What the kinetic energies are divided by.
        pub normalize: Normalize,
        /// The energy divided by (`None` without samples).
        pub normalizing_energy_mg_mm2_per_us2: Option<f64>,
    }

    /// The result object as stored: [`Results`] for one member, the
    /// ensemble form for several.
    pub type Stored = crate::tables::AnyResults<Results>;
}

table_contract! {
    /// `vmax`: one row per sample (Fig. 3; the input of `chain-fit erfc`).
    pub mod vmax = "vmax" {
        /// sample time, µs
        t_us: f64,
        /// the ensemble member, 0-based (0 for a run without an ensemble)
        member: u32,
        /// max_i |v_i|
        vmax_mm_per_us: f64,
        /// the grain holding it (the lowest index on a tie)
        grain: u32,
    }

    /// The result of `vmax`: nothing beyond the rows (an empty object).
    #[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
    pub struct Results {}

    /// The result object as stored: [`Results`] for one member, the
    /// ensemble form for several.
    pub type Stored = crate::tables::AnyResults<Results>;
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
        /// the ensemble member, 0-based (0 for a run without an ensemble)
        member: u32,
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
        /// κ_eq = √(8/(9N+10)), the microcanonical value (chain-physics).
        #[serde(default)]
        pub kappa_eq: f64,
        /// The late part: the windows starting at or after this time, the
        /// last `late_fraction` of the span of the samples.
        #[serde(default)]
        pub late_fraction: f64,
        /// The start of the late part (`None` without samples).
        pub late_from_us: Option<f64>,
        /// Complete windows in the late part.
        #[serde(default)]
        pub late_windows: u64,
        /// Mean of σ_K over the late windows: Eq. (6)'s estimator
        /// (`None` without one).
        #[serde(default)]
        pub sigma_k_mean_late: Option<f64>,
        /// sqrt of the mean of σ_K² over the late windows (`None` without one).
        #[serde(default)]
        pub sigma_k_rms_late: Option<f64>,
    }

    /// What `fluctuation` pools over the members of an ensemble (the
    /// result's `pooled`).
    #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct Pooled {
        /// Members pooled.
        pub members: u32,
        /// Complete windows of all members together.
        pub windows: u64,
        /// sqrt of the mean of σ_K² over every window of every member
        /// (`None` without a window).
        pub sigma_k_rms: Option<f64>,
    }

    /// The result object as stored: [`Results`] for one member, the
    /// ensemble form for several.
    pub type Stored = crate::tables::AnyResults<Results, Pooled>;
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
        /// the ensemble member, 0-based (0 for a run without an ensemble); `POOLED` (2³²−1) in a histogram of all members
        member: u32,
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
        /// The start of the range, µs.
        pub from_us: f64,
        /// Its end, µs.
        pub to_us: f64,
        /// Samples in the range.
        pub samples: u64,
        /// Velocities binned or not: samples × N.
        pub values: u64,
        /// Values beyond the span (0 unless `--v-max` or the memory cap applies).
        pub outside: u64,
        /// The bins span ±this.
        pub span_mm_per_us: f64,
        /// How velocities of different masses share the axis.
        pub scale: Scale,
        /// m_ref, the mean grain mass.
        pub mass_ref_mg: f64,
        /// ⟨Σ m_i v_i²/2⟩ over the range.
        pub mean_kinetic_mg_mm2_per_us2: f64,
        /// ⟨u²⟩, so k_BT = m_ref⟨u²⟩.
        pub mean_u2_mm2_per_us2: f64,
        /// For one histogram of every member of an ensemble (the default
        /// for K > 1): K, the members pooled. Then `samples` and `values`
        /// count member-samples and their velocities. Absent otherwise.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub pooled_members: Option<u32>,
    }

    /// The `member` of every row of a histogram that pools all members.
    pub const POOLED: u32 = u32::MAX;

    /// The result object as stored: [`Results`] for one member or a pooled
    /// histogram, the ensemble form for `--per-member`.
    pub type Stored = crate::tables::AnyResults<Results>;
}

table_contract! {
    /// `contacts`: one row per sample (Fig. 7a, c).
    pub mod contacts = "contacts" {
        /// sample time, µs
        t_us: f64,
        /// the ensemble member, 0-based (0 for a run without an ensemble)
        member: u32,
        /// number of grain–grain contacts with δ > 0
        grain_grain: u32,
        /// number of grain–wall contacts with δ > 0 (0, 1 or 2; a free end never counts)
        grain_wall: u32,
    }

    /// The result of `contacts`, over its time range (population standard
    /// deviations over the samples).
    #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct Results {
        /// The start of the range, µs.
        pub from_us: f64,
        /// Its end, µs.
        pub to_us: f64,
        /// Samples in the range.
        pub samples: u64,
        /// Mean number of closed grain–grain contacts per sample.
        pub grain_grain_mean: f64,
        /// Their standard deviation.
        pub grain_grain_std: f64,
        /// Mean number of closed grain–wall contacts per sample.
        pub grain_wall_mean: f64,
        /// Their standard deviation.
        pub grain_wall_std: f64,
    }

    /// What `contacts` pools over the members of an ensemble (the result's
    /// `pooled`): the same statistics over every sample of the range of
    /// every member (`samples` counts member-samples).
    pub type Pooled = Results;

    /// The result object as stored: [`Results`] for one member, the
    /// ensemble form for several.
    pub type Stored = crate::tables::AnyResults<Results, Pooled>;
}

table_contract! {
    /// `forces`: one row per sample, member and contact asked for.
    pub mod forces = "forces" {
        /// sample time, µs
        t_us: f64,
        /// the ensemble member, 0-based (0 for a run without an ensemble)
        member: u32,
        /// the contact k, joining grain k and k + 1 (0: the left wall, N: the right wall)
        contact: u32,
        /// δ_k = x_k − x_{k+1}, the walls where the run put them (negative: open)
        overlap_mm: f64,
        /// k δ^p of the contact's law when δ > 0, else 0
        elastic_force_mg_mm_per_us2: f64,
        /// F − F_el: the damping's share of the force (the clamp included; 0 when undamped)
        damping_force_mg_mm_per_us2: f64,
        /// F, the compressive force of the contact (never negative when clamped)
        force_mg_mm_per_us2: f64,
    }

    /// The result of `forces`, over its time range.
    #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct Results {
        /// The start of the range, µs.
        pub from_us: f64,
        /// Its end, µs.
        pub to_us: f64,
        /// Samples in the range.
        pub samples: u64,
        /// The contacts written per sample.
        pub contacts: Vec<u32>,
        /// The largest force over the range and contacts, its contact and
        /// time (`None` without a sample).
        pub max_force_mg_mm_per_us2: Option<f64>,
        /// The contact of the largest force.
        pub max_force_contact: Option<u32>,
        /// Its time, µs.
        pub max_force_t_us: Option<f64>,
    }

    /// The result object as stored: [`Results`] for one member, the
    /// ensemble form for several.
    pub type Stored = crate::tables::AnyResults<Results>;
}

table_contract! {
    /// `impulse`: one row per sample (Figs. 7b, d and 8).
    pub mod impulse = "impulse" {
        /// sample time, µs
        t_us: f64,
        /// the ensemble member, 0-based (0 for a run without an ensemble)
        member: u32,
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
        /// The start of the range, µs.
        pub from_us: f64,
        /// Its end, µs.
        pub to_us: f64,
        /// Samples in the range.
        pub samples: u64,
        /// ∫F dt / duration over the range (trapezoid).
        pub mean_force_left_mg_mm_per_us2: f64,
        /// The same for the right wall.
        pub mean_force_right_mg_mm_per_us2: f64,
        /// Least-squares slope of I(t) over the range (the paper's method).
        pub impulse_slope_left_mg_mm_per_us2: Option<f64>,
        /// The same for the right wall.
        pub impulse_slope_right_mg_mm_per_us2: Option<f64>,
        /// ⟨δ^{3/2}⟩ = |F_avg|/(5/2·a) (`None` at a free end).
        pub delta32_left_mm3_2: Option<f64>,
        /// The same for the right wall.
        pub delta32_right_mm3_2: Option<f64>,
        /// I at the last sample: the integral over the whole file.
        pub impulse_total_left_mg_mm_per_us: f64,
        /// The same for the right wall.
        pub impulse_total_right_mg_mm_per_us: f64,
        /// The simulator's step-by-step `summary.wall_impulse_*`.
        pub reported_impulse_left_mg_mm_per_us: f64,
        /// The same for the right wall.
        pub reported_impulse_right_mg_mm_per_us: f64,
    }

    /// The result object as stored: [`Results`] for one member, the
    /// ensemble form for several.
    pub type Stored = crate::tables::AnyResults<Results>;
}

table_contract! {
    /// `spectrum`: one row per DCT component (Fig. 10).
    pub mod spectrum = "spectrum" {
        /// DCT index
        k: u32,
        /// f_k
        frequency_hz: f64,
        /// the ensemble member, 0-based (0 for a run without an ensemble)
        member: u32,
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
        /// The start of the range, µs.
        pub from_us: f64,
        /// Its end, µs.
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
        /// The band threshold: a band is a contiguous run of components
        /// whose smoothed power exceeds this fraction of the largest
        /// smoothed power above the cut (`--band-fraction`).
        #[serde(default)]
        pub band_fraction: f64,
        /// Width of the moving average the power is smoothed with, Hz
        /// (`--smooth-hz`; the window holds round(smooth_hz/resolution_hz)
        /// components, at least 1, centred).
        #[serde(default)]
        pub smooth_hz: f64,
        /// The bands, by frequency.
        #[serde(default)]
        pub bands: Vec<Band>,
        /// Runs above the threshold narrower than the smoothing window,
        /// left out of `bands`.
        #[serde(default)]
        pub narrow_bands: u64,
    }

    /// One spectral band: a contiguous range of components whose smoothed
    /// power exceeds `band_fraction` of the largest.
    #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct Band {
        /// Frequency of the band's first component, Hz.
        pub lo_hz: f64,
        /// Frequency of its last component, Hz.
        pub hi_hz: f64,
        /// Frequency of its largest smoothed power, Hz.
        pub peak_hz: f64,
        /// The band's share of the (unsmoothed) power above the cut.
        pub power_fraction: f64,
    }

    /// The result object as stored: [`Results`] for one member, the
    /// ensemble form for several.
    pub type Stored = crate::tables::AnyResults<Results>;
}

table_contract! {
    /// `walls`: one row per grain–wall contact episode (the ISW's dwell at
    /// the far wall). Rows are sorted by wall, episode, then member.
    pub mod walls = "walls" {
        /// 0 = left wall (grain 1), 1 = right wall (grain N)
        wall: u32,
        /// 1-based index of the episode at its wall, in time order
        episode: u32,
        /// the ensemble member, 0-based (0 for a run without an ensemble)
        member: u32,
        /// the grain touching the wall: 1 or N
        grain: u32,
        /// the overlap's zero crossing into contact, interpolated linearly between samples (the first sample if already in contact there)
        start_us: f64,
        /// the zero crossing out of contact, interpolated (the last sample if still in contact there)
        end_us: f64,
        /// end_us − start_us
        duration_us: f64,
        /// the largest sampled overlap δ of the episode, mm
        peak_overlap_mm: f64,
        /// ∫ F dt over the episode, F = 5/2·a·δ^{3/2} (≥ 0: the wall's push, away from it), trapezoid over the samples with F = 0 at the interpolated ends
        impulse_mg_mm_per_us: f64,
        /// the grain's speed toward the wall at the start, interpolated between samples
        speed_in_mm_per_us: f64,
        /// its speed away from the wall at the end, interpolated
        speed_out_mm_per_us: f64,
        /// the two-body Hertz contact time of the grain on the wall at speed_in (chain-physics)
        hertz_time_us: f64,
        /// 0 complete; 1 already in contact at the first sample; 2 still in contact at the last; 3 both
        censored: u32,
    }

    /// Which wall.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
    #[serde(rename_all = "kebab-case")]
    pub enum Wall {
        /// The left wall (contact 0).
        Left,
        /// The right wall (contact N).
        Right,
    }

    /// `censored` flag: the episode had begun before the file's first sample.
    pub const OPEN_AT_START: u32 = 1;
    /// `censored` flag: the episode had not ended at the file's last sample.
    pub const OPEN_AT_END: u32 = 2;

    /// The result of `walls`.
    #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct Results {
        /// The time resolution of the episodes: the sample interval, µs.
        pub sample_interval_us: f64,
        /// Samples read.
        pub samples: u64,
        /// Episodes at each wall (rows), censored ones included.
        pub episodes_left: u64,
        /// The same at the right wall.
        pub episodes_right: u64,
        /// Episodes cut by the start or end of the file (`censored` ≠ 0).
        pub censored: u64,
        /// The wall opposite the kicked end (the kick on grain g ≤ N/2 is
        /// at the left end); `None` without a kick or a wall there.
        pub far_wall: Option<Wall>,
        /// The first episode at the far wall, the ISW's arrival (`None`
        /// without one).
        pub isw_start_us: Option<f64>,
        /// Its end (`None` without one).
        pub isw_end_us: Option<f64>,
        /// Its duration: the ISW's dwell at the far wall.
        pub isw_dwell_us: Option<f64>,
        /// Whether it ended within the file (else the dwell is a lower bound).
        pub isw_complete: Option<bool>,
        /// The end grain's speed towards the wall at the episode's start
        /// (interpolated between samples), mm/µs.
        pub isw_speed_in_mm_per_us: Option<f64>,
        /// The largest sampled overlap with the wall over the episode, mm.
        pub isw_peak_overlap_mm: Option<f64>,
        /// ∫F dt of the wall over the episode, mg·mm/µs.
        pub isw_impulse_mg_mm_per_us: Option<f64>,
        /// The two-body Hertz contact time of the end grain on the far
        /// wall at the ISW's incoming speed (chain-physics), µs.
        pub hertz_contact_time_us: Option<f64>,
        /// isw_dwell_us / hertz_contact_time_us.
        pub isw_dwell_over_hertz: Option<f64>,
        /// The ISW's first pulse in that episode: the running maximum of
        /// the overlap until it first falls below half of it (the ISW
        /// rebounding; in a chain whose end grain then stays pressed into
        /// a soft wall the episode itself never ends).
        pub isw_pulse_peak_mm: Option<f64>,
        /// Where the overlap crosses half that peak going up and coming
        /// down (interpolated).
        pub isw_pulse_rise_us: Option<f64>,
        /// The crossing coming down.
        pub isw_pulse_fall_us: Option<f64>,
        /// isw_pulse_fall_us − isw_pulse_rise_us: the pulse's full width at
        /// half maximum.
        pub isw_half_width_us: Option<f64>,
        /// The same width for the two-body Hertz collision of the end grain
        /// on the wall at the ISW's incoming speed (chain-physics
        /// `overlap_width`, about 0.65 t_c).
        pub hertz_half_width_us: Option<f64>,
        /// isw_half_width_us / hertz_half_width_us.
        pub isw_half_width_over_hertz: Option<f64>,
    }

    /// The result object as stored: [`Results`] for one member, the
    /// ensemble form for several.
    pub type Stored = crate::tables::AnyResults<Results>;
}

table_contract! {
    /// `ergodicity`: the Thirumalai–Mountain energy metric, one row per
    /// sample from `--from-us` and member.
    pub mod ergodicity = "ergodicity" {
        /// sample time, µs
        t_us: f64,
        /// the ensemble member, 0-based (0 for a run without an ensemble)
        member: u32,
        /// Ω(t)/E_ref² with Ω(t) = (1/N) Σ_i (ē_i(t) − ⟨ē(t)⟩)², ē_i the time average of grain i's energy from the start to t
        omega: f64,
        /// Ω(t₀)/Ω(t), t₀ the first sample of the range
        omega_ratio: f64,
    }

    /// The result of `ergodicity`.
    #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct Results {
        /// t₀, the first sample at or after `--from-us`.
        pub from_us: Option<f64>,
        /// Samples from t₀ (rows).
        pub samples: u64,
        /// Ω(t₀)/E_ref² and Ω at the last sample / E_ref².
        pub omega_first: Option<f64>,
        /// The same at the last sample.
        pub omega_final: Option<f64>,
        /// Ω(t₀)/Ω at the last sample.
        pub ratio_final: Option<f64>,
        /// The fit of omega_ratio = intercept + slope·t over the last
        /// `fit_fraction` of [t₀, t_end].
        pub fit_fraction: f64,
        /// The start of the fitted part, µs.
        pub fit_from_us: Option<f64>,
        /// Samples fitted.
        pub fit_samples: u64,
        /// The fit's slope, per µs.
        pub ratio_slope_per_us: Option<f64>,
        /// Its intercept.
        pub ratio_intercept: Option<f64>,
        /// Its R².
        pub ratio_r2: Option<f64>,
        /// slope > 0 and R² ≥ `min_r2`.
        pub ratio_linear: bool,
        /// The least R² of a linear ratio (`--min-r2`).
        pub min_r2: f64,
        /// The time averages compared with the ensemble: grain energies
        /// averaged over the last `late_fraction` of the run.
        pub late_fraction: f64,
        /// The start of the late part, µs.
        pub late_from_us: f64,
        /// The largest |z| allowed (`--max-z`).
        pub max_z: f64,
        /// Instants of the ensemble average (`--snapshots`).
        #[serde(default)]
        pub snapshots: u32,
        /// `total` (kinetic + contact shares, Σ e_i = E) or `kinetic`.
        #[serde(default)]
        pub energy: String,
        /// The system's verdict, the same in every member's object:
        /// `ergodic` or `not shown`.
        pub verdict: String,
        /// Why (the criterion and the numbers).
        pub reason: String,
    }

    /// The time averages against the ensemble average (the result's
    /// `pooled`, K > 1).
    #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct Pooled {
        /// K, the members pooled.
        pub members: u32,
        /// The instants of the ensemble average: the samples at or after
        /// `--snapshots` instants spread evenly over the late part (the
        /// last at the last sample).
        pub snapshot_times_us: Vec<f64>,
        /// The fit of the members' mean omega_ratio against t (the same
        /// part as the members' fits; `None` with fewer than 3 samples).
        pub mean_ratio_slope_per_us: Option<f64>,
        /// Its R².
        pub mean_ratio_r2: Option<f64>,
        /// Its slope > 0 and R² ≥ `min_r2`.
        pub mean_ratio_linear: bool,
        /// max over grains of |z_i|, z_i = (T_i − A_i)/√(se_T² + se_A²):
        /// T_i the members' mean of grain i's late time average, A_i the
        /// mean of e_i over the members and the snapshots, se_T the
        /// standard error over the members, se_A over the member-snapshots.
        pub max_abs_z: f64,
        /// The grain of the largest |z|.
        pub grain_at_max_z: u32,
        /// (T_i − A_i)/A_i there.
        pub rel_diff_at_max_z: f64,
        /// max over grains of |T_i − A_i|/A_i.
        pub max_abs_rel_diff: f64,
    }

    /// The result object as stored: [`Results`] for one member, the
    /// ensemble form for several.
    pub type Stored = crate::tables::AnyResults<Results, Pooled>;
}

table_contract! {
    /// `waves`: the leading solitary wave, one row per sample and member.
    pub mod waves = "waves" {
        /// sample time, µs
        t_us: f64,
        /// the ensemble member, 0-based (0 for a run without an ensemble)
        member: u32,
        /// the grain of the leading peak: the right-most local maximum of v_i among the grains with v_i ≥ threshold · max_j v_j (0 when no grain moves right)
        grain: u32,
        /// the peak's position in grains, sub-grain: the vertex of the parabola through v at grain − 1, grain, grain + 1 (the grain itself at an end; 0 without a peak)
        position_grain: f64,
        /// the same as a distance from the left wall, mm: interpolated between the grains' rest centres
        position_mm: f64,
        /// (position_mm(t) − position_mm(t − W))/W over the trailing window W = `--window-us` (shorter at the start; 0 at the first sample)
        speed_mm_per_us: f64,
        /// the parabola's vertex value: the peak velocity, mm/µs
        amplitude_mm_per_us: f64,
    }

    /// The result of `waves`: the leading wave's first pass through the
    /// chain, from each grain's velocity peak.
    #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct Results {
        /// A peak counts when v_i ≥ threshold · max_j v_j (`--threshold`).
        pub threshold: f64,
        /// The trailing window of the `speed_mm_per_us` column, µs.
        pub window_us: f64,
        /// Grains left out at each end (`--margin`).
        pub margin_grains: u32,
        /// Whether the leading peak reached grain N − margin/2 (the first
        /// pass ended); the fit below needs it.
        pub first_pass_complete: bool,
        /// The end of the first pass: the first sample with the peak at or
        /// beyond grain N − margin/2 (`None` if it never got there).
        pub first_pass_end_us: Option<f64>,
        /// Grains fitted: 1 + margin to N − margin.
        pub fit_grains: u32,
        /// The first fitted grain's peak time, µs.
        pub fit_from_us: Option<f64>,
        /// The last fitted grain's peak time, µs.
        pub fit_to_us: Option<f64>,
        /// V_s: the least-squares slope of the fitted grains' rest centres
        /// against their peak times (time of flight), mm/µs.
        pub speed_mm_per_us: Option<f64>,
        /// v_m: the mean over the fitted grains of each grain's largest
        /// velocity in the first pass (a parabola through the samples
        /// around it), mm/µs.
        pub amplitude_mm_per_us: Option<f64>,
        /// The population standard deviation of those peaks over the
        /// fitted grains, relative to v_m (small for a steady wave).
        pub amplitude_rel_std: Option<f64>,
        /// Nesterenko's long-wavelength solitary-wave speed at amplitude
        /// v_m, for a chain of identical grains with Hertz contacts
        /// (`None` otherwise), mm/µs.
        pub nesterenko_speed_mm_per_us: Option<f64>,
        /// speed_mm_per_us / nesterenko_speed_mm_per_us.
        pub speed_over_nesterenko: Option<f64>,
    }

    /// The result object as stored: [`Results`] for one member, the
    /// ensemble form for several.
    pub type Stored = crate::tables::AnyResults<Results>;
}

table_contract! {
    /// `lyapunov`: the distance of every perturbed member from member 0,
    /// one row per sample and member m ≥ 1.
    pub mod lyapunov = "lyapunov" {
        /// sample time, µs
        t_us: f64,
        /// the ensemble member m ≥ 1 (member 0 is the reference)
        member: u32,
        /// d_m = √((Σ_i m_i Δv_i² + Σ_k K_k (Δx_k − Δx_{k+1})²)/(2 E_0)): the energy norm of the difference from member 0, K_k = p k δ_k^{p−1} at member 0's closed contacts (0 at open ones), E_0 member 0's initial energy
        distance: f64,
        /// √(Σ_i m_i Δv_i² / (2 E_0)): the velocities' share of it
        velocity_distance: f64,
    }

    /// The result of `lyapunov`.
    #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct Results {
        /// K, the members of the file (member 0 the reference).
        pub members: u32,
        /// The fits start at the first sample at or after this time, µs
        /// (`--from-us`).
        pub from_us: f64,
        /// Each member's fit ends at the first sample with d_m ≥ this
        /// (`--max-distance`), before the distance saturates.
        pub max_distance: f64,
        /// λ: the mean over the perturbed members of their growth rates,
        /// per µs.
        pub lambda_per_us: f64,
        /// The standard deviation of the members' rates (ddof = 1; `None`
        /// for one perturbed member), per µs.
        pub lambda_std_per_us: Option<f64>,
        /// The standard error of λ: std / √(K − 1), per µs.
        pub lambda_sem_per_us: Option<f64>,
        /// 1/λ, µs (`None` unless λ > 0).
        pub lyapunov_time_us: Option<f64>,
        /// The mean over the members of d_m at the first sample.
        pub initial_distance: f64,
        /// ln(1/d₀)/λ: the time the distance takes to grow from its initial
        /// value to 1, the members' decorrelation, at rate λ, µs (`None`
        /// unless λ > 0).
        pub decorrelation_us: Option<f64>,
        /// Perturbed members whose distance reached `max_distance`.
        pub saturated_members: u32,
        /// Every perturbed member's own fit, in file order.
        pub per_member: Vec<MemberFit>,
    }

    /// One perturbed member's fit of ln d_m against t.
    #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct MemberFit {
        /// The member, m ≥ 1.
        pub member: u32,
        /// The least-squares slope of ln d_m against t over its window,
        /// per µs.
        pub lambda_per_us: f64,
        /// The window's first and last sample, µs.
        pub fit_from_us: f64,
        /// The window's last sample: the first with d_m ≥ max_distance, or
        /// the last sample of the run.
        pub fit_to_us: f64,
        /// Samples fitted.
        pub fit_samples: u64,
        /// d_m at the first sample.
        pub initial_distance: f64,
        /// d_m at the last sample of the run.
        pub final_distance: f64,
        /// Whether d_m reached max_distance.
        pub saturated: bool,
    }
}

table_contract! {
    /// `transmission`: the energy on either side of an interface and near
    /// it, one row per sample and member.
    pub mod transmission = "transmission" {
        /// sample time, µs
        t_us: f64,
        /// the ensemble member, 0-based (0 for a run without an ensemble)
        member: u32,
        /// E_left = Σ e_i over grains 1 ..= k − W (k the interface contact, W = `--near`); e_i = m_i v_i²/2 + half of each of its two contacts' potential (a wall's contact wholly)
        left_mg_mm2_per_us2: f64,
        /// E_near = Σ e_i over grains k − W + 1 ..= k + W (within the chain)
        near_mg_mm2_per_us2: f64,
        /// E_right = Σ e_i over grains k + W + 1 ..= N
        right_mg_mm2_per_us2: f64,
        /// E_left + E_near + E_right
        sum_mg_mm2_per_us2: f64,
        /// E = K + V by the chain's own sums (chain_physics::Chain), which the sum equals up to rounding
        total_mg_mm2_per_us2: f64,
        /// E_0, the pulse's energy: E at the member's first sample (t = 0)
        pulse_mg_mm2_per_us2: f64,
        /// E_left / E_0
        left_fraction: f64,
        /// E_near / E_0
        near_fraction: f64,
        /// E_right / E_0
        right_fraction: f64,
    }

    /// Where the interface came from.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
    #[serde(rename_all = "kebab-case")]
    pub enum InterfaceFrom {
        /// The one contact whose two grains differ (mass, radius or material).
        Grains,
        /// The one change of contact law between identical grains.
        Laws,
        /// `--interface K`.
        Option,
    }

    /// Which sample the fractions are read at.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
    #[serde(rename_all = "kebab-case")]
    pub enum AtFrom {
        /// The last sample before the transmitted front reached the far
        /// wall's zone.
        FarWall,
        /// The last sample before the reflected front reached the near
        /// wall's zone.
        NearWall,
        /// The first sample at or after `--at-us`.
        Option,
        /// Neither front reached its wall: the last sample.
        End,
    }

    /// The result of `transmission`: the interface, and the pulse's
    /// reflected and transmitted shares at one sample.
    #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct Results {
        /// k: the interface is contact k, between grains k and k + 1.
        pub interface_contact: u32,
        /// Where k came from.
        pub interface_from: InterfaceFrom,
        /// W (`--near`): the near zone is W grains on either side.
        pub near_grains: u32,
        /// The near zone's first grain, 1-based: max(1, k − W + 1).
        pub near_first_grain: u32,
        /// Its last grain: min(N, k + W) (the zone is empty for W = 0).
        pub near_last_grain: u32,
        /// F (`--floor`): a grain carries a pulse when e_i ≥ F · E_0.
        pub floor: f64,
        /// Samples read.
        pub samples: u64,
        /// E_0 (`None` without samples).
        pub pulse_mg_mm2_per_us2: Option<f64>,
        /// E_right / E_0 at the first sample (0 for a pulse from the left).
        pub initial_right_fraction: Option<f64>,
        /// The sample the fractions below are read at, µs.
        pub at_us: Option<f64>,
        /// Why that sample.
        pub at_from: AtFrom,
        /// R = E_left / E_0 there: the energy on the incident side.
        pub reflected_fraction: Option<f64>,
        /// E_near / E_0 there: what stays near the interface.
        pub near_fraction: Option<f64>,
        /// T = E_right / E_0 there: the energy that crossed.
        pub transmitted_fraction: Option<f64>,
        /// Pulses running left on the incident side there: local maxima
        /// of −v_i > 0 at grains with e_i ≥ F · E_0.
        pub reflected_pulses: Option<u32>,
        /// Pulses running right beyond the near zone there: local maxima
        /// of v_i > 0 at grains with e_i ≥ F · E_0.
        pub transmitted_pulses: Option<u32>,
        /// max over the samples of |E_left + E_near + E_right − E| / E_0:
        /// the partition is exact (rounding only).
        pub max_abs_partition_error: f64,
        /// max over the samples of |E_left + E_near + E_right − E_0| / E_0:
        /// the integrator's energy error.
        pub max_abs_energy_error: f64,
    }

    /// The result object as stored: [`Results`] for one member, the
    /// ensemble form for several.
    pub type Stored = crate::tables::AnyResults<Results>;
}

/// Every analysis table, for tests and docs.
pub const ALL: &[crate::TableSpec] = &[
    energy::SPEC,
    ke_density::SPEC,
    vmax::SPEC,
    fluctuation::SPEC,
    velocities::SPEC,
    contacts::SPEC,
    forces::SPEC,
    impulse::SPEC,
    spectrum::SPEC,
    walls::SPEC,
    ergodicity::SPEC,
    waves::SPEC,
    lyapunov::SPEC,
    transmission::SPEC,
];

/// What kind of file a table is, from its own stage records (the last
/// entry of `chain.stages`), in words for an error: "a fluctuation table
/// (chain-analyze fluctuation)", "an ensemble table (chain-analyze
/// ensemble)", "a trajectory (chain-sim run)", "a chain-fit collect table".
/// `None` when the file records no stage (or an unreadable one): then
/// nothing is claimed about it.
pub fn kind_of(metadata: &std::collections::BTreeMap<String, String>) -> Option<String> {
    let stages: Vec<crate::StageRecord> =
        serde_json::from_str(metadata.get(crate::provenance::STAGES_KEY)?).ok()?;
    let last = stages.last()?;
    let (tool, stage) = (last.tool.name.as_str(), crate::clip(&last.stage));
    Some(match tool {
        "chain-sim" => format!("a trajectory ({tool} {stage})"),
        "chain-analyze" => {
            let article = if stage.starts_with(['a', 'e', 'i', 'o', 'u']) {
                "an"
            } else {
                "a"
            };
            format!("{article} {stage} table ({tool} {stage})")
        }
        _ => format!("a {} {stage} table", crate::clip(tool)),
    })
}

/// The problem of a column a reader needs and the file lacks. A file whose
/// stage records say what it is is named as that kind first — "missing
/// (expected Float64); the file is a fluctuation table (chain-analyze
/// fluctuation): window, t_start_us, …" — so that a table of the wrong
/// kind (`summary`, which reads a trajectory, given a fluctuation table)
/// reads as that, not as a broken file; its columns follow, cut short
/// enough that the kind survives the 200-character error line. Otherwise
/// "missing (expected …); the file has: COLUMNS".
pub fn missing_column(
    metadata: &std::collections::BTreeMap<String, String>,
    expected: &str,
    columns: &[&str],
) -> String {
    let all = columns.join(", ");
    match kind_of(metadata) {
        Some(kind) => {
            const ROOM: usize = 40;
            let listed = if all.chars().count() <= ROOM {
                all
            } else {
                let cut: String = all.chars().take(ROOM).collect();
                let cut = cut.rsplit_once(", ").map_or(cut.as_str(), |(head, _)| head);
                format!("{cut}, …")
            };
            format!("missing (expected {expected}); the file is {kind}: {listed}")
        }
        None => format!(
            "missing (expected {expected}); the file has: {}",
            crate::clip(&all)
        ),
    }
}

#[cfg(test)]
mod kind_tests {
    use super::*;

    fn with_stages(stages: &[(&str, &str)]) -> std::collections::BTreeMap<String, String> {
        let records: Vec<crate::StageRecord> = stages
            .iter()
            .map(|(tool, stage)| crate::StageRecord {
                tool: crate::ToolInfo::new(tool, "0.1.0"),
                stage: (*stage).into(),
                input: "in.parquet".into(),
                parameters: serde_json::json!({}),
            })
            .collect();
        [(
            crate::STAGES_KEY.to_owned(),
            serde_json::to_string(&records).unwrap(),
        )]
        .into()
    }

    /// The last stage names the kind; no stage (or a broken record)
    /// claims nothing.
    #[test]
    fn kinds_from_the_last_stage() {
        let fl = with_stages(&[("chain-sim", "run"), ("chain-analyze", "fluctuation")]);
        assert_eq!(
            kind_of(&fl).as_deref(),
            Some("a fluctuation table (chain-analyze fluctuation)")
        );
        let columns = [
            "window",
            "t_start_us",
            "t_end_us",
            "member",
            "samples",
            "sigma_k",
            "kappa",
        ];
        assert_eq!(
            missing_column(&fl, "Float64", &columns),
            "missing (expected Float64); the file is a fluctuation table (chain-analyze \
             fluctuation): window, t_start_us, t_end_us, member, …"
        );
        let ens = with_stages(&[("chain-analyze", "vmax"), ("chain-analyze", "ensemble")]);
        assert_eq!(
            kind_of(&ens).as_deref(),
            Some("an ensemble table (chain-analyze ensemble)")
        );
        let traj = with_stages(&[("chain-sim", "run")]);
        assert_eq!(
            kind_of(&traj).as_deref(),
            Some("a trajectory (chain-sim run)")
        );
        let col = with_stages(&[("chain-fit", "collect")]);
        assert_eq!(kind_of(&col).as_deref(), Some("a chain-fit collect table"));
        assert_eq!(
            missing_column(&Default::default(), "a number", &["t_us", "y"]),
            "missing (expected a number); the file has: t_us, y"
        );
        let broken = [(crate::STAGES_KEY.to_owned(), "[1]".to_owned())].into();
        assert_eq!(kind_of(&broken), None);
    }
}

/// The spread of one numeric result field over the members of an ensemble.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Spread {
    /// The mean over the members where the field is defined.
    pub mean: f64,
    /// Their standard deviation, ddof = 1 (`None` for n < 2).
    pub std: Option<f64>,
    /// The standard error of the mean, std/√n.
    pub sem: Option<f64>,
    /// Members where the field is defined (not `null`): K, unless the
    /// field can be undefined.
    pub n: u32,
}

impl Spread {
    /// The spread of `values` (two passes; identical values give exactly
    /// that value and a spread of 0). `None` for no values.
    pub fn of(values: &[f64]) -> Option<Spread> {
        let first = *values.first()?;
        let n = values.len();
        let mean = if values.iter().all(|v| v.to_bits() == first.to_bits()) {
            first
        } else {
            values.iter().sum::<f64>() / n as f64
        };
        let std = (n >= 2).then(|| {
            let ss: f64 = values.iter().map(|v| (v - mean) * (v - mean)).sum();
            (ss / (n - 1) as f64).sqrt()
        });
        Some(Spread {
            mean,
            std,
            sem: std.map(|s| s / (n as f64).sqrt()),
            n: n as u32,
        })
    }
}

/// One member's own result object, with its member number.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MemberResults<R> {
    /// The member, 0..K.
    pub member: u32,
    /// Its result object (its fields flattened beside `member`).
    #[serde(flatten)]
    pub results: R,
}

/// The result object of an analysis of an ensemble of K > 1 members: the
/// fields of the one-member object `R` hold the mean over the members (so a
/// JSON pointer such as `/kappa_final` reads the ensemble mean), beside
/// them every member's own object, the spread of every numeric field and
/// what the analysis pools over the members (`P`, where it pools).
///
/// The mean object: a number is the mean over the members where it is
/// defined (`null` only where no member defines it); an integer field is
/// that mean rounded to the nearest integer (exact where the members
/// agree, as for sample counts); a string or other value is the first
/// member's (the members agree: they come from the options). Nested
/// objects (`summary`) are averaged field by field; their fields appear in
/// `across_members` as `object/field`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnsembleResults<R, P = ()> {
    /// The mean over the members (its fields flattened into this object).
    #[serde(flatten)]
    pub mean: R,
    /// K.
    pub members: u32,
    /// Every member's own result object, in file order.
    pub per_member: Vec<MemberResults<R>>,
    /// For every numeric field: mean, std (ddof = 1), sem = std/√n, n.
    pub across_members: std::collections::BTreeMap<String, Spread>,
    /// What the analysis pools over every member's samples (fluctuation,
    /// contacts; absent for the others).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pooled: Option<P>,
}

/// A stored result object: one member's (exactly the object of a run
/// without an ensemble), or an ensemble's. Reads either (untagged).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(untagged)]
pub enum AnyResults<R, P = ()> {
    /// An ensemble's result object.
    Ensemble(EnsembleResults<R, P>),
    /// One member's (a run without an ensemble).
    One(R),
}

impl<R, P> AnyResults<R, P> {
    /// The one-member object, or the ensemble's mean object.
    pub fn mean(&self) -> &R {
        match self {
            AnyResults::Ensemble(e) => &e.mean,
            AnyResults::One(r) => r,
        }
    }

    /// The one-member object (`None` for an ensemble).
    pub fn one(self) -> Option<R> {
        match self {
            AnyResults::One(r) => Some(r),
            AnyResults::Ensemble(_) => None,
        }
    }

    /// The ensemble's object (`None` for one member).
    pub fn ensemble(self) -> Option<EnsembleResults<R, P>> {
        match self {
            AnyResults::Ensemble(e) => Some(e),
            AnyResults::One(_) => None,
        }
    }
}

impl<R, P> EnsembleResults<R, P>
where
    R: serde::Serialize + serde::de::DeserializeOwned,
{
    /// The ensemble object of `members` ((member, its results), file
    /// order, at least one) and what was pooled.
    ///
    /// ```
    /// use chain_io::tables::{EnsembleResults, fluctuation};
    ///
    /// let member = |m: u32, kappa: f64| (m, fluctuation::Results {
    ///     tau_us: 100.0, windows: 10, k_virial_mg_mm2_per_us2: Some(1.0),
    ///     kappa_final: Some(kappa), kappa_eq: 0.15, late_fraction: 0.5,
    ///     late_from_us: Some(500.0), late_windows: 5,
    ///     sigma_k_mean_late: Some(0.14), sigma_k_rms_late: Some(0.15),
    /// });
    /// let e: EnsembleResults<fluctuation::Results> =
    ///     EnsembleResults::of(vec![member(0, 0.1), member(1, 0.3)], None).unwrap();
    /// assert_eq!(e.members, 2);
    /// assert_eq!(e.mean.windows, 10);
    /// assert!((e.mean.kappa_final.unwrap() - 0.2).abs() < 1e-15);
    /// let s = e.across_members["kappa_final"];
    /// assert!((s.std.unwrap() - 0.02f64.sqrt()).abs() < 1e-15);
    /// assert_eq!(s.n, 2);
    /// assert_eq!(e.per_member[1].member, 1);
    /// ```
    pub fn of(members: Vec<(u32, R)>, pooled: Option<P>) -> Result<Self, String> {
        if members.is_empty() {
            return Err("an ensemble result needs at least one member".into());
        }
        let values = members
            .iter()
            .map(|(_, r)| serde_json::to_value(r).map_err(|e| e.to_string()))
            .collect::<Result<Vec<_>, _>>()?;
        let refs: Vec<&serde_json::Value> = values.iter().collect();
        let mut across = std::collections::BTreeMap::new();
        let mean = mean_value(&refs, "", &mut across);
        let mean: R = serde_json::from_value(mean)
            .map_err(|e| format!("the members' mean does not read as the result object ({e})"))?;
        Ok(EnsembleResults {
            mean,
            members: members.len() as u32,
            per_member: members
                .into_iter()
                .map(|(member, results)| MemberResults { member, results })
                .collect(),
            across_members: across,
            pooled,
        })
    }
}

/// The mean of the members' `values` at `path` (see [`EnsembleResults`]),
/// recording the spread of every number in `across`.
fn mean_value(
    values: &[&serde_json::Value],
    path: &str,
    across: &mut std::collections::BTreeMap<String, Spread>,
) -> serde_json::Value {
    use serde_json::Value;
    let join = |key: &str| {
        if path.is_empty() {
            key.to_owned()
        } else {
            format!("{path}/{key}")
        }
    };
    // An object (in any member): field by field, in the first object's order.
    if let Some(Value::Object(first)) = values.iter().find(|v| v.is_object()) {
        let mut out = serde_json::Map::new();
        for key in first.keys() {
            let field: Vec<&Value> = values
                .iter()
                .map(|v| v.get(key).unwrap_or(&Value::Null))
                .collect();
            out.insert(key.clone(), mean_value(&field, &join(key), across));
        }
        return Value::Object(out);
    }
    let numbers: Vec<&serde_json::Number> = values
        .iter()
        .filter_map(|v| match v {
            Value::Number(n) => Some(n),
            _ => None,
        })
        .collect();
    if numbers.is_empty() {
        // Strings, booleans, arrays, all-null: the first member's.
        return values
            .iter()
            .find(|v| !v.is_null())
            .map_or(Value::Null, |v| (*v).clone());
    }
    let floats: Vec<f64> = numbers.iter().filter_map(|n| n.as_f64()).collect();
    let Some(spread) = Spread::of(&floats) else {
        return Value::Null;
    };
    across.insert(path.to_owned(), spread);
    if numbers.iter().all(|n| n.is_u64()) {
        let exact: Vec<u64> = numbers.iter().filter_map(|n| n.as_u64()).collect();
        if exact.iter().all(|&v| v == exact[0]) {
            return Value::from(exact[0]);
        }
        return Value::from(spread.mean.round() as u64);
    }
    if numbers.iter().all(|n| n.is_i64() || n.is_u64()) {
        return Value::from(spread.mean.round() as i64);
    }
    serde_json::Number::from_f64(spread.mean).map_or(Value::Null, Value::Number)
}

/// The ensemble reduction (`chain-analyze ensemble`): from any per-member
/// table (sorted by its key, then member), one row per key value with the
/// number of members and the mean, standard deviation and standard error
/// over the members of every other numeric column. Its columns follow
/// from the input's, by [`ensemble::COLUMN_RULE`]:
///
/// ```
/// use chain_io::tables::{ensemble, vmax};
///
/// let out = ensemble::output_columns(&vmax::SPEC.schema()).unwrap();
/// let names: Vec<&str> = out.schema.fields().iter().map(|f| f.name().as_str()).collect();
/// assert_eq!(names, ["t_us", "members", "vmax_mm_per_us_mean", "vmax_mm_per_us_std",
///                    "vmax_mm_per_us_sem", "grain_mean", "grain_std", "grain_sem"]);
/// assert_eq!(ensemble::mean("vmax_mm_per_us"), "vmax_mm_per_us_mean");
/// ```
pub mod ensemble {
    use std::sync::Arc;

    use arrow_schema::{DataType, Field, Schema, SchemaRef};

    /// The stage and table name.
    pub const NAME: &str = "ensemble";
    /// The input's member column; the key is every column before it.
    pub const MEMBER: &str = "member";
    /// The output's count of members at each key.
    pub const MEMBERS: &str = "members";
    /// The metadata key of the reduction's own result object
    /// ([`Results`]); `chain.analyze.result` is carried from the input.
    pub const RESULT_KEY: &str = "chain.ensemble.result";

    /// `C_mean`: the mean over the members of column C.
    pub fn mean(column: &str) -> String {
        format!("{column}_mean")
    }
    /// `C_std`: their standard deviation, ddof = 1.
    pub fn std(column: &str) -> String {
        format!("{column}_std")
    }
    /// `C_sem`: the standard error of the mean, `C_std`/√K.
    pub fn sem(column: &str) -> String {
        format!("{column}_sem")
    }

    /// The naming rule of the output's columns, in order, as
    /// docs/analyses.md lists it: (column, type, meaning).
    pub const COLUMN_RULE: &[(&str, &str, &str)] = &[
        (
            "KEY",
            "as in the input",
            "every column before `member`, unchanged (`t_us`; `window`, `t_start_us`, `t_end_us`; `t_us`, `grain`; …)",
        ),
        (MEMBERS, "u32", "K, the members at this key"),
        (
            "C_mean",
            "f64",
            "for every numeric column C after `member`, in order: the mean over the members",
        ),
        ("C_std", "f64", "their standard deviation (ddof = 1)"),
        ("C_sem", "f64", "the standard error of the mean, C_std/√K"),
    ];

    /// The key and statistics columns of an input, and the output schema.
    #[derive(Debug, Clone)]
    pub struct Columns {
        /// Indices (in the input) of the key columns.
        pub keys: Vec<usize>,
        /// Index of `member`.
        pub member: usize,
        /// Indices of the numeric columns after `member`.
        pub statistics: Vec<usize>,
        /// Columns after `member` that are not numbers (left out).
        pub skipped: Vec<usize>,
        /// The output's schema: the keys, then C_mean, C_std, C_sem per statistic.
        pub schema: SchemaRef,
    }

    /// Whether a column of this type can be a key (or a statistic).
    pub fn is_key_type(t: &DataType) -> bool {
        matches!(t, DataType::Float64 | DataType::UInt32 | DataType::UInt64)
    }

    /// The output columns for an input of `schema`; an error (a sentence)
    /// when the input has no `member` column of type u32, no key, a key
    /// column of another type than f64, u32 or u64, or names that clash.
    pub fn output_columns(schema: &Schema) -> Result<Columns, String> {
        let member = schema.index_of(MEMBER).map_err(|_| {
            "has no `member` column: not a per-member table (the reduction reads the \
             tables of chain-analyze, whose key columns come before `member`)"
                .to_owned()
        })?;
        if schema.field(member).data_type() != &DataType::UInt32 {
            return Err(format!(
                "column `member` has type {}, expected u32",
                schema.field(member).data_type()
            ));
        }
        if member == 0 {
            return Err("column `member` comes first: the table has no key column".into());
        }
        let mut fields = Vec::new();
        for f in &schema.fields()[..member] {
            if !is_key_type(f.data_type()) {
                return Err(format!(
                    "key column `{}` has type {}, expected f64, u32 or u64",
                    f.name(),
                    f.data_type()
                ));
            }
            fields.push(Field::new(f.name(), f.data_type().clone(), false));
        }
        fields.push(Field::new(MEMBERS, DataType::UInt32, false));
        let mut statistics = Vec::new();
        let mut skipped = Vec::new();
        for (i, f) in schema.fields().iter().enumerate().skip(member + 1) {
            if is_key_type(f.data_type()) {
                statistics.push(i);
                for name in [mean(f.name()), std(f.name()), sem(f.name())] {
                    fields.push(Field::new(name, DataType::Float64, false));
                }
            } else {
                skipped.push(i);
            }
        }
        let mut seen = std::collections::BTreeSet::new();
        for f in &fields {
            if !seen.insert(f.name().clone()) {
                return Err(format!(
                    "the output would have two columns named `{}`",
                    f.name()
                ));
            }
        }
        Ok(Columns {
            keys: (0..member).collect(),
            member,
            statistics,
            skipped,
            schema: Arc::new(Schema::new(fields)),
        })
    }

    /// The reduction's own result object, stored under [`RESULT_KEY`].
    #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct Results {
        /// The stage that wrote the input (`vmax`, …), if recorded.
        pub input_stage: Option<String>,
        /// K, the members at every key.
        pub members: u32,
        /// The members, in the input's order.
        pub member_ids: Vec<u32>,
        /// Rows written: one per key value.
        pub keys: u64,
        /// The key columns' names.
        pub key_columns: Vec<String>,
        /// The input columns reduced to C_mean, C_std, C_sem.
        pub statistics: Vec<String>,
        /// Input columns left out (not numbers).
        pub skipped: Vec<String>,
    }
}
