//! Presets of the next study's physics, one per class the simulator
//! integrates beyond the paper's chain: each the paper's N = 38 steel
//! chain (R = 6 mm, grain 1 kicked with v₀) changed in one respect, run
//! for [`STUDY_T_END_US`] (past the 20–50 ms the conservative chain takes
//! to reach quasi-equilibrium) sampled every 10 µs, on the general engine.
//!
//! * `precompressed-n38-f1n`: steel walls, a static load of 1 N (the
//!   Nesterenko / Daraio et al. regime, PRE 73, 026610, 2006).
//! * `damped-n38-e0.95`: rubber walls (D_w = 19), viscoelastic
//!   (Kuwabara–Kono) damping on every contact set for e = 0.95 at v₀.
//! * `gravity-column-n38`: a vertical column resting on a steel floor (the
//!   right wall) under 9.81 m/s², the top free, the top grain kicked down.
//! * `power-law-n38-p2.5`: F = k δ^{5/2} on every contact, k chosen so
//!   that a two-body collision of two grains at v₀ compresses as deep as
//!   steel's Hertz contact ([`matched_stiffness`]); steel walls.
//! * `interface-n38-p1.5-p2.5`: 19 Hertz grains, then 19 with that
//!   p = 5/2 law; the interface contact takes the left (Hertz) segment's
//!   law.
//! * `driven-n38-f1n-1khz`: the precompressed chain, not kicked, its left
//!   wall driven by a displacement sine of 0.2 µm at 1 kHz for the first
//!   5 ms (TaperChain's sinusoidal wall drive).
//!
//! ```
//! use chain_sim::presets;
//! let column = presets::get("gravity-column-n38").unwrap();
//! assert_eq!(column.config.gravity_mm_per_us2, Some(9.81e-9));
//! assert_eq!(column.config.walls.left.free, Some(true));
//! ```

use chain_physics::{hertz, power_law};

use super::generate::{GRAINS, KICK_MM_PER_US, RADIUS_MM, RUBBER_D_W, STEEL};
use crate::config::{Kick, MaterialSpec, RunConfig, Segment, WallSpec};
use crate::loads::{DampingSpec, PrecompressionSpec};
use crate::materials;
use crate::presets::Preset;

/// The study presets' run length, µs (50 ms).
pub const STUDY_T_END_US: f64 = 50_000.0;
/// Their sample interval, µs.
pub const STUDY_SAMPLE_EVERY_US: f64 = 10.0;
/// Earth's gravity, mm/µs² (9.81 m/s²).
pub const EARTH_GRAVITY_MM_PER_US2: f64 = 9.81e-9;
/// The precompression of `precompressed-n38-f1n`, N.
pub const PRECOMPRESSION_N: f64 = 1.0;
/// The restitution of `damped-n38-e0.95`.
pub const RESTITUTION: f64 = 0.95;
/// The drive of `driven-n38-f1n-1khz`: amplitude (mm), frequency (Hz)
/// and how long it lasts (µs).
pub const DRIVE_AMPLITUDE_MM: f64 = 2e-4;
/// The drive's frequency, Hz.
pub const DRIVE_FREQUENCY_HZ: f64 = 1e3;
/// How long the drive lasts, µs.
pub const DRIVE_LASTS_US: f64 = 5_000.0;
/// The exponent of the power-law presets.
pub const POWER_LAW_EXPONENT: f64 = 2.5;

/// The presets of this module, in the order built.
pub fn presets() -> Vec<Preset> {
    vec![
        precompressed(),
        damped(),
        gravity_column(),
        power_law(),
        interface(),
        driven(),
    ]
}

/// `precompressed-n38-f1n`: a steel chain under a static load of 1 N, kicked.
fn precompressed() -> Preset {
    let mut precompressed = base(
        "steel N=38, precompressed by 1 N",
        "N = 38 steel grains between steel walls under a static load of 1 N (every contact carries it at rest), left end kicked with v0.",
        vec![steel_segment(GRAINS)],
        steel_wall(),
    );
    precompressed.precompression = Some(PrecompressionSpec {
        force_n: PRECOMPRESSION_N,
    });
    Preset {
        name: "precompressed-n38-f1n".into(),
        config: precompressed,
    }
}

/// `damped-n38-e0.95`: a damped steel chain (e = 0.95) between rubber walls, kicked.
fn damped() -> Preset {
    let mut damped = base(
        "steel N=38, damped (e = 0.95), rubber walls",
        "N = 38 steel grains between rubber walls (D_w = 19), viscoelastic (Kuwabara-Kono) damping on every contact with gamma set for a two-body restitution e = 0.95 at v0; left end kicked with v0.",
        vec![steel_segment(GRAINS)],
        WallSpec {
            d_w: Some(RUBBER_D_W),
            ..empty_wall()
        },
    );
    damped.damping = Some(DampingSpec {
        model: "viscoelastic".into(),
        gamma: None,
        restitution: Some(RESTITUTION),
        impact_speed_mm_per_us: None,
        clamp: None,
    });
    Preset {
        name: "damped-n38-e0.95".into(),
        config: damped,
    }
}

/// `gravity-column-n38`: a steel column resting under gravity on a steel floor, its top kicked.
fn gravity_column() -> Preset {
    let mut column = base(
        "steel column N=38 under gravity",
        "A vertical column of N = 38 steel grains resting under 9.81 m/s^2 on a steel floor (the right wall), the top free; the top grain kicked down with v0.",
        vec![steel_segment(GRAINS)],
        steel_wall(),
    );
    column.walls.left = WallSpec {
        free: Some(true),
        ..empty_wall()
    };
    column.gravity_mm_per_us2 = Some(EARTH_GRAVITY_MM_PER_US2);
    Preset {
        name: "gravity-column-n38".into(),
        config: column,
    }
}

/// `power-law-n38-p2.5`: a steel chain with F = k δ^{5/2} contacts, k matched to Hertz at v₀.
fn power_law() -> Preset {
    let k = matched_stiffness(POWER_LAW_EXPONENT);
    let power = base(
        "steel N=38, F = k delta^(5/2)",
        "N = 38 steel grains with F = k delta^(5/2) on every contact (walls included), k such that two grains meeting at v0 compress as deep as steel's Hertz contact; steel walls, left end kicked with v0.",
        vec![Segment {
            exponent: Some(POWER_LAW_EXPONENT),
            stiffness: Some(k),
            ..steel_segment(GRAINS)
        }],
        steel_wall(),
    );
    Preset {
        name: "power-law-n38-p2.5".into(),
        config: power,
    }
}

/// `interface-n38-p1.5-p2.5`: half Hertz, half F = k δ^{5/2}: a chain with an interface.
fn interface() -> Preset {
    let k = matched_stiffness(POWER_LAW_EXPONENT);
    let interface = base(
        "steel N=38, Hertz | p = 5/2 interface",
        "19 steel grains with Hertz contacts, then 19 with F = k delta^(5/2) (k as in power-law-n38-p2.5); the interface contact takes the left segment's (Hertz) law; steel walls, left end kicked with v0.",
        vec![
            steel_segment(GRAINS / 2),
            Segment {
                exponent: Some(POWER_LAW_EXPONENT),
                stiffness: Some(k),
                ..steel_segment(GRAINS / 2)
            },
        ],
        steel_wall(),
    );
    Preset {
        name: "interface-n38-p1.5-p2.5".into(),
        config: interface,
    }
}

/// `driven-n38-f1n-1khz`: a precompressed steel chain not kicked but driven by its left wall.
fn driven() -> Preset {
    let mut driven = base(
        "steel N=38, precompressed by 1 N, left wall driven at 1 kHz",
        "N = 38 steel grains between steel walls under a static load of 1 N, not kicked; the left wall moves by 0.2 um sin(2 pi 1 kHz t) for the first 5 ms, then stops where it is.",
        vec![steel_segment(GRAINS)],
        steel_wall(),
    );
    driven.precompression = Some(PrecompressionSpec {
        force_n: PRECOMPRESSION_N,
    });
    driven.kicks = Vec::new();
    driven.drives = vec![chain_io::DriveRecord {
        target: serde_json::json!("left-wall"),
        displacement: Some(chain_io::drives::MotionRecord {
            sine: Some(chain_io::drives::SineRecord {
                amplitude: DRIVE_AMPLITUDE_MM,
                frequency_hz: DRIVE_FREQUENCY_HZ,
                phase: 0.0,
            }),
            poly: None,
        }),
        velocity: None,
        frozen: false,
        from_us: None,
        to_us: Some(DRIVE_LASTS_US),
    }];
    Preset {
        name: "driven-n38-f1n-1khz".into(),
        config: driven,
    }
}

/// k of F = k δ^p for which two steel grains (R = 6 mm) meeting at v₀
/// compress to the same δ_max as with their Hertz contact: from
/// ½μv₀² = k δ_max^{p+1}/(p+1), k = (p+1) μ v₀² / (2 δ_max^{p+1}), with
/// δ_max = (½μv₀²/a)^{2/5} of Hertz ([`hertz::max_overlap`]). Rounded to
/// 6 significant digits, so the file states it plainly.
pub fn matched_stiffness(p: f64) -> f64 {
    let steel = materials::lookup(STEEL).expect("steel is in Table I");
    let d = steel.prefactor_with(steel);
    let a = hertz::prefactor(d, hertz::effective_radius(RADIUS_MM, RADIUS_MM));
    let mass = steel.density_mg_per_mm3 * 4.0 / 3.0 * std::f64::consts::PI * RADIUS_MM.powi(3);
    let mu = hertz::reduced_mass(mass, mass);
    let delta = hertz::max_overlap(mu, a, KICK_MM_PER_US);
    let k = (p + 1.0) * mu * KICK_MM_PER_US * KICK_MM_PER_US / (2.0 * delta.powf(p + 1.0));
    debug_assert!((power_law::max_overlap(p, mu, k, KICK_MM_PER_US) / delta - 1.0).abs() < 1e-9);
    crate::numfmt::significant(k, 6)
        .parse()
        .expect("a formatted number parses")
}

fn base(title: &str, description: &str, grains: Vec<Segment>, wall: WallSpec) -> RunConfig {
    let kick = Kick {
        grain: 1,
        v_mm_per_us: KICK_MM_PER_US,
        at_us: None,
    };
    RunConfig {
        t_end_us: STUDY_T_END_US,
        sample_every_us: STUDY_SAMPLE_EVERY_US,
        ..super::generate::config(title, description, grains, wall, vec![kick])
    }
}

fn steel_segment(count: i64) -> Segment {
    Segment {
        count,
        radius_mm: RADIUS_MM,
        material: MaterialSpec::Named(STEEL.into()),
        exponent: None,
        stiffness: None,
        taper: None,
        mass_mg: None,
        intruders: Vec::new(),
        disorder: None,
    }
}

fn empty_wall() -> WallSpec {
    WallSpec {
        material: None,
        d_w: None,
        free: None,
        damping: None,
    }
}

fn steel_wall() -> WallSpec {
    WallSpec {
        material: Some(MaterialSpec::Named(STEEL.into())),
        ..empty_wall()
    }
}
