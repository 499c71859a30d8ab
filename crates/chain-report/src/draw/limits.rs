//! What a figure can show, checked before plotters sees a number.
//!
//! plotters 0.3.7 computes an axis' key points (ticks and grid lines) in
//! loops that never end for some ranges:
//!
//! * a linear axis (`RangedCoordf64`, `compute_f64_key_points`) starts from
//!   `scale = 10^floor(log10(hi − lo))`: with `hi − lo = inf` (a bound ±inf,
//!   or bounds like ±1e308 whose difference overflows) the scale is inf,
//!   `rem_euclid(lo, inf)` is NaN, the point count NaN never exceeds the
//!   limit, and its `'outer` loop divides the scale by ten forever;
//! * a log axis (`LogCoord::key_points`) counts decades as
//!   `ln(hi/lo)/ln 10` cast to `usize`: when `hi/lo` overflows to inf (a
//!   bound inf, or 1e-10 and 1e300) that is `usize::MAX`, and `while
//!   max_points < bold_count / cnt` runs ~10¹⁸ times; with `hi = inf` the
//!   tick loop `while val <= end { val *= multiplier }` never ends either,
//!   and with `lo = 0` it multiplies 0 forever.
//!
//! So every range the report hands to plotters passes [`drawable`]: finite
//! bounds within ±[`MAX_AXIS`], `lo < hi`, a linear span of at least
//! [`MIN_REL_SPAN`] of the bounds' magnitude, and on a log axis
//! `lo ≥ `[`MIN_LOG_AXIS`] and at most [`MAX_DECADES`] decades. Ranges
//! given on the command line pass [`given`] (the same, with the data
//! limits). Data values pass [`value`] where they are read: finite and
//! within ±[`MAX_VALUE`] (an error naming the file, column and row); on a
//! log axis, values outside [[`MIN_LOG_VALUE`], [`MAX_VALUE`]] are left
//! out like values ≤ 0. The limits are far beyond any figure of the paper
//! (its axes span at most 15 decades, values between 1e-12 and 1e6).

use chain_io::numfmt::compact;

/// The largest magnitude of a value drawn (data, fit curve, error bar).
pub const MAX_VALUE: f64 = 1e300;
/// The smallest positive value a log axis shows.
pub const MIN_LOG_VALUE: f64 = 1e-300;
/// The most decades a log axis spans.
pub const MAX_DECADES: f64 = 300.0;
/// The smallest span of a linear axis, relative to the larger magnitude of
/// its bounds (f64 resolves 1e-16; ticks need a few digits more).
pub const MIN_REL_SPAN: f64 = 1e-12;
/// The largest magnitude of an axis bound, padding and decade rounding of
/// values within ±[`MAX_VALUE`] included.
pub const MAX_AXIS: f64 = 1e302;
/// The smallest lower bound of a log axis, decade rounding included.
pub const MIN_LOG_AXIS: f64 = 1e-302;

/// A data value: finite and within ±[`MAX_VALUE`], or what is wrong
/// with it ("inf, expected a finite number").
pub fn value(v: f64) -> Result<(), String> {
    if !v.is_finite() {
        return Err(format!("{}, expected a finite number", compact(v)));
    }
    if v.abs() > MAX_VALUE {
        return Err(format!(
            "{}, beyond ±{}: more than a figure can show",
            compact(v),
            compact(MAX_VALUE)
        ));
    }
    Ok(())
}

/// Whether a value within the data limits has a place on an axis of this
/// scale (a log axis leaves out values ≤ 0 and tiny ones).
pub fn on_axis(v: f64, log: bool) -> bool {
    v.is_finite() && v.abs() <= MAX_VALUE && (!log || (MIN_LOG_VALUE..=MAX_VALUE).contains(&v))
}

/// The decades between two positive bounds.
fn decades(lo: f64, hi: f64) -> f64 {
    hi.log10() - lo.log10()
}

fn check(lo: f64, hi: f64, log: bool, max: f64, min_log: f64) -> Result<(), String> {
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(format!(
            "{}..{}: the bounds must be finite",
            compact(lo),
            compact(hi)
        ));
    }
    if lo >= hi {
        return Err(format!(
            "{}..{}: expected LO < HI",
            compact(lo),
            compact(hi)
        ));
    }
    if lo.abs() > max || hi.abs() > max {
        return Err(format!(
            "{}..{}: the bounds must lie within ±{}",
            compact(lo),
            compact(hi),
            compact(max)
        ));
    }
    if log {
        if lo < min_log {
            return Err(format!(
                "{}..{}: a log axis needs LO ≥ {}",
                compact(lo),
                compact(hi),
                compact(min_log)
            ));
        }
        let d = decades(lo, hi);
        if d > MAX_DECADES {
            return Err(format!(
                "{}..{} spans {d:.0} decades; a log axis shows at most {MAX_DECADES}",
                compact(lo),
                compact(hi)
            ));
        }
    } else if hi - lo < MIN_REL_SPAN * lo.abs().max(hi.abs()) {
        return Err(format!(
            "{}..{}: LO and HI too close (the span must be at least {} of their magnitude)",
            compact(lo),
            compact(hi),
            compact(MIN_REL_SPAN)
        ));
    }
    Ok(())
}

/// An axis range given on the command line.
pub fn given(lo: f64, hi: f64, log: bool) -> Result<(), String> {
    check(lo, hi, log, MAX_VALUE, MIN_LOG_VALUE)
}

/// The range an axis is drawn with: checked last, right before plotters.
pub fn drawable(lo: f64, hi: f64, log: bool) -> Result<(), String> {
    check(lo, hi, log, MAX_AXIS, MIN_LOG_AXIS)
}

/// Whether a linear span is too small to draw (and gets widened).
pub fn too_narrow(lo: f64, hi: f64) -> bool {
    // A NaN span is too narrow as well: it compares as unordered.
    let wide = (hi - lo)
        .partial_cmp(&(MIN_REL_SPAN * lo.abs().max(hi.abs())))
        .is_some_and(|o| o != std::cmp::Ordering::Less);
    !wide || hi <= lo
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_and_ranges() {
        assert!(value(1.0).is_ok() && value(-1e300).is_ok());
        assert_eq!(
            value(f64::INFINITY).unwrap_err(),
            "inf, expected a finite number"
        );
        assert!(value(f64::NAN).unwrap_err().starts_with("NaN"));
        assert!(
            value(1e308)
                .unwrap_err()
                .starts_with("1e308, beyond ±1e300")
        );
        assert!(given(0.0, 8000.0, false).is_ok());
        assert!(given(0.0, f64::INFINITY, false).is_err());
        assert!(given(0.0, 1e308, false).is_err());
        assert!(given(1.0, 1.0 + 1e-15, false).is_err());
        assert!(given(0.0, 10.0, true).unwrap_err().contains("log axis"));
        assert!(given(1e-200, 1e200, true).unwrap_err().contains("decades"));
        assert!(given(1e-3, 1e4, true).is_ok());
        // Padding and decade rounding of the data limits stay drawable.
        assert!(drawable(-1.08e300, 1.08e300, false).is_ok());
        assert!(drawable(0.9999e-300, 1.0001e-1, true).is_ok());
        assert!(too_narrow(1.0, 1.0) && too_narrow(5.0, 4.0) && too_narrow(f64::NAN, 1.0));
        assert!(!too_narrow(0.0, 1e-300) && !too_narrow(1.0, 1.001));
        assert!(on_axis(1e-5, true) && !on_axis(0.0, true) && !on_axis(1e-310, true));
        assert!(on_axis(-3.0, false) && !on_axis(f64::INFINITY, false));
    }
}
