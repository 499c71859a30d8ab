//! The embedded font. Text must render on a machine without any font
//! package, so DejaVu Sans (2.37, unmodified upstream file; licence in
//! `assets/DejaVu-LICENSE`) is compiled into the binary and registered with
//! plotters' `ab_glyph` text renderer before anything is drawn.

use std::sync::OnceLock;

/// DejaVu Sans, the whole TrueType file.
pub static DEJAVU_SANS: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The family name figures ask for. SVG viewers fall back to their own
/// sans-serif face when DejaVu Sans is not installed.
pub const FAMILY: &str = "sans-serif";

static REGISTERED: OnceLock<bool> = OnceLock::new();

/// Registers the embedded font (idempotent, thread safe). Returns false only
/// if the embedded bytes could not be parsed, which a test rules out.
pub fn register() -> bool {
    *REGISTERED.get_or_init(|| {
        use plotters::style::FontStyle;
        let mut ok = true;
        for style in [FontStyle::Normal, FontStyle::Bold, FontStyle::Italic] {
            ok &= plotters::style::register_font(FAMILY, style, DEJAVU_SANS).is_ok();
        }
        ok
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn embedded_font_registers() {
        assert!(super::DEJAVU_SANS.len() > 700_000);
        assert!(super::register());
    }
}
