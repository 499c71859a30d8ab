pub use chain_sim::on_steel_clock;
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
  # A run of 20 ms sampled every 10 us on the steel clock, on the Teflon
  # chain's clock, with exactly the steel run's samples and steps (the
  # factor is applied inside, without rounding):
  chain-sim run preset:homogeneous-n38-teflon --steel-clock \\
      --t-end-us 20000 --sample-every-us 10 -q -o teflon.parquet")]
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

#[cfg(test)]
mod tests {
    use super::*;
    use chain_sim::Plan;

    /// (samples, steps per sample, steps) of a preset run with these
    /// overrides.
    fn shape(preset: &str, t_end_us: f64, every_us: f64) -> (u64, u64, u64) {
        let o = Overrides {
            t_end_us: Some(t_end_us),
            sample_every_us: Some(every_us),
            ..Overrides::default()
        };
        let loaded = load_config(&format!("preset:{preset}"), &o).unwrap();
        let chain = Chain::from_config(&loaded.config, &loaded.source).unwrap();
        let plan = Plan::from_config(&loaded.config, &chain, &loaded.source).unwrap();
        (plan.samples, plan.steps_per_sample, plan.steps())
    }

    /// The pipelines' runs (pipelines/figures.mk): the long runs of QUICK=1
    /// and of full mode, sampled as the presets are (10 µs), and the
    /// heatmaps' early runs (10 ms every 2 µs), all on the steel clock.
    const PIPELINE_RUNS: [(f64, f64); 3] = [(50_000.0, 10.0), (1.0e6, 10.0), (10_000.0, 2.0)];

    #[test]
    fn every_homogeneous_preset_has_the_steel_samples_and_steps() {
        let homogeneous: Vec<&str> = chain_sim::presets::names()
            .into_iter()
            .filter(|n| n.starts_with("homogeneous-"))
            .collect();
        assert_eq!(homogeneous.len(), 18);
        for (t, every) in PIPELINE_RUNS {
            let steel = shape("homogeneous-n38-stainless-steel", t, every);
            assert_eq!(steel.0, (t / every) as u64 + 1);
            for name in &homogeneous {
                let (t_m, every_m) =
                    on_steel_clock(&format!("preset:{name}"), &Overrides::default(), t, every)
                        .unwrap();
                assert_eq!(
                    shape(name, t_m, every_m),
                    steel,
                    "{name} at {t} µs every {every} µs"
                );
            }
        }
    }

    #[test]
    fn the_rounded_path_it_replaces_loses_samples() {
        // pipelines/lib/sim.sh before: t_end and the interval each times the
        // factor, printed with %.10g. Some material loses a sample that way
        // (PTFE: 20 000 against steel's 20 001), so the test above can fail.
        let g10 = |v: f64| numfmt::significant(v, 10).parse::<f64>().unwrap();
        let lost = chain_sim::presets::names()
            .into_iter()
            .filter(|n| n.starts_with("homogeneous-"))
            .filter(|name| {
                let loaded = load_config(&format!("preset:{name}"), &Overrides::default()).unwrap();
                let clock = Chain::from_config(&loaded.config, &loaded.source)
                    .unwrap()
                    .clock()
                    .unwrap();
                let (t, every) = (200_000.0 * clock.factor, 10.0 * clock.factor);
                shape(name, g10(t), g10(every)).0 != 20_001
            })
            .count();
        assert!(lost > 0);
    }

    #[test]
    fn mixed_grains_have_no_steel_clock() {
        let e = on_steel_clock(
            "preset:toy-n39-3-rubber",
            &Overrides::default(),
            1000.0,
            5.0,
        )
        .unwrap_err();
        assert!(e.to_string().contains("no clock factor"), "{e}");
        let e =
            on_steel_clock("preset:steel-n38-dw-19", &Overrides::default(), -1.0, 5.0).unwrap_err();
        assert!(e.to_string().contains("--t-end-us"), "{e}");
        // Steel grains: the factor is 1, the times are the steel ones.
        assert_eq!(
            on_steel_clock(
                "preset:steel-n38-dw-19",
                &Overrides::default(),
                20_000.0,
                10.0
            )
            .unwrap(),
            (20_000.0, 10.0)
        );
    }
}
