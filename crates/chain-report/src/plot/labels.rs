//! Default axis labels: of a table column (line kinds) and of a value spec
//! (point kinds). Columns are named by the table contracts' constants, so a
//! renamed column breaks the build here, not a figure.

use chain_io::tables::{fluctuation, spectrum, velocities, vmax};

use crate::style::TimeUnit;

/// An axis label for a column, with its unit; a time column (`t…_us`)
/// reads in `time_unit`.
pub fn column_label(col: &str, time_unit: TimeUnit) -> String {
    // An ensemble table's (chain-analyze ensemble) reductions of a column.
    for (suffix, what) in [
        ("_mean", "mean over members"),
        ("_std", "std across members"),
        ("_sem", "s.e. of the mean"),
    ] {
        if let Some(base) = col.strip_suffix(suffix) {
            let l = column_label(base, time_unit);
            if l != base {
                return format!("{l}, {what}");
            }
        }
    }
    match col {
        c if c.ends_with("_us") && c.starts_with('t') => time_unit.label().to_owned(),
        vmax::col::vmax_mm_per_us => "|v_max| (mm/µs)".into(),
        fluctuation::col::kappa => "κ(t)".into(),
        fluctuation::col::sigma_k => "σ_K".into(),
        spectrum::col::frequency_hz => "f (Hz)".into(),
        spectrum::col::dct_mm2_per_us2 => "DCT of v² (mm²/µs²)".into(),
        spectrum::col::power => "DCT² (mm⁴/µs⁴)".into(),
        velocities::col::v_mid_mm_per_us => "v (mm/µs)".into(),
        velocities::col::density_per_mm_per_us => "probability density (µs/mm)".into(),
        velocities::col::count => "count".into(),
        other => other.to_owned(),
    }
}

/// An axis label for a value spec: `rho-dw` → "ρD_w ((mm/µs)⁻²)",
/// `/parameters/sigma_us/value` → "σ (µs)", `abs:/x` → "|x|".
pub fn spec_label(spec: &str) -> String {
    let base = spec.trim_start_matches("abs:").trim_start_matches("neg:");
    let l = match base {
        "n" => "N".to_owned(),
        "dw" => "D_w (mm µs²/mg)".to_owned(),
        "d" => "D (mm µs²/mg)".to_owned(),
        "rho-dw" => "ρD_w ((mm/µs)⁻²)".to_owned(),
        "rho-d" => "ρD ((mm/µs)⁻²)".to_owned(),
        other => {
            let name = other
                .rsplit('/')
                .find(|s| !s.is_empty() && *s != "value")
                .unwrap_or(other);
            quantity_label(name).unwrap_or(name).to_owned()
        }
    };
    // Bars and signs go around the name, not the unit: |dI/dt| (mg mm/µs²).
    let (name, unit) = match l.split_once(" (") {
        Some((n, u)) => (n.to_owned(), format!(" ({u}")),
        None => (l.clone(), String::new()),
    };
    if spec.starts_with("abs:") {
        format!("|{name}|{unit}")
    } else if spec.starts_with("neg:") {
        format!("−{name}{unit}")
    } else {
        l
    }
}

/// Axis labels of the quantities chain-analyze and chain-fit report.
fn quantity_label(name: &str) -> Option<&'static str> {
    Some(match name {
        "sigma_us" => "σ (µs)",
        "tau_star_us" => "τ* (µs)",
        "r_squared" => "R²",
        "kappa_final" => "κ(t → ∞)",
        "b" => "exponent b",
        "grain_grain_mean" => "grain–grain contacts",
        "grain_wall_mean" => "grain–wall contacts",
        "delta32_left_mm3_2" | "delta32_right_mm3_2" => "⟨δ^3/2⟩ (mm^3/2)",
        "impulse_slope_left_mg_mm_per_us2" | "impulse_slope_right_mg_mm_per_us2" => {
            "dI/dt (mg mm/µs²)"
        }
        "mean_force_left_mg_mm_per_us2" | "mean_force_right_mg_mm_per_us2" => {
            "mean wall force (mg mm/µs²)"
        }
        "kbt_mg_mm2_per_us2" => "k_BT (mg mm²/µs²)",
        "kinetic_from_t_mg_mm2_per_us2" => "N k_BT/2 (mg mm²/µs²)",
        "mean_kinetic_mg_mm2_per_us2" => "⟨Σ m v²/2⟩ (mg mm²/µs²)",
        "kinetic_ratio" => "N k_BT/2 ÷ ⟨Σ m v²/2⟩",
        "peak_frequency_hz" => "peak frequency (Hz)",
        "mean_kinetic_fraction" => "⟨K⟩/E",
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_from_specs() {
        assert_eq!(spec_label("rho-dw"), "ρD_w ((mm/µs)⁻²)");
        assert_eq!(spec_label("/parameters/sigma_us/value"), "σ (µs)");
        assert_eq!(spec_label("/parameters/custom/value"), "custom");
        assert_eq!(
            spec_label("abs:result:/impulse_slope_right_mg_mm_per_us2"),
            "|dI/dt| (mg mm/µs²)"
        );
        assert_eq!(spec_label("neg:/x"), "−x");
    }

    #[test]
    fn labels_from_columns() {
        assert_eq!(column_label("t_end_us", TimeUnit::Ms), "t (ms)");
        assert_eq!(
            column_label("vmax_mm_per_us", TimeUnit::Ms),
            "|v_max| (mm/µs)"
        );
        assert_eq!(column_label("power", TimeUnit::Us), "DCT² (mm⁴/µs⁴)");
        assert_eq!(column_label("custom", TimeUnit::Us), "custom");
    }
}
