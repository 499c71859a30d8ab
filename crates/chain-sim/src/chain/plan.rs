//! The time step and the sampling plan of a run: the sample grid from
//! `t_end_us` and `sample_every_us`, the step fixed or automatic, and the
//! limits on speeds, overlaps and step counts.

use crate::config::{RunConfig, TimeStep};
use crate::error::SimError;

use super::{AUTO_DT_DIVISOR, Chain};

/// The largest overlap a run may reach, as a fraction of the radius of the
/// smaller body of the contact (a grain's against a wall), by the two-body
/// Hertz estimate at the largest initial speed: δ_max = (½μv²/a)^{2/5}
/// (`chain_physics::hertz::max_overlap`). Past it a run is refused (one
/// kick of 1 mm/µs on a steel grain against a wall of D_w = 19 reaches
/// 14 radii): the contact law describes overlaps small against the radii,
/// and at half the radius the spheres are no longer spheres.
pub const MAX_OVERLAP_OF_RADIUS: f64 = 0.5;
/// Past this fraction of the radius a run warns (the paper's kick of
/// 9.9·10⁻⁵ mm/µs reaches under 1 %).
pub const WARN_OVERLAP_OF_RADIUS: f64 = 0.1;

/// At most this many steps per sample interval.
pub const MAX_STEPS_PER_SAMPLE: f64 = 1e12;
/// At most this many steps in one run (the paper's literal dt = 10⁻⁵ µs
/// over 10⁶ µs is 10¹¹).
pub const MAX_STEPS: f64 = 1e15;

/// The time step and the sampling plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The time step, µs: the sample interval over `steps_per_sample`,
    /// the config's step (which must divide it) or t_c/[`AUTO_DT_DIVISOR`]
    /// rounded down to divide it.
    pub dt_us: f64,
    /// Steps between two samples (the sample interval over `dt_us`).
    pub steps_per_sample: u64,
    /// Samples at t = k · sample_every_us for k = 0..samples.
    pub samples: u64,
    /// The sample interval, µs, as the config gives it.
    pub sample_every_us: f64,
    /// The end the config asks for, µs; the run ends at the last sample
    /// ([`Plan::t_last_us`]), which `note` mentions when it falls short.
    pub t_end_us: f64,
    /// The shortest time scale the step resolves, µs
    /// ([`Chain::shortest_time_scale`] at the largest kick or drive
    /// speed); `None` when nothing moves or acts.
    pub shortest_collision_time_us: Option<f64>,
    /// A note for the user about rounding, if any.
    pub note: Option<String>,
}

impl Plan {
    /// Steps in the whole run: (samples − 1) × steps per sample.
    pub fn steps(&self) -> u64 {
        (self.samples - 1) * self.steps_per_sample
    }

    /// Time of the last sample.
    pub fn t_last_us(&self) -> f64 {
        (self.samples - 1) as f64 * self.sample_every_us
    }

    /// The plan of `config` on its resolved `chain`: the sample grid, the
    /// time step and the checks on both (a refusal names `source` and the
    /// field).
    pub fn from_config(config: &RunConfig, chain: &Chain, source: &str) -> Result<Plan, SimError> {
        let err = |field: &str, problem: String| SimError::Config {
            path: source.into(),
            field: field.into(),
            problem,
        };
        let (samples, mut note) = sample_grid(config, source)?;
        let t_end = config.t_end_us;
        let every = config.sample_every_us;
        let t_c = time_scale(chain, t_end, &mut note, &err)?;
        let (dt, steps_per_sample) = time_step(&config.dt_us, every, t_c, &err)?;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(err("dt_us", format!("the time step came out as {dt} µs")));
        }
        match (samples - 1).checked_mul(steps_per_sample) {
            Some(total) if total as f64 <= MAX_STEPS => {}
            _ => {
                return Err(err(
                    "t_end_us",
                    format!(
                        "{samples} samples × {steps_per_sample} steps is more than the {MAX_STEPS:e} steps one run may take; shorten t_end_us or lengthen dt_us"
                    ),
                ));
            }
        }
        Ok(Plan {
            dt_us: dt,
            steps_per_sample,
            samples,
            sample_every_us: every,
            t_end_us: t_end,
            shortest_collision_time_us: t_c,
            note,
        })
    }
}

/// The number of samples from `t_end_us` and `sample_every_us`, and a note
/// when the run ends short of `t_end_us`, at the last sample.
fn sample_grid(config: &RunConfig, source: &str) -> Result<(u64, Option<String>), SimError> {
    let err = |field: &str, problem: String| SimError::Config {
        path: source.into(),
        field: field.into(),
        problem,
    };
    let t_end = config.t_end_us;
    if !(t_end.is_finite() && t_end > 0.0) {
        return Err(err(
            "t_end_us",
            format!(
                "must be a number > 0 (µs), got {}",
                crate::numfmt::echo(t_end)
            ),
        ));
    }
    let every = config.sample_every_us;
    if !(every.is_finite() && every > 0.0) {
        return Err(err(
            "sample_every_us",
            format!(
                "must be a number > 0 (µs), got {}",
                crate::numfmt::echo(every)
            ),
        ));
    }
    if every > t_end {
        return Err(err(
            "sample_every_us",
            format!(
                "{} µs is longer than the run (t_end_us = {})",
                crate::numfmt::echo(every),
                crate::numfmt::echo(t_end)
            ),
        ));
    }
    let intervals = (t_end / every * (1.0 + 1e-12)).floor();
    if intervals.is_nan() || intervals > 1e12 {
        return Err(err(
            "sample_every_us",
            format!("{intervals:e} samples; at most 1e12"),
        ));
    }
    let samples = intervals as u64 + 1;
    let mut note = None;
    let t_last = intervals * every;
    if (t_last - t_end).abs() > 1e-9 * t_end {
        note = Some(format!(
            "t_end_us = {} is not a multiple of sample_every_us = {}: the run ends at the last sample, {} µs",
            crate::numfmt::echo(t_end),
            crate::numfmt::echo(every),
            crate::numfmt::echo(t_last)
        ));
    }
    Ok((samples, note))
}

/// The shortest time scale of `chain` ([`Chain::shortest_time_scale`]) at
/// the fastest speed a kick or a drive (up to `t_end`) gives, which must
/// be resolvable; its largest Hertz overlap at that speed is refused past
/// [`MAX_OVERLAP_OF_RADIUS`] and noted in `note` past
/// [`WARN_OVERLAP_OF_RADIUS`].
fn time_scale(
    chain: &Chain,
    t_end: f64,
    note: &mut Option<String>,
    err: &dyn Fn(&str, String) -> SimError,
) -> Result<Option<f64>, SimError> {
    // A later kick adds its velocity to whatever the grain has then:
    // its own size decides, as an initial kick's does.
    let v_max = chain
        .v0
        .iter()
        .chain(chain.later_kicks.iter().map(|k| &k.v_mm_per_us))
        .fold(0.0f64, |m, v| m.max(v.abs()));
    // A drive moves its target at up to its own speed, and a grain it
    // pushes at up to twice that.
    let v_max =
        v_max.max(2.0 * chain_physics::drive::largest_speed(&chain.loads.resolved_drives, t_end));
    let t_c = chain.shortest_time_scale(v_max);
    if let Some(t) = t_c
        && !(t.is_finite() && t > 0.0)
    {
        return Err(err(
            "kicks",
            format!(
                "the shortest two-body collision time is {} µs: the kick speed {} mm/µs and the contacts' prefactors are beyond what double precision resolves",
                crate::numfmt::echo(t),
                crate::numfmt::echo(v_max)
            ),
        ));
    }
    // Hertz's law holds for overlaps small against the radii: the
    // two-body estimate at the largest initial speed decides.
    if let Some((k, delta, r)) = chain.largest_overlap(v_max) {
        let what = || {
            format!(
                "kick {} mm/µs: contact {k} ({}) reaches δ_max ≈ {} mm, {}× the radius {} mm",
                crate::numfmt::echo(v_max),
                if k == 0 {
                    "the left wall".to_owned()
                } else if k == chain.len() {
                    "the right wall".to_owned()
                } else {
                    format!("grains {k} and {}", k + 1)
                },
                crate::numfmt::significant(delta, 3),
                crate::numfmt::significant(delta / r, 2),
                crate::numfmt::echo(r)
            )
        };
        if delta > MAX_OVERLAP_OF_RADIUS * r {
            return Err(err(
                "kicks",
                format!(
                    "{}; past {MAX_OVERLAP_OF_RADIUS}× Hertz fails: kick less",
                    what()
                ),
            ));
        }
        if delta > WARN_OVERLAP_OF_RADIUS * r {
            let warning = format!(
                "{}: Hertz's law assumes overlaps much smaller than the radius",
                what()
            );
            *note = Some(match note.take() {
                Some(n) => format!("{n}; {warning}"),
                None => warning,
            });
        }
    }
    Ok(t_c)
}

/// The time step and the steps per sample interval `every`: a fixed step
/// must divide the interval, the automatic one is t_c/[`AUTO_DT_DIVISOR`]
/// rounded down to divide it.
fn time_step(
    dt_us: &TimeStep,
    every: f64,
    t_c: Option<f64>,
    err: &dyn Fn(&str, String) -> SimError,
) -> Result<(f64, u64), SimError> {
    Ok(match *dt_us {
        TimeStep::Fixed(dt) => {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(err(
                    "dt_us",
                    format!(
                        "must be a number > 0 (µs) or \"auto\", got {}",
                        crate::numfmt::echo(dt)
                    ),
                ));
            }
            if dt > every * (1.0 + 1e-12) {
                return Err(err(
                    "dt_us",
                    format!(
                        "{} µs is longer than the sample interval sample_every_us = {}",
                        crate::numfmt::echo(dt),
                        crate::numfmt::echo(every)
                    ),
                ));
            }
            let ratio = every / dt;
            let steps = ratio.round();
            if (ratio - steps).abs() > 1e-6 * steps.max(1.0) {
                return Err(err(
                    "sample_every_us",
                    format!(
                        "{} µs is not a multiple of dt_us = {} ({ratio:.4} steps); choose a dt that divides it, or \"auto\"",
                        crate::numfmt::echo(every),
                        crate::numfmt::echo(dt)
                    ),
                ));
            }
            if steps > MAX_STEPS_PER_SAMPLE {
                return Err(err(
                    "dt_us",
                    format!("{steps:e} steps per sample; at most {MAX_STEPS_PER_SAMPLE:e}"),
                ));
            }
            // Steps are counted per sample, so the sample times stay
            // exact multiples of sample_every_us.
            (every / steps, steps as u64)
        }
        TimeStep::Auto => match t_c {
            Some(t_c) => {
                let steps = (every / (t_c / AUTO_DT_DIVISOR)).ceil().max(1.0);
                if !(steps.is_finite() && steps <= MAX_STEPS_PER_SAMPLE) {
                    return Err(err(
                        "sample_every_us",
                        format!(
                            "the automatic step t_c/{AUTO_DT_DIVISOR} = {:e} µs needs {steps:e} steps per sample of {} µs; at most {MAX_STEPS_PER_SAMPLE:e}",
                            t_c / AUTO_DT_DIVISOR,
                            crate::numfmt::echo(every)
                        ),
                    ));
                }
                (every / steps, steps as u64)
            }
            // Nothing moves: one step per sample is exact.
            None => (every, 1),
        },
    })
}
