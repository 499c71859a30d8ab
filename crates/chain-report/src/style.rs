//! Shared look: font sizes, palette, panel letters, tick labels, the unit
//! of time axes.

use chain_io::numfmt::short_number;
use plotters::style::RGBColor;

pub const TITLE_H: u32 = 40;
pub const TITLE_FONT: u32 = 22;
pub const CAPTION_FONT: u32 = 19;
pub const AXIS_FONT: u32 = 17;
pub const TICK_FONT: u32 = 14;
pub const LEGEND_FONT: u32 = 14;

/// A colour-blind-safe palette (Okabe–Ito), black last.
const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(120, 120, 120),
    RGBColor(0, 0, 0),
];

pub fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Text as it may stand in an SVG or the page: every control character
/// left out (XML 1.0 forbids most of them, and a figure shows none), a tab
/// or line break as a space. Every string drawn into a figure or written
/// into the page goes through this: titles, captions, axis labels, legends,
/// file names (plotters and [`crate::page::render::esc`] escape the rest).
pub fn printable(s: &str) -> String {
    s.chars()
        .filter_map(|c| match c {
            '\t' | '\n' | '\r' => Some(' '),
            c if c.is_control() => None,
            c => Some(c),
        })
        .collect()
}

/// "(a) title", "(a)", "title" or "" (the title [`printable`]).
pub fn caption(letter: Option<&str>, title: &str) -> String {
    let title = printable(title);
    match (letter, title.is_empty()) {
        (Some(l), false) => format!("({l}) {title}"),
        (Some(l), true) => format!("({l})"),
        (None, _) => title.to_owned(),
    }
}

/// Panel letters: the characters of `given` (e.g. "bd"), else a, b, c, …
pub fn letters(given: Option<&str>, n: usize) -> Vec<String> {
    match given {
        Some(s) if !s.is_empty() => s.chars().map(|c| c.to_string()).collect(),
        _ => (0..n)
            .map(|i| char::from(b'a' + (i % 26) as u8).to_string())
            .collect(),
    }
}

/// A tick label. On a log axis, powers of ten read 10ⁿ (plain for 0.1, 1,
/// 10, 100) and the other ticks get no label; linear ticks are short
/// numbers.
pub fn tick(v: f64, log: bool) -> String {
    if log {
        if v <= 0.0 {
            return String::new();
        }
        let e = v.log10();
        if (e - e.round()).abs() > 1e-6 {
            return String::new();
        }
        let e = e.round() as i32;
        return match e {
            -1 => "0.1".into(),
            0 => "1".into(),
            1 => "10".into(),
            2 => "100".into(),
            _ => chain_io::numfmt::pow10(e),
        };
    }
    if v.abs() < 1e-12 {
        return "0".into();
    }
    short_number(v)
}

/// The unit of a time axis: µs (`us`), ms (`ms`) or s (`s`).
// No doc comments on the values: clap would show them as their help in
// `--help`.
#[allow(missing_docs)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TimeUnit {
    Us,
    Ms,
    S,
}

impl TimeUnit {
    /// This unit per µs (the tables' time unit).
    pub fn per_us(self) -> f64 {
        match self {
            TimeUnit::Us => 1.0,
            TimeUnit::Ms => 1e-3,
            TimeUnit::S => 1e-6,
        }
    }

    /// The axis label.
    pub fn label(self) -> &'static str {
        match self {
            TimeUnit::Us => "t (µs)",
            TimeUnit::Ms => "t (ms)",
            TimeUnit::S => "t (s)",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels() {
        assert_eq!(tick(1e-3, true), "10⁻³");
        assert_eq!(tick(1e4, true), "10⁴");
        assert_eq!(tick(3e-3, true), "");
        assert_eq!(tick(1.0, true), "1");
        assert_eq!(tick(0.25, false), "0.25");
        assert_eq!(caption(Some("b"), "D_w = 19"), "(b) D_w = 19");
        assert_eq!(caption(None, "a\x1bb\u{85}c\nd"), "abc d");
        assert_eq!(printable("σ\t<b>\u{7f}"), "σ <b>");
        assert_eq!(letters(Some("bd"), 2), vec!["b", "d"]);
        assert_eq!(letters(None, 3), vec!["a", "b", "c"]);
        assert_eq!(tick(1234.6, false), "1235");
        assert_eq!(tick(2.5e-5, false), "2.5e-5");
        assert_eq!(TimeUnit::Ms.per_us() * 20_000.0, 20.0);
    }
}
