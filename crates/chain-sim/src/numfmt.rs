//! Numbers as C's `printf("%.Pg")` (and Python's `format(x, ".Pg")`) write
//! them: P significant digits, trailing zeros dropped, exponent form outside
//! 1e-4 ≤ |x| < 10^P. Shell tools (`awk`, `printf`) read and write this
//! form, and the preset descriptions were first written with it.
//!
//! ```
//! use chain_sim::numfmt::significant;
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
/// use chain_sim::numfmt::echo;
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

#[cfg(test)]
mod tests {
    use super::significant;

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
