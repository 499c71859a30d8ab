//! Hand-built run records ([`RunRecord::synthetic`]) for trajectories that
//! tests and examples write without the simulator: any masses and
//! prefactors, no material, no config.

use super::{
    ContactKind, ContactRecord, EnergyRecord, GrainRecord, MaterialRecord, RunRecord, RunSummary,
    TimeStepRecord, ToolInfo, WallRecord, WallsRecord,
};

/// [`RunRecord::synthetic`]'s grains: one record per grain, radius 1 mm,
/// of no real material (its constants zero: JSON has no NaN).
fn synthetic_grains(masses_mg: &[f64]) -> Vec<GrainRecord> {
    let material = MaterialRecord {
        name: Some("synthetic".into()),
        youngs_gpa: 0.0,
        poisson: 0.0,
        density_mg_per_mm3: 0.0,
    };
    masses_mg
        .iter()
        .enumerate()
        .map(|(i, &m)| GrainRecord {
            grain: i as u32 + 1,
            count: 1,
            stride: 1,
            radius_mm: 1.0,
            mass_mg: m,
            material: material.clone(),
        })
        .collect()
}

/// [`RunRecord::synthetic`]'s contacts 0..N with prefactors a_0..a_N: a
/// free end where a is 0, else the walls at the ends and grain–grain
/// contacts between.
fn synthetic_contacts(prefactors: &[f64]) -> Vec<ContactRecord> {
    let n = prefactors.len() - 1;
    prefactors
        .iter()
        .enumerate()
        .map(|(k, &a)| ContactRecord {
            contact: k as u32,
            count: 1,
            stride: 1,
            kind: if a == 0.0 {
                ContactKind::FreeEnd
            } else if k == 0 {
                ContactKind::LeftWall
            } else if k == n {
                ContactKind::RightWall
            } else {
                ContactKind::GrainGrain
            },
            d_mm_us2_per_mg: None,
            radius_eff_mm: 1.0,
            a_mg_per_sqrt_mm_per_us2: a,
            exponent: None,
            stiffness: None,
            damping: None,
        })
        .collect()
}

impl RunRecord {
    /// A run record for hand-built (synthetic) trajectories in tests and
    /// examples: grains of the given masses (radius 1 mm, no material),
    /// contacts with the given prefactors a_0..a_N (N+1 of them; 0 means no
    /// force, as at a free end), a fixed sampling interval, no kick.
    pub fn synthetic(masses_mg: &[f64], prefactors: &[f64], sample_every_us: f64) -> RunRecord {
        assert_eq!(
            prefactors.len(),
            masses_mg.len() + 1,
            "N grains have N+1 contacts"
        );
        let n = masses_mg.len();
        let grains = synthetic_grains(masses_mg);
        let contacts = synthetic_contacts(prefactors);
        let wall = WallRecord {
            kind: "synthetic".into(),
            material: None,
            d_w_mm_us2_per_mg: None,
            x_mm: None,
        };
        let zero = EnergyRecord {
            kinetic_mg_mm2_per_us2: 0.0,
            potential_mg_mm2_per_us2: 0.0,
            total_mg_mm2_per_us2: 0.0,
        };
        RunRecord {
            tool: ToolInfo::new("synthetic", "0"),
            name: Some("synthetic".into()),
            description: None,
            config_source: "synthetic".into(),
            config: serde_json::Value::Null,
            grain_count: n as u32,
            grains,
            walls: WallsRecord {
                left: wall.clone(),
                right: wall,
            },
            contacts,
            kicks: Vec::new(),
            later_kicks: Vec::new(),
            gravity_mm_per_us2: None,
            precompression: None,
            drives: Vec::new(),
            integrator: "none".into(),
            kernel: String::new(),
            engine: None,
            time_step: TimeStepRecord {
                requested: serde_json::Value::Null,
                dt_us: sample_every_us,
                shortest_collision_time_us: None,
                steps_per_collision: None,
            },
            t_end_us: 0.0,
            sample_every_us,
            steps_per_sample: 1,
            initial_energy: zero,
            clock: None,
            ensemble: None,
            summary: RunSummary {
                steps: 0,
                samples: 0,
                max_rel_energy_error: 0.0,
                energy_checks: 0,
                energy_check_every_steps: 0,
                final_energy: zero,
                wall_impulse_left_mg_mm_per_us: 0.0,
                wall_impulse_right_mg_mm_per_us: 0.0,
                dissipated_mg_mm2_per_us2: None,
                drive_work_mg_mm2_per_us2: None,
                later_kicks_energy_mg_mm2_per_us2: None,
            },
        }
    }
}
