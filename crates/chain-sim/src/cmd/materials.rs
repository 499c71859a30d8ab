use chain_sim::{SimError, materials};

/// Print the materials of Table I (slug, Y, σ, ρ, D, ρD).
#[derive(clap::Args)]
#[command(after_help = "\
The slug is what a config names (case-insensitive):
  {\"material\": \"stainless-steel\"}
D for a contact follows Eq. (2): D = ¾[(1−σ₁²)/Y₁ + (1−σ₂²)/Y₂], in mm µs²/mg
(1/GPa); the column is two grains of the material, ρD the paper's sort key.

Examples:
  chain-sim materials
  chain-sim materials --csv > materials.csv")]
pub struct Args {
    /// Print the CSV as shipped (data/materials.csv) instead of a table.
    #[arg(long)]
    csv: bool,
}

pub fn run(args: Args) -> Result<(), SimError> {
    if args.csv {
        return super::print_out(materials::MATERIALS_CSV);
    }
    let mut out = format!(
        "{:<22} {:<24} {:>10} {:>7} {:>9} {:>14} {:>10}\n",
        "slug", "name", "Y (GPa)", "σ", "ρ (mg/mm³)", "D (mm µs²/mg)", "ρD (mm/µs)⁻²"
    );
    for m in materials::table() {
        out += &format!(
            "{:<22} {:<24} {:>10} {:>7} {:>9} {:>14.4e} {:>10.4}\n",
            m.slug.as_deref().unwrap_or(""),
            m.name,
            m.youngs_gpa,
            m.poisson,
            m.density_mg_per_mm3,
            m.prefactor_with(m),
            m.rho_d()
        );
    }
    super::print_out(&out)
}
