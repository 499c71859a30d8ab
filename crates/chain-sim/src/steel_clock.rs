//! Run lengths given on the steel clock, on a homogeneous chain's own
//! clock, exactly: at a fixed kick a chain of one material and radius is
//! a time-rescaling of the steel one by its clock factor
//! (ρD/ρD_steel)^{2/5}, so `t_end_us` and `sample_every_us` multiply by it
//! — as doubles, never through decimal text, and with the run length
//! chosen so that the number of samples is exactly the steel run's.
//! `chain-sim run --steel-clock` and `chain-sim plan`'s `steel_clock`
//! sweeps both use [`on_steel_clock`].

use crate::{Chain, Overrides, Plan, SimError, load_config};

/// The run length and sample interval of a config, given on the steel
/// clock (`t_end_us`, `every_us`), on its own clock: each times the clock
/// factor, as doubles (no rounding on the way). The run length is chosen so
/// that the run has exactly the number of samples a steel run of
/// `t_end_us`, `every_us` has (the automatic time step, t_c/divisor,
/// scales by the same factor, so the steps per sample are the steel
/// run's too: tested for every homogeneous preset). `overrides` are the
/// other command-line changes (members, …); their times are ignored.
pub fn on_steel_clock(
    config: &str,
    overrides: &Overrides,
    t_end_us: f64,
    every_us: f64,
) -> Result<(f64, f64), SimError> {
    let base = Overrides {
        t_end_us: None,
        sample_every_us: None,
        ..overrides.clone()
    };
    let loaded = load_config(config, &base)?;
    let chain = Chain::from_config(&loaded.config, &loaded.source)?;
    let bad = |field: &str, problem: String| SimError::Config {
        path: loaded.source.clone(),
        field: field.into(),
        problem,
    };
    let clock = chain.clock().ok_or_else(|| {
        bad(
            "grains",
            "--steel-clock: no clock factor: the grains are not all of one material and radius"
                .into(),
        )
    })?;
    for (name, v) in [("--t-end-us", t_end_us), ("--sample-every-us", every_us)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(SimError::Usage(format!(
                "{name}: with --steel-clock, expected a number > 0 (µs on the steel clock), got {}",
                crate::numfmt::echo(v)
            )));
        }
    }
    let f = clock.factor;
    let every = every_us * f;
    let mut t_end = t_end_us * f;
    // The samples of the steel run, counted as its plan counts them; the
    // scaled run gets the same count (n intervals of the scaled interval,
    // if t_end·f and every·f round apart).
    let mut steel = loaded.config.clone();
    (steel.t_end_us, steel.sample_every_us) = (t_end_us, every_us);
    let mut scaled = loaded.config.clone();
    (scaled.t_end_us, scaled.sample_every_us) = (t_end, every);
    let samples = |c: &crate::RunConfig| -> Result<u64, SimError> {
        Ok(Plan::from_config(c, &chain, &loaded.source)?.samples)
    };
    let want = samples(&steel)?;
    if samples(&scaled)? != want {
        t_end = (want - 1) as f64 * every;
        scaled.t_end_us = t_end;
        if samples(&scaled)? != want {
            return Err(bad(
                "t_end_us",
                format!(
                    "--steel-clock: no run length on this clock gives the steel run's {want} samples"
                ),
            ));
        }
    }
    Ok((t_end, every))
}
