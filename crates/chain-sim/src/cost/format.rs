//! How costs are written: counts, amounts, bytes and durations to three
//! significant digits.

/// A count as it is, or past 99 999 as 1.23e9 (three significant digits).
pub fn count(n: u64) -> String {
    if n < 100_000 {
        n.to_string()
    } else {
        format!("{:.2e}", n as f64)
    }
}

/// Three significant digits, without an exponent from 1e-4 to 1e9.
pub(crate) fn amount(x: f64) -> String {
    if (1000.0..1e9).contains(&x.abs()) {
        format!(
            "{:.0}",
            crate::numfmt::significant(x, 3).parse::<f64>().unwrap_or(x)
        )
    } else {
        crate::numfmt::significant(x, 3)
    }
}

/// Bytes as kB, MB, GB, TB, PB (powers of 1000, three significant digits).
pub fn bytes(b: u64) -> String {
    let b = b as f64;
    for (unit, scale) in [
        ("PB", 1e15),
        ("TB", 1e12),
        ("GB", 1e9),
        ("MB", 1e6),
        ("kB", 1e3),
    ] {
        if b >= scale {
            return format!("{} {unit}", crate::numfmt::significant(b / scale, 3));
        }
    }
    format!("{b} B")
}

/// Seconds as s, min, h or days (three significant digits).
pub fn duration(s: f64) -> String {
    let sig = |x: f64| crate::numfmt::significant(x, 3);
    if s < 120.0 {
        format!("{} s", sig(s))
    } else if s < 7200.0 {
        format!("{} min", sig(s / 60.0))
    } else if s < 3.0 * 86400.0 {
        format!("{} h", sig(s / 3600.0))
    } else {
        format!("{} days", sig(s / 86400.0))
    }
}
