//! The paper's systems as run descriptions, built from the study's
//! constants and Table I (`crate::materials`).
//!
//! * `steel-n38-dw-D` (Sec. III; Figs. 1, 3–8): N = 38 stainless-steel
//!   grains (R = 6 mm) between two walls of prefactor D_w = D, grain 1
//!   kicked with v₀ = 9.899·10⁻⁵ mm/µs.
//! * `homogeneous-n38-MATERIAL` (Figs. 2–8): grains and both walls of one
//!   Table I material.
//! * `sweep-dw19-nNNN`, `sweep-steel-nNNN` (Fig. 5(b), (d)): N = 10 … 320
//!   steel grains between rubber (D_w = 19) or steel walls.
//! * `toy-nN-K-rubber` (Sec. IV; Figs. 9, 10): 18 steel grains, K
//!   hard-rubber grains of half the radius, 18 steel grains, rubber walls,
//!   both ends kicked towards the centre.
//!
//! **Run lengths.** The N = 38 steel chain reaches quasi-equilibrium some
//! 20–50 ms after the kick; soft walls delay it. Every steel-grain run is
//! 1 s sampled every 10 µs, so its last 10 % (the paper's "deep in QEQ") is
//! 0.9–1 s. A homogeneous chain of another material is an exact
//! time-rescaling of the steel one by the clock factor (ρD/ρD_steel)^{2/5}
//! (`chain_physics::elastic::clock_factor`) at the same kick, so its run
//! length and sample interval are the steel ones times that factor: every
//! homogeneous run has the same number of samples, and its figures are the
//! steel figures on a stretched clock. The toy runs are 100 ms sampled
//! every 5 µs, for the DCT of Fig. 10.
//!
//! ```
//! use chain_sim::presets::generate;
//!
//! let all = generate::presets();
//! assert_eq!(all.len(), 10 + 18 + 2 * 6 + 2);
//! let dw19 = all.iter().find(|p| p.name == "steel-n38-dw-19").unwrap();
//! assert_eq!(dw19.config.walls.left.d_w, Some(19.0));
//! assert_eq!(dw19.config.t_end_us, generate::STEEL_T_END_US);
//! ```

use crate::config::{Kick, MaterialSpec, RunConfig, Segment, TimeStep, WallSpec, Walls};
use crate::materials;
use crate::numfmt::significant;
use crate::presets::Preset;

/// The grains of the main chain (Table I slug).
pub const STEEL: &str = "stainless-steel";
/// The soft material of the walls and of the toy model's soft grains.
pub const RUBBER: &str = "rubber-hard";
/// v₀, the kick of grain 1 (and of grain N, inwards, in the toy model), mm/µs.
pub const KICK_MM_PER_US: f64 = 9.899e-5;
/// R of every steel grain, mm.
pub const RADIUS_MM: f64 = 6.0;
/// N of the paper's main chain.
pub const GRAINS: i64 = 38;
/// The run length on the steel clock, µs (1 s).
pub const STEEL_T_END_US: f64 = 1.0e6;
/// The sample interval on the steel clock, µs.
pub const STEEL_SAMPLE_EVERY_US: f64 = 10.0;
/// The wall prefactors D_w of Sec. III, mm µs² mg⁻¹ (0.0071 is steel's own).
pub const WALL_PREFACTORS: [f64; 10] =
    [0.0041, 0.0071, 0.05, 0.5, 5.0, 10.0, 19.0, 30.0, 50.0, 75.0];
/// The chain lengths of Fig. 5's N sweeps.
pub const SWEEP_GRAINS: [i64; 6] = [10, 20, 38, 80, 160, 320];
/// D_w of the rubber walls of Fig. 5(b) (steel on hard rubber, Eq. (2)).
pub const RUBBER_D_W: f64 = 19.0;
/// Steel grains on each side of the toy model's soft segment.
pub const TOY_OUTER_GRAINS: i64 = 18;
/// Soft grains of the two toy models.
pub const TOY_SOFT_GRAINS: [i64; 2] = [3, 4];
/// The toy runs: length and sampling, µs.
pub const TOY_T_END_US: f64 = 100_000.0;
/// The toy runs' sample interval, µs.
pub const TOY_SAMPLE_EVERY_US: f64 = 5.0;

/// Every preset, in the order built (see [`crate::presets::all`] for the
/// sorted list).
pub fn presets() -> Vec<Preset> {
    let mut out = Vec::new();
    for d_w in WALL_PREFACTORS {
        let d = significant(d_w, 6);
        out.push(steel(
            &format!("steel-n38-dw-{d}"),
            GRAINS,
            prefactor_wall(d_w),
            &format!("steel N=38, D_w = {d}"),
            &format!(
                "Sec. III: N = 38 stainless-steel grains (R = 6 mm, D_g = 0.0071) between two walls \
                 of prefactor D_w = {d} mm us^2 mg^-1, left end kicked with v0 = {KICK_MM_PER_US:e} mm/us \
                 (Figs. 1, 3-8)."
            ),
        ));
    }
    for material in materials::table() {
        out.push(homogeneous(material));
    }
    for n in SWEEP_GRAINS {
        out.push(steel(
            &format!("sweep-dw19-n{n:03}"),
            n,
            prefactor_wall(RUBBER_D_W),
            &format!("steel N={n}, rubber walls D_w = 19"),
            &format!(
                "Fig. 5(b): N = {n} steel grains between rubber walls (D_w = 19), left end kicked."
            ),
        ));
        out.push(steel(
            &format!("sweep-steel-n{n:03}"),
            n,
            material_wall(STEEL),
            &format!("homogeneous steel N={n}"),
            &format!("Fig. 5(d): N = {n} steel grains between steel walls, left end kicked."),
        ));
    }
    for soft in TOY_SOFT_GRAINS {
        out.push(toy(soft));
    }
    out
}

/// `steel_us` on a clock `factor` times slower, rounded to 10 significant
/// digits: the committed preset files and every figure are made from these
/// lengths. The rounding is lossy (the sample count need not be exactly
/// the steel run's; `crate::steel_clock` scales a sweep's times exactly).
fn on_clock(steel_us: f64, factor: f64) -> f64 {
    format!("{:.9e}", steel_us * factor)
        .parse()
        .expect("a formatted number parses")
}

fn steel(name: &str, n: i64, wall: WallSpec, title: &str, description: &str) -> Preset {
    preset(
        name.into(),
        config(
            title,
            description,
            vec![segment(n, RADIUS_MM, STEEL)],
            wall,
            vec![kick(1, KICK_MM_PER_US)],
        ),
    )
}

fn homogeneous(material: &materials::Material) -> Preset {
    let slug = material.slug.as_deref().expect("Table I rows have slugs");
    let clock = material.clock();
    let mut config = config(
        &format!("homogeneous {} N=38", material.name),
        &format!(
            "Sec. III: homogeneous chain, N = 38 grains (R = 6 mm) and both walls of {} \
             (rho*D = {}), left end kicked with v0. Run length and sampling are the steel ones \
             times (rhoD/rhoD_steel)^(2/5) = {} (Figs. 2-8).",
            material.name,
            significant(clock.rho_d_us2_per_mm2, 4),
            significant(clock.factor, 6)
        ),
        vec![segment(GRAINS, RADIUS_MM, slug)],
        material_wall(slug),
        vec![kick(1, KICK_MM_PER_US)],
    );
    config.t_end_us = on_clock(STEEL_T_END_US, clock.factor);
    config.sample_every_us = on_clock(STEEL_SAMPLE_EVERY_US, clock.factor);
    preset(format!("homogeneous-n38-{slug}"), config)
}

fn toy(soft: i64) -> Preset {
    let n = 2 * TOY_OUTER_GRAINS + soft;
    let mut config = config(
        &format!("toy model N={n}, {soft} soft grains"),
        &format!(
            "Sec. IV: {TOY_OUTER_GRAINS} steel grains (R = 6 mm), {soft} hard-rubber grains of half the \
             radius, {TOY_OUTER_GRAINS} steel grains; rubber walls; both ends kicked towards the \
             centre with v0 (Figs. 9, 10). Sampled every 5 us for the DCT of Fig. 10 (first 100 000 us)."
        ),
        vec![
            segment(TOY_OUTER_GRAINS, RADIUS_MM, STEEL),
            segment(soft, RADIUS_MM / 2.0, RUBBER),
            segment(TOY_OUTER_GRAINS, RADIUS_MM, STEEL),
        ],
        material_wall(RUBBER),
        vec![kick(1, KICK_MM_PER_US), kick(n, -KICK_MM_PER_US)],
    );
    config.t_end_us = TOY_T_END_US;
    config.sample_every_us = TOY_SAMPLE_EVERY_US;
    preset(format!("toy-n{n}-{soft}-rubber"), config)
}

/// A config on the steel clock (the steel run length and sampling).
pub(crate) fn config(
    title: &str,
    description: &str,
    grains: Vec<Segment>,
    wall: WallSpec,
    kicks: Vec<Kick>,
) -> RunConfig {
    RunConfig {
        schema: None,
        ensemble: None,
        name: Some(title.into()),
        description: Some(description.into()),
        grains: grains.into_iter().map(Into::into).collect(),
        walls: Walls {
            left: wall.clone(),
            right: wall,
        },
        kicks,
        dt_us: TimeStep::Auto,
        t_end_us: STEEL_T_END_US,
        sample_every_us: STEEL_SAMPLE_EVERY_US,
        integrator: None,
        gravity_mm_per_us2: None,
        damping: None,
        precompression: None,
        contacts: Vec::new(),
        thermal: None,
        initial_state: None,
        drives: Vec::new(),
    }
}

fn preset(name: String, config: RunConfig) -> Preset {
    Preset { name, config }
}

fn segment(count: i64, radius_mm: f64, slug: &str) -> Segment {
    Segment {
        count,
        radius_mm,
        material: MaterialSpec::Named(slug.into()),
        exponent: None,
        stiffness: None,
        taper: None,
        mass_mg: None,
        intruders: Vec::new(),
        disorder: None,
    }
}

fn kick(grain: i64, v_mm_per_us: f64) -> Kick {
    Kick {
        grain,
        v_mm_per_us,
        at_us: None,
    }
}

fn prefactor_wall(d_w: f64) -> WallSpec {
    WallSpec {
        material: None,
        d_w: Some(d_w),
        free: None,
        damping: None,
    }
}

fn material_wall(slug: &str) -> WallSpec {
    WallSpec {
        material: Some(MaterialSpec::Named(slug.into())),
        d_w: None,
        free: None,
        damping: None,
    }
}
