//! Time ranges: [`RangeSpec`], as the command line asks for one, resolved
//! against the run's span into a [`TimeRange`].

use serde::Serialize;

use super::Context;
use crate::error::{Error, Result};

/// How a time range was asked for on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RangeSpec {
    /// Every sample.
    Whole,
    /// The last fraction of the run: `[t_end − f·t_end, t_end]`.
    LastFraction(f64),
    /// Inclusive bounds; a missing one is the run's own end.
    Between {
        /// The first time, µs (`--from-us`).
        from_us: Option<f64>,
        /// The last time, µs (`--to-us`).
        to_us: Option<f64>,
    },
}

/// A resolved, non-empty, inclusive time range inside the run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TimeRange {
    /// The first time inside, µs.
    pub from_us: f64,
    /// The last time inside, µs.
    pub to_us: f64,
}

impl TimeRange {
    /// Whether sample time `t` is inside (with a rounding margin).
    #[inline]
    pub fn contains(&self, t: f64) -> bool {
        let eps = 1e-9 * (1.0 + t.abs());
        t >= self.from_us - eps && t <= self.to_us + eps
    }
}

impl RangeSpec {
    /// Checks the range against the run's span; an error names the input.
    pub fn resolve(&self, ctx: &Context) -> Result<TimeRange> {
        let (t0, t1) = (ctx.t_first_us, ctx.t_last_us);
        let (from, to) = match *self {
            RangeSpec::Whole => (t0, t1),
            RangeSpec::LastFraction(f) => {
                if !(f > 0.0 && f <= 1.0) {
                    return Err(Error::option(
                        "--last-fraction",
                        format!("{f:?}: expected a number in (0, 1]"),
                    ));
                }
                (t1 - f * (t1 - t0), t1)
            }
            RangeSpec::Between { from_us, to_us } => (from_us.unwrap_or(t0), to_us.unwrap_or(t1)),
        };
        if !(from.is_finite() && to.is_finite()) || from > to {
            return Err(Error::input(
                &ctx.input,
                format!("time range {from:?} to {to:?} µs is empty or reversed"),
            ));
        }
        let eps = 1e-9 * (1.0 + t1.abs());
        if from < t0 - eps || to > t1 + eps {
            return Err(Error::input(
                &ctx.input,
                format!(
                    "time range {from:?} to {to:?} µs is outside the run, which has samples from {t0:?} to {t1:?} µs"
                ),
            ));
        }
        Ok(TimeRange {
            from_us: from,
            to_us: to,
        })
    }
}
