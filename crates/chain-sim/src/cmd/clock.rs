use chain_sim::{Chain, Overrides, SimError, load_config, numfmt};

/// Print the clock factor (ρD/ρD_steel)^{2/5} of a config's grains.
#[derive(clap::Args)]
#[command(after_help = "\
A homogeneous chain (every grain of one material and radius) is an exact
time-rescaling of the steel one by this factor at the same kick, so run
lengths and sample intervals given on the steel clock are multiplied by it.
Prints one line, 17 significant digits by default (enough to read back the
same double; 1 for steel); a chain of mixed grains, such as the toy models, has
no clock factor and is an error. The same record is in every trajectory's
`chain.run.clock`.

Examples:
  chain-sim clock preset:homogeneous-n38-teflon
  chain-sim clock my-chain.json
  # The factor to 10 significant digits, as the presets' sampling holds it:
  chain-sim clock --digits 10 preset:homogeneous-n38-teflon
  # 20 ms on the steel clock, as the Teflon chain's run length:
  chain-sim clock preset:homogeneous-n38-teflon \\
      | awk '{ printf \"%.10g\\n\", 20000 * $1 }'")]
pub struct Args {
    /// Run description: a JSON file, `-` for stdin, or preset:NAME.
    config: String,
    /// Significant digits to print (as printf's %.Ng).
    #[arg(long, value_name = "N", default_value_t = 17,
          value_parser = clap::value_parser!(u8).range(1..=17))]
    digits: u8,
}

pub fn run(args: Args) -> Result<(), SimError> {
    let loaded = load_config(&args.config, &Overrides::default())?;
    let chain = Chain::from_config(&loaded.config, &loaded.source)?;
    let clock = chain.clock().ok_or_else(|| SimError::Config {
        path: loaded.source.clone(),
        field: "grains".into(),
        problem: "no clock factor: the grains are not all of one material and radius".into(),
    })?;
    super::print_out(&format!(
        "{}\n",
        numfmt::significant(clock.factor, args.digits.into())
    ))
}
