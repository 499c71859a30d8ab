//! The trajectory's columns: their names and Arrow types, the schemas of
//! one-member and ensemble files, and the per-frame values
//! ([`FrameScalars`]) with the columns a run record calls for
//! ([`FrameColumns`]).

use std::sync::Arc;

use arrow_schema::{DataType, Field, Schema, SchemaRef};

use crate::provenance::RunRecord;

/// The time column, µs.
pub const T_US: &str = "t_us";
/// The ensemble member column (files of K > 1 members).
pub const MEMBER: &str = "member";
/// The grain column, 1..=N.
pub const GRAIN: &str = "grain";
/// The displacement column, mm.
pub const X_MM: &str = "x_mm";
/// The velocity column, mm/µs.
pub const V_MM_PER_US: &str = "v_mm_per_us";
/// The energy dissipated so far, mg·mm²/µs² (a damped run).
pub const DISSIPATED: &str = "dissipated_mg_mm2_per_us2";
/// The work the drives have done so far, mg·mm²/µs² (a driven run).
pub const DRIVE_WORK: &str = "drive_work_mg_mm2_per_us2";
/// The left wall's position, mm (a driven left wall).
pub const WALL_LEFT_X_MM: &str = "wall_left_x_mm";
/// The right wall's position, mm (a driven right wall).
pub const WALL_RIGHT_X_MM: &str = "wall_right_x_mm";

/// The per-frame columns, in the order they follow `v_mm_per_us`.
pub const FRAME_SCALARS: [&str; 4] = [DISSIPATED, DRIVE_WORK, WALL_LEFT_X_MM, WALL_RIGHT_X_MM];

/// A frame's values beyond x and v, the same on every grain row of it
/// (`None` where the file has no such column).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FrameScalars {
    /// W_dissipated, ≥ 0.
    pub dissipated: Option<f64>,
    /// W_drive.
    pub drive_work: Option<f64>,
    /// The left wall's position (mm).
    pub wall_left_x_mm: Option<f64>,
    /// The right wall's position (mm).
    pub wall_right_x_mm: Option<f64>,
}

impl FrameScalars {
    /// In [`FRAME_SCALARS`] order.
    pub fn values(&self) -> [Option<f64>; 4] {
        [
            self.dissipated,
            self.drive_work,
            self.wall_left_x_mm,
            self.wall_right_x_mm,
        ]
    }

    /// [x_L, x_R]: a driven wall where the frame has it, the other at
    /// `rest` (where the run record puts it).
    pub fn walls_or(&self, rest: [f64; 2]) -> [f64; 2] {
        [
            self.wall_left_x_mm.unwrap_or(rest[0]),
            self.wall_right_x_mm.unwrap_or(rest[1]),
        ]
    }

    pub(super) fn from_values(v: [Option<f64>; 4]) -> FrameScalars {
        FrameScalars {
            dissipated: v[0],
            drive_work: v[1],
            wall_left_x_mm: v[2],
            wall_right_x_mm: v[3],
        }
    }

    /// Which columns these values fill.
    pub fn columns(&self) -> FrameColumns {
        FrameColumns(self.values().map(|v| v.is_some()))
    }
}

/// Which of the [`FrameScalars`] a trajectory has as columns, in
/// [`FRAME_SCALARS`] order.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FrameColumns(pub [bool; 4]);

impl FrameColumns {
    /// None of them: the paper's trajectories.
    pub const NONE: FrameColumns = FrameColumns([false; 4]);

    /// What a trajectory of the run `run` carries: the energy dissipated
    /// when it damps a contact, the drives' work when it has drives, and a
    /// wall's position when a drive moves that wall.
    pub fn of(run: &RunRecord) -> FrameColumns {
        let n = run.grain_count as usize;
        let moved = |slot: usize| {
            run.drives
                .iter()
                .any(|d| d.slot(n, run.walls_present()) == Ok(slot))
        };
        FrameColumns([
            run.contacts.iter().any(|c| c.damping.is_some()),
            !run.drives.is_empty(),
            moved(0),
            moved(n + 1),
        ])
    }

    /// The present columns' names.
    pub fn names(self) -> Vec<&'static str> {
        FRAME_SCALARS
            .iter()
            .zip(self.0)
            .filter_map(|(name, on)| on.then_some(*name))
            .collect()
    }
}

/// The columns of a one-member trajectory, in order, with their Arrow types.
pub const COLUMNS: [(&str, DataType); 4] = [
    (T_US, DataType::Float64),
    (GRAIN, DataType::UInt32),
    (X_MM, DataType::Float64),
    (V_MM_PER_US, DataType::Float64),
];

/// The columns of an ensemble trajectory: `member` after `t_us`.
pub const ENSEMBLE_COLUMNS: [(&str, DataType); 5] = [
    (T_US, DataType::Float64),
    (MEMBER, DataType::UInt32),
    (GRAIN, DataType::UInt32),
    (X_MM, DataType::Float64),
    (V_MM_PER_US, DataType::Float64),
];

/// The Arrow schema of a one-member trajectory.
pub fn trajectory_schema() -> SchemaRef {
    schema_of(&COLUMNS)
}

/// The Arrow schema of an ensemble trajectory.
pub fn ensemble_trajectory_schema() -> SchemaRef {
    schema_of(&ENSEMBLE_COLUMNS)
}

pub(super) fn schema_of(columns: &[(&str, DataType)]) -> SchemaRef {
    Arc::new(Schema::new(
        columns
            .iter()
            .map(|(name, ty)| Field::new(*name, ty.clone(), false))
            .collect::<Vec<_>>(),
    ))
}

/// `schema` with the per-frame columns `columns` after the others.
pub(super) fn with_scalars(schema: SchemaRef, columns: FrameColumns) -> SchemaRef {
    let mut fields: Vec<Field> = schema.fields().iter().map(|f| f.as_ref().clone()).collect();
    for name in columns.names() {
        fields.push(Field::new(name, DataType::Float64, false));
    }
    Arc::new(Schema::new(fields))
}
