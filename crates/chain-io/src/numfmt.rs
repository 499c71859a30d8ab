//! Every number a tool prints or a figure shows, in one of a few forms,
//! each kept exactly (the regression outputs and the figures' hashes
//! depend on the characters):
//!
//! * [`significant`]: C's `printf("%.Pg")` (Python's `format(x, ".Pg")`):
//!   P significant digits, trailing zeros dropped, exponent form outside
//!   1e-4 ≤ |x| < 10^P. Shell tools (`awk`, `printf`) read and write this
//!   form; the preset descriptions and chain-sim's reports use it.
//! * [`short_number`]: a label (a legend, a table of the report page, a
//!   tick): 4 significant digits, exponent form outside 1e-3 ≤ |v| < 1e5.
//! * [`echo`]: a number echoed in a message, as given (shortest
//!   round-trip form).
//! * [`compact`]: a bound or value in a message, Rust's `{}` or, outside
//!   1e-4 ≤ |v| < 1e6, `{:e}`.
//! * [`pow10`]: a power of ten as a label, `10⁻³`.
//!
//! ```
//! use chain_io::numfmt::significant;
//!
//! assert_eq!(significant(3.994325871986718, 6), "3.99433");
//! assert_eq!(significant(1.0, 17), "1");
//! assert_eq!(significant(0.0041, 6), "0.0041");
//! assert_eq!(significant(1234567.0, 4), "1.235e+06");
//! assert_eq!(significant(9.899e-5, 4), "9.899e-05");
//! ```

/// `x` with `digits` (≥ 1) significant digits, as `%.{digits}g` prints it.
pub fn significant(x: f64, digits: usize) -> String {
    let digits = digits.max(1);
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return if x.is_sign_negative() { "-0" } else { "0" }.into();
    }
    // Rounded once to `digits` digits; its exponent picks the form, as in C.
    let sci = format!("{:.*e}", digits - 1, x);
    let (mantissa, exponent) = sci.split_once('e').expect("`{:e}` has an exponent");
    let exponent: i32 = exponent.parse().expect("an integer exponent");
    if exponent < -4 || exponent >= digits as i32 {
        let sign = if exponent < 0 { '-' } else { '+' };
        format!(
            "{}e{sign}{:02}",
            trim_zeros(mantissa),
            exponent.unsigned_abs()
        )
    } else {
        let decimals = (digits as i32 - 1 - exponent) as usize;
        trim_zeros(&format!("{x:.decimals$}")).to_owned()
    }
}

/// "1.2300" → "1.23", "5.000" → "5", "40" → "40".
fn trim_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// A number echoed in a message: Rust's shortest round-trip form, with an
/// exponent where `{}` would print hundreds of digits (`5e-324`, `1e308`),
/// and whole numbers without a trailing `.0` (`400`).
///
/// ```
/// use chain_io::numfmt::echo;
///
/// assert_eq!(echo(5e-324), "5e-324");
/// assert_eq!(echo(1e308), "1e308");
/// assert_eq!(echo(400.0), "400");
/// assert_eq!(echo(-0.25), "-0.25");
/// assert_eq!(echo(f64::NAN), "NaN");
/// ```
pub fn echo(x: f64) -> String {
    let text = format!("{x:?}");
    match text.strip_suffix(".0") {
        Some(whole) => whole.to_owned(),
        None => text,
    }
}

/// A number as a short label: 4 significant digits, trailing zeros dropped,
/// scientific notation outside 1e-3 ≤ |v| < 1e5.
///
/// ```
/// use chain_io::numfmt::short_number;
///
/// assert_eq!(short_number(3.14159), "3.142");
/// assert_eq!(short_number(0.5), "0.5");
/// assert_eq!(short_number(123456.0), "1.235e5");
/// assert_eq!(short_number(0.0), "0");
/// ```
pub fn short_number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        let s = format!("{v:.3e}");
        let (m, e) = s.split_once('e').expect("scientific");
        return format!("{}e{e}", trim_zeros(m));
    }
    let digits = (3 - a.log10().floor() as i32).max(0) as usize;
    trim_zeros(&format!("{v:.digits$}")).to_owned()
}

/// `v` as a message states a bound or a value: Rust's `{}` form, or its
/// `{:e}` form for a finite non-zero `v` outside 1e-4 ≤ |v| < 1e6
/// (`inf`, `NaN`, `1e308`).
///
/// ```
/// use chain_io::numfmt::compact;
///
/// assert_eq!(compact(1e308), "1e308");
/// assert_eq!(compact(f64::INFINITY), "inf");
/// assert_eq!(compact(2.5), "2.5");
/// ```
pub fn compact(v: f64) -> String {
    if v.is_finite() && v != 0.0 && !(1e-4..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

const SUPERSCRIPT: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];

/// 10^e as a label with superscript digits: `10³`, `10⁻¹²`.
///
/// ```
/// assert_eq!(chain_io::numfmt::pow10(-12), "10⁻¹²");
/// ```
pub fn pow10(e: i32) -> String {
    let mut s = String::from("10");
    if e < 0 {
        s.push('⁻');
    }
    for d in e.unsigned_abs().to_string().bytes() {
        s.push(SUPERSCRIPT[(d - b'0') as usize]);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What C's `printf("%.Pg")` prints for the same doubles (checked with
    /// Python's `format(x, ".Pg")`; bash's printf reads long doubles and
    /// differs at 17 digits).
    #[test]
    fn matches_printf_g() {
        let cases: &[(f64, usize, &str)] = &[
            (1.758_003, 4, "1.758"),
            (0.004_150_1, 4, "0.00415"),
            (52.43, 4, "52.43"),
            (1e-5, 4, "1e-05"),
            (123_456.0, 6, "123456"),
            (1_234_567.0, 6, "1.23457e+06"),
            (0.5, 6, "0.5"),
            (-2.5, 3, "-2.5"),
            (99.99, 3, "100"),
            (999.96, 4, "1000"),
            (9999.6, 4, "1e+04"),
            (0.000_099_996, 4, "0.0001"),
            (3.994_325_871_986_718_3, 17, "3.9943258719867183"),
            (0.1, 17, "0.10000000000000001"),
        ];
        for &(x, p, want) in cases {
            assert_eq!(significant(x, p), want, "%.{p}g of {x:e}");
        }
    }
}
